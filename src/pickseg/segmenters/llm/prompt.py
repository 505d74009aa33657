"""Messages for approaches A, B, C and feedback, fitted to the model's context window.

A: role, rules, Table I, output form. B: role, rules, the labelled example recordings (no
explanation of their characteristics), output form. C: both. feedback: C plus past mistakes
and their corrections. The series to segment is the user message, with its sample indices.

When a prompt exceeds the window, examples are reduced first (raw tables decimated, fewer per
primitive, then summarised), then corrections, and the series itself last; a note says what
was dropped.

The labels the prompt lists are the examples' vocabulary (:func:`prompt_vocabulary`): Table I's
five for the paper's data, a user's own primitives (and ``none``) otherwise. Approach A shows no
examples and stays Table I.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, replace
from typing import Generator, Iterator, Sequence

from ...errors import PicksegError, param
from ...types import LABELS, NONE, Example, Motion, vocabulary_of
from .encoding import ENCODINGS, encode
from .templates import Templates

APPROACHES = ("A", "B", "C", "feedback")
_EXPLAINS = {"A", "C", "feedback"}
_SHOWS_EXAMPLES = {"B", "C", "feedback"}
SAFETY_TOKENS = 64


@dataclass(frozen=True)
class PromptPlan:
    """How much of each block goes into a prompt (the knobs the fitter turns)."""

    per_label: int = 5
    example_encoding: str = "raw"
    example_step: int = 1
    n_corrections: int | None = None  # None: all
    series_step: int = 1


@dataclass
class Prompt:
    """Messages ready to send, their token count and what fitting them cost."""

    messages: list[dict]
    tokens: int
    plan: PromptPlan
    notes: list[str]


def prompt_vocabulary(approach: str, examples: Sequence[Example] = (), corrections: Sequence = ()) -> tuple[str, ...]:
    """The primitives a prompt lists: Table I's five for approach A or when the examples (and
    corrections, for feedback) name only those, else their own (sorted)."""
    if check_approach(approach) == "A":
        return LABELS
    names = vocabulary_of([*(lab for ex in examples for lab in ex.truth.labels),
                           *(lab for c in corrections for lab in c.correct.labels)])
    return LABELS if set(names) <= set(LABELS) else names


def answer_labels(vocabulary: Sequence[str]) -> tuple[str, ...]:
    """Labels an answer may use: a user's vocabulary may also say ``none`` (Table I's may not,
    as in the paper)."""
    return tuple(vocabulary) if tuple(vocabulary) == LABELS else (*vocabulary, NONE)


def label_values(vocabulary: Sequence[str]) -> dict[str, str]:
    """Template values that name the vocabulary (``{labels}``, ``{labels_or}``, the example answer)."""
    vocabulary = tuple(vocabulary)
    if vocabulary == LABELS:
        return {"labels": ", ".join(LABELS), "labels_or": "pull, slide, swing, tilt or twist",
                "example_names": "a slide and then a pull",
                "example_answer": "slide (Index 0\u201321), pull (Index 22\u201339)"}
    allowed = answer_labels(vocabulary)
    first, second = vocabulary[0], vocabulary[1 % len(vocabulary)]
    return {"labels": ", ".join(vocabulary) + f" (a span that is none of them is labelled {NONE})",
            "labels_or": ", ".join(allowed[:-1]) + f" or {allowed[-1]}",
            "example_names": f"{first} and then {second}",
            "example_answer": f"{first} (Index 0\u201321), {second} (Index 22\u201339)"}


def check_approach(approach: str) -> str:
    a = approach if approach == "feedback" else approach.upper()
    if a not in APPROACHES:
        raise PicksegError(None, f"unknown approach {approach!r} (choose from {', '.join(APPROACHES)})")
    return a


class PromptBuilder:
    """Builds the messages of one approach from templates, examples and corrections."""

    def __init__(self, approach: str = "C", encoding: str = "summary",
                 templates: Templates | None = None, examples: Sequence[Example] = (),
                 corrections: Sequence = (), per_label: int = 5) -> None:
        self.approach = check_approach(approach)
        if encoding not in ENCODINGS:
            raise PicksegError(None, f"unknown encoding {encoding!r} (choose from {', '.join(ENCODINGS)})")
        self.encoding = encoding
        self.templates = templates or Templates()
        self.examples = _by_label(examples) if self.approach in _SHOWS_EXAMPLES else {}
        self.corrections = list(corrections) if self.approach == "feedback" else []
        self.per_label = per_label
        self.vocabulary = prompt_vocabulary(self.approach, examples, self.corrections)
        self.answer_labels = answer_labels(self.vocabulary)
        self.vocabulary_notes: list[str] = []
        if self.approach in _SHOWS_EXAMPLES and not any(self.examples.values()):
            raise PicksegError(None, f"approach {self.approach} shows example recordings: give "
                               f"labelled examples (e.g. {param('examples', 'DIR')} with a train/ folder)")

    # -- building ---------------------------------------------------------------------------
    def base_plan(self) -> PromptPlan:
        return PromptPlan(per_label=self.per_label, example_encoding=self.encoding)

    def build(self, motion: Motion, plan: PromptPlan | None = None) -> list[dict]:
        plan = plan or self.base_plan()
        t = self.templates
        names = label_values(self.vocabulary)
        parts = [t.render("role", **names), t.text("rules")]
        if self.approach in _EXPLAINS:
            explanation = self._explanation()
            if explanation:
                parts.append(explanation)
        encodings = {self.encoding}
        if self.examples or self.corrections:
            encodings.add(plan.example_encoding)
        for enc in sorted(encodings):
            parts.append(t.render(f"encoding_{enc}", rate_hz=_fmt_rate(motion.rate_hz)))
        if self.examples:
            parts.append(t.render("examples", examples="\n\n".join(self._example_blocks(plan)),
                                  examples_kind=self._examples_kind()))
        corrections = self._corrections(plan)
        if corrections:
            blocks = [
                t.render("correction", number=i + 1, last_index=len(c.velocity) - 1,
                         series=encode(c.motion(), plan.example_encoding, step=plan.example_step),
                         answer=(c.model_answer or "(not recorded)").strip(),
                         correct=c.correct.to_text())
                for i, c in enumerate(corrections)
            ]
            parts.append(t.render("feedback", corrections="\n\n".join(blocks)))
        parts.append(t.render("output", **names))
        user = t.render("series", n_samples=len(motion), last_index=len(motion) - 1,
                        series=encode(motion, self.encoding, step=plan.series_step))
        return [{"role": "system", "content": "\n\n".join(parts)}, {"role": "user", "content": user}]

    def _explanation(self) -> str:
        """Table I's characteristics of the vocabulary's primitives (all of it for Table I's own)."""
        text = self.templates.text("explanation")
        if self.vocabulary == LABELS:
            return text
        lines = text.splitlines()
        kept = [ln for ln in lines if ln.startswith("- ") and ln[2:].split(":")[0].strip() in self.vocabulary]
        if not kept:
            self.vocabulary_notes = [f"approach {self.approach}: Table I's characteristics describe none of the "
                                     f"examples' primitives ({', '.join(self.vocabulary)}); the prompt shows the "
                                     "examples without them"]
            return ""
        return "\n".join([ln for ln in lines if not ln.startswith("- ")] + kept)

    def _examples_kind(self) -> str:
        """How the examples are labelled: by name (single primitives), or in the output form."""
        shown = [ex for exs in self.examples.values() for ex in exs]
        if all(len(ex.truth.segments) == 1 for ex in shown):
            return "each of one primitive performed alone, labelled with its name"
        if all(len(ex.truth.segments) > 1 for ex in shown):
            return "each a sequence of primitives, labelled with its segmentation in the answer's form"
        return ("each labelled with its name (one primitive performed alone) or with its segmentation in "
                "the answer's form (a sequence)")

    def _example_blocks(self, plan: PromptPlan) -> list[str]:
        out, number = [], 1
        for label in sorted(self.examples):
            for ex in self.examples.get(label, [])[: plan.per_label]:
                text = label if len(ex.truth.segments) == 1 else ex.truth.to_text()
                out.append(self.templates.render(
                    "example", number=number, label=text, last_index=len(ex.motion) - 1,
                    series=encode(ex.motion, plan.example_encoding, step=plan.example_step)))
                number += 1
        return out

    def _corrections(self, plan: PromptPlan) -> list:
        if plan.n_corrections is None:
            return self.corrections
        return self.corrections[len(self.corrections) - plan.n_corrections:] if plan.n_corrections else []

    # -- fitting ----------------------------------------------------------------------------
    def fit(self, motion: Motion, backend, max_tokens: int) -> Prompt:
        """The fullest prompt that leaves ``max_tokens`` for the answer in ``backend``'s window."""
        budget = backend.context_window - max_tokens - SAFETY_TOKENS
        base = self.base_plan()
        tried = 0
        for plan in self._reductions(base):
            messages = self.build(motion, plan)
            tokens = backend.count_messages(messages)
            tried += 1
            if tokens <= budget:
                notes = self.vocabulary_notes + self._notes(base, plan, backend.context_window)
                return Prompt(messages, tokens, plan, notes)
        if self.encoding == "summary":
            advice = ("use a model with a larger context window (or, if pickseg underestimates it, "
                      f"give it with {param('context_window')}), or a smaller {param('max_tokens')}")
        else:
            advice = (f"use {param('encoding', 'summary')} (far fewer tokens) or a model with a larger "
                      "context window")
        raise PicksegError(motion.path, f"approach {self.approach} does not fit the context window "
                           f"of {backend.context_window} tokens (with {max_tokens} for the answer) "
                           f"even after {tried} reductions; {advice}")

    def _reductions(self, base: PromptPlan) -> Iterator[PromptPlan]:
        """Ever smaller plans: examples first, then corrections, then the series."""
        plan = base
        yield plan
        has_ex = bool(self.examples)
        shown = bool(self.examples or self.corrections)
        if shown and plan.example_encoding == "raw":
            for step in (2, 4, 8):
                plan = replace(plan, example_step=step)
                yield plan
            if has_ex:
                plan = yield from self._fewer_per_label(plan)
            plan = replace(plan, example_encoding="summary", example_step=1, per_label=base.per_label)
            yield plan
        if has_ex:
            plan = yield from self._fewer_per_label(plan)
        for k in range(len(self.corrections) - 1, -1, -1):
            plan = replace(plan, n_corrections=k)
            yield plan
        if self.encoding == "raw":
            for step in (2, 3, 4, 6, 8):
                yield replace(plan, series_step=step)

    @staticmethod
    def _fewer_per_label(plan: PromptPlan) -> Generator[PromptPlan, None, PromptPlan]:
        """Yield ``plan`` with 3, 2, then 1 examples per label (those below its own); return the last."""
        for k in (3, 2, 1):
            if k < plan.per_label:
                plan = replace(plan, per_label=k)
                yield plan
        return plan

    def _notes(self, base: PromptPlan, plan: PromptPlan, window: int) -> list[str]:
        if plan == base:
            return []
        what = []
        if plan.example_encoding != base.example_encoding:
            what.append(f"examples shown in the {plan.example_encoding} encoding instead of {base.example_encoding}")
        if plan.example_step > 1:
            what.append(f"example tables decimated to 1 sample in {plan.example_step}")
        n_ex = sum(len(v) for v in self.examples.values())
        kept = sum(min(len(v), plan.per_label) for v in self.examples.values())
        if kept < n_ex:
            what.append(f"{kept} of {n_ex} examples kept ({plan.per_label} per primitive), {n_ex - kept} dropped")
        if plan.n_corrections is not None and plan.n_corrections < len(self.corrections):
            what.append(f"{len(self.corrections) - plan.n_corrections} oldest of "
                        f"{len(self.corrections)} corrections dropped")
        if plan.series_step > 1:
            what.append(f"series decimated to 1 sample in {plan.series_step} (original indices kept)")
        return [f"prompt fitted to the {window}-token context window: " + "; ".join(what)]


def _by_label(examples: Sequence[Example]) -> dict[str, list[Example]]:
    out: dict[str, list[Example]] = defaultdict(list)
    for ex in examples:
        out[ex.truth.segments[0].label].append(ex)
    return dict(out)


def _fmt_rate(rate_hz: float) -> str:
    return f"{rate_hz:g}"

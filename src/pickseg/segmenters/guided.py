"""The farmer's sentence as a constraint: align the recording to the instructed primitives.

The sentence fixes *what* happens and in which order; the data only has to say *when*. The
per-frame evidence of the examples method is aligned to that order by dynamic programming
(:func:`.decode.decode_sequence`). The free decoding is computed too: when it explains the data
far better than the instructed order, the sentence is probably wrong for this recording, and the
result says so and carries both answers. The primitives are those the examples taught (the
evidence's ``vocabulary_``): Table I's five by default, or a user's own, named in the sentence.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import PicksegError, param
from ..types import LABELS, NONE, Example, Motion, Segment, Segmentation
from .base import Segmenter, clone
from .decode import decode_free, decode_sequence, runs
from .examples import ExamplesSegmenter
from .instructions import parse_instruction
from .params import BASE_URL, SEED, Param
from .refine import forced_split, refine_onsets, segment_confidence


class GuidedSegmenter(Segmenter):
    """Segment a recording into the primitives a sentence names, in its order.

    Parameters
    ----------
    instruction: the sentence, e.g. "twist it and then pull it".
    sequence: the primitives directly (overrides ``instruction``).
    llm: a backend spec (``openai:MODEL``, ``local``); when given, the language model turns the
        sentence into primitives, and the deterministic parser is the fallback.
    base_url: server address for an OpenAI-compatible ``llm``.
    contradiction_per_s: log-likelihood per second by which the free decoding must beat the
        instructed one before the instruction is reported as contradicted by the data.
    base: the :class:`ExamplesSegmenter` that gives the evidence. Already fitted (e.g. a saved
        model), it is used as is and ``fit`` only resolves the sequence; otherwise a copy of it
        is fitted on the examples. Default: ``ExamplesSegmenter(seed=seed)``.
    seed: the default base's augmentation seed.
    """

    name = "guided"
    PARAMS = (
        Param("instruction", str, "the sentence that names the primitives, e.g. 'twist it then pull it'",
              flag="--instruction", metavar="TEXT", page=True),
        Param("sequence", None, "the primitives directly (overrides instruction)"),
        Param("llm", str, "a language model that reads the sentence (the built-in parser is the fallback)"),
        BASE_URL,
        Param("contradiction_per_s", float, "log-likelihood per second by which the free decoding must "
              "beat the instructed one to report a contradiction"),
        Param("base", None, "the examples segmenter that gives the per-frame evidence"),
        SEED,
    )

    def __init__(
        self,
        instruction: str | None = None,
        sequence: Sequence[str] | None = None,
        llm: str | None = None,
        base_url: str | None = None,
        contradiction_per_s: float = 1.0,
        base: ExamplesSegmenter | None = None,
        seed: int = 0,
    ) -> None:
        self.instruction = instruction
        self.sequence = sequence
        self.llm = llm
        self.base_url = base_url
        self.contradiction_per_s = contradiction_per_s
        self.base = base
        self.seed = seed

    def fit(self, examples: Sequence[Example] = ()) -> "GuidedSegmenter":
        if self.base is None:
            return self.fit_from(ExamplesSegmenter(seed=self.seed).fit(examples))
        if hasattr(self.base, "means_"):  # fitted already (a saved model): use it as is
            return self.fit_from(self.base)
        return self.fit_from(clone(self.base).fit(examples))

    def fit_from(self, base: ExamplesSegmenter) -> "GuidedSegmenter":
        """Fit on an examples model fitted already (e.g. the cached built-in one), used as is."""
        self.base_ = base
        self.vocabulary_ = self.base_.vocabulary_
        self.sequence_ = self._resolve_sequence()
        return self

    @property
    def reads_fruit_frame(self) -> bool:
        """As its fitted base does (an own-vocabulary base learned the examples' frame)."""
        return getattr(getattr(self, "base_", None), "reads_fruit_frame", True)

    def _check_known(self, wanted: Sequence[str]) -> None:
        vocabulary = self.base_.vocabulary_
        bad = [s for s in wanted if s not in vocabulary]
        if bad:
            raise PicksegError(None, f"unknown primitive(s) {', '.join(bad)} (the examples teach "
                                     f"{', '.join(vocabulary)})")
        if not wanted:
            raise PicksegError(None, "empty sequence of primitives")

    def _resolve_sequence(self) -> list[str]:
        vocabulary = self.base_.vocabulary_
        if self.sequence:
            self._check_known(self.sequence)
            return list(self.sequence)
        if not self.instruction:
            example = "twist it and then pull it" if vocabulary == LABELS else f"{vocabulary[0]} then {vocabulary[-1]}"
            raise PicksegError(None, f"the guided method needs {param('instruction', 'TEXT')} (e.g. '{example}')")
        if self.llm:
            from .llm.instruction import sequence_from_llm

            seq = sequence_from_llm(self.instruction, self.llm, base_url=self.base_url, vocabulary=vocabulary)
            if seq:
                return seq
        return parse_instruction(self.instruction, vocabulary)

    def predict(self, motion: Motion, sequence: Sequence[str] | None = None) -> Segmentation:
        """Align ``motion`` to the instructed primitives (or to ``sequence``, for this call only)."""
        if not hasattr(self, "base_"):
            self.fit()
        base = self.base_
        wanted = list(sequence) if sequence is not None else self.sequence_
        self._check_known(wanted)
        if getattr(base, "segment_model_", None) is not None:
            return self._predict_units(motion, wanted)
        names = base.vocabulary_
        post, f = base.posterior(motion)
        weight = f.activity
        loglik = base.loglik(motion, post, f)
        min_len = base.min_len(motion)
        seq = [names.index(s) for s in wanted]
        if len(motion) < len(seq):
            raise PicksegError(motion.path, f"{len(motion)} samples cannot hold the {len(seq)} instructed primitives")
        positions, _ = decode_sequence(loglik, seq, min_len)
        if names == LABELS:  # onsets and the rest between repeats are read from Table I's channels
            refined = refine_onsets(motion, positions, min_len, base.onset_threshold, classes=seq)
            segs = _resplit_repeats(motion, [(seq[i], a, b) for i, a, b in runs(refined)], min_len)
        else:
            segs = [(seq[i], a, b) for i, a, b in runs(positions)]
        states = np.asarray(seq)[positions]
        conf = segment_confidence(post, segs, weight)
        result = Segmentation(
            [Segment(names[c], a, b, round(p, 4)) for (c, a, b), p in zip(segs, conf)],
            n_samples=len(motion), rate_hz=motion.rate_hz, method=self.name, recording=motion.name,
        )
        free = decode_free(loglik, min_len, base.switch_penalty)
        free_ll = float(loglik[np.arange(len(free)), free].sum()) - base.switch_penalty * (len(runs(free)) - 1)
        guided_total = float(loglik[np.arange(len(states)), states].sum()) - base.switch_penalty * (len(seq) - 1)
        gap = free_ll - guided_total
        self.last_gap_ = gap
        free_labels = [names[c] for c, _, _ in runs(free)]
        contradicts = gap > self.contradiction_per_s * len(motion) / motion.rate_hz and free_labels != wanted
        return self._say_contradiction(result, wanted, base.predict(motion) if contradicts else None, gap)

    def _say_contradiction(self, result: Segmentation, wanted: list[str], free_seg: Segmentation | None,
                           gap: float) -> Segmentation:
        """Note on ``result`` that the free answer ``free_seg`` (None: no contradiction) is far
        more likely than the instructed one."""
        self.contradiction_ = free_seg
        if free_seg is not None:
            result.notes.append(
                f"the data contradict the instruction: it asks for {', '.join(wanted)}, but the "
                f"recording looks like {', '.join(free_seg.labels)} (free segmentation: {free_seg.to_text()}; "
                f"log-likelihood gap {gap:.1f})"
            )
        return result

    def _predict_units(self, motion: Motion, wanted: list[str]) -> Segmentation:
        """A user's own vocabulary: the segment model aligned to the instructed order (pauses
        allowed between units), and compared with its free answer as above."""
        model = self.base_.segment_model_
        segs = model.decode(motion, wanted)
        guided_total = model.score_
        result = Segmentation(
            [Segment(lab, a, b, round(c, 4)) for (lab, a, b), c in zip(segs, model.confidence(motion, segs))],
            n_samples=len(motion), rate_hz=motion.rate_hz, method=self.name, recording=motion.name,
        )
        free_seg = self.base_.predict(motion)
        self.last_gap_ = gap = model.score_ - guided_total
        pauses = set(model.pause_labels_) | {NONE}
        free_units = [lab for lab in free_seg.labels if lab not in pauses or lab in wanted]
        contradicts = gap > self.contradiction_per_s * len(motion) / motion.rate_hz and free_units != wanted
        return self._say_contradiction(result, wanted, free_seg if contradicts else None, gap)


def _resplit_repeats(motion: Motion, segs: list[tuple[int, int, int]], min_len: int) -> list[tuple[int, int, int]]:
    """Two instructed neighbours of one class: the evidence cannot place their boundary, the rest
    between the two strokes can."""
    segs = list(segs)
    for i in range(1, len(segs)):
        (c0, a0, _), (c1, _, b1) = segs[i - 1], segs[i]
        if c0 == c1:
            cut = forced_split(motion, c0, a0, b1, min_len)
            segs[i - 1], segs[i] = (c0, a0, cut - 1), (c1, cut, b1)
    return segs

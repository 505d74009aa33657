"""What to evaluate: a method name, its parameters, and the label it is reported under."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..segmenters.llm.prompt import APPROACHES as LLM_APPROACHES


@dataclass
class MethodSpec:
    """One column of Table II: ``get_segmenter(name, **params)`` reported as ``label``.

    ``label`` names the prediction cache folder, so two specs of one method with different
    parameters must carry different labels.
    """

    name: str
    params: dict = field(default_factory=dict)
    label: str = ""

    def __post_init__(self) -> None:
        if not self.label:
            self.label = self.name

    @property
    def approach(self) -> str | None:
        return self.params.get("approach") if self.name == "llm" else None

    @property
    def is_feedback(self) -> bool:
        """The feedback approach runs as a protocol over the test set, not per recording."""
        return self.approach == "feedback"

    @property
    def learns(self) -> bool:
        """Fitted on labelled recordings (so a dataset without ``train/`` is cross-validated);
        rules and approach A learn nothing, feedback runs its own protocol."""
        return self.name in ("examples", "guided") or self.approach in ("B", "C")

    @property
    def title(self) -> str:
        """Name in the paper's words: ``Approach A``, ``Feedback Approach``, else the label."""
        if self.is_feedback:
            return "Feedback Approach"
        if self.approach in ("A", "B", "C"):
            return f"Approach {self.approach}"
        return self.label

    @property
    def short(self) -> str:
        """Preferred one-letter mark for Table II cells (see :func:`marks_for`)."""
        if self.is_feedback:
            return "F"
        if self.approach in ("A", "B", "C"):
            return str(self.approach)
        return self.label[:1].upper()


def marks_for(specs: list[MethodSpec]) -> dict[str, str]:
    """label → cell mark, one letter where unique, the full label where letters collide."""
    letters = [s.short for s in specs]
    return {s.label: (s.short if letters.count(s.short) == 1 else s.label) for s in specs}


def expand_methods(
    methods: list[str], approaches: list[str] | None = None, llm_params: dict | None = None,
) -> list[MethodSpec]:
    """Command-line names → specs; ``llm`` becomes one spec per approach (default C).

    Raises ValueError on an unknown method or approach or a duplicate method, before anything runs.
    """
    from .. import segmenters

    unknown = [m for m in methods if m not in segmenters.METHODS]
    if unknown:
        raise ValueError(f"unknown method {', '.join(map(repr, unknown))} "
                         f"(choose from {', '.join(segmenters.METHODS)})")
    out: list[MethodSpec] = []
    for name in methods:
        if name != "llm":
            out.append(MethodSpec(name, {}, name))
            continue
        for approach in approaches or ["C"]:
            if approach not in LLM_APPROACHES:
                raise ValueError(
                    f"unknown approach {approach!r} (choose from {', '.join(LLM_APPROACHES)})")
            params = {**(llm_params or {}), "approach": approach}
            label = "llm-feedback" if approach == "feedback" else f"llm-{approach}"
            out.append(MethodSpec("llm", params, label))
    labels = [s.label for s in out]
    dupes = sorted({x for x in labels if labels.count(x) > 1})
    if dupes:
        raise ValueError(f"method given twice: {', '.join(dupes)}")
    return out

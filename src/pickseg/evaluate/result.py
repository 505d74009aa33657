"""What an evaluation produced: per method its predictions and scores, and the failures.

Its own module so that the runner (which fills it) and the report (which reads it) both depend
on it and not on each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..io.options import InputOptions
from ..types import Segmentation
from .data import Case
from .methods import MethodSpec


@dataclass
class Failure:
    method: str  # a method label, or "*" when the recording could not be loaded at all
    recording: str
    error: str


@dataclass
class MethodRun:
    """One method's predictions (by case name), their run info, and the fitted usage."""

    spec: MethodSpec
    predictions: dict[str, Segmentation] = field(default_factory=dict)
    info: dict[str, dict] = field(default_factory=dict)
    computed: int = 0  # predictions made in this run (the rest came from the cache)
    vocabulary: tuple[str, ...] | None = None  # what the fitted method can name (None: not fitted here)


@dataclass
class EvaluationResult:
    dataset: Path
    out_dir: Path
    methods: list[MethodSpec]
    cases: list[Case]
    runs: dict[str, MethodRun]
    scores: dict[str, dict[str, dict]]  # label → case name → metrics.score()
    summaries: dict[str, dict]  # label → metrics.summarize() (+ usage)
    failures: list[Failure]
    validation: list[str]
    options: InputOptions
    files: dict[str, Path] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)  # e.g. labels of the data a method cannot produce
    # "train": learned methods fit on train/ (or, with none, the built-in examples);
    # "leave-one-out": no train/, so each recording is predicted by a fit on the others
    protocol: str = "train"
    examples: Path | None = None  # what the learned methods fit on instead of train/ (--examples)

    @property
    def protocol_line(self) -> str:
        """One sentence saying how the learned methods were fitted (printed, and in report.md)."""
        learned = [m.label for m in self.methods if m.learns and not m.is_feedback]
        if self.protocol == "leave-one-out":
            n = len(self.cases)
            return (f"no train/ folder: {', '.join(learned)} evaluated by leave-one-recording-out "
                    f"cross-validation (each of the {n} recordings predicted by a fit on the other {n - 1})")
        if learned and self.examples is not None:
            return f"{', '.join(learned)} fitted on {self.examples}"
        if learned and not self.dataset.joinpath("train").is_dir():
            return f"no train/ folder: {', '.join(learned)} fitted on pickseg's built-in examples"
        return f"{', '.join(learned)} fitted on train/" if learned else ""

    @property
    def ok(self) -> bool:
        return not self.failures

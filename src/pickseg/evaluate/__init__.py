"""Evaluation: run methods over a dataset's test recordings, score them as in Table II and the
action-segmentation literature, and write ``metrics.json``, ``report.md`` and plots."""

from __future__ import annotations

from .data import Case, InputOptions
from .methods import LLM_APPROACHES, MethodSpec, expand_methods
from .report import tally_lines, totals_lines
from .result import EvaluationResult, Failure
from .runner import evaluate_dataset

__all__ = [
    "evaluate_dataset", "EvaluationResult", "Failure", "MethodSpec", "expand_methods",
    "LLM_APPROACHES", "InputOptions", "Case", "tally_lines", "totals_lines",
]

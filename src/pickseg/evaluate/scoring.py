"""Scoring one method's predictions against the test cases' truth (Table II and the standards)."""

from __future__ import annotations

from ..metrics import score, summarize
from .data import Case
from .result import Failure, MethodRun


def score_run(run: MethodRun, cases: list[Case]) -> tuple[dict[str, dict], dict, list[Failure]]:
    """Per case the scores of ``run``'s prediction, their summary (with the LLM usage), and the
    cases whose prediction could not be scored (a missing prediction is the runner's failure)."""
    scores: dict[str, dict] = {}
    failures: list[Failure] = []
    for case in cases:
        pred = run.predictions.get(case.name)
        if pred is None:
            continue
        try:
            scores[case.name] = score(case.truth, pred)
        except ValueError as exc:
            failures.append(Failure(run.spec.label, case.name, f"cannot score: {exc}"))
    summary = summarize(scores.values())
    summary["usage"] = total_usage(run)
    return scores, summary, failures


def total_usage(run: MethodRun) -> dict | None:
    """LLM calls and tokens summed over the run's recordings (None for other methods)."""
    totals: dict[str, float] = {}
    for info in run.info.values():
        for k, v in (info.get("usage") or {}).items():
            totals[k] = totals.get(k, 0) + v
    return totals or None

"""Running a method over labelled cases, choosing peers' free parameters, printing tables."""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import Callable, Sequence

from bench_data import Case
from pickseg.metrics import score, summarize
from pickseg.segmenters import Example, Segmenter


@dataclass
class Result:
    """One method on one test set: the pooled metrics and the time it took per recording."""

    method: str
    summary: dict
    seconds_per_recording: float
    note: str = ""


def predict_case(seg: Segmenter, case: Case):
    """``predict`` with whatever per-recording knowledge the method is granted (stated in the table).

    Peers flagged ``needs_oracle`` get the true number of segments; pickseg's guided method gets
    the true sequence, as a farmer's sentence would give it.
    """
    if getattr(seg, "needs_oracle", False):
        return seg.predict(case.motion, len(case.truth.segments))
    if getattr(seg, "name", "") == "guided":
        return seg.predict(case.motion, sequence=case.truth.labels)
    return seg.predict(case.motion)


def evaluate(seg: Segmenter, cases: Sequence[Case], label: str | None = None, note: str = "") -> Result:
    """Score ``seg`` (already fitted) on ``cases``; the time covers predict only (preprocessing is shared)."""
    scores, elapsed = [], 0.0
    for case in cases:
        t0 = time.perf_counter()
        pred = predict_case(seg, case)
        elapsed += time.perf_counter() - t0
        scores.append(score(case.truth, pred))
    return Result(label or seg.name, summarize(scores), elapsed / max(len(cases), 1), note)


def select(factory: Callable[..., Segmenter], grid: dict[str, Sequence], train: Sequence[Example],
           valid: Sequence[Case]) -> tuple[dict, Segmenter]:
    """The grid point with the best validation segment accuracy (ties: lower median boundary error).

    Only validation recordings are used, never the test set: this is how a user would tune a
    peer for this data, so it favours the peers rather than handicapping them.
    """
    best = None
    names = list(grid)
    for values in itertools.product(*(grid[n] for n in names)):
        params = dict(zip(names, values))
        seg = factory(**params).fit(train)
        s = evaluate(seg, valid).summary
        key = (s["segment_accuracy"] or 0.0, -(s["boundary_error_s"]["median"] or 1e9))
        if best is None or key > best[0]:
            best = (key, params, seg)
    return best[1], best[2]


COLUMNS = ("method", "segments correct", "exact seq.", "boundary err. median (s)", "p90 (s)",
           "F1@10", "F1@25", "F1@50", "ms / recording")


def _f(x, fmt: str) -> str:
    return "–" if x is None else format(x, fmt)


def row(r: Result) -> list[str]:
    s = r.summary
    b = s["boundary_error_s"]
    name = f"{r.method} ({r.note})" if r.note else r.method
    return [name, f"{s['correct']}/{s['segments']} ({_f(s['segment_accuracy'], '.1f')}%)",
            f"{s['exact_sequences']}/{s['recordings']}", _f(b["median"], ".2f"), _f(b["p90"], ".2f"),
            _f(s["f1"]["10"], ".1f"), _f(s["f1"]["25"], ".1f"), _f(s["f1"]["50"], ".1f"),
            _f(1000 * r.seconds_per_recording, ".1f")]


def markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(map(str, r)) + " |" for r in rows]
    return "\n".join(lines)

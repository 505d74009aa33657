"""Scores of a predicted segmentation against the truth.

:func:`score` gives everything for one recording (Table II marks, boundary errors, exact
sequence, and the MS-TCN standards); :func:`summarize` pools a method's recordings the way each
metric is conventionally pooled (segment and frame counts summed, edit averaged per recording,
F1 from summed tp/fp/fn, boundary errors pooled before taking median and p90).

Labels may be any vocabulary. A true ``none`` segment (a gap in the labels file) is no
primitive, so the Table II counts (``n_segments``, ``n_correct``) score the named segments only;
the gaps get their own count (``n_none``, ``n_none_correct``: did the method call them none?) and
appear in the confusion matrix, whose labels are those of truth and prediction together.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from ..types import LABELS, NONE, Segmentation, vocabulary_of
from .boundaries import boundary_errors
from .segments import matched_labels, segment_marks
from .standard import F1_THRESHOLDS, edit_score, f1_counts, f1_from_counts, frame_accuracy

__all__ = [
    "score", "summarize", "fraction_text", "segment_marks", "matched_labels",
    "boundary_errors", "frame_accuracy", "edit_score", "f1_counts", "F1_THRESHOLDS",
]


def _k(threshold: float) -> str:
    return str(int(round(threshold * 100)))


def run_labels(seg: Segmentation) -> list[str]:
    """Label sequence with adjacent repeats merged (what "the sequence" of a method is)."""
    out: list[str] = []
    for lab in seg.labels:
        if not out or out[-1] != lab:
            out.append(lab)
    return out


def score(truth: Segmentation, pred: Segmentation) -> dict:
    """All per-recording metrics as a JSON-ready dict."""
    matched = matched_labels(truth, pred)
    marks = segment_marks(truth, pred)
    named = [lab != NONE for lab in truth.labels]
    vocabulary = vocabulary_of(truth.labels + pred.labels)
    yt, yp = truth.frame_labels(vocabulary), pred.frame_labels(vocabulary)
    counts = {_k(k): list(f1_counts(yt, yp, k)) for k in F1_THRESHOLDS}
    return {
        "truth_labels": truth.labels,
        "matched": matched,
        "marks": marks,
        "n_segments": int(sum(named)),
        "n_correct": int(sum(m for m, n in zip(marks, named) if n)),
        "n_none": len(marks) - int(sum(named)),
        "n_none_correct": int(sum(m for m, n in zip(marks, named) if not n)),
        "boundary_errors_s": [round(float(e), 6) for e in boundary_errors(truth, pred)],
        "truth_sequence": run_labels(truth),
        "predicted_sequence": run_labels(pred),
        "exact_sequence": run_labels(truth) == run_labels(pred),
        "n_frames": int(yt.size),
        "n_frames_correct": int(np.sum(yt == yp)),
        "frame_accuracy": frame_accuracy(yt, yp),
        "edit": edit_score(yt, yp),
        "f1_counts": counts,
        "f1": {k: f1_from_counts(*c) for k, c in counts.items()},
    }


def _pct(num: float, den: float) -> float | None:
    return 100.0 * num / den if den else None


def summarize(scores: Iterable[dict]) -> dict:
    """Pool per-recording :func:`score` dicts into one method's summary."""
    scores = list(scores)
    n_seg = sum(s["n_segments"] for s in scores)
    n_ok = sum(s["n_correct"] for s in scores)
    n_exact = sum(bool(s["exact_sequence"]) for s in scores)
    errors = np.array([e for s in scores for e in s["boundary_errors_s"]], dtype=float)
    frames = sum(s["n_frames"] for s in scores)
    frames_ok = sum(s["n_frames_correct"] for s in scores)
    f1 = {}
    for k in (_k(t) for t in F1_THRESHOLDS):
        tp, fp, fn = (sum(s["f1_counts"][k][i] for s in scores) for i in range(3))
        f1[k] = f1_from_counts(tp, fp, fn)
    labels = confusion_labels(lab for s in scores for lab in (*s["truth_labels"], *s["matched"]))
    index = {lab: i for i, lab in enumerate(labels)}
    confusion = np.zeros((len(labels), len(labels)), dtype=int)
    for s in scores:
        for t, m in zip(s["truth_labels"], s["matched"]):
            confusion[index[t], index[m]] += 1
    return {
        "recordings": len(scores),
        "segments": n_seg,
        "correct": n_ok,
        "segment_accuracy": _pct(n_ok, n_seg),
        "segments_text": fraction_text(n_ok, n_seg),
        "exact_sequences": n_exact,
        "exact_sequence_rate": _pct(n_exact, len(scores)),
        "boundary_error_s": {
            "n": int(errors.size),
            "median": float(np.median(errors)) if errors.size else None,
            "p90": float(np.percentile(errors, 90)) if errors.size else None,
            "mean": float(np.mean(errors)) if errors.size else None,
        },
        "frame_accuracy": _pct(frames_ok, frames),
        "edit": float(np.mean([s["edit"] for s in scores])) if scores else None,
        "f1": f1,
        "confusion": {"labels": labels, "matrix": confusion.tolist()},
        "none_segments": sum(s.get("n_none", 0) for s in scores),
        "none_correct": sum(s.get("n_none_correct", 0) for s in scores),
    }


def confusion_labels(labels: Iterable[str]) -> list[str]:
    """Rows and columns of a confusion matrix: Table I's five whenever the labels are among them
    (so tables of the paper's data always line up), else the vocabulary seen; ``none`` last."""
    seen = set(labels)
    names = vocabulary_of(seen)
    out = list(LABELS) if set(names) <= set(LABELS) else list(names)
    return out + [NONE] if NONE in seen else out


def fraction_text(num: int, den: int) -> str:
    """The paper's form ``11 / 56 (19%)``: the percentage is truncated, as in Table II."""
    pct = (100 * num) // den if den else 0
    return f"{num} / {den} ({pct}%)"

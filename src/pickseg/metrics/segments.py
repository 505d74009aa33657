"""Table II scoring: is each ground-truth segment recognised?

The paper marks a true segment correct when the method's output names it; we make that
operational as "the predicted segment overlapping it most carries its label". A tie between
predicted segments of different labels (an even split) is *not* a recognition: the segment is
correct only when every maximally-overlapping predicted segment carries the true label.
"""

from __future__ import annotations

import numpy as np

from ..types import Segmentation


def check_comparable(truth: Segmentation, pred: Segmentation) -> None:
    """Scores compare sample indices, so both must live on the same grid."""
    if truth.n_samples != pred.n_samples:
        raise ValueError(
            f"prediction has {pred.n_samples} samples but the truth has {truth.n_samples}")
    if not np.isclose(truth.rate_hz, pred.rate_hz):
        raise ValueError(f"prediction is at {pred.rate_hz} Hz but the truth at {truth.rate_hz} Hz")


def overlaps(truth: Segmentation, pred: Segmentation) -> np.ndarray:
    """(n_true, n_pred) matrix of shared samples (inclusive index ranges)."""
    ts = np.array([[s.start, s.end] for s in truth.segments])
    ps = np.array([[s.start, s.end] for s in pred.segments])
    lo = np.maximum(ts[:, None, 0], ps[None, :, 0])
    hi = np.minimum(ts[:, None, 1], ps[None, :, 1])
    return np.clip(hi - lo + 1, 0, None)


def matched_labels(truth: Segmentation, pred: Segmentation) -> list[str]:
    """Per true segment, the label the prediction gives it (the max-overlap segment's).

    On a tie between different labels the first tied label that differs from the truth is
    returned, so a tie shows up as a confusion rather than a hit.
    """
    check_comparable(truth, pred)
    ov = overlaps(truth, pred)
    out = []
    for i, seg in enumerate(truth.segments):
        tied = np.flatnonzero(ov[i] == ov[i].max())
        labels = [pred.segments[j].label for j in tied]
        wrong = [lab for lab in labels if lab != seg.label]
        out.append(wrong[0] if wrong else seg.label)
    return out


def segment_marks(truth: Segmentation, pred: Segmentation) -> list[bool]:
    """Table II marks: one bool per true segment, in order."""
    return [m == s.label for m, s in zip(matched_labels(truth, pred), truth.segments)]

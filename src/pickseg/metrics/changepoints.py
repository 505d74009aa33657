"""Change-point precision, recall and F1 within a tolerance: the boundary score of the
segmentation literature on real human motion.

A change point is the start of every segment but the first, ``none`` segments included: a gap
between two labelled segments (a pause the annotator left unlabelled) therefore gives two change
points, its start and its end, and a segmenter that predicts the gap as a ``none`` segment is
scored on both. Predicted and true change points are matched one to one, closest pairs first,
and a pair counts only within ``tolerance_s``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np


def change_points(starts_s: Sequence[float]) -> np.ndarray:
    """Sorted change points (s) from segment start times (the first segment's start dropped)."""
    s = np.sort(np.asarray(starts_s, float))
    return s[1:] if s.size else s


def match_counts(truth_s: Sequence[float], pred_s: Sequence[float], tolerance_s: float) -> tuple[int, int, int]:
    """(tp, fp, fn): a greedy one-to-one matching of the closest pairs within ``tolerance_s``."""
    t, p = np.asarray(truth_s, float), np.asarray(pred_s, float)
    if t.size == 0 or p.size == 0:
        return 0, int(p.size), int(t.size)
    d = np.abs(t[:, None] - p[None, :])
    ii, jj = np.nonzero(d <= tolerance_s + 1e-9)
    order = np.argsort(d[ii, jj], kind="stable")
    used_t, used_p = set(), set()
    for k in order:
        i, j = int(ii[k]), int(jj[k])
        if i not in used_t and j not in used_p:
            used_t.add(i)
            used_p.add(j)
    tp = len(used_t)
    return tp, int(p.size) - tp, int(t.size) - tp


def prf(tp: int, fp: int, fn: int) -> dict:
    """Precision, recall and F1 (fractions, 0 when undefined)."""
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return {"precision": precision, "recall": recall, "f1": f1, "tp": tp, "fp": fp, "fn": fn}


def nearest_distances(truth_s: Sequence[float], pred_s: Sequence[float]) -> np.ndarray:
    """Seconds from each true change point to the nearest predicted one (inf when none)."""
    t, p = np.asarray(truth_s, float), np.asarray(pred_s, float)
    if t.size == 0:
        return np.zeros(0)
    if p.size == 0:
        return np.full(t.size, np.inf)
    return np.abs(t[:, None] - p[None, :]).min(axis=1)

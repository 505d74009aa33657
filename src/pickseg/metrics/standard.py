"""Action-segmentation standards, computed as MS-TCN's ``eval.py`` does.

Frame accuracy, the segmental edit score (Levenshtein distance between the run-length label
sequences, normalised by the longer one, ×100) and F1@k (a predicted segment is a true positive
when its IoU with the best-matching, not yet matched, same-label true segment is ≥ k). Segment
ends are exclusive here, exactly as in MS-TCN, so numbers are comparable with that literature.
F1 over a dataset is computed from the summed tp/fp/fn counts (see :func:`f1_from_counts`).
"""

from __future__ import annotations

import numpy as np

F1_THRESHOLDS: tuple[float, ...] = (0.10, 0.25, 0.50)


def runs(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run-length encode frame labels: (labels, starts, exclusive ends)."""
    frames = np.asarray(frames)
    if frames.size == 0:
        empty = np.zeros(0, dtype=np.int64)
        return frames[:0], empty, empty
    change = np.flatnonzero(frames[1:] != frames[:-1]) + 1
    starts = np.r_[0, change]
    ends = np.r_[change, frames.size]
    return frames[starts], starts, ends


def frame_accuracy(truth: np.ndarray, pred: np.ndarray) -> float:
    """Percentage of frames whose predicted class equals the true one."""
    truth, pred = np.asarray(truth), np.asarray(pred)
    if truth.shape != pred.shape:
        raise ValueError(f"frame arrays differ in length: {truth.shape} vs {pred.shape}")
    return 100.0 * float(np.mean(truth == pred)) if truth.size else 0.0


def levenshtein(a, b) -> int:
    """Edit distance between two short sequences (insert, delete, substitute all cost 1)."""
    a, b = list(a), list(b)
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, 1):
        cur = [i]
        for j, y in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y)))
        prev = cur
    return prev[-1]


def edit_score(truth: np.ndarray, pred: np.ndarray) -> float:
    """MS-TCN's normalised segmental edit score: ``(1 - D / max(|P|, |Y|)) × 100``."""
    p, _, _ = runs(pred)
    y, _, _ = runs(truth)
    longest = max(len(p), len(y))
    if longest == 0:
        return 100.0
    return (1.0 - levenshtein(p, y) / longest) * 100.0


def f1_counts(truth: np.ndarray, pred: np.ndarray, overlap: float) -> tuple[int, int, int]:
    """MS-TCN's ``f_score``: (tp, fp, fn) at IoU threshold ``overlap`` (a fraction)."""
    p_lab, p_start, p_end = runs(pred)
    y_lab, y_start, y_end = runs(truth)
    tp = fp = 0
    hits = np.zeros(len(y_lab), dtype=bool)
    for lab, a, b in zip(p_lab, p_start, p_end):  # greedy in time order, as MS-TCN
        inter = np.minimum(b, y_end) - np.maximum(a, y_start)
        union = np.maximum(b, y_end) - np.minimum(a, y_start)
        iou = inter / union * (y_lab == lab)
        idx = int(np.argmax(iou))
        if iou[idx] >= overlap and not hits[idx]:
            tp += 1
            hits[idx] = True
        else:
            fp += 1
    return tp, fp, int(len(y_lab) - hits.sum())


def f1_from_counts(tp: float, fp: float, fn: float) -> float:
    """F1 ×100 from (summed) counts; 0 where precision and recall are both undefined or zero."""
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    if precision + recall == 0:
        return 0.0
    return 100.0 * 2.0 * precision * recall / (precision + recall)


def f1_at_k(truth: np.ndarray, pred: np.ndarray, overlap: float) -> float:
    """F1@k ×100 for one recording."""
    return f1_from_counts(*f1_counts(truth, pred, overlap))

"""Boundary error (the paper's Fig. 3): how far each true transition is from a predicted one.

Boundaries live in sample-index space: a boundary at ``b`` means a segment starts at sample
``b``. The recording's two ends sit at ``0`` and ``n_samples``, so a prediction with no internal
boundary is charged the distance from each true boundary to the nearer end.
"""

from __future__ import annotations

import numpy as np

from ..types import Segmentation
from .segments import check_comparable


def boundary_indices(seg: Segmentation) -> np.ndarray:
    """Start index of every segment but the first."""
    return np.array([s.start for s in seg.segments[1:]], dtype=float)


def boundary_errors(truth: Segmentation, pred: Segmentation) -> np.ndarray:
    """Seconds from each true internal boundary to the nearest predicted one.

    One value per true boundary (``len(truth.segments) - 1`` values, possibly none), so a box
    plot can show every transition.
    """
    check_comparable(truth, pred)
    tb = boundary_indices(truth)
    pb = boundary_indices(pred)
    if pb.size == 0:
        pb = np.array([0.0, float(truth.n_samples)])
    if tb.size == 0:
        return np.zeros(0)
    dist = np.abs(tb[:, None] - pb[None, :]).min(axis=1)
    return dist / truth.rate_hz

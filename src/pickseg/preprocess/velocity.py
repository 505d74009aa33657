"""Velocities from smoothed poses: centred differences (paper §Pre-processing)."""

from __future__ import annotations

import numpy as np

from .quaternion import qconj, qmul


def linear_velocity(p: np.ndarray, dt: float) -> np.ndarray:
    """Centred differences inside, one-sided at the two ends (``np.gradient``)."""
    if len(p) < 2:
        return np.zeros_like(p)
    return np.gradient(p, dt, axis=0)


def angular_velocity(q: np.ndarray, dt: float) -> np.ndarray:
    """ω = 2·vec(Q̇ ⊗ Q*): the angular velocity expressed in the frame the poses are in ({F}).

    The spatial form computed by the authors' notebook; Q̇ from centred differences of a
    sign-continuous unit series.
    """
    if len(q) < 2:
        return np.zeros((len(q), 3))
    qdot = np.gradient(q, dt, axis=0)
    return 2.0 * qmul(qdot, qconj(q))[:, 1:]


def supremum(v: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """The paper's helper: the largest absolute value of the linear and of the angular channels.

    Plots divide by these so every recording shows on one scale whatever its magnitude.
    """
    sv = float(np.max(np.abs(v))) if np.size(v) else 0.0
    sw = float(np.max(np.abs(w))) if np.size(w) else 0.0
    return (sv if sv > 0 else 1.0), (sw if sw > 0 else 1.0)


def normalized(v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    sv, sw = supremum(v, w)
    return v / sv, w / sw

"""From velocity to pose: exact rotation steps, the admittance lag, and nothing approximate.

Orientation follows q̇ = ½ ω ⊗ q with ω the spatial angular velocity in {F}. Over one sample
the step is the exact exponential exp(½ ω dt) (ω taken at the midpoint), and the running
product of all steps is a prefix scan in log₂(N) vectorised passes rather than an N-step loop.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from ..preprocess.quaternion import qmul, qnormalize


def quat_exp(rotvec: np.ndarray) -> np.ndarray:
    """Unit quaternions of rotation vectors (…, 3): angle |r| about r/|r|."""
    rotvec = np.asarray(rotvec, float)
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(half)/angle → ½ as angle → 0
    k = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5)
    return np.concatenate([np.cos(half), k * rotvec], axis=-1)


def cumulative_left_product(steps: np.ndarray) -> np.ndarray:
    """Row i holds steps[i] ⊗ steps[i−1] ⊗ … ⊗ steps[0] (Hillis–Steele scan)."""
    out = np.array(steps, float, copy=True)
    shift = 1
    while shift < len(out):
        out[shift:] = qmul(out[shift:], out[:-shift])
        shift *= 2
    return qnormalize(out)


def integrate_pose(v: np.ndarray, w: np.ndarray, dt: float, p0: np.ndarray, q0: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Poses (N, 3) and (N, 4) from velocities (N, 3) sampled every ``dt`` s, trapezoidal."""
    v = np.asarray(v, float)
    w = np.asarray(w, float)
    dp = 0.5 * (v[1:] + v[:-1]) * dt
    p = np.asarray(p0, float) + np.vstack([np.zeros(3), np.cumsum(dp, axis=0)])
    steps = quat_exp(0.5 * (w[1:] + w[:-1]) * dt)
    rot = cumulative_left_product(np.vstack([[1.0, 0.0, 0.0, 0.0], steps]))
    q = qnormalize(qmul(rot, np.broadcast_to(np.asarray(q0, float), rot.shape)))
    return p, q


def first_order_lag(x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """Response of y' = (x − y)/τ, starting at rest (the robot trailing the hand's command)."""
    if tau <= 0:
        return np.asarray(x, float)
    a = np.exp(-dt / tau)
    return lfilter([1.0 - a], [1.0, -a], np.asarray(x, float), axis=0)

"""Hogan's minimum-jerk profile: the smooth bell-shaped speed of a human point-to-point reach.

A primitive is one or more *strokes*; each stroke moves its coordinate by a signed increment
along s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, which starts and ends at rest with zero acceleration. A
back-and-forth motion is several strokes of alternating sign that overlap a little, so the
velocity passes straight through zero at each reversal instead of dwelling there (a dwell is
what separates two primitives).
"""

from __future__ import annotations

import numpy as np


def minjerk(tau: np.ndarray) -> np.ndarray:
    """Normalised position s(τ) on [0, 1]; clamped to 0 before and 1 after the stroke."""
    tau = np.clip(np.asarray(tau, float), 0.0, 1.0)
    return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def minjerk_rate(tau: np.ndarray) -> np.ndarray:
    """ds/dτ = 30τ²(1 − τ)²: zero outside the stroke, peak 1.875 at τ = ½."""
    tau = np.asarray(tau, float)
    inside = (tau >= 0.0) & (tau <= 1.0)
    return np.where(inside, 30.0 * tau**2 * (1.0 - tau) ** 2, 0.0)


def stroke_times(duration: float, n_strokes: int, overlap: float) -> tuple[np.ndarray, float]:
    """Onsets and common length of ``n_strokes`` strokes that fill ``duration`` exactly.

    Consecutive strokes overlap by the fraction ``overlap`` of a stroke's length.
    """
    d = duration / (n_strokes - (n_strokes - 1) * overlap)
    return np.arange(n_strokes) * d * (1.0 - overlap), d


def strokes(t: np.ndarray, duration: float, increments: np.ndarray, overlap: float = 0.0
            ) -> tuple[np.ndarray, np.ndarray]:
    """Coordinate and its rate at local times ``t`` for strokes with the given increments.

    Returns ``(s, ds/dt)``; ``s`` ends at ``sum(increments)``. One increment of 1 is the plain
    minimum-jerk stroke of length ``duration``.
    """
    inc = np.asarray(increments, float)
    onsets, d = stroke_times(duration, len(inc), overlap)
    tau = (np.asarray(t, float)[:, None] - onsets[None, :]) / d
    s = minjerk(tau) @ inc
    sdot = minjerk_rate(tau) @ inc / d
    return s, sdot

"""The structure of real movement, read off the velocity series: strokes, speed minima, pauses
and changes of the direction of motion.

A hand moves in strokes: the speed rises and falls in a bell, linear and angular together, and
one movement unit ends where its stroke does — at a minimum of speed, or at the edge of a pause
when the hand rests (to grasp, to release). Inside a stroke the direction of motion changes
smoothly; between two units it often turns sharply. These are the evidence a boundary needs
besides Table I's axis shares, which drift inside one stroke of a real hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..types import Motion
from .features import FeatureConfig, _robust_peak

EPS = 1e-9


@dataclass
class MotionEvidence:
    """Per-frame motion structure of one recording (all arrays have one row per frame)."""

    speed: np.ndarray  # (M,) combined speed, linear and angular, each relative to its peak (≈ 0…1)
    minima: np.ndarray  # (M,) bool: a local minimum of speed with some depth (between two strokes)
    peaks: np.ndarray  # (M,) bool: the top of a stroke (a local maximum with some prominence)
    turn: np.ndarray  # (M,) 0 (straight on) … 2 (reversal): 1 − cos of the direction change
    local_depth: np.ndarray  # (M,) speed over the highest speed within ±window: small in a valley
    slope: np.ndarray  # (M,) d speed / dt relative to the peak, per second (falls < 0 < rises)


def combined_speed(motion: Motion, config: FeatureConfig = FeatureConfig(), angular_weight: float = 0.5) -> np.ndarray:
    """Linear and angular speed, each over the recording's own robust peak, combined (RMS).

    A real hand rotates and translates together: a stroke is where either moves, and a pause
    where neither does. Relative units make the evidence independent of size and of units.
    """
    sv = np.linalg.norm(np.asarray(motion.v, float), axis=1)
    sw = np.linalg.norm(np.asarray(motion.w, float), axis=1)
    av = sv / _robust_peak(sv, config.v_floor)
    aw = sw / _robust_peak(sw, config.w_floor)
    k = angular_weight * angular_weight
    return np.sqrt((av * av + k * aw * aw) / (1.0 + k))


def prominent_peaks(x: np.ndarray, prominence: float) -> np.ndarray:
    """Indices of the local maxima of ``x`` that stand at least ``prominence`` above the higher
    of the two valleys separating them from a higher point (or an end) on either side; a
    plateau counts once, at its middle. (What ``scipy.signal.find_peaks`` calls prominence,
    without importing scipy.signal, which costs seconds at start-up.)"""
    x = np.asarray(x, float)
    n = len(x)
    if n < 3:
        return np.zeros(0, dtype=np.int64)
    change = np.r_[True, x[1:] != x[:-1]]
    starts = np.flatnonzero(change)  # plateaus: runs of equal values
    vals = x[starts]
    ends = np.r_[starts[1:], n] - 1
    up = np.r_[False, vals[1:] > vals[:-1]]
    down = np.r_[vals[:-1] > vals[1:], False]
    out = []
    for r in np.flatnonzero(up & down):
        a, b, v = starts[r], ends[r], vals[r]
        higher_l = np.flatnonzero(x[:a] > v)
        higher_r = np.flatnonzero(x[b + 1 :] > v)
        lo = higher_l[-1] if higher_l.size else 0
        hi = b + 1 + higher_r[0] if higher_r.size else n - 1
        base = max(x[lo : a + 1].min(), x[b : hi + 1].min())
        if v - base >= prominence:
            out.append((a + b) // 2)
    return np.asarray(out, dtype=np.int64)


def _extrema(s: np.ndarray, prominence: float, maxima: bool) -> np.ndarray:
    out = np.zeros(len(s), dtype=bool)
    out[prominent_peaks(s if maxima else -np.asarray(s), prominence)] = True
    return out


def _window_max(s: np.ndarray, before: int, after: int) -> np.ndarray:
    """Highest value of ``s`` on frames t−before … t+after (the ends repeated outside)."""
    s = np.asarray(s, float)
    if s.size == 0:
        return s
    pad = np.concatenate([np.full(before, s[0]), s, np.full(after, s[-1])])
    return np.lib.stride_tricks.sliding_window_view(pad, before + after + 1).max(axis=1)


def direction_turn(motion: Motion, window_s: float = 0.25, config: FeatureConfig = FeatureConfig()) -> np.ndarray:
    """How sharply the direction of motion turns at each frame: 1 − cos between the mean
    velocity (linear and angular, relative to their peaks) over the ``window_s`` before and the
    ``window_s`` after it. 0 on a straight stroke, 1 at a right angle, 2 at a reversal."""
    v, w = np.asarray(motion.v, float), np.asarray(motion.w, float)
    m = len(v)
    if m < 3:
        return np.zeros(m)
    sv = _robust_peak(np.linalg.norm(v, axis=1), config.v_floor)
    sw = _robust_peak(np.linalg.norm(w, axis=1), config.w_floor)
    x = np.hstack([v / sv, w / sw])
    k = max(1, int(round(window_s * motion.rate_hz)))
    c = np.vstack([np.zeros((1, 6)), np.cumsum(x, axis=0)])
    t = np.arange(m)
    lo, hi = np.clip(t - k, 0, m), np.clip(t + k + 1, 0, m)
    before = c[t + 1] - c[lo]
    after = c[hi] - c[t]
    nb, na = np.linalg.norm(before, axis=1), np.linalg.norm(after, axis=1)
    cos = np.einsum("ij,ij->i", before, after) / (nb * na + EPS)
    return np.where((nb > EPS) & (na > EPS), 1.0 - cos, 0.0)


def motion_evidence(
    motion: Motion, prominence: float = 0.03, window_s: float = 0.5, turn_window_s: float = 0.25,
    config: FeatureConfig = FeatureConfig(), angular_weight: float = 0.5,
) -> MotionEvidence:
    """Strokes, minima, pauses and turns of one recording.

    ``prominence`` (relative to the peak) is the least depth a valley between two strokes needs
    to count as a minimum: the hand's tremor makes shallower ones everywhere.
    """
    s = combined_speed(motion, config, angular_weight)
    k = max(1, int(round(window_s * motion.rate_hz)))
    slope = np.gradient(s) * motion.rate_hz if len(s) >= 2 else np.zeros_like(s)
    return MotionEvidence(
        speed=s,
        minima=_extrema(s, prominence, maxima=False),
        peaks=_extrema(s, 0.1, maxima=True),
        turn=direction_turn(motion, turn_window_s, config),
        local_depth=s / (_window_max(s, k, k) + EPS),
        slope=slope,
    )


def in_stroke(speed: np.ndarray, rate_hz: float, window_s: float = 0.5, rest: float = 0.1) -> np.ndarray:
    """0 … 1 per frame: how surely the hand is inside one stroke rather than between two.

    A frame is between strokes when its speed is low against the highest speed on *both* sides
    within ``window_s`` (a valley), or when the hand rests (below ``rest`` of its peak); the
    falling tail of a stroke into a rest is still inside it. Continuous, so that the answer
    does not jump with the sampling rate.
    """
    s = np.asarray(speed, float)
    if s.size == 0:
        return s
    k = max(1, int(round(window_s * rate_hz)))
    left, right = _window_max(s, k, 0), _window_max(s, 0, k)
    valley = s / (np.minimum(left, right) + EPS)
    return np.clip((valley - 0.5) / 0.4, 0.0, 1.0) * np.clip((s - 0.5 * rest) / rest, 0.0, 1.0)


def pauses(speed: np.ndarray, level: float, min_frames: int = 2) -> list[tuple[int, int]]:
    """Runs of frames (start, end inclusive) where the speed stays below ``level``."""
    quiet = np.r_[False, np.asarray(speed) < level, False]
    edges = np.flatnonzero(np.diff(quiet.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2]) if b - a >= min_frames]


def strokes(ev: MotionEvidence) -> list[tuple[int, int, int]]:
    """(start, peak, end) of each stroke: the frames between two consecutive speed minima (or
    the ends of the recording) around one or more peaks."""
    m = len(ev.speed)
    cuts = np.r_[0, np.flatnonzero(ev.minima), m - 1]
    out = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b > a:
            out.append((int(a), int(a + np.argmax(ev.speed[a : b + 1])), int(b)))
    return out

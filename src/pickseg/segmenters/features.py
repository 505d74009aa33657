"""Per-frame kinematic features read off the velocity series, shared by every method.

Table I separates the primitives by *which axes move*: rotation about x, y or z picks twist, tilt
or swing; translation without significant rotation is a pull along x or a slide in the y–z plane.
So the features are axis shares (sign-free, so back-and-forth motion looks the same both ways), the
balance between rotation and translation, and activity relative to the recording's own peak (rest
is where neither moves).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..types import Motion

EPS = 1e-12
REST_LEVEL = 0.05  # share of the recording's peak speed below which a frame is rest


@dataclass(frozen=True)
class FeatureConfig:
    """Scales that turn physical units into comparable quantities.

    ``lever_m`` converts rotation to an equivalent translation speed (rad/s × m): a rotation is
    "significant" when ω·lever is comparable to the linear speed. ``v_floor``/``w_floor`` keep a
    recording that barely moves (or never rotates) from having its noise blown up to full scale.
    """

    lever_m: float = 0.1
    v_floor: float = 0.01  # m/s
    w_floor: float = 0.08  # rad/s
    smooth_frames: int = 1


def _robust_peak(x: np.ndarray, floor: float) -> float:
    if x.size == 0:
        return floor
    return max(float(np.percentile(x, 98)), floor)


def _smooth(x: np.ndarray, k: int) -> np.ndarray:
    if k <= 0 or len(x) < 3:
        return x
    width = 2 * k + 1
    kernel = np.ones(width) / width
    pad = np.pad(x, ((k, k), (0, 0)), mode="edge")
    return np.stack([np.convolve(pad[:, j], kernel, mode="valid") for j in range(x.shape[1])], axis=1)


@dataclass
class Frames:
    """The feature table of one motion (all arrays have one row per frame)."""

    v_share: np.ndarray  # (M, 3) v_i² / |v|²
    w_share: np.ndarray  # (M, 3) ω_i² / |ω|²
    rot_ratio: np.ndarray  # (M,) ω·L / (|v| + ω·L)
    act_v: np.ndarray  # (M,) |v| / recording peak
    act_w: np.ndarray  # (M,) |ω| / recording peak
    speed_v: np.ndarray  # (M,) |v| m/s
    speed_w: np.ndarray  # (M,) |ω| rad/s

    @property
    def activity(self) -> np.ndarray:
        """How much the arm moves, 0 (rest) to 1 (the recording's peak), as a vote weight.

        Below ``REST_LEVEL`` of the peak a hand is holding still: slow drift there has confident
        axis shares but says nothing about a primitive, and summed over a long rest it would
        outvote the cost of a switch, so it weighs nothing.
        """
        a = np.maximum(self.act_v, self.act_w)
        return np.clip((a - REST_LEVEL) / (1.0 - REST_LEVEL), 0.0, 1.0)

    def matrix(self) -> np.ndarray:
        """Features for a learned classifier: shares, balance, and log speeds."""
        return np.column_stack(
            [
                self.v_share,
                self.w_share,
                self.rot_ratio,
                np.log(self.speed_v + 1e-3),
                np.log(self.speed_w + 1e-2),
                self.act_v,
                self.act_w,
            ]
        )


def frame_features(motion: Motion, config: FeatureConfig = FeatureConfig()) -> Frames:
    v = _smooth(np.asarray(motion.v, float), config.smooth_frames)
    w = _smooth(np.asarray(motion.w, float), config.smooth_frames)
    v2, w2 = v * v, w * w
    sv2, sw2 = v2.sum(1), w2.sum(1)
    sv, sw = np.sqrt(sv2), np.sqrt(sw2)
    rot = sw * config.lever_m
    return Frames(
        v_share=v2 / (sv2[:, None] + EPS),
        w_share=w2 / (sw2[:, None] + EPS),
        rot_ratio=rot / (sv + rot + EPS),
        act_v=sv / _robust_peak(sv, config.v_floor),
        act_w=sw / _robust_peak(sw, config.w_floor),
        speed_v=sv,
        speed_w=sw,
    )

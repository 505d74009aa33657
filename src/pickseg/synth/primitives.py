"""The five primitives of Table I as velocity-profile generators in the fruit frame {F}.

Each primitive moves one normalised coordinate along minimum-jerk strokes and maps it onto the
axes Table I names: pull along x, slide in the y–z plane, swing as a pendulum about the stem
(yaw about z carrying the fruit along y), tilt about y with a small coupled drop in z, twist
about x in place. Cross-axis leakage (a hand never moves along one axis only) rides on the same
strokes, slightly delayed (it trails the intended motion, never precedes its onset).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..types import LABELS
from .minjerk import strokes
from .tiers import Tier

ROT_LEVER_M = 0.05
"""Metres of stray translation per radian of rotation (a twisting hand moves its wrist a little)."""
TRANS_LEVER_M = 0.25
"""Metres of translation per radian of stray rotation (a pulling hand turns a little)."""
V_MAX = 0.6   # m/s: fastest stroke a hand drives the admittance-controlled arm through
W_MAX = 3.0   # rad/s
MIN_STROKE_S = 0.4  # a reversal faster than this would blur away under the 0.1 s smoothing kernel

DEG = np.pi / 180.0

# Main axes per label: (linear channels, angular channels) that carry the characteristic motion.
MAIN_AXES: dict[str, tuple[tuple[int, ...], tuple[int, ...]]] = {
    "pull": ((0,), ()),
    "slide": ((1, 2), ()),
    "swing": ((0, 1), (2,)),
    "tilt": ((2,), (1,)),
    "twist": ((), (0,)),
}


@dataclass(frozen=True)
class Primitive:
    """One sampled primitive; ``velocity`` evaluates it at times measured from its onset.

    ``lin``/``ang`` are the displacement (m / rad, in {F}) per unit of the normalised coordinate,
    whose strokes have the signed ``increments`` (first = 1). A swing uses ``pivot_m``: the
    fruit turns about a stem that far behind it, so its translation follows the yaw exactly.
    """

    label: str
    duration: float
    increments: np.ndarray
    overlap: float
    lin: np.ndarray
    ang: np.ndarray
    pivot_m: float
    leak: np.ndarray  # (6,) leakage per unit coordinate: 3 linear (m), 3 angular (rad)
    leak_delay: float

    @property
    def reversals(self) -> int:
        return len(self.increments) - 1

    def velocity(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Linear (m/s) and angular (rad/s) velocity in {F} at local times ``t``: (n, 3) each."""
        s, sdot = strokes(t, self.duration, self.increments, self.overlap)
        v = sdot[:, None] * self.lin[None, :]
        w = sdot[:, None] * self.ang[None, :]
        if self.pivot_m > 0.0:  # pendulum about the stem: v = ω × r, r of length pivot_m
            theta, theta_dot = s * self.ang[2], sdot * self.ang[2]
            v = v + self.pivot_m * theta_dot[:, None] * np.stack(
                [-np.sin(theta), np.cos(theta), np.zeros_like(theta)], axis=1)
        if np.any(self.leak):
            _, sd_leak = strokes(t - self.leak_delay, self.duration, self.increments, self.overlap)
            v = v + sd_leak[:, None] * self.leak[None, :3]
            w = w + sd_leak[:, None] * self.leak[None, 3:]
        return v, w


def sample_primitive(label: str, rng: np.random.Generator, tier: Tier) -> Primitive:
    """Draw one primitive of ``label`` with Table I's axes and human-like ranges."""
    if label not in MAIN_AXES:
        raise ValueError(f"unknown primitive {label!r} (expected one of {', '.join(LABELS)})")
    increments, overlap = np.array([1.0]), 0.0
    if label in ("twist", "swing") and rng.random() < tier.p_back_and_forth:
        n_rev = int(rng.integers(tier.reversals[0], tier.reversals[1] + 1))
        back = rng.uniform(0.8, 1.5, size=n_rev) * np.where(np.arange(n_rev) % 2 == 0, -1.0, 1.0)
        increments = np.r_[1.0, back]
        overlap = rng.uniform(0.15, 0.3)
    oscillating = len(increments) > 1  # back-and-forth strokes are smaller than one long stroke

    sign = rng.choice([-1.0, 1.0])
    lin, ang, pivot = np.zeros(3), np.zeros(3), 0.0
    if label == "pull":
        lin[0] = sign * rng.uniform(0.03, 0.15)
    elif label == "slide":
        phi = rng.uniform(0.0, 2.0 * np.pi)
        lin[1:] = rng.uniform(0.03, 0.12) * np.array([np.cos(phi), np.sin(phi)])
    elif label == "swing":
        yaw = rng.uniform(10.0, 25.0 if oscillating else 40.0) * DEG
        ang[2] = sign * yaw
        pivot = rng.uniform(0.02, 0.10) / np.sin(yaw)  # the fruit travels 2–10 cm along y
    elif label == "tilt":
        pitch = rng.uniform(10.0, 45.0) * DEG
        ang[1] = sign * pitch
        lin[2] = -sign * pitch * rng.uniform(0.01, 0.03)  # centre of rotation 1–3 cm off the fruit
    else:  # twist
        ang[0] = sign * rng.uniform(15.0, 50.0 if oscillating else 90.0) * DEG
    reach = np.linalg.norm(lin) + pivot * np.sin(abs(ang[2]))
    turn = np.linalg.norm(ang)

    # duration: the tier's range, but no stroke faster than a hand or than the smoothing resolves
    n = len(increments)
    fastest = 1.875 * np.max(np.abs(increments)) * max(reach / V_MAX, turn / W_MAX)
    stroke_min = max(fastest, MIN_STROKE_S if oscillating else 0.0)
    lo, hi = tier.duration_s
    lo = max(lo, stroke_min * (n - (n - 1) * overlap))
    duration = rng.uniform(lo, max(hi, lo))

    main_lin, main_ang = MAIN_AXES[label]
    coef = rng.uniform(*tier.leakage, size=6) * rng.choice([-1.0, 1.0], size=6)
    # leakage scales with the primitive's own motion in that domain, else with the other one
    lin_scale = reach if reach > 0 else turn * ROT_LEVER_M
    ang_scale = turn if turn > 0 else reach / TRANS_LEVER_M
    leak = coef * np.r_[np.full(3, lin_scale), np.full(3, ang_scale)]
    leak[list(main_lin)] = 0.0
    leak[[3 + a for a in main_ang]] = 0.0
    return Primitive(label, float(duration), increments, float(overlap), lin, ang, float(pivot),
                     leak, float(rng.uniform(0.0, 0.1) * duration))  # leakage trails, never leads

"""Poses on a uniform time grid: what a DMP learns from and what a reproduction is."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PicksegError
from ..preprocess.quaternion import make_continuous, qconj, qmul, to_rotvec
from ..types import Recording, Segmentation


@dataclass
class Trajectory:
    """Positions ``p`` (N, 3) m and unit quaternions ``q`` (N, 4) at ``t = i / rate_hz``."""

    p: np.ndarray
    q: np.ndarray
    rate_hz: float

    def __len__(self) -> int:
        return len(self.p)

    @property
    def t(self) -> np.ndarray:
        return np.arange(len(self.p)) / self.rate_hz

    @property
    def y(self) -> np.ndarray:
        """The (N, 7) state ``px py pz qw qx qy qz`` movement_primitives works on."""
        return np.hstack([self.p, self.q])


def nominal_rate(rec: Recording) -> float:
    """The logger's rate from its median sample step (dropped samples and jitter do not count).

    Loggers run at whole rates (125, 250, 500 Hz …): from 20 Hz up the rate is rounded to 1 Hz.
    """
    rate = 1.0 / float(np.median(np.diff(rec.t)))
    return float(round(rate)) if rate >= 20.0 else round(rate, 1)


def resample(rec: Recording, rate_hz: float | None = None) -> Trajectory:
    """The recording on a uniform grid at its own rate (linear in p, normalised linear in q).

    The logged quaternions are sign-continuous and close together at a logger's rate, so
    normalised linear interpolation is slerp to within rounding.
    """
    rate = nominal_rate(rec) if rate_hz is None else float(rate_hz)
    n = int(np.floor(rec.duration * rate + 1e-9)) + 1
    g = rec.t[0] + np.arange(n) / rate
    p = np.column_stack([np.interp(g, rec.t, rec.p[:, k]) for k in range(3)])
    q = np.column_stack([np.interp(g, rec.t, rec.q[:, k]) for k in range(4)])
    q, _ = make_continuous(q / np.linalg.norm(q, axis=1, keepdims=True))
    return Trajectory(p, q, rate)


def smoothed(traj: Trajectory, sigma_s: float) -> Trajectory:
    """``traj`` through a Gaussian kernel of ``sigma_s`` seconds (ends held), q renormalised.

    A logger's sensor noise is small in pose but dominates velocity and acceleration at
    hundreds of hertz, which is what a DMP is fitted to and what a primitive hands the next one.
    """
    if sigma_s <= 0:
        return traj
    from scipy.ndimage import gaussian_filter1d

    sigma = sigma_s * traj.rate_hz
    p = gaussian_filter1d(traj.p, sigma, axis=0, mode="nearest")
    q = gaussian_filter1d(traj.q, sigma, axis=0, mode="nearest")
    return Trajectory(p, q / np.linalg.norm(q, axis=1, keepdims=True), traj.rate_hz)


def spans_on_grid(seg: Segmentation, traj: Trajectory, name: str | None = None) -> list[tuple[str, int, int]]:
    """Each segment as (label, first, last) grid indices; neighbours share their join sample.

    A segment's boundary is its first processed sample's time; the grid sample nearest to it is
    both the end of one primitive and the start of the next, so the chain is continuous.
    """
    duration = (len(traj) - 1) / traj.rate_hz
    covered = (seg.n_samples - 1) / seg.rate_hz
    if abs(covered - duration) > 1.5 / seg.rate_hz + 1.0 / traj.rate_hz:
        raise PicksegError(name, f"the segmentation covers {covered:.3g} s ({seg.n_samples} samples at "
                                 f"{seg.rate_hz:g} Hz) but the recording lasts {duration:.3g} s")
    starts = [0] + [min(len(traj) - 1, int(round(s.start / seg.rate_hz * traj.rate_hz))) for s in seg.segments[1:]]
    ends = starts[1:] + [len(traj) - 1]
    spans = [(s.label, a, b) for s, a, b in zip(seg.segments, starts, ends)]
    short = [(i + 1, lab) for i, (lab, a, b) in enumerate(spans) if b - a < 3]
    if short:
        i, lab = short[0]
        raise PicksegError(name, f"segment {i} ({lab}) is too short for a movement primitive "
                                 f"(fewer than 4 samples at {traj.rate_hz:g} Hz)")
    return spans


def rotation_angle(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """Angle (rad) of the rotation from ``q_ref`` to each row of ``q``."""
    return np.linalg.norm(to_rotvec(qmul(q, qconj(q_ref))), axis=-1)


def pose_errors(a: Trajectory, b: Trajectory, first: int, last: int) -> tuple[float, float]:
    """RMS position (mm) and orientation (degrees) difference over samples ``first…last``."""
    sl = slice(first, last + 1)
    dp = np.linalg.norm(a.p[sl] - b.p[sl], axis=1) * 1000.0
    dq = np.degrees(rotation_angle(a.q[sl], b.q[sl]))
    return float(np.sqrt(np.mean(dp**2))), float(np.sqrt(np.mean(dq**2)))


def displacement(traj: Trajectory, first: int, last: int) -> tuple[float, float]:
    """How far a segment turns and travels: the largest rotation (degrees) from its first pose,
    and the distance (mm) from its first to its last position."""
    turn = float(np.degrees(rotation_angle(traj.q[first: last + 1], traj.q[first]).max()))
    travel = float(np.linalg.norm(traj.p[last] - traj.p[first]) * 1000.0)
    return turn, travel

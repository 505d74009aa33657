"""Preprocessing as the paper defines it: kernel regression to 20 samples/s, then velocities."""

from __future__ import annotations

import numpy as np

from ..errors import PicksegError
from ..types import Motion, Recording
from .frame import Frame, parse_frame
from .kernel import nadaraya_watson, nadaraya_watson_dense
from .quaternion import make_continuous, qnormalize
from .velocity import angular_velocity, linear_velocity, normalized, supremum

DEFAULT_RATE_HZ = 20.0
DEFAULT_SIGMA_S = 0.1

__all__ = [
    "preprocess", "Frame", "parse_frame", "nadaraya_watson", "nadaraya_watson_dense",
    "linear_velocity", "angular_velocity", "supremum", "normalized",
    "DEFAULT_RATE_HZ", "DEFAULT_SIGMA_S",
]


def preprocess(
    rec: Recording,
    rate_hz: float = DEFAULT_RATE_HZ,
    sigma_s: float = DEFAULT_SIGMA_S,
    frame: Frame | None = None,
) -> Motion:
    """Recording → Motion: Nadaraya–Watson onto a uniform grid, then centred differences.

    The grid starts at the first time stamp and steps 1/rate_hz up to the last. The real time
    stamps are used throughout, so a dropped sample only thins the kernel sums.
    """
    if not np.isfinite(rate_hz) or rate_hz <= 0:
        raise PicksegError(rec.path, f"rate must be positive, got {rate_hz}")
    if not np.isfinite(sigma_s) or sigma_s <= 0:
        raise PicksegError(rec.path, f"kernel sigma must be positive, got {sigma_s}")
    if frame is not None:
        rec = frame.apply(rec)
    t = rec.t - rec.t[0]
    dt = 1.0 / rate_hz
    m = int(np.floor(t[-1] * rate_hz + 1e-9)) + 1
    grid = np.arange(m) * dt
    q, flips = make_continuous(rec.q)
    # one pass for all seven channels: the kernel weights depend only on the time stamps
    smooth = nadaraya_watson(t, np.hstack([rec.p, q]) if flips else _pose_matrix(rec.p, rec.q), grid, sigma_s)
    p, q = smooth[:, :3], qnormalize(smooth[:, 3:])
    return Motion(
        t=grid,
        v=linear_velocity(p, dt),
        w=angular_velocity(q, dt),
        rate_hz=float(rate_hz),
        p=p,
        q=q,
        path=rec.path,
        repairs=list(rec.repairs),
    )


def _pose_matrix(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The (N, 7) array ``[p q]``: the loaders' own array when p and q are its two views, else a copy."""
    base = p.base
    if (base is not None and base is q.base and isinstance(base, np.ndarray) and base.ndim == 2
            and base.shape == (len(p), 7) and base.dtype == np.float64 and p.shape == (len(p), 3)
            and p.strides == base.strides and q.strides == base.strides
            and p.ctypes.data == base.ctypes.data and q.ctypes.data == base.ctypes.data + 3 * base.strides[1]):
        return base
    return np.hstack([p, q])

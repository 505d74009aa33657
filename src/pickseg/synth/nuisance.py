"""What a real logger adds to a clean demonstration: tremor, noise, a skewed frame, lost samples.

Each function takes the generator's ``rng`` so a recording is reproducible from its seed.
Magnitudes at ``noise = 1`` follow a UR arm under kinesthetic teaching: encoder noise of a few
tens of micrometres and hundredths of a degree, and a 8–12 Hz physiological tremor of a tenth
of a millimetre at the hand.
"""

from __future__ import annotations

import numpy as np

from ..preprocess.quaternion import from_axis_angle, qmul
from .kinematics import quat_exp

TREMOR_M = 1e-4          # tremor amplitude at the hand (m)
TREMOR_RAD = 5e-4        # tremor amplitude in orientation (rad, ≈ 0.03°)
SENSOR_M = 3e-5          # position noise (m, 1 σ)
SENSOR_RAD = 3e-4        # orientation noise (rad, 1 σ)


def tremor(t: np.ndarray, rng: np.random.Generator, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocity of an 8–12 Hz tremor (linear m/s, angular rad/s), slowly waxing and waning.

    The random draws do not depend on ``scale``, so the noise level never changes the motion.
    """
    f = rng.uniform(8.0, 12.0, size=6)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=6)
    f_env = rng.uniform(0.2, 1.0, size=6)
    env = 0.6 + 0.4 * np.sin(2.0 * np.pi * f_env * t[:, None] + rng.uniform(0, 2 * np.pi, 6))
    amp = scale * np.r_[np.full(3, TREMOR_M), np.full(3, TREMOR_RAD)] * rng.uniform(0.5, 1.0, 6)
    vel = amp * env * 2.0 * np.pi * f * np.cos(2.0 * np.pi * f * t[:, None] + phase)
    return vel[:, :3], vel[:, 3:]


def sensor_noise(p: np.ndarray, q: np.ndarray, rng: np.random.Generator, scale: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """White measurement noise on position and, as a small random rotation, on orientation."""
    dp = rng.normal(0.0, SENSOR_M, size=p.shape)
    dq = quat_exp(rng.normal(0.0, SENSOR_RAD, size=(len(q), 3)) * scale)
    return p + scale * dp, qmul(dq, q)


def random_rotation(rng: np.random.Generator, angle_deg: tuple[float, float]) -> np.ndarray:
    """A quaternion turning by an angle drawn from ``angle_deg`` about a uniformly random axis."""
    axis = rng.normal(size=3)
    return from_axis_angle(axis, np.deg2rad(rng.uniform(*angle_deg)))


def sign_flips(q: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, int]:
    """Negate quaternions as loggers do: a few hemisphere switches plus isolated flipped samples.

    Returns the flipped series and how many sign changes between neighbours it now has.
    """
    n = len(q)
    toggles = np.zeros(n)
    toggles[rng.choice(np.arange(1, n), size=int(rng.integers(1, 5)), replace=False)] = 1
    sign = np.where(np.cumsum(toggles) % 2 == 1, -1.0, 1.0)
    single = rng.choice(np.arange(1, n), size=int(rng.integers(2, 9)), replace=False)
    sign[single] *= -1.0
    return q * sign[:, None], int(np.count_nonzero(np.diff(sign)))


def drop_mask(n: int, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Boolean keep-mask losing about ``fraction`` of samples, singly and in short bursts.

    The first and last samples are always kept, so the recording's span is the true one.
    """
    keep = np.ones(n, bool)
    target = int(round(fraction * n))
    if target == 0 or n < 3:
        return keep
    lengths = rng.choice([1, 1, 1, 2, 3, 5], size=target)
    lengths = lengths[: int(np.searchsorted(np.cumsum(lengths), target)) + 1]
    starts = rng.integers(1, n - 1, size=len(lengths))
    idx = (starts[:, None] + np.arange(lengths.max())[None, :])[np.arange(lengths.max()) < lengths[:, None]]
    keep[np.clip(idx, 1, n - 2)] = False
    return keep

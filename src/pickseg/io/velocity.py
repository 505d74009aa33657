"""The paper's velocity table (docs/formats.md, Inputs): ``t,p_1,p_2,p_3,w_1,w_2,w_3`` at the processed rate."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..errors import PicksegError
from ..preprocess import DEFAULT_RATE_HZ
from ..types import CHANNELS, Motion
from .atomic import atomic_write_text
from .tables import Table, read_table
from .validate import MIN_DURATION_S, MIN_SAMPLES

HEADER = ("t",) + CHANNELS
UNIFORM_TOL = 1e-3  # relative spread of time steps still read as one rate (CSV rounding)
RATE_TOL = 0.01  # a given rate further than this from the t column's is reported, not used


def read_velocity_csv(path: Path, rate_hz: float = DEFAULT_RATE_HZ, table: Table | None = None) -> Motion:
    """Velocity table → Motion; the rate comes from a uniform ``t`` column, else ``rate_hz``."""
    table = table or read_table(path)
    vel = table.columns(CHANNELS, "velocity")
    bad = ~np.all(np.isfinite(vel), axis=1)
    if np.any(bad):
        line = table.lines[int(np.argmax(bad))]
        raise PicksegError(path, f"line {line}: velocity is missing, NaN or infinite "
                                 f"({int(bad.sum())} rows in all)")
    repairs: list[str] = []
    rate = float(rate_hz)
    if "t" in table.header:
        t = table.columns(("t",), "velocity")[:, 0]
        rate, note = _rate_from_time(path, t, table.lines, rate)
        if note:
            repairs.append(note)
    if not np.isfinite(rate) or rate <= 0:
        raise PicksegError(path, f"rate must be positive, got {rate}")
    n = len(vel)
    duration = (n - 1) / rate
    if n < MIN_SAMPLES or duration < MIN_DURATION_S:
        raise PicksegError(path, f"too short to segment: {n} samples over {duration:.3g} s "
                                 f"(need at least {MIN_SAMPLES} samples and {MIN_DURATION_S} s)")
    return Motion(t=np.arange(n) / rate, v=vel[:, :3].copy(), w=vel[:, 3:].copy(), rate_hz=rate,
                  path=path, repairs=repairs)


def _rate_from_time(path: Path, t: np.ndarray, lines: list[int], fallback: float) -> tuple[float, str]:
    if not np.all(np.isfinite(t)):
        line = lines[int(np.argmax(~np.isfinite(t)))]
        raise PicksegError(path, f"line {line}: t is missing, NaN or infinite")
    if len(t) < 2:
        return fallback, ""
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.argmax(dt <= 0)) + 1
        raise PicksegError(path, f"line {lines[i]}: time does not increase ({t[i]:.6g} s after {t[i - 1]:.6g} s)")
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > UNIFORM_TOL * step:
        return fallback, f"t column is not uniform; used the given rate {fallback:g} Hz"
    rate = round(1.0 / step, 6)
    if abs(rate - fallback) > RATE_TOL * rate:
        return rate, f"used the t column's rate {rate:g} Hz, not the given {fallback:g} Hz"
    return rate, ""


def velocity_csv_text(motion: Motion) -> str:
    """The table as CSV text: seconds from the first sample, then the six channels (%.9g)."""
    t = np.asarray(motion.t, float)
    data = np.column_stack([t - t[0] if len(t) else t, motion.v, motion.w])
    buf = io.StringIO()
    buf.write(",".join(HEADER) + "\n")
    np.savetxt(buf, data, fmt="%.9g", delimiter=",")
    return buf.getvalue()


def write_velocity_csv(path: str | Path, motion: Motion) -> Path:
    """Write :func:`velocity_csv_text` to ``path`` atomically."""
    return atomic_write_text(path, velocity_csv_text(motion))

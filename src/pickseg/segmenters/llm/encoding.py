"""How a velocity series becomes text for a language model.

``raw`` is the paper's: the 20 Hz six-channel table with its sample index, linear and angular
channels divided by their supremum (the authors' helper). ``summary`` is ours: runs of windows
whose significant axes agree, with their relative magnitudes — a few lines instead of thousands
of numbers, so a model reasons about motion rather than reading digits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import PicksegError
from ...preprocess.velocity import supremum
from ...types import Motion

ENCODINGS = ("raw", "summary")
AXES = ("x", "y", "z")


@dataclass(frozen=True)
class SummaryParams:
    """Thresholds of the summary: an axis is significant above both a relative and an absolute floor.

    The absolute floors keep the supremum normalisation from inflating sensor noise into motion
    in a recording that barely rotates (a pull) or barely translates (a twist).
    """

    window_s: float = 0.25
    rel_floor: float = 0.2
    v_floor: float = 0.01  # m/s
    w_floor: float = 0.08  # rad/s


def encode(motion: Motion, encoding: str = "summary", *, step: int = 1, decimals: int = 2,
           window_s: float | None = None) -> str:
    """Text for one motion in the named encoding (``step`` decimates a raw table)."""
    if encoding == "raw":
        return encode_raw(motion, step=step, decimals=decimals)
    if encoding == "summary":
        params = SummaryParams() if window_s is None else SummaryParams(window_s=window_s)
        return encode_summary(motion, params)
    raise PicksegError(None, f"unknown encoding {encoding!r} (choose from {', '.join(ENCODINGS)})")


def encode_raw(motion: Motion, step: int = 1, decimals: int = 2) -> str:
    """The paper's table: ``index p_1 p_2 p_3 w_1 w_2 w_3``, supremum-normalised, fixed decimals.

    With ``step`` > 1 only every step-th row (and the last) is kept, with its true index, so
    an answer stays in the series' own index space.
    """
    sv, sw = supremum(motion.v, motion.w)
    table = np.hstack([motion.v / sv, motion.w / sw])
    n = len(table)
    rows = np.arange(0, n, max(int(step), 1))
    if n and rows[-1] != n - 1:
        rows = np.r_[rows, n - 1]
    body = np.round(table[rows], decimals) + 0.0  # + 0.0 turns -0.0 into 0.0
    fmt = f"{{:.{decimals}f}}"
    lines = ["index p_1 p_2 p_3 w_1 w_2 w_3"]
    lines += [f"{i} " + " ".join(fmt.format(x) for x in row) for i, row in zip(rows, body)]
    return "\n".join(lines)


def _significant(mag: np.ndarray, sup: float, floor: float, rel: float) -> np.ndarray:
    return (mag >= rel * sup) & (mag >= floor)


def encode_summary(motion: Motion, params: SummaryParams = SummaryParams()) -> str:
    """Runs of alike windows: ``a-b: translate x 0.62 (+); rotate none`` or ``a-b: rest``."""
    n = len(motion)
    if n == 0:
        raise PicksegError(motion.path, "empty motion")
    width = max(int(round(params.window_s * motion.rate_hz)), 1)
    starts = np.arange(0, n, width)
    v, w = motion.v, motion.w
    # window means of |v|, |w| and of v (for the sign), vectorised with reduceat
    abs_v = np.add.reduceat(np.abs(v), starts, axis=0)
    abs_w = np.add.reduceat(np.abs(w), starts, axis=0)
    sum_v = np.add.reduceat(v, starts, axis=0)
    sum_w = np.add.reduceat(w, starts, axis=0)
    counts = np.diff(np.r_[starts, n])[:, None]
    abs_v, abs_w, sum_v, sum_w = abs_v / counts, abs_w / counts, sum_v / counts, sum_w / counts
    sv, sw = float(abs_v.max()) or 1.0, float(abs_w.max()) or 1.0
    sig_v = _significant(abs_v, sv, params.v_floor, params.rel_floor)
    sig_w = _significant(abs_w, sw, params.w_floor, params.rel_floor)
    key = sig_v.astype(int) @ [1, 2, 4] + 8 * (sig_w.astype(int) @ [1, 2, 4])
    run_starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    run_ends = np.r_[run_starts[1:], len(starts)]
    sup_v, sup_w = supremum(v, w)
    lines = [f"peak translation speed {sup_v:.3f} m/s, peak rotation speed {sup_w:.3f} rad/s"]
    for a, b in zip(run_starts, run_ends):
        i0 = int(starts[a])
        i1 = int(starts[b] - 1) if b < len(starts) else n - 1
        mv = abs_v[a:b].mean(axis=0) / sv
        mw = abs_w[a:b].mean(axis=0) / sw
        dv = sum_v[a:b].mean(axis=0)
        dw = sum_w[a:b].mean(axis=0)
        trans = _axes(sig_v[a], mv, dv)
        rot = _axes(sig_w[a], mw, dw)
        what = "rest" if not trans and not rot else (
            f"translate {trans or 'none'}; rotate {rot or 'none'}")
        lines.append(f"{i0}-{i1}: {what}")
    return "\n".join(lines)


def _axes(sig: np.ndarray, mag: np.ndarray, direction: np.ndarray) -> str:
    order = np.argsort(-mag)
    return ", ".join(f"{AXES[k]} {mag[k]:.2f} ({'+' if direction[k] >= 0 else '-'})"
                     for k in order if sig[k])

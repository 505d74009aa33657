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
    """When an axis is significant in a window: above an absolute floor, above ``peak_floor`` of
    the recording's peak, and above ``rel_floor`` of the window's own dominant axis.

    The absolute floors keep sensor noise from becoming motion in a recording that barely
    rotates (a pull) or barely translates (a twist); the low peak floor keeps a slow slide
    visible after a fast swing; the window-relative floor names only the axes that matter there.
    """

    window_s: float = 0.25
    rel_floor: float = 0.2
    peak_floor: float = 0.1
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


def _significant(mag: np.ndarray, sup: float, floor: float, p: SummaryParams) -> np.ndarray:
    """Axes (last dimension) significant against the floors; ``mag`` is one window or many."""
    own = mag.max(axis=-1, keepdims=True)
    return (mag >= floor) & (mag >= p.peak_floor * sup) & (mag >= p.rel_floor * own)


def _dominant(mag: np.ndarray, sig: np.ndarray) -> np.ndarray:
    """Per window, the index of the largest significant axis, or -1 where none is significant."""
    masked = np.where(sig, mag, -1.0)
    return np.where(sig.any(axis=1), masked.argmax(axis=1), -1)


def _runs(key: np.ndarray) -> list[tuple[int, int]]:
    """``[a, b)`` window ranges of equal key; a lone window between two equal runs joins them.

    Without the joining, one noisy window in a long rotation splits a primitive in three lines
    that a model then reads as three primitives.
    """
    cuts = np.flatnonzero(key[1:] != key[:-1]) + 1
    bounds = np.r_[0, cuts, len(key)]
    runs = [[int(a), int(b), int(key[a])] for a, b in zip(bounds[:-1], bounds[1:])]
    i = 1
    while i < len(runs) - 1:
        prev, cur, nxt = runs[i - 1], runs[i], runs[i + 1]
        if cur[1] - cur[0] == 1 and prev[2] == nxt[2]:
            prev[1] = nxt[1]
            del runs[i:i + 2]
        else:
            i += 1
    return [(a, b) for a, b, _ in runs]


def encode_summary(motion: Motion, params: SummaryParams = SummaryParams()) -> str:
    """Runs of windows with the same dominant axes, named without ambiguity.

    ``10-29: translation along y (p_2) 0.59 (+); rotation about z (w_3) 0.74 (+)``,
    ``30-49: translation along x (p_1) 0.64 (-); no rotation``, ``50-70: rest``. Magnitudes are
    the run's mean speed on that axis over the recording's peak window speed.
    """
    n = len(motion)
    if n == 0:
        raise PicksegError(motion.path, "empty motion")
    width = max(int(round(params.window_s * motion.rate_hz)), 1)
    starts = np.arange(0, n, width)
    v, w = motion.v, motion.w
    # window means of |v|, |w| and of v (for the sign), vectorised with reduceat
    counts = np.diff(np.r_[starts, n])[:, None]
    abs_v = np.add.reduceat(np.abs(v), starts, axis=0) / counts
    abs_w = np.add.reduceat(np.abs(w), starts, axis=0) / counts
    sum_v = np.add.reduceat(v, starts, axis=0) / counts
    sum_w = np.add.reduceat(w, starts, axis=0) / counts
    sv, sw = float(abs_v.max()) or 1.0, float(abs_w.max()) or 1.0
    sig_v = _significant(abs_v, sv, params.v_floor, params)
    sig_w = _significant(abs_w, sw, params.w_floor, params)
    key = (_dominant(abs_v, sig_v) + 1) * 4 + _dominant(abs_w, sig_w) + 1
    sup_v, sup_w = supremum(v, w)
    lines = [f"peak translation speed {sup_v:.3f} m/s, peak rotation speed {sup_w:.3f} rad/s"]
    for a, b in _runs(key):
        i0 = int(starts[a])
        i1 = int(starts[b] - 1) if b < len(starts) else n - 1
        mv, mw = abs_v[a:b].mean(axis=0), abs_w[a:b].mean(axis=0)
        trans = _axes(_significant(mv, sv, params.v_floor, params), mv / sv,
                      sum_v[a:b].mean(axis=0), "translation along", "p")
        rot = _axes(_significant(mw, sw, params.w_floor, params), mw / sw,
                    sum_w[a:b].mean(axis=0), "rotation about", "w")
        what = "rest" if not trans and not rot else (
            f"{trans or 'no translation'}; {rot or 'no rotation'}")
        lines.append(f"{i0}-{i1}: {what}")
    return "\n".join(lines)


def _axes(sig: np.ndarray, mag: np.ndarray, direction: np.ndarray, kind: str, channel: str) -> str:
    """``rotation about y (w_2) 0.80 (+), about z (w_3) 0.22 (-)``: largest first."""
    words = kind.split()[-1]  # "along" / "about", repeated before each further axis
    parts = [f"{AXES[k]} ({channel}_{k + 1}) {mag[k]:.2f} ({'+' if direction[k] >= 0 else '-'})"
             for k in np.argsort(-mag) if sig[k]]
    if not parts:
        return ""
    return f"{kind} " + f", {words} ".join(parts)

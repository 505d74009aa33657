"""Nadaraya–Watson Gaussian kernel regression (paper eq. 1), truncated to stay linear.

The authors' notebook builds the dense N×M weight matrix; a two-minute 500 Hz recording then
needs gigabytes. Weights beyond ``truncate``·σ are below exp(−truncate²/2) (1.5e-8 at 6σ), so
summing only the samples inside that window agrees with the dense form to ~1e-8 relative, and
the cost is O(N + M·W) with W the samples per window.
"""

from __future__ import annotations

import numpy as np

TRUNCATE = 6.0
_BLOCK = 1024  # grid points per block: bounds memory at ~BLOCK·W floats


def nadaraya_watson(
    t: np.ndarray, y: np.ndarray, grid: np.ndarray, sigma: float, truncate: float = TRUNCATE
) -> np.ndarray:
    """Kernel-weighted average of ``y`` (N, D) at the ``grid`` times (M,): returns (M, D).

    ``t`` must be sorted. A grid point with no sample inside its window takes the value of the
    nearest sample (where the dense form is 0/0 or dominated by that sample anyway).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    squeeze = y.ndim == 1
    if squeeze:
        y = y[:, None]
    grid = np.asarray(grid, float)
    half = truncate * sigma
    lo = np.searchsorted(t, grid - half, side="left")
    hi = np.searchsorted(t, grid + half, side="right")
    out = np.empty((len(grid), y.shape[1]))
    inv2s2 = 1.0 / (2.0 * sigma * sigma)
    for b0 in range(0, len(grid), _BLOCK):
        b1 = min(b0 + _BLOCK, len(grid))
        lo_b, hi_b, g = lo[b0:b1], hi[b0:b1], grid[b0:b1]
        width = int((hi_b - lo_b).max(initial=0))
        if width == 0:
            out[b0:b1] = y[_nearest(t, g)]
            continue
        idx = lo_b[:, None] + np.arange(width)[None, :]
        valid = idx < hi_b[:, None]
        idx = np.minimum(idx, len(t) - 1)
        d = t[idx] - g[:, None]
        wts = np.where(valid, np.exp(-(d * d) * inv2s2), 0.0)
        den = wts.sum(axis=1)
        num = np.einsum("mw,mwd->md", wts, y[idx])
        empty = den <= 1e-300
        if np.any(empty):
            num[empty] = y[_nearest(t, g[empty])]
            den[empty] = 1.0
        out[b0:b1] = num / den[:, None]
    return out[:, 0] if squeeze else out


def _nearest(t: np.ndarray, g: np.ndarray) -> np.ndarray:
    i = np.clip(np.searchsorted(t, g), 1, len(t) - 1)
    left_closer = (g - t[i - 1]) <= (t[i] - g)
    return np.where(left_closer, i - 1, i) if len(t) > 1 else np.zeros(len(g), int)


def nadaraya_watson_dense(t: np.ndarray, y: np.ndarray, grid: np.ndarray, sigma: float) -> np.ndarray:
    """The untruncated N×M form of the authors' notebook: a reference for tests and benchmarks."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    d = np.asarray(grid, float)[:, None] - t[None, :]
    w = np.exp(-(d * d) / (2.0 * sigma * sigma))
    den = w.sum(axis=1)
    return (w @ y) / (den[:, None] if y.ndim > 1 else den)

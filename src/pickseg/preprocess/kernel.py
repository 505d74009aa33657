"""Nadaraya–Watson Gaussian kernel regression (paper eq. 1), truncated to stay linear.

The authors' notebook builds the dense N×M weight matrix; a two-minute 500 Hz recording then
needs gigabytes. Weights beyond ``truncate``·σ are below exp(−truncate²/2) (1.5e-8 at 6σ), so
summing only the samples near each grid point agrees with the dense form to ~1e-8 relative, and
the cost is O(N + M·W) with W the samples per window.
"""

from __future__ import annotations

import numpy as np

TRUNCATE = 6.0
_SLAB = 16  # grid points per block: each block is one small dense matrix product


def nadaraya_watson(
    t: np.ndarray, y: np.ndarray, grid: np.ndarray, sigma: float, truncate: float = TRUNCATE
) -> np.ndarray:
    """Kernel-weighted average of ``y`` (N, D) at the ``grid`` times (M,): returns (M, D).

    ``t`` must be sorted. A grid point with no sample inside its window takes the value of the
    nearest sample (where the dense form is 0/0 or dominated by that sample anyway).

    The grid is taken in blocks of ``_SLAB`` points. Every point of a block sums the run of
    samples from its first point's window start to its last point's window end: at least its
    own ±``truncate``·σ window, never fewer samples than the dense form minus that tail. The
    block's weights are then one dense (points × samples) matrix and the sums one matrix product
    with that run of ``y``: no gathered copy of ``y`` per point, memory bounded by the block.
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
    den = np.empty(len(grid))
    inv2s2 = 1.0 / (2.0 * sigma * sigma)
    for b0 in range(0, len(grid), _SLAB):
        b1 = min(b0 + _SLAB, len(grid))
        s0, s1 = int(lo[b0]), int(hi[b1 - 1])  # lo and hi grow with the grid
        if s1 <= s0:
            den[b0:b1] = 0.0
            continue
        wts = t[s0:s1][None, :] - grid[b0:b1, None]
        wts *= wts
        wts *= -inv2s2
        np.exp(wts, out=wts)
        den[b0:b1] = wts.sum(axis=1)
        np.matmul(wts, y[s0:s1], out=out[b0:b1])
    empty = (hi <= lo) | (den <= 1e-300)  # no sample within the window: the nearest one
    if np.any(empty):
        out[empty] = y[_nearest(t, grid[empty])]
        den[empty] = 1.0
    out /= den[:, None]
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

"""The checks and repairs every pose loader shares, whatever the file format.

Loaders only get arrays out of their file; :func:`build_recording` decides whether those arrays
are a usable recording. Harmless defects a logger produces (sign flips, unnormalised or
duplicated samples, a few NaNs, a clock that does not start at 0) are repaired and listed in
``Recording.repairs``; anything that would change the motion is refused with a
:class:`PicksegError` that says what is wrong.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import PicksegError
from ..preprocess.quaternion import make_continuous
from ..types import Recording

POSE_COLUMNS = ("px", "py", "pz", "qw", "qx", "qy", "qz")
POSE_LAYOUT = "px py pz qw qx qy qz"

MAX_BAD_FRACTION = 0.02  # at most 2 % non-finite samples are interpolated
MAX_BAD_GAP_S = 0.1  # ... and no run of them may span more than this
MIN_DURATION_S = 0.4  # shorter than this cannot hold one primitive at 20 Hz
MIN_SAMPLES = 5
UNIT_TOL = 1e-6  # quaternion norms closer to 1 than this are normalised silently
ZERO_NORM = 1e-9
MAX_ABS_POSITION = 1e6  # metres; beyond this the numbers are not a pose (and overflow the kernel)
MAX_DURATION_S = 6 * 3600.0  # six hours; longer usually means t is in milliseconds
MAX_MEDIAN_STEP_S = 0.25  # a pose logger samples far faster; slower usually means milliseconds
MAX_TIME_GAP_S = 1.0  # a hole in the time stamps longer than this is reported (the kernel fills it)


def numeric_array(path: Path | None, name: str, value: object) -> np.ndarray:
    """``value`` as a real float array, or a refusal naming the variable."""
    if not isinstance(value, np.ndarray):
        raise PicksegError(path, f"{name} is not a numeric array (got {type(value).__name__})")
    if value.dtype.kind == "c":
        raise PicksegError(path, f"{name} holds complex numbers, expected real values")
    if value.dtype.kind not in "fiu":
        raise PicksegError(path, f"{name} is not a numeric array (got {_kind_name(value)})")
    return value.astype(np.float64, copy=False)


def time_vector(path: Path | None, t: np.ndarray) -> np.ndarray:
    """Accept N×1, 1×N or flat time stamps."""
    if t.ndim > 2 or (t.ndim == 2 and min(t.shape) > 1):
        raise PicksegError(path, f"t has shape {_shape(t)}, expected N×1 time stamps")
    return t.reshape(-1)


def pose_table(path: Path | None, x: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Accept N×7 poses, or 7×N when that reading is the only one that fits."""
    if x.ndim != 2:
        raise PicksegError(path, f"x has shape {_shape(x)}, expected N×7 ({POSE_LAYOUT})")
    rows, cols = x.shape
    if cols == 7:
        return x, []
    if rows == 7:
        return x.T, ["read x as 7×N (transposed)"]
    raise PicksegError(path, f"x has {cols} columns, expected 7 ({POSE_LAYOUT})")


def build_recording(path: Path | None, t: np.ndarray, x: np.ndarray, repairs: list[str] | None = None) -> Recording:
    """Validate and repair time stamps ``t`` (N,) and poses ``x`` (N, 7) into a Recording."""
    repairs = list(repairs or [])
    t = np.asarray(t, np.float64)
    x = np.asarray(x, np.float64)
    if len(t) == 0 or len(x) == 0:
        raise PicksegError(path, "no samples (t and x are empty)")
    if len(t) != len(x):
        raise PicksegError(path, f"t has {len(t)} samples but x has {len(x)} rows")

    bad_t = ~np.isfinite(t)
    bad_x = ~np.all(np.isfinite(x), axis=1)
    _check_bad_budget(path, t, bad_t | bad_x)

    keep = ~bad_t
    if np.any(bad_t):
        repairs.append(f"dropped {int(bad_t.sum())} samples with non-finite time")
        t, x, bad_x = t[keep], x[keep], bad_x[keep]
    _check_time_order(path, t, np.flatnonzero(keep))

    any_bad = bool(np.any(bad_x))
    p_in = x[:, :3]
    big = (np.abs(np.where(bad_x[:, None], 0.0, p_in)).max(initial=0.0) if any_bad
           else max(float(p_in.max(initial=0.0)), -float(p_in.min(initial=0.0))))
    if big > MAX_ABS_POSITION:
        raise PicksegError(path, f"positions reach {big:.3g}; px py pz must be in metres")
    if any_bad:
        p = p_in.copy()
        q = _unit_continuous_quaternions(path, x[:, 3:].copy(), bad_x, repairs)
    else:  # the common case: one new (N, 7) array, p and q views of it (preprocess smooths that array as it is)
        pose = _unit_continuous_poses(path, x, repairs)
        p, q = pose[:, :3], pose[:, 3:]
    _check_distinct_stamps(path, t)
    t, p, q, bad_x = _merge_duplicate_stamps(t, p, q, bad_x, repairs)
    if np.any(bad_x):
        good = ~bad_x
        p[bad_x] = _interp_rows(t[bad_x], t[good], p[good])
        qi = _interp_rows(t[bad_x], t[good], q[good])
        q[bad_x] = qi / np.linalg.norm(qi, axis=1, keepdims=True)
        repairs.append(f"interpolated {int(bad_x.sum())} non-finite samples")

    if t[0] != 0.0:
        repairs.append(f"shifted time to start at 0 (first stamp {t[0]:.6g} s)")
        t = t - t[0]
    duration = float(t[-1])
    if duration > MAX_DURATION_S:
        raise PicksegError(path, f"lasts {duration:.3g} s, over {MAX_DURATION_S:g} s; t must be in seconds "
                                 "(is it in milliseconds?)")
    if len(t) < MIN_SAMPLES or duration < MIN_DURATION_S:
        raise PicksegError(
            path, f"too short to segment: {len(t)} samples over {duration:.3g} s "
                  f"(need at least {MIN_SAMPLES} samples and {MIN_DURATION_S} s)")
    step = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    if step > MAX_MEDIAN_STEP_S:
        raise PicksegError(path, f"samples are {step:.3g} s apart (median), far slower than a pose logger; "
                                 "t must be in seconds (is it in milliseconds?)")
    gaps = np.diff(t)
    long_gaps = gaps[gaps > MAX_TIME_GAP_S]
    if len(long_gaps):
        repairs.append(f"{len(long_gaps)} gap(s) in the time stamps, the longest {float(long_gaps.max()):.3g} s: "
                       "interpolated across")
    return Recording(t=t, p=p, q=q, path=path, repairs=repairs)


def _check_bad_budget(path: Path | None, t: np.ndarray, bad: np.ndarray) -> None:
    """Refuse unless the non-finite samples are few and short enough to interpolate honestly."""
    n_bad, n = int(bad.sum()), len(bad)
    if n_bad == 0:
        return
    if n_bad == n:
        raise PicksegError(path, "every sample is NaN or infinite")
    if n_bad > MAX_BAD_FRACTION * n:
        raise PicksegError(
            path, f"{n_bad} of {n} samples ({100 * n_bad / n:.1f} %) are NaN or infinite; "
                  f"at most {100 * MAX_BAD_FRACTION:g} % can be interpolated")
    # runs of bad samples, each spanning from its last good neighbour to its next one
    good_idx = np.flatnonzero(~bad & np.isfinite(t))
    if len(good_idx) == 0:
        raise PicksegError(path, "no sample has a finite time stamp")
    edges = np.diff(np.r_[0, bad.astype(np.int8), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)  # [start, end)
    before = np.searchsorted(good_idx, starts) - 1
    after = np.searchsorted(good_idx, ends)
    t_before = t[good_idx[np.clip(before, 0, None)]]
    t_after = t[good_idx[np.clip(after, None, len(good_idx) - 1)]]
    t_before = np.where(before < 0, t_after, t_before)  # a run at the start: measure to its end
    t_after = np.where(after >= len(good_idx), t_before, t_after)
    span = np.abs(t_after - t_before)
    # a run at either end has one neighbour only: count its samples at the local step instead
    step = np.median(np.diff(t[good_idx])) if len(good_idx) > 1 else 0.0
    span = np.maximum(span, (ends - starts + 1) * step)
    worst = int(np.argmax(span))
    if span[worst] > MAX_BAD_GAP_S + 1e-9:
        raise PicksegError(
            path, f"{ends[worst] - starts[worst]} consecutive NaN/infinite samples from sample "
                  f"{starts[worst]} span {span[worst]:.3g} s; gaps over {MAX_BAD_GAP_S} s cannot be interpolated")


def _check_time_order(path: Path | None, t: np.ndarray, orig_index: np.ndarray) -> None:
    back = np.flatnonzero(np.diff(t) < 0)
    if len(back):
        i = int(back[0]) + 1
        raise PicksegError(
            path, f"time goes backwards at sample {orig_index[i]} ({t[i]:.6g} s after {t[i - 1]:.6g} s)")


def _check_distinct_stamps(path: Path | None, t: np.ndarray) -> None:
    """Duplicate stamps are merged; so many that too few instants remain is a broken clock."""
    if len(t) < MIN_SAMPLES:
        return
    distinct = 1 + int(np.count_nonzero(np.diff(t)))  # t is sorted here
    if distinct == 1:
        raise PicksegError(path, f"all {len(t)} samples have the same time stamp ({t[0]:.6g} s): "
                                 "t must increase")
    if distinct < MIN_SAMPLES:
        raise PicksegError(path, f"only {distinct} distinct time stamps among {len(t)} samples: "
                                 "t must increase")


def _unit_continuous_quaternions(path: Path | None, q: np.ndarray, bad: np.ndarray, repairs: list[str]) -> np.ndarray:
    good = ~bad
    scale = np.abs(q[good]).max(axis=1, initial=0.0)  # scaled norms cannot overflow
    norms = scale * np.linalg.norm(q[good] / np.where(scale > 0, scale, 1.0)[:, None], axis=1)
    zero = norms < ZERO_NORM
    if np.any(zero):
        i = int(np.flatnonzero(good)[np.argmax(zero)])
        raise PicksegError(path, f"quaternion at sample {i} has zero norm (qw qx qy qz all 0)")
    off = float(np.max(np.abs(norms - 1.0)))
    if off > UNIT_TOL:
        repairs.append(f"normalised {int(np.sum(np.abs(norms - 1.0) > UNIT_TOL))} non-unit quaternions "
                       f"(norm off by up to {off:.3g})")
    qg = q[good] / scale[:, None]
    qg, flips = make_continuous(qg / np.linalg.norm(qg, axis=1, keepdims=True))
    if flips:
        repairs.append(f"undid {flips} quaternion sign flips")
    q = q.copy()
    q[good] = qg
    return q


def _unit_continuous_poses(path: Path | None, x: np.ndarray, repairs: list[str]) -> np.ndarray:
    """:func:`_unit_continuous_quaternions` for finite poses, into one new C-ordered (N, 7) array.

    Written for hour-long logs: the only full-size temporaries are per-sample vectors.
    """
    q = x[:, 3:]
    norms = np.sqrt(np.einsum("ij,ij->i", q, q))
    if not np.all(np.isfinite(norms)):  # squares overflowed: the scaled form copes
        pose = np.empty((len(x), 7))
        pose[:, :3] = x[:, :3]
        pose[:, 3:] = _unit_continuous_quaternions(path, q.copy(), np.zeros(len(x), dtype=bool), repairs)
        return pose
    zero = norms < ZERO_NORM
    if np.any(zero):
        raise PicksegError(path, f"quaternion at sample {int(np.argmax(zero))} has zero norm (qw qx qy qz all 0)")
    dev = np.abs(norms - 1.0)
    off = float(dev.max(initial=0.0))
    if off > UNIT_TOL:
        repairs.append(f"normalised {int(np.count_nonzero(dev > UNIT_TOL))} non-unit quaternions "
                       f"(norm off by up to {off:.3g})")
    del dev
    flips = np.r_[False, np.einsum("ij,ij->i", q[1:], q[:-1]) < 0]
    n_flips = int(np.count_nonzero(flips))
    if n_flips:
        repairs.append(f"undid {n_flips} quaternion sign flips")
        norms *= np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)
    del flips
    pose = np.empty((len(x), 7))
    pose[:, :3] = x[:, :3]
    np.divide(q, norms[:, None], out=pose[:, 3:])
    return pose


def _merge_duplicate_stamps(t, p, q, bad, repairs):
    """Average samples that share a time stamp (NaN rows contribute nothing)."""
    dup = np.r_[False, np.diff(t) == 0]
    if not np.any(dup):
        return t, p, q, bad
    starts = np.flatnonzero(~dup)
    w = (~bad).astype(float)[:, None]
    cnt = np.add.reduceat(w, starts, axis=0)
    safe = np.maximum(cnt, 1.0)
    p_m = np.add.reduceat(np.where(bad[:, None], 0.0, p), starts, axis=0) / safe
    q_m = np.add.reduceat(np.where(bad[:, None], 0.0, q), starts, axis=0) / safe
    bad_m = cnt[:, 0] == 0
    q_m[~bad_m] /= np.linalg.norm(q_m[~bad_m], axis=1, keepdims=True)
    p_m[bad_m] = np.nan
    q_m[bad_m] = np.nan
    repairs.append(f"merged {int(dup.sum())} samples with duplicate time stamps")
    return t[starts], p_m, q_m, bad_m


def _interp_rows(at: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(at, t, y[:, k]) for k in range(y.shape[1])])


def _shape(a: np.ndarray) -> str:
    return "×".join(str(s) for s in a.shape) or "scalar"


def _kind_name(a: np.ndarray) -> str:
    return {"U": "text", "S": "bytes", "O": "objects", "b": "booleans", "V": "a structure"}.get(a.dtype.kind, str(a.dtype))

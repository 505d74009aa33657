"""Which primitives to change (``scale``, ``goal``; ``pickseg dmp --scale/--goal``), by label or by segment number."""

from __future__ import annotations

import math

import numpy as np

from ..errors import PicksegError, param

MAX_SCALE = 10.0


def _target(spec: str, option: str) -> tuple[str, str]:
    key, sep, value = spec.partition("=")
    if not sep or not key.strip() or not value.strip():
        raise PicksegError(None, f"{option} takes LABEL=VALUE or N=VALUE (segment number, 1-based), got {spec!r}")
    return key.strip(), value.strip()


def _indices(key: str, labels: list[str], option: str) -> list[int]:
    """``"twist"`` → every twist's index; ``"2"`` → the second segment (index 1)."""
    if key.isdigit():
        n = int(key)
        if not 1 <= n <= len(labels):
            raise PicksegError(None, f"{option} {key}=…: there are {len(labels)} segments (numbered 1–{len(labels)})")
        return [n - 1]
    hits = [i for i, lab in enumerate(labels) if lab == key]
    if not hits:
        raise PicksegError(None, f"{option} {key}=…: no segment is labelled {key!r} "
                                 f"(segments: {', '.join(labels)}; or give a segment number)")
    return hits


def parse_scales(specs: list[str] | None, labels: list[str]) -> dict[int, float]:
    """``["twist=1.5", "3=0.5"]`` → {primitive index: factor}; a later spec wins for one segment."""
    out: dict[int, float] = {}
    for spec in specs or []:
        key, value = _target(spec, param("scale"))
        try:
            factor = float(value)
        except ValueError:
            raise PicksegError(None, f"{param('scale')} {spec!r}: {value!r} is not a number") from None
        if not math.isfinite(factor) or not 0.0 <= factor <= MAX_SCALE:
            raise PicksegError(None, f"{param('scale')} {spec!r}: the factor must be between 0 and {MAX_SCALE:g}")
        for i in _indices(key, labels, param("scale")):
            out[i] = factor
    return out


def parse_goals(specs: list[str] | None, labels: list[str]) -> dict[int, np.ndarray]:
    """``["pull=0.4,0,0.3"]`` (position, m) or with ``,qw,qx,qy,qz`` → {primitive index: goal}."""
    out: dict[int, np.ndarray] = {}
    for spec in specs or []:
        key, value = _target(spec, param("goal"))
        try:
            nums = np.array([float(v) for v in value.split(",")])
        except ValueError:
            raise PicksegError(None, f"{param('goal')} {spec!r}: expected px,py,pz[,qw,qx,qy,qz] numbers") from None
        if len(nums) not in (3, 7) or not np.all(np.isfinite(nums)):
            raise PicksegError(None, f"{param('goal')} {spec!r}: expected 3 (px,py,pz in m) or 7 numbers (and qw,qx,qy,qz)")
        if len(nums) == 7:
            norm = np.linalg.norm(nums[3:])
            if norm < 1e-9:
                raise PicksegError(None, f"{param('goal')} {spec!r}: the quaternion has zero norm")
            nums[3:] /= norm
        hits = _indices(key, labels, param("goal"))
        if len(hits) > 1:
            raise PicksegError(None, f"{param('goal')} {key}=…: {len(hits)} segments are labelled {key!r}; "
                                     "give the segment number instead")
        out[hits[0]] = nums
    return out

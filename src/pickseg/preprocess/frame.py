"""Re-expressing poses logged in the robot's base frame in the fruit frame {F}."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import PicksegError, param
from ..types import Recording
from .quaternion import from_matrix, make_continuous, qconj, qmul, qnormalize, to_matrix


FAR_FROM_F_M = 0.2  # a hand holding the fruit starts within centimetres of {F}'s origin


def frame_advice(rec: Recording) -> str | None:
    """One sentence when ``rec`` is plainly not in {F}: its first position is far from the origin.

    {F} sits at the fruit the hand holds, so a demonstration in {F} starts within a few
    centimetres of its origin; a UR logger's base frame puts the tool 0.3–1 m away. The
    orientation says nothing either way (the gripper may hold the fruit at any angle).
    """
    if len(rec.p) == 0:
        return None
    first = np.asarray(rec.p[0], float)
    dist = float(np.linalg.norm(first))
    if not np.isfinite(dist) or dist <= FAR_FROM_F_M:
        return None
    return (f"the first pose is {dist:.2f} m from the origin of the fruit frame {{F}} (at "
            f"{', '.join(f'{c:.2f}' for c in first)} m): the poses look logged in the robot's base frame; "
            f"pass {{F}}'s pose in that frame ({param('frame', 'px,py,pz,qw,qx,qy,qz')} or "
            f"{param('frame', 'FILE.json')}), or {param('frame', 'initial')} if the tool starts aligned "
            f"with the fruit, or {param('frame', 'fruit')} if they really are in {{F}}")


@dataclass(frozen=True)
class Frame:
    """{F} seen from the base frame: its origin (m) and orientation (unit quaternion)."""

    origin: np.ndarray
    quat: np.ndarray

    def apply(self, rec: Recording) -> Recording:
        R = to_matrix(self.quat)
        p = (rec.p - self.origin) @ R  # Rᵀ(p − o), row-wise
        qf = np.broadcast_to(qconj(self.quat), rec.q.shape)
        q, _ = make_continuous(qnormalize(qmul(qf, rec.q)))
        return replace(rec, p=p, q=q)


def parse_frame(spec: str | None, rec: Recording | None = None) -> Frame | None:
    """Turn a ``--frame`` value into a :class:`Frame`.

    ``initial``: the first pose is {F}; ``px,py,pz,qw,qx,qy,qz``: origin and orientation of {F}
    in the base frame; ``FILE.json``: ``{"origin": [...], "quat": [...]}`` or ``"rotation"`` (3×3).
    """
    if spec is None or spec in ("", "fruit", "none"):
        return None
    if spec == "initial":
        if rec is None:
            raise PicksegError(None, f"{param('frame', 'initial')} needs a recording")
        return Frame(rec.p[0].copy(), rec.q[0].copy())
    if spec.endswith(".json"):
        origin, quat = _read_frame_file(spec)
    else:
        try:
            vals = [float(x) for x in spec.split(",")]
        except ValueError:
            raise PicksegError(None, f"{param('frame', repr(spec))}: expected 'initial', 7 numbers or a "
                                     ".json file") from None
        if len(vals) != 7:
            raise PicksegError(None, f"{param('frame', repr(spec))}: expected px,py,pz,qw,qx,qy,qz (7 numbers)")
        origin, quat = np.asarray(vals[:3]), np.asarray(vals[3:])
    n = float(np.linalg.norm(quat))
    if not np.isfinite(n) or n < 1e-9 or not np.all(np.isfinite(origin)):
        where = spec if spec.endswith(".json") else None  # a number list is not a file
        raise PicksegError(where, "frame must have a finite origin and a non-zero finite quaternion")
    return Frame(origin, quat / n)


def _numbers(spec: str, data: dict, key: str, shape: tuple[int, ...], what: str) -> np.ndarray:
    """``data[key]`` as a finite float array of ``shape``, or a plain refusal naming the key."""
    def ok(v, dims) -> bool:  # nested JSON lists of real numbers (no strings, no booleans)
        if not dims:
            return isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) < 1e300
        return isinstance(v, list) and len(v) == dims[0] and all(ok(e, dims[1:]) for e in v)

    if not ok(data[key], shape):
        raise PicksegError(spec, f"{key} must be {what}")
    return np.asarray(data[key], dtype=float)


def _read_frame_file(spec: str) -> tuple[np.ndarray, np.ndarray]:
    """``{"origin": [3 numbers], "quat": [4 numbers]}`` or ``"rotation"`` (3×3); origin defaults to 0."""
    path = Path(spec)
    if not path.exists():
        raise PicksegError(spec, "no such file")
    if path.is_dir():
        raise PicksegError(spec, "is a directory")
    if not path.is_file():  # a FIFO would block the read forever
        raise PicksegError(spec, "is not a regular file (a FIFO, socket or device)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise PicksegError(spec, "not a UTF-8 text file") from None
    except OSError as exc:
        raise PicksegError(spec, f"cannot read ({(exc.strerror or str(exc)).lower()})") from None
    from ..jsonsafe import loads

    try:
        data = loads(text)
    except json.JSONDecodeError as exc:
        raise PicksegError(spec, f"not JSON: {exc.msg.lower()} at line {exc.lineno} column {exc.colno}") from None
    except ValueError as exc:  # beyond the limits JSON is read with (depth, number length)
        raise PicksegError(spec, f"not a frame file: {exc}") from None
    if not isinstance(data, dict):
        raise PicksegError(spec, 'must be a JSON object like {"origin": [x, y, z], "quat": [w, x, y, z]}')
    origin = (_numbers(spec, data, "origin", (3,), "3 finite numbers (metres)")
              if "origin" in data else np.zeros(3))
    if "quat" in data:
        quat = _numbers(spec, data, "quat", (4,), "4 finite numbers (w, x, y, z)")
    elif "rotation" in data:
        rot = _numbers(spec, data, "rotation", (3, 3), "a 3×3 matrix of finite numbers")
        if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-3) or np.linalg.det(rot) < 0:
            raise PicksegError(spec, "rotation is not a rotation matrix (orthonormal, determinant +1)")
        quat = from_matrix(rot)
    else:
        raise PicksegError(spec, "has neither quat (4 numbers) nor rotation (3×3)")
    return origin, quat

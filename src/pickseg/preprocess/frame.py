"""Re-expressing poses logged in the robot's base frame in the fruit frame {F}."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import PicksegError
from ..types import Recording
from .quaternion import from_matrix, make_continuous, qconj, qmul, qnormalize, to_matrix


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
            raise PicksegError(None, "--frame initial needs a recording")
        return Frame(rec.p[0].copy(), rec.q[0].copy())
    if spec.endswith(".json"):
        try:
            data = json.loads(Path(spec).read_text())
            origin = np.asarray(data.get("origin", [0, 0, 0]), float).reshape(3)
            if "quat" in data:
                quat = np.asarray(data["quat"], float).reshape(4)
            else:
                quat = from_matrix(np.asarray(data["rotation"], float).reshape(3, 3))
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise PicksegError(spec, f"not a usable frame file ({exc})") from None
    else:
        try:
            vals = [float(x) for x in spec.split(",")]
        except ValueError:
            raise PicksegError(None, f"--frame {spec!r}: expected 'initial', 7 numbers or a .json file") from None
        if len(vals) != 7:
            raise PicksegError(None, f"--frame {spec!r}: expected px,py,pz,qw,qx,qy,qz (7 numbers)")
        origin, quat = np.asarray(vals[:3]), np.asarray(vals[3:])
    n = float(np.linalg.norm(quat))
    if not np.isfinite(n) or n < 1e-9 or not np.all(np.isfinite(origin)):
        where = spec if spec.endswith(".json") else None  # a number list is not a file
        raise PicksegError(where, "frame must have a finite origin and a non-zero finite quaternion")
    return Frame(origin, quat / n)

"""UR RTDE logs: ``timestamp`` and ``actual_TCP_pose_0 … 5`` (metres and a rotation vector).

ur_rtde's recorder writes them comma-separated, UR's ``record.py`` (RTDE client library)
space-separated; both carry the TCP pose in the robot base frame as position plus axis-angle
rotation vector, which becomes a unit quaternion here (scalar first, pickseg's layout).
"""

from __future__ import annotations

import numpy as np

from ..preprocess.quaternion import from_rotvec
from ..types import Recording
from .validate import build_recording

TIME_COLUMN = "timestamp"
TCP_COLUMNS = tuple(f"actual_tcp_pose_{i}" for i in range(6))  # headers are read lower-cased
RTDE_HEADER = (TIME_COLUMN,) + TCP_COLUMNS


def is_rtde_header(header: list[str]) -> bool:
    """True when the (lower-cased) header is an RTDE log's: ``timestamp`` and TCP pose columns.

    A header with ``timestamp`` but only some TCP columns counts too, so that the refusal names
    the missing ones.
    """
    names = set(header)
    if TIME_COLUMN not in names or "t" in names:
        return False
    return bool(names & set(TCP_COLUMNS)) or "px" not in names


def rotvec_to_quat(r: np.ndarray) -> np.ndarray:
    """Rotation vectors (N, 3) → unit quaternions (N, 4) ``qw qx qy qz``.

    UR's rotation vectors jump where the angle passes π (the axis flips); the quaternions then
    change sign, which the recording checks undo like any logger's sign flip.
    """
    return from_rotvec(r)


def rtde_recording(path, table) -> Recording:
    """A parsed RTDE table (see :mod:`pickseg.io.tables`) → Recording."""
    data = table.columns(RTDE_HEADER, "UR RTDE")
    t, pose = data[:, 0], data[:, 1:]
    x = np.column_stack([pose[:, :3], rotvec_to_quat(pose[:, 3:])])
    x[~np.all(np.isfinite(pose), axis=1)] = np.nan  # a missing cell spoils the whole pose
    return build_recording(path, t, x)

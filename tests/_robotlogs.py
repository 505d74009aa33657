"""Robot-log fixtures for the tests: one held-out demonstration as bags and UR RTDE logs.

Bags are written with rosbags (no downloads); RTDE logs in the two layouts UR's tools write.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks" / "heldout"))

import generator as ho  # noqa: E402

from pickseg.io.rosbag_write import write_pose_bag  # noqa: E402
from pickseg.preprocess.quaternion import to_rotvec as quat_to_rotvec  # noqa: E402


def heldout_demo(labels=("twist", "tilt", "pull"), seed: int = 3, rate_hz: float = 250.0):
    """A short held-out demonstration (independent generator), logged at ``rate_hz``."""
    return ho.simulate(list(labels), np.random.default_rng(seed), "realistic", rate_hz=rate_hz)


def write_rtde(path: Path, t: np.ndarray, p: np.ndarray, q: np.ndarray, form: str = "comma") -> Path:
    """An RTDE log: ur_rtde's recorder (comma) or UR's record.py (space), with other columns too."""
    r = quat_to_rotvec(q)
    cols = (["timestamp"] + [f"actual_q_{i}" for i in range(6)] + [f"actual_TCP_pose_{i}" for i in range(6)]
            + ["robot_mode"])
    joints = np.zeros((len(t), 6))
    data = np.column_stack([t, joints, p, r, np.full(len(t), 7.0)])
    sep = "," if form == "comma" else " "
    lines = [sep.join(cols)] + [sep.join(repr(float(v)) for v in row) for row in data]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_all_forms(folder: Path, demo, stem: str = "demo") -> dict[str, Path]:
    """The demonstration as .mat (with labels), three bags and both RTDE forms."""
    folder.mkdir(parents=True, exist_ok=True)
    mat = folder / f"{stem}.mat"
    ho.write_demo(mat, demo)
    t = demo.t - demo.t[0]
    out = {"mat": mat}
    out["sqlite3"] = write_pose_bag(folder / f"{stem}_ros2", t, demo.p, demo.q, storage="sqlite3")
    out["mcap"] = write_pose_bag(folder / f"{stem}_mcap", t, demo.p, demo.q, storage="mcap")
    out["ros1"] = write_pose_bag(folder / f"{stem}.bag", t, demo.p, demo.q, storage="ros1",
                                 extra={"/gripper/status": ["open", "closing", "closed"]})
    out["rtde_comma"] = write_rtde(folder / f"{stem}_rtde.csv", demo.t, demo.p, demo.q, "comma")
    out["rtde_space"] = write_rtde(folder / f"{stem}_record.csv", demo.t, demo.p, demo.q, "space")
    return out

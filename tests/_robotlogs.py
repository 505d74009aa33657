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


def write_pose_topics(path: Path, t: np.ndarray, topics: dict[str, tuple[np.ndarray, np.ndarray]]) -> Path:
    """A ROS 2 bag with several PoseStamped topics at the same stamps: ``{name: (p, q)}``."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.LATEST)
    T = store.types
    kind = "geometry_msgs/msg/PoseStamped"
    with Writer(path, version=Writer.VERSION_LATEST) as w:
        conns = {name: w.add_connection(name, kind, typestore=store) for name in topics}
        for i, ti in enumerate(t):
            ns = 10**18 + int(round(ti * 1e9))
            stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            for name, (p, q) in topics.items():
                pose = T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=float(p[i, 0]), y=float(p[i, 1]), z=float(p[i, 2])),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=float(q[i, 1]), y=float(q[i, 2]),
                                                                  z=float(q[i, 3]), w=float(q[i, 0])))
                msg = T[kind](header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="base"), pose=pose)
                w.write(conns[name], ns, store.serialize_cdr(msg, kind))
    return path

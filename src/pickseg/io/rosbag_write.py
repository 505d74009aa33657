"""Poses written as a ROS bag with ``rosbags``: a recording or a reproduction, for replay in ROS.

The inverse of :mod:`pickseg.io.rosbag`: ROS 2 (sqlite3 or MCAP storage, a bag folder) or ROS 1
(a ``.bag`` file), one message per pose as PoseStamped, TransformStamped or tf2_msgs/TFMessage.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import PicksegError

STORAGES = ("sqlite3", "mcap", "ros1")
MESSAGES = ("PoseStamped", "TransformStamped", "TFMessage")
DEFAULT_START_NS = 1_700_000_000_000_000_000  # header stamps count from a plausible epoch time


def write_pose_bag(path: str | Path, t: np.ndarray, p: np.ndarray, q: np.ndarray, *, topic: str = "/tcp_pose",
                   message: str = "PoseStamped", storage: str = "sqlite3", frame_id: str = "base",
                   child_frame_id: str = "tool0", start_ns: int = DEFAULT_START_NS,
                   extra: dict[str, list[str]] | None = None, compress: bool = False) -> Path:
    """Write poses ``p`` (N, 3) m and ``q`` (N, 4) ``qw qx qy qz`` at times ``t`` (N,) s.

    ``extra`` maps further topic names to ``std_msgs/String`` payloads (one message each, spread
    over the recording): unrelated traffic as a real bag has. ``compress``: LZ4 chunks (ROS 1) or
    zstd messages (ROS 2), as ``rosbag record --lz4`` / ``ros2 bag record --compression-mode
    message`` write them. Refuses an existing ``path``.
    """
    if storage not in STORAGES:
        raise PicksegError(path, f"unknown bag storage {storage!r} (one of {', '.join(STORAGES)})")
    if message not in MESSAGES:
        raise PicksegError(path, f"unknown pose message {message!r} (one of {', '.join(MESSAGES)})")
    path = Path(path)
    if path.exists():
        raise PicksegError(path, "exists already; a bag is never overwritten")
    from rosbags.typesys import Stores, get_typestore

    ros1 = storage == "ros1"
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.LATEST)
    if "tf2_msgs/msg/TFMessage" not in store.types:  # Noetic's store lacks tf2_msgs
        from rosbags.typesys import get_types_from_msg

        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    stamps = start_ns + np.round(np.asarray(t, np.float64) * 1e9).astype(np.int64)
    msgtype = {"PoseStamped": "geometry_msgs/msg/PoseStamped",
               "TransformStamped": "geometry_msgs/msg/TransformStamped",
               "TFMessage": "tf2_msgs/msg/TFMessage"}[message]
    serialize = store.serialize_ros1 if ros1 else store.serialize_cdr
    writer = _open_writer(path, storage, compress)
    with writer:
        conn = writer.add_connection(topic, msgtype, typestore=store)
        extras = [(writer.add_connection(name, "std_msgs/msg/String", typestore=store), texts)
                  for name, texts in (extra or {}).items()]
        for i, ns in enumerate(stamps):
            msg = _pose_message(store, message, int(ns), p[i], q[i], frame_id, child_frame_id, i, ros1)
            writer.write(conn, int(ns), serialize(msg, msgtype))
        String = store.types["std_msgs/msg/String"]
        for econn, texts in extras:
            for k, text in enumerate(texts):
                ns = int(stamps[min(len(stamps) - 1, (k * len(stamps)) // max(len(texts), 1))])
                writer.write(econn, ns, serialize(String(data=text), "std_msgs/msg/String"))
    return path


def _open_writer(path: Path, storage: str, compress: bool):
    if storage == "ros1":
        from rosbags.rosbag1 import Writer

        writer = Writer(path)
        if compress:
            writer.set_compression(Writer.CompressionFormat.LZ4)
        return writer
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    writer = Writer(path, version=Writer.VERSION_LATEST, storage_plugin=plugin)
    if compress:
        writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
    return writer


def _pose_message(store, message: str, ns: int, p, q, frame_id: str, child: str, seq: int, ros1: bool):
    T = store.types
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
    Header = T["std_msgs/msg/Header"]
    header = Header(seq=seq, stamp=stamp, frame_id=frame_id) if ros1 else Header(stamp=stamp, frame_id=frame_id)
    quat = T["geometry_msgs/msg/Quaternion"](x=float(q[1]), y=float(q[2]), z=float(q[3]), w=float(q[0]))
    if message == "PoseStamped":
        pose = T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2])), orientation=quat)
        return T["geometry_msgs/msg/PoseStamped"](header=header, pose=pose)
    tr = T["geometry_msgs/msg/Transform"](
        translation=T["geometry_msgs/msg/Vector3"](x=float(p[0]), y=float(p[1]), z=float(p[2])), rotation=quat)
    stamped = T["geometry_msgs/msg/TransformStamped"](header=header, child_frame_id=child, transform=tr)
    if message == "TransformStamped":
        return stamped
    return T["tf2_msgs/msg/TFMessage"](transforms=[stamped])

"""ROS bags as recordings, read with ``rosbags`` (pure Python, no ROS installation needed).

A ROS 1 ``.bag``, a ROS 2 bag folder (with ``metadata.yaml``) or a bare ROS 2 ``.db3`` / ``.mcap``
file holding end-effector poses on one topic: ``geometry_msgs/PoseStamped``,
``geometry_msgs/TransformStamped``, or ``tf2_msgs/TFMessage`` filtered to one
``PARENT,CHILD`` frame pair. The header stamp is the sample time (the bag's record time only
when every header stamp is unset). Messages stream from the bag into preallocated arrays, one at
a time, so a long bag never becomes a list of message objects.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import PicksegError, param
from ..types import Recording
from .tf_tree import frame_id as _frame_id
from .validate import build_recording

BAG_SUFFIXES = (".bag", ".db3", ".mcap")
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TRANSFORM_STAMPED = "geometry_msgs/msg/TransformStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
POSE_TYPES = (POSE_STAMPED, TRANSFORM_STAMPED, TF_MESSAGE)
_SHORT = {POSE_STAMPED: "PoseStamped", TRANSFORM_STAMPED: "TransformStamped", TF_MESSAGE: "TFMessage"}
_MAX_LISTED = 8


def is_bag(path: str | Path) -> bool:
    """A ROS bag by name: ``.bag``/``.db3``/``.mcap``, or a folder holding ``metadata.yaml``."""
    path = Path(path)
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    return path.suffix.lower() in BAG_SUFFIXES


def parse_frames(spec: str | tuple[str, str] | None) -> tuple[str, str] | None:
    """``"base_link,tool0"`` → ``("base_link", "tool0")`` (leading slashes dropped, as tf does)."""
    if spec is None or spec == "":
        return None
    parts = list(spec) if isinstance(spec, (tuple, list)) else str(spec).split(",")
    parts = [_frame_id(p.strip()) for p in parts]
    if len(parts) != 2 or not all(parts):
        raise PicksegError(None, f"{param('frames')} takes PARENT,CHILD (two frame ids, e.g. base_link,tool0), got {spec!r}")
    if parts[0] == parts[1]:
        raise PicksegError(None, f"{param('frames')} names the same frame twice ({parts[0]})")
    return parts[0], parts[1]


def load_rosbag(path: str | Path, topic: str | None = None, frames: str | tuple[str, str] | None = None) -> Recording:
    """The poses on ``topic`` (found by itself when the bag has exactly one pose topic)."""
    path = Path(path)
    pair = _frames_for(path, frames)
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:  # pragma: no cover - a core dependency
        raise PicksegError(path, f"reading ROS bags needs the rosbags package ({exc})") from None
    try:
        # ROS 2 sqlite bags before Iron carry no message definitions: fall back to the built-in ones
        reader = AnyReader([path], default_typestore=get_typestore(Stores.LATEST))
        reader.open()
    except PicksegError:
        raise
    except MemoryError:
        raise PicksegError(path, "too large to load into memory") from None
    except Exception as exc:  # noqa: BLE001 - rosbags, sqlite, yaml and decoding errors alike
        raise PicksegError(path, f"not a readable ROS bag ({_reason(exc)})") from None
    try:
        name, info = _pick_topic(path, reader.topics, topic, pair)
        ns, rec_ns, x, repairs = _read_poses(path, reader, name, info, pair)
    except PicksegError:
        raise
    except MemoryError:
        raise PicksegError(path, "too large to load into memory") from None
    except Exception as exc:  # noqa: BLE001 - a damaged chunk or message part-way through
        raise PicksegError(path, f"damaged ROS bag: reading topic {topic or '(auto)'} failed ({_reason(exc)})") from None
    finally:
        try:
            reader.close()
        except Exception:  # noqa: BLE001 - closing a half-read bag must not hide the real error
            pass
    return _to_recording(path, name, ns, rec_ns, x, repairs)


def _frames_for(path: Path, frames) -> tuple[str, str] | None:
    try:
        return parse_frames(frames)
    except PicksegError as exc:
        raise PicksegError(path, exc.message) from None


def _pick_topic(path: Path, topics: dict, topic: str | None, pair) -> tuple[str, object]:
    """The topic to read: the named one, checked, or the only candidate."""
    if not topics:
        raise PicksegError(path, "the bag holds no topics")
    if topic is not None:
        name = topic if topic in topics else ("/" + topic if "/" + topic in topics else None)
        if name is None:
            raise PicksegError(path, f"no topic {topic!r} in the bag; {_describe_all(topics)}")
        info = topics[name]
        if info.msgtype not in POSE_TYPES:
            raise PicksegError(path, f"topic {name} holds {info.msgtype}, not poses (readable: "
                                     f"{', '.join(POSE_TYPES)})")
        if info.msgtype == POSE_STAMPED and pair is not None:
            raise PicksegError(path, f"{param('frames')} selects transforms; topic {name} holds PoseStamped "
                                     f"(leave {param('frames')} out)")
        if info.msgtype == TF_MESSAGE and pair is None:
            raise PicksegError(path, f"topic {name} holds tf2_msgs/TFMessage: give {param('frames', 'PARENT,CHILD')} "
                                     f"(e.g. {param('frames', 'base_link,tool0')})")
        return name, info
    if pair is not None:  # --frames: transforms on a tf topic (or on a TransformStamped topic)
        cands = [n for n, i in topics.items() if i.msgtype in (TF_MESSAGE, TRANSFORM_STAMPED)]
        tf = [n for n in cands if topics[n].msgtype == TF_MESSAGE]
        if "/tf" in tf:  # the dynamic tree; /tf_static holds the fixed transforms
            cands = ["/tf"]
        elif len(tf) == 1:
            cands = tf
    else:
        cands = [n for n, i in topics.items() if i.msgtype in (POSE_STAMPED, TRANSFORM_STAMPED)]
    if len(cands) == 1:
        return cands[0], topics[cands[0]]
    if not cands:
        tf = [n for n, i in topics.items() if i.msgtype == TF_MESSAGE]
        if tf and pair is None:
            raise PicksegError(path, f"no PoseStamped or TransformStamped topic; {', '.join(tf)} holds tf "
                                     f"transforms: give {param('frames', 'PARENT,CHILD')} (e.g. {param('frames', 'base_link,tool0')})")
        raise PicksegError(path, f"no pose topic ({', '.join(_SHORT.values())}); {_describe_all(topics)}")
    listed = ", ".join(_describe(n, topics[n]) for n in sorted(cands)[:_MAX_LISTED])
    more = f" and {len(cands) - _MAX_LISTED} more" if len(cands) > _MAX_LISTED else ""
    raise PicksegError(path, f"{len(cands)} pose topics, pick one with {param('topic')}: {listed}{more}")


def _describe(name: str, info) -> str:
    kind = _SHORT.get(info.msgtype, info.msgtype)
    return f"{name} ({kind}, {info.msgcount} message{'s' if info.msgcount != 1 else ''})"


def _describe_all(topics: dict) -> str:
    names = sorted(topics)
    listed = ", ".join(_describe(n, topics[n]) for n in names[:_MAX_LISTED])
    more = f" and {len(names) - _MAX_LISTED} more" if len(names) > _MAX_LISTED else ""
    return f"topics: {listed}{more}"


class _PoseBuffer:
    """Stamps and poses appended one message at a time into arrays that double when full."""

    def __init__(self, capacity: int) -> None:
        capacity = max(int(capacity), 16)
        self.ns = np.empty(capacity, np.int64)
        self.rec_ns = np.empty(capacity, np.int64)
        self.x = np.empty((capacity, 7))
        self.n = 0

    def add(self, stamp, rec_ns: int, position, orientation) -> None:
        self.add_pose(int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec), rec_ns,
                      (position.x, position.y, position.z, orientation.w, orientation.x, orientation.y, orientation.z))

    def add_pose(self, ns: int, rec_ns: int, pose) -> None:
        """One sample: header stamp (ns), record time (ns), ``px py pz qw qx qy qz``."""
        if self.n == len(self.ns):
            self.ns = np.resize(self.ns, 2 * self.n)
            self.rec_ns = np.resize(self.rec_ns, 2 * self.n)
            self.x = np.resize(self.x, (2 * self.n, 7))
        self.ns[self.n], self.rec_ns[self.n], self.x[self.n] = ns, rec_ns, pose
        self.n += 1


def _read_poses(path: Path, reader, name: str, info, pair):
    if info.msgcount == 0:
        raise PicksegError(path, f"topic {name} has no messages")
    buf = _PoseBuffer(info.msgcount)
    if info.msgtype == TF_MESSAGE:  # a tf tree: compose the chain from PARENT to CHILD
        from .tf_tree import read_tf

        read_tf(path, reader, name, pair, buf)
        return buf.ns[: buf.n], buf.rec_ns[: buf.n], buf.x[: buf.n], []
    conns = [c for c in reader.connections if c.topic == name]
    frames_seen: set[str] = set()
    pairs_seen: set[tuple[str, str]] = set()
    for conn, rec_ns, raw in reader.messages(connections=conns):
        msg = reader.deserialize(raw, conn.msgtype)
        if conn.msgtype == POSE_STAMPED:
            if len(frames_seen) < 2:
                frames_seen.add(_frame_id(msg.header.frame_id))
            buf.add(msg.header.stamp, rec_ns, msg.pose.position, msg.pose.orientation)
            continue
        key = (_frame_id(msg.header.frame_id), _frame_id(msg.child_frame_id))  # a TransformStamped
        if pair is not None and key != pair:
            if len(pairs_seen) < 50:
                pairs_seen.add(key)
            continue
        if pair is None and len(frames_seen) < 2:
            frames_seen.add("→".join(key))
        buf.add(msg.header.stamp, rec_ns, msg.transform.translation, msg.transform.rotation)
    if buf.n == 0:
        if pair is not None:
            seen = ", ".join(f"{a},{b}" for a, b in sorted(pairs_seen)[:_MAX_LISTED]) or "none"
            hint = " (swap them: the pose of CHILD in PARENT is wanted)" if pair[::-1] in pairs_seen else ""
            raise PicksegError(path, f"topic {name} has no transform from {pair[0]} to {pair[1]}{hint}; "
                                     f"frame pairs seen: {seen}")
        raise PicksegError(path, f"topic {name} has no messages")
    if len(frames_seen) > 1:
        raise PicksegError(path, f"topic {name} mixes poses in several frames ({', '.join(sorted(frames_seen))}); "
                                 f"pick one transform with {param('frames', 'PARENT,CHILD')}")
    return buf.ns[: buf.n], buf.rec_ns[: buf.n], buf.x[: buf.n], []


def _to_recording(path: Path, topic: str, ns: np.ndarray, rec_ns: np.ndarray, x: np.ndarray,
                  repairs: list[str]) -> Recording:
    if not np.any(ns):
        ns = rec_ns
        repairs.append(f"topic {topic}: header stamps are unset (0), used the bag's record times")
    order = np.argsort(ns, kind="stable")
    moved = int(np.count_nonzero(order != np.arange(len(order))))
    if moved:
        ns, x = ns[order], x[order]
        repairs.append(f"put {moved} messages of {topic} in header-stamp order")
    t = (ns - ns[0]).astype(np.float64) * 1e-9  # integer nanoseconds: no precision lost to the epoch
    rec = build_recording(path, t, x, repairs)
    return rec


def _reason(exc: BaseException) -> str:
    from .mat import shorten

    args = [str(a) for a in getattr(exc, "args", ()) if str(a).strip()]
    text = " ".join(args) if args else str(exc)
    text = " ".join(text.split()) or type(exc).__name__
    return shorten(text)

"""The pose of one frame in another from a bag's tf tree (``/tf`` and ``/tf_static``).

A robot's tf rarely holds the wanted transform directly: robot_state_publisher sends one
transform per link (``base_link → shoulder_link → … → tool0``) and the fixed ones once on
``/tf_static``. The tree keeps each frame's latest transform from its parent; whenever a moving
link between PARENT and CHILD changes, the chain is composed into one pose, stamped with that
link's header stamp (tf's "latest" lookup, no interpolation between links).
"""

from __future__ import annotations

import numpy as np

from ..errors import PicksegError
from ..preprocess.quaternion import qmul, to_matrix

STATIC_TOPIC = "/tf_static"
_MAX_LISTED = 8


def frame_id(name: str) -> str:
    return str(name).strip().lstrip("/")


class TfTree:
    """Latest transform of every frame from its parent, and the chain between two frames."""

    def __init__(self, parent: str, child: str) -> None:
        self.parent, self.child = parent, child
        self.links: dict[str, tuple[str, np.ndarray, bool]] = {}  # child → (parent, pose (7,), static)
        self._chain: list[str] | None = None  # frames below PARENT down to CHILD, top first

    def update(self, parent: str, child: str, pose: np.ndarray, static: bool) -> None:
        old = self.links.get(child)
        if old is None or old[0] != parent:
            self._chain = None  # the tree's shape changed: look the chain up again
        self.links[child] = (parent, pose, static)

    def chain(self) -> list[str] | None:
        """The frames from PARENT's child down to CHILD, or None when CHILD is not below PARENT."""
        if self._chain is None:
            path, frame, seen = [], self.child, set()
            while frame != self.parent:
                if frame not in self.links or frame in seen:
                    return None
                seen.add(frame)
                path.append(frame)
                frame = self.links[frame][0]
            self._chain = path[::-1]
        return self._chain

    def pose(self) -> np.ndarray:
        """CHILD's pose in PARENT (7,): the chain's transforms composed, top first."""
        p, q = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
        for frame in self.chain() or ():
            link = self.links[frame][1]
            p = p + to_matrix(q) @ link[:3]
            q = qmul(q, link[3:])
        return np.r_[p, q / np.linalg.norm(q)]

    def describe(self) -> str:
        pairs = sorted((p, c) for c, (p, _, _) in self.links.items())
        listed = ", ".join(f"{p}→{c}" for p, c in pairs[:_MAX_LISTED])
        return (listed + (f" and {len(pairs) - _MAX_LISTED} more" if len(pairs) > _MAX_LISTED else "")) or "none"

    def is_above(self, upper: str, lower: str) -> bool:
        frame, seen = lower, set()
        while frame in self.links and frame not in seen:
            seen.add(frame)
            frame = self.links[frame][0]
            if frame == upper:
                return True
        return False


def read_tf(path, reader, topic: str, pair: tuple[str, str], buf) -> None:
    """Fill ``buf`` (see :mod:`pickseg.io.rosbag`) with CHILD's pose in PARENT over the bag."""
    topics = {topic}
    if STATIC_TOPIC != topic and STATIC_TOPIC in reader.topics:
        topics.add(STATIC_TOPIC)
    conns = [c for c in reader.connections if c.topic in topics and c.msgtype == "tf2_msgs/msg/TFMessage"]
    tree = TfTree(*pair)
    for conn, rec_ns, raw in reader.messages(connections=conns):
        msg = reader.deserialize(raw, conn.msgtype)
        static = conn.topic == STATIC_TOPIC
        changed, stamp = [], None
        for tr in msg.transforms:
            child = frame_id(tr.child_frame_id)
            t, r = tr.transform.translation, tr.transform.rotation
            tree.update(frame_id(tr.header.frame_id), child, np.array([t.x, t.y, t.z, r.w, r.x, r.y, r.z]), static)
            if not static:
                changed.append(child)
                stamp = tr.header.stamp if stamp is None or _ns(tr.header.stamp) > _ns(stamp) else stamp
        chain = tree.chain() if changed else None
        if chain is not None and any(c in chain for c in changed):
            buf.add_pose(_ns(stamp), rec_ns, tree.pose())
    if buf.n:
        return
    chain = tree.chain()
    parent, child = pair
    if chain is not None:  # the chain exists but nothing on it moves
        raise PicksegError(path, f"the transform from {parent} to {child} never changes (all of it is on "
                                 f"{STATIC_TOPIC}): no motion to read")
    hint = " (swap them: the pose of CHILD in PARENT is wanted)" if tree.is_above(child, parent) else ""
    raise PicksegError(path, f"topic {topic} has no transform from {parent} to {child}{hint}; "
                             f"transforms seen: {tree.describe()}")


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)

"""Entry points: any supported file → Recording, or straight to the Motion segmenters read."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

from ..errors import PicksegError, param
from ..preprocess import DEFAULT_RATE_HZ, DEFAULT_SIGMA_S
from ..types import Motion, Recording
from .dataset import RECORDING_SUFFIXES
from .mat import load_mat
from .npz import load_npz
from .options import InputOptions
from .rosbag import is_bag, load_rosbag
from .tables import load_pose_csv, read_table
from .velocity import read_velocity_csv

INPUT_KINDS = ("auto", "pose", "velocity")
MAX_PROCESSED_SAMPLES = 5e6
_POSE_LOADERS = {".mat": load_mat, ".npz": load_npz, ".csv": load_pose_csv}


def check_readable(path: str | Path) -> Path:
    """Refuse a path that is missing, a directory, unreadable or empty, before parsing it.

    A ROS 2 bag folder (with ``metadata.yaml``) is the one directory that is a recording.
    """
    path = Path(path)
    if not path.exists():
        raise PicksegError(path, "no such file")
    if path.is_dir():
        if is_bag(path):
            return path
        raise PicksegError(path, "is a directory, not a recording (a ROS 2 bag folder holds metadata.yaml)")
    kind = not_regular(path)
    if kind:
        raise PicksegError(path, f"is {kind}, not a regular file; save the recording to a file first")
    if not os.access(path, os.R_OK):
        raise PicksegError(path, "cannot read (permission denied)")
    if path.stat().st_size == 0:
        raise PicksegError(path, "is empty (0 bytes)")
    return path


def not_regular(path: Path) -> str:
    """What ``path`` is when it is not a regular file ("a FIFO (named pipe)", ...), else ""."""
    import stat

    mode = path.stat().st_mode
    for test, name in ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device")):
        if test(mode):
            return name
    return "" if stat.S_ISREG(mode) else "not a regular file"


def load_recording(path: str | Path, topic: str | None = None, frames=None) -> Recording:
    """Read a pose recording, validated and repaired (see ``validate``).

    .mat v5, .csv (pickseg's columns or a UR RTDE log), .npz, or a ROS bag (.bag, .db3, .mcap,
    a ROS 2 bag folder); ``topic`` and ``frames`` (``"PARENT,CHILD"``) pick the poses in a bag
    and are not used by the other formats.
    """
    path = check_readable(path)
    if is_bag(path):
        return load_rosbag(path, topic=topic, frames=frames)
    loader = _POSE_LOADERS.get(path.suffix.lower())
    if loader is None:
        raise PicksegError(path, f"unknown file type {path.suffix or '(no extension)'!r} "
                                 f"(supported: {', '.join(RECORDING_SUFFIXES)})")
    try:
        return loader(path)
    except MemoryError:
        raise PicksegError(path, "too large to load into memory") from None


def load_motion(path: str | Path, options: InputOptions | None = None, **overrides) -> Motion:
    """Load ``path`` and return its velocity series at ``options.rate_hz``.

    ``options`` (default ``InputOptions()``) says how; keyword ``overrides`` replace
    single fields (``load_motion(f, rate_hz=10.0)``). ``input``: ``pose`` preprocesses a
    recording (paper §Pre-processing), ``velocity`` reads the table as is, ``auto`` picks
    velocity for a CSV whose header names p_1…w_3. ``frame`` is a ``--frame`` spec string (or a
    :class:`~pickseg.preprocess.Frame`) re-expressing the poses. ``topic``/``frames`` pick the
    poses of a ROS bag (see :func:`load_recording`). Repairs made while loading are carried over
    to ``Motion.repairs``.
    """
    opts = options or InputOptions()
    if overrides:
        opts = replace(opts, **overrides)
    input, rate_hz, sigma_s, frame = opts.input, opts.rate_hz, opts.sigma_s, opts.frame
    topic, frames = opts.topic, opts.frames
    if input not in INPUT_KINDS:
        raise PicksegError(path, f"unknown input kind {input!r} (expected one of {', '.join(INPUT_KINDS)})")
    path = check_readable(path)
    table = None
    if path.suffix.lower() == ".csv" and input != "pose":
        table = read_table(path)
        if input == "auto":
            input = table.kind()
    elif input == "velocity":
        raise PicksegError(path, "a velocity table must be a .csv file with columns p_1,p_2,p_3,w_1,w_2,w_3")
    if input == "velocity":
        if frame not in (None, "", "fruit", "none"):
            raise PicksegError(path, f"{param('frame')} needs poses; a velocity table is already in {{F}}")
        return read_velocity_csv(path, rate_hz, table)
    rec = load_pose_csv(path, table) if table is not None else load_recording(path, topic=topic, frames=frames)
    return recording_to_motion(rec, rate_hz=rate_hz, sigma_s=sigma_s, frame=frame)


def recording_to_motion(rec: Recording, rate_hz: float = DEFAULT_RATE_HZ, sigma_s: float = DEFAULT_SIGMA_S,
                        frame=None) -> Motion:
    """A loaded recording's velocity series (what :func:`load_motion` does after reading)."""
    from ..preprocess import Frame, parse_frame, preprocess

    path = rec.path
    if rec.duration * rate_hz > MAX_PROCESSED_SAMPLES:
        raise PicksegError(path, f"{param('rate_hz', f'{rate_hz:g}')} over {rec.duration:.3g} s would give more than "
                                 f"{MAX_PROCESSED_SAMPLES:.0e} samples")
    try:
        fr = frame if isinstance(frame, Frame) or frame is None else parse_frame(frame, rec)
    except PicksegError as exc:  # a bad frame spec: still name the recording it was for
        if exc.path is not None:
            raise
        raise PicksegError(path, exc.message) from None
    motion = preprocess(rec, rate_hz=rate_hz, sigma_s=sigma_s, frame=fr)
    if len(motion) < 2:
        raise PicksegError(path, f"at {rate_hz:g} Hz its {rec.duration:.3g} s give only {len(motion)} sample; "
                                 f"use a higher {param('rate_hz')}")
    if frame is None:  # no --frame at all: say so when the poses are plainly not in {F}
        from ..preprocess.frame import frame_advice

        advice = frame_advice(rec)
        if advice:
            motion.advice.append(advice)
    return motion

"""Finding recordings on disk: a flat folder or a ``train/`` + ``test/`` dataset (docs/formats.md, Labels and sidecars)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import PicksegError

RECORDING_SUFFIXES = (".mat", ".csv", ".npz", ".bag", ".db3", ".mcap")


@dataclass
class Dataset:
    """Recordings of a dataset folder: ``train`` (single primitives) and ``test`` (sequences)."""

    root: Path
    train: list[Path] = field(default_factory=list)
    test: list[Path] = field(default_factory=list)


def natural_key(path: Path) -> list:
    """Sort key that orders embedded numbers by value: seq_2 before seq_10."""
    return [int(tok) if tok.isdigit() else tok.lower() for tok in re.split(r"(\d+)", path.name)]


def is_recording_path(path: Path) -> bool:
    """A recording by name: a file with a recording suffix, or a ROS 2 bag folder."""
    from .rosbag import is_bag

    if path.name.startswith("."):
        return False
    if path.is_dir():
        return is_bag(path)
    return path.suffix.lower() in RECORDING_SUFFIXES and path.is_file()


def find_recordings(directory: str | Path) -> list[Path]:
    """The recordings directly in ``directory`` (files, and ROS 2 bag folders), naturally sorted.

    Hidden files are skipped.
    """
    d = Path(directory)
    if not d.exists():
        raise PicksegError(d, "no such directory")
    if not d.is_dir():
        raise PicksegError(d, "is not a directory")
    try:
        files = [p for p in d.iterdir() if is_recording_path(p)]
    except OSError as exc:
        raise PicksegError(d, f"cannot list ({exc.strerror or exc})") from None
    return sorted(files, key=natural_key)


def load_dataset(directory: str | Path) -> Dataset:
    """``train/`` and ``test/`` subfolders when present, else every recording in ``directory`` is test."""
    root = Path(directory)
    find_recordings(root)  # refuses a missing path or a file
    train_dir, test_dir = root / "train", root / "test"
    if train_dir.is_dir() or test_dir.is_dir():
        ds = Dataset(root,
                     train=find_recordings(train_dir) if train_dir.is_dir() else [],
                     test=find_recordings(test_dir) if test_dir.is_dir() else [])
    else:
        ds = Dataset(root, train=[], test=find_recordings(root))
    if not ds.train and not ds.test:
        raise PicksegError(root, f"no recordings ({', '.join(RECORDING_SUFFIXES)}) in it or in train/ and test/")
    return ds

"""NumPy ``.npz`` recordings with the same keys as the .mat files (never unpickled)."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from ..errors import PicksegError
from ..types import Recording
from .mat import _reason, arrays_to_recording

_KEYS = ("t", "x", "p")


def load_npz(path: Path) -> Recording:
    """Read an .npz archive holding ``t`` and ``x`` (``allow_pickle=False``: no code runs)."""
    if path.is_file() and not zipfile.is_zipfile(path) and not _is_npy(path):
        raise PicksegError(path, "not an .npz (zip) archive")
    try:
        archive = np.load(path, allow_pickle=False)
    except Exception as exc:  # noqa: BLE001 - zipfile/zlib/pickle-refusal errors on bad files
        raise PicksegError(path, f"not a readable .npz archive ({_reason(exc)})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise PicksegError(path, "is a single .npy array, not an .npz archive with t and x")
    try:
        with archive:
            # only the keys we use are decoded; the others are listed by name in errors
            data = {k: (archive[k] if k in _KEYS else None) for k in archive.files}
    except Exception as exc:  # noqa: BLE001 - a damaged or pickled member
        raise PicksegError(path, f"not a readable .npz archive ({_reason(exc)})") from None
    return arrays_to_recording(path, data)


def _is_npy(path: Path) -> bool:
    """A bare ``.npy`` array (refused below with its own message)."""
    with open(path, "rb") as fh:
        return fh.read(6) == b"\x93NUMPY"

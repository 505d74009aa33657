"""Atomic file writes: a reader never sees a half-written output, even after a crash.

The data go to a temporary file in the target's own directory (so ``os.replace`` is a rename
on one file system), are flushed and fsynced, then replace the target in one step.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import PicksegError, param


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (parents created); returns the path."""
    path = Path(path)
    if path.is_dir():
        raise PicksegError(path, "is a directory, cannot write a file there")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise PicksegError(path, f"cannot write ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except OSError as exc:
        _unlink_quietly(tmp)
        raise PicksegError(path, f"cannot write ({exc.strerror or exc})") from None
    except BaseException:
        _unlink_quietly(tmp)
        raise
    _fsync_dir(path.parent)
    return path


def ensure_dir(path: str | Path, option: str = "out") -> Path:
    """Create the output folder ``path`` (with parents) or refuse in one line why it cannot be.

    Checked before any work starts, so a file in the way, a read-only file system or a
    pseudo-file system (/proc, /dev) is reported at once rather than after the first result.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise PicksegError(path, f"{param(option)} must be a directory, and this is a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        why = exc.strerror or str(exc)
        if isinstance(exc, (FileExistsError, NotADirectoryError)):
            why = "a file is in the way of this folder"
        raise PicksegError(path, f"cannot create the {param(option)} folder ({why})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise PicksegError(path, f"cannot write into the {param(option)} folder (permission denied or read-only)")
    return path


def check_out_dir(path: str | Path, option: str = "out") -> Path:
    """Refuse, before any work and without creating anything, an output folder that cannot be.

    The nearest existing ancestor must be a writable folder (not a file, not read-only); the
    folder itself is made later with :func:`ensure_dir`, when the first answer is written.
    """
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            raise PicksegError(path, f"{param(option)} must be a directory, and this is a file")
        probe = path
    else:
        probe = path.parent
        while not probe.exists() and probe != probe.parent:
            probe = probe.parent
        if not probe.is_dir():
            raise PicksegError(path, f"cannot create the {param(option)} folder (a file is in the way of this folder)")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise PicksegError(path, f"cannot write into the {param(option)} folder (permission denied or read-only)")
    return path


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8, newlines as given)."""
    return atomic_write_bytes(path, text.encode(encoding))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _unlink_quietly(p: str) -> None:
    try:
        os.unlink(p)
    except OSError:
        pass


def _fsync_dir(d: Path) -> None:
    """Make the rename itself durable (POSIX); harmless where directories cannot be opened."""
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)

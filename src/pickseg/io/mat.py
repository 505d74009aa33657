"""MATLAB v5 recordings, the lab's UR logger format: ``t`` (N×1) and ``x`` (N×7)."""

from __future__ import annotations

import io
import warnings
from pathlib import Path


from ..errors import PicksegError
from ..types import Recording
from .mat5_guard import LogicalData, MatStructureError, check_mat5, read_mat5
from .validate import POSE_LAYOUT, build_recording, numeric_array, pose_table, time_vector

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_VARIABLES = ("t", "x", "p")
P_ONLY = ("has only t and p (no orientation): rotations cannot be told apart; "
          "record the full pose x (N×7)")


def load_mat(path: Path) -> Recording:
    """Read a MATLAB v5 (or v4) file holding ``t`` and ``x``."""
    plain = _read_streaming(path)
    if plain:  # the common file: plain numeric t and x, read straight into their arrays
        return arrays_to_recording(path, plain)
    raw = _read_all(path)
    if b"MATLAB 7.3" in raw[:128] or raw[512:520] == _HDF5_SIGNATURE:
        raise PicksegError(path, "is a MATLAB v7.3 (HDF5) file, which pickseg cannot read; "
                                 "re-save it with save(FILE, 't', 'x', '-v7') or export a .csv")
    if len(raw) >= 4 and 0 not in raw[:4]:  # v5 (a v4 file starts with zero bytes; scipy's rule)
        try:
            plain = check_mat5(raw, _VARIABLES)
        except LogicalData as exc:
            raise _booleans(path, exc) from None
        except MatStructureError as exc:
            raise PicksegError(path, f"not a readable MATLAB v5 file ({exc})") from None
        if plain:  # the common file: plain numeric t and x, already read and checked
            return arrays_to_recording(path, plain)
    import scipy.io

    try:
        with warnings.catch_warnings():  # odd headers warn; the answer is the error or the data
            warnings.simplefilter("ignore")
            data = scipy.io.loadmat(io.BytesIO(raw))
    except Exception as exc:  # noqa: BLE001 - scipy raises a dozen types on malformed files
        raise PicksegError(path, f"not a readable MATLAB v5 file ({_reason(exc)})") from None
    return arrays_to_recording(path, {k: v for k, v in data.items() if not k.startswith("__")})


def arrays_to_recording(path: Path, data: dict) -> Recording:
    """The variables of a .mat or .npz file → Recording (shared so both refuse alike)."""
    found = ", ".join(sorted(data)) or "nothing"
    if "x" not in data:
        if "t" in data and "p" in data:
            raise PicksegError(path, P_ONLY)
        raise PicksegError(path, f"no pose variable x (N×7 {POSE_LAYOUT}); found: {found}")
    if "t" not in data:
        raise PicksegError(path, f"no time variable t (N×1 seconds); found: {found}")
    t = time_vector(path, numeric_array(path, "t", data["t"]))
    x, repairs = pose_table(path, numeric_array(path, "x", data["x"]))
    return build_recording(path, t, x, repairs)


def _booleans(path: Path, exc: LogicalData) -> PicksegError:
    """MATLAB logicals load as uint8 0/1, which would pass for poses: refused as .npz booleans are."""
    return PicksegError(path, f"{exc.name} is not a numeric array (got booleans)")


def _read_streaming(path: Path) -> dict | None:
    """The plain variables of an uncompressed v5 file, read without holding the file in memory."""
    try:
        with open(path, "rb") as f:
            head = f.read(520)
            if len(head) < 128 or b"MATLAB 7.3" in head[:128] or head[512:520] == _HDF5_SIGNATURE or 0 in head[:4]:
                return None  # v7.3 and v4 files, and short ones: the whole-file path says what they are
            size = f.seek(0, 2)
            try:
                return read_mat5(f, size, _VARIABLES)
            except LogicalData as exc:
                raise _booleans(path, exc) from None
            except MatStructureError as exc:
                raise PicksegError(path, f"not a readable MATLAB v5 file ({exc})") from None
    except OSError as exc:
        raise PicksegError(path, f"cannot read ({exc.strerror or exc})") from None


def _read_all(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise PicksegError(path, f"cannot read ({exc.strerror or exc})") from None


def _reason(exc: Exception) -> str:
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return shorten(msg)


def shorten(msg: str, limit: int = 120) -> str:
    """``msg`` cut at the last word boundary before ``limit`` characters, marked with "…"."""
    if len(msg) <= limit:
        return msg
    cut = msg[: limit - 1]
    space = cut.rfind(" ")
    if space > limit // 2:
        cut = cut[:space]
    return cut.rstrip(" ,;:(") + "…"

"""JSON read with limits: every JSON document pickseg takes in comes through here.

Python's ``json`` recurses once per nesting level (a file nested 100 000 deep raises
``RecursionError``) and turns any digit string into an int (a 5000-digit number raises a bare
``ValueError``, or costs quadratic time below the interpreter's limit). Sidecars, models,
frame files, feedback labels, outputs read back for resume and the page's request bodies are
checked here first, so a hostile or broken file is one plain refusal naming it.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from .errors import PicksegError

MAX_DEPTH = 64  # pickseg's own documents nest at most 4 deep
MAX_NUMBER_CHARS = 64  # a float64 written in full needs 24; anything longer is not a measurement
MAX_BYTES = 256 * 1024 * 1024

_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)
_DEPTH_STEP = np.zeros(256, np.int8)  # +1 for [ {, -1 for ] }
_DEPTH_STEP[[ord("["), ord("{")]] = 1
_DEPTH_STEP[[ord("]"), ord("}")]] = -1
_NUMBER_CHAR = np.zeros(256, bool)
_NUMBER_CHAR[list(b"-+0123456789.eE")] = True


class JSONLimitError(ValueError):
    """The document is valid-looking JSON beyond the limits pickseg reads (or not JSON at all)."""


def check_limits(raw: bytes, max_depth: int = MAX_DEPTH, max_number_chars: int = MAX_NUMBER_CHARS) -> None:
    """Raise :class:`JSONLimitError` if ``raw`` nests deeper than ``max_depth`` or holds a long number.

    Vectorised (strings blanked by one regex pass, then NumPy over the bytes: a cumulative sum
    of the brackets, run lengths of number characters), so a model file of megabytes is cheap.
    """
    bare = _STRING.sub(b'""', raw)
    codes = np.frombuffer(bare, np.uint8)
    if codes.size == 0:
        return
    depth = np.cumsum(_DEPTH_STEP[codes], dtype=np.int32)
    if int(depth.max()) > max_depth:
        raise JSONLimitError(f"nested more than {max_depth} levels deep")
    edges = np.flatnonzero(np.diff(np.r_[False, _NUMBER_CHAR[codes], False].astype(np.int8)))
    starts, ends = edges[::2], edges[1::2]  # runs of number characters [start, end)
    if starts.size:
        longest = int(np.argmax(ends - starts))
        n = int(ends[longest] - starts[longest])
        if n > max_number_chars:
            raise JSONLimitError(f"holds a number of {n} characters; at most {max_number_chars} are read")


def loads(data: str | bytes, *, max_depth: int = MAX_DEPTH) -> Any:
    """``json.loads`` within the limits; raises :class:`JSONLimitError` or ``json.JSONDecodeError``.

    ``NaN`` and ``Infinity`` are read as Python reads them: the callers' checks of finite
    numbers refuse them with a message naming the key.
    """
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    check_limits(raw, max_depth)
    text = raw.decode("utf-8-sig") if isinstance(data, (bytes, bytearray)) else data
    try:
        return json.loads(text)
    except RecursionError:  # the check above makes this unreachable; kept as a last guard
        raise JSONLimitError(f"nested more than {max_depth} levels deep") from None


def why(exc: Exception) -> str:
    """One line on why a document was refused (a decode error with its position)."""
    if isinstance(exc, json.JSONDecodeError):
        return f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
    if isinstance(exc, UnicodeDecodeError):
        return "not a UTF-8 text JSON file"
    return f"not readable JSON: {exc}"


def load_file(path: str | Path, what: str = "JSON file", *, max_bytes: int = MAX_BYTES) -> Any:
    """The JSON document in ``path``, or one :class:`PicksegError` naming the file and the fault."""
    path = Path(path)
    if not path.exists():
        raise PicksegError(path, "no such file")
    if path.is_dir():
        raise PicksegError(path, f"is a directory, not a {what}")
    try:
        if not path.is_file():
            raise PicksegError(path, f"is not a regular file (a FIFO, socket or device), not a {what}")
        size = path.stat().st_size
        if size > max_bytes:
            raise PicksegError(path, f"is {size} bytes, over the {max_bytes} a {what} may have")
        raw = path.read_bytes()
    except OSError as exc:
        raise PicksegError(path, f"cannot read ({exc.strerror or exc})") from None
    try:
        return loads(raw)
    except (ValueError, UnicodeDecodeError) as exc:
        raise PicksegError(path, why(exc)) from None

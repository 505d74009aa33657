"""What produced an output: the ``"provenance"`` key of every segmentation JSON pickseg writes.

A segmentation is only as good as the method, parameters, preprocessing and training data
behind it. Each output records them (docs/formats.md#provenance), so a reader can tell two
answers apart and a resumed batch reuses an output only when it was made the same way from the
same bytes (:func:`same_run`).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Iterable

from . import __version__
from .preprocess import DEFAULT_RATE_HZ, DEFAULT_SIGMA_S

# parameters that change how a run goes, not what it answers: not compared on resume
NOT_IN_RESULT = frozenset({"concurrency", "log_path", "no_cache", "timeout", "max_retries", "jobs"})
_SECRET_HINTS = ("key", "secret", "password", "token")
COMPARED = ("method", "params", "input", "frame", "rate_hz", "sigma_s", "learned_from", "source")


def sha256_file(path: str | Path, chunk: int = 1 << 20) -> str:
    """Hex SHA-256 of a file's bytes (streamed: a large recording costs no memory)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(chunk), b""):
            h.update(block)
    return h.hexdigest()


def sha256_files(paths: Iterable[str | Path], root: str | Path | None = None) -> str:
    """One digest over several files: each one's name (relative to ``root``) and bytes."""
    h = hashlib.sha256()
    for p in sorted(Path(p) for p in paths):
        name = p.relative_to(root).as_posix() if root is not None and p.is_relative_to(root) else p.name
        h.update(name.encode() + b"\0" + sha256_file(p).encode() + b"\n")
    return h.hexdigest()


def jsonable(value, depth: int = 0):
    """Parameters as plain JSON: paths as text, nested estimators as their own parameters."""
    if depth > 6:
        return str(value)
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if value == value and abs(value) != float("inf") else str(value)
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, dict):
        return {str(k): jsonable(v, depth + 1) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        if value and not isinstance(value[0], (bool, int, float, str, list, tuple, dict, Path)):
            return f"{len(value)} {type(value[0]).__name__} object(s)"
        return [jsonable(v, depth + 1) for v in value]
    if hasattr(value, "get_params"):
        return {"method": getattr(value, "name", type(value).__name__),
                "params": public(value.get_params(), depth + 1)}
    return type(value).__name__


def public(params: dict, depth: int = 0) -> dict:
    """Parameters fit to write down: secrets (API keys) are left out, the rest made JSON."""
    return {k: jsonable(v, depth) for k, v in sorted(params.items())
            if not any(h in k.lower() for h in _SECRET_HINTS)}


def run_provenance(method: str, params: dict, *, input: str = "auto", rate_hz: float = DEFAULT_RATE_HZ,
                   sigma_s: float = DEFAULT_SIGMA_S, frame=None, learned_from: dict | None = None) -> dict:
    """The part of the provenance every recording of one run shares."""
    return {
        "pickseg": __version__,
        "method": method,
        "params": public(params),
        "input": input,
        "frame": None if frame is None else str(frame),
        "rate_hz": float(rate_hz),
        "sigma_s": float(sigma_s),
        "learned_from": learned_from,
    }


def for_recording(run: dict, path: str | Path | None, repairs: Iterable[str] = ()) -> dict:
    """``run`` completed with the recording it was made from (path and content hash) and the
    repairs its loader made."""
    source = None
    if path is not None:
        source = {"path": str(path), "sha256": sha256_file(path) if Path(path).is_file() else None}
    return {**run, "source": source, "repairs": list(repairs)}


def same_run(found: object, expected: dict) -> bool:
    """True when ``found`` (an output's provenance) was made as ``expected`` would make it.

    Compared: method, parameters that shape the answer, preprocessing, training data and the
    recording's bytes; not the pickseg version, the path spelling, or run-only settings.
    """
    if not isinstance(found, dict):
        return False
    for key in COMPARED:
        a, b = found.get(key), expected.get(key)
        if key == "params":
            a = {k: v for k, v in (a or {}).items() if k not in NOT_IN_RESULT} if isinstance(a, dict) else a
            b = {k: v for k, v in (b or {}).items() if k not in NOT_IN_RESULT}
        elif key == "source":
            a = a.get("sha256") if isinstance(a, dict) else a
            b = b.get("sha256") if isinstance(b, dict) else b
        if a != b:
            return False
    return True

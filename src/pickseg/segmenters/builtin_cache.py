"""The default method's built-in model, fitted once per installation and then read from disk.

Without examples the examples method learns from pickseg's own synthetic demonstrations;
generating, preprocessing and learning from them costs about a second, which every one-file
command used to pay. ``fit`` itself stays pure (no file read or written); the callers that fit
(the command line, the page, ``evaluate``) go through :func:`fit_segmenter`, which reads or
writes the cache here when no examples are given. The fitted state is written to ``$PICKSEG_HOME/cache/`` (default
``~/.pickseg/cache``; ``PICKSEG_NO_CACHE=1`` turns the cache off) under a key that hashes
everything the answer depends on: pickseg's version and the content of every module of the
package, NumPy's version, and the method's parameters. Any change to the code or parameters
gives a new key, so a stale model is never read; an unreadable or damaged entry is ignored and
rewritten. The file is JSON (arrays as lists): loading it cannot run code.
"""

from __future__ import annotations

import hashlib
import json
import os
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..jsonsafe import loads

CACHE_FORMAT = "pickseg-builtin-model/1"


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """SHA-256 over pickseg's version, NumPy's version and the bytes of every module of the package."""
    from .. import __version__

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(f"{__version__}|numpy {np.__version__}".encode())
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_dir() -> Path | None:
    if os.environ.get("PICKSEG_NO_CACHE", "").strip() not in ("", "0"):
        return None
    from ..io.sqlite import pickseg_home

    return pickseg_home() / "cache"


def cache_path(segmenter) -> Path | None:
    """Where ``segmenter``'s built-in fit lives, or None when its parameters cannot be keyed."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        params = json.dumps(segmenter.get_params(), sort_keys=True, default=_param_json)
    except TypeError:
        return None
    key = hashlib.sha256(f"{code_fingerprint()}|{type(segmenter).__qualname__}|{params}".encode()).hexdigest()
    return folder / f"{segmenter.name}-{key[:32]}.json"


def load_builtin(segmenter) -> bool:
    """Give ``segmenter`` its cached built-in fit; False (nothing changed) when there is none."""
    path = cache_path(segmenter)
    if path is None or not path.is_file():
        return False
    try:
        doc = loads(path.read_bytes())  # a damaged cache is refitted, never a crash
        if doc.get("format") != CACHE_FORMAT or doc.get("key") != path.stem:
            return False
        state = {name: _decode(value) for name, value in doc["state"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return False
    for name, value in state.items():
        setattr(segmenter, name, value)
    return True


def store_builtin(segmenter) -> Path | None:
    """Write ``segmenter``'s fitted state (attributes ending in ``_``) for the next process.

    Nothing is written when a fitted attribute is not plain data (then every process fits).
    Failing to write (read-only home, full disk) only costs the next process the fit.
    """
    path = cache_path(segmenter)
    if path is None:
        return None
    try:
        state = {k: _encode(v) for k, v in vars(segmenter).items() if k.endswith("_") and not k.startswith("_")}
    except TypeError:
        return None
    from ..io.atomic import atomic_write_text

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps({"format": CACHE_FORMAT, "key": path.stem, "state": state}))
    except Exception:  # noqa: BLE001 - a cache that cannot be written is only slower
        return None
    return path


def builtin_segmenter(segmenter):
    """``segmenter`` (an unfitted examples model) fitted on the built-in demonstrations: the
    cached fit when there is one, else fitted now and stored for the next process."""
    if load_builtin(segmenter):
        return segmenter
    segmenter.fit()
    store_builtin(segmenter)
    return segmenter


def fit_segmenter(segmenter, examples=()):
    """``segmenter.fit(examples)``, with the built-in examples model (the default method's, and
    the guided method's base) taken from the cache when there are no examples."""
    from .examples import ExamplesSegmenter
    from .guided import GuidedSegmenter

    examples = list(examples)
    if examples:
        return segmenter.fit(examples)
    if type(segmenter) is ExamplesSegmenter:
        return builtin_segmenter(segmenter)
    if isinstance(segmenter, GuidedSegmenter) and segmenter.base is None:
        return segmenter.fit_from(builtin_segmenter(ExamplesSegmenter(seed=segmenter.seed)))
    return segmenter.fit(examples)


def _param_json(value):
    if isinstance(value, (Path,)):
        return str(value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(type(value).__name__)


def _encode(value):
    """Plain data → JSON-able, arrays and tuples marked so that they come back as they were."""
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            raise TypeError("array of objects")
        return {"__ndarray__": value.tolist(), "dtype": value.dtype.str, "shape": list(value.shape)}
    if isinstance(value, np.generic):
        return _encode(value.item())
    if isinstance(value, tuple):
        return {"__tuple__": [_encode(v) for v in value]}
    if isinstance(value, list):
        return [_encode(v) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("dict with non-text keys")
        return {"__dict__": {k: _encode(v) for k, v in value.items()}}
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(type(value).__name__)


def _decode(value):
    if isinstance(value, list):
        return [_decode(v) for v in value]
    if isinstance(value, dict):
        if "__ndarray__" in value:
            return np.array(value["__ndarray__"], dtype=np.dtype(value["dtype"])).reshape(value["shape"])
        if "__tuple__" in value:
            return tuple(_decode(v) for v in value["__tuple__"])
        if "__dict__" in value:
            return {k: _decode(v) for k, v in value["__dict__"].items()}
        raise ValueError("unknown entry")
    return value

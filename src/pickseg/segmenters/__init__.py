"""Segmentation methods, one per module, all with ``fit(examples).predict(motion)``.

- ``rules``: Table I as an analytic method (per-frame evidence + duration-aware decoding).
- ``examples``: learns per-frame evidence from labelled recordings.
- ``guided``: aligns a recording to the sequence a farmer's sentence names.
- ``llm``: the paper's approaches A, B, C and feedback on a language model.
"""

from __future__ import annotations

import importlib

from .base import Example, Segmenter

_REGISTRY = {
    "rules": ("rules", "RulesSegmenter"),
    "examples": ("examples", "ExamplesSegmenter"),
    "guided": ("guided", "GuidedSegmenter"),
    "llm": ("llm", "LLMSegmenter"),
}

DEFAULT_METHOD = "examples"

METHODS = tuple(_REGISTRY)


def get_segmenter(name: str, **params) -> Segmenter:
    """Construct a segmenter by name; unknown names raise ValueError listing the choices."""
    try:
        module, cls = _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r} (choose from {', '.join(_REGISTRY)})") from None
    mod = importlib.import_module(f".{module}", __name__)
    return getattr(mod, cls)(**params)


__all__ = ["Example", "Segmenter", "get_segmenter", "METHODS", "DEFAULT_METHOD"]

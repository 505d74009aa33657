"""Segmentation methods, one per module, all with ``fit(examples).predict(motion)``.

- ``rules``: Table I as an analytic method (per-frame evidence + duration-aware decoding).
- ``examples``: learns per-frame evidence from labelled recordings.
- ``guided``: aligns a recording to the sequence a farmer's sentence names.
- ``llm``: the paper's approaches A, B, C and feedback on a language model.

:data:`REGISTRY` is the one list of methods: each entry names its estimator class, whose
``PARAMS`` specify its parameters. The command line's flags, ``evaluate``'s method specs and the
page's method form are all built from it. Adding a method: write its module (a
:class:`~.base.Segmenter` subclass with ``name``, ``PARAMS``, ``fit`` and ``predict``), then add
one :class:`Method` line below.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..types import Example
from .base import Segmenter, clone
from .examples import ExamplesSegmenter
from .guided import GuidedSegmenter
from .llm import LLMSegmenter
from .params import Param, param_specs
from .rules import RulesSegmenter


@dataclass(frozen=True)
class Method:
    """A registered method: its name, its estimator, and a line for ``--help``."""

    name: str
    estimator: type[Segmenter]
    summary: str

    @property
    def params(self) -> tuple[Param, ...]:
        """The estimator's parameter specifications, defaults read from its signature."""
        return param_specs(self.estimator)

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)


REGISTRY: dict[str, Method] = {m.name: m for m in (
    Method("rules", RulesSegmenter, "Table I as an analytic method; needs no examples"),
    Method("examples", ExamplesSegmenter, "per-frame classifier learned from labelled recordings, "
           "fused with Table I; without examples it learns from pickseg's built-in demonstrations"),
    Method("guided", GuidedSegmenter, "aligns the recording to the primitives a sentence names"),
    Method("llm", LLMSegmenter, "the paper's GPT approaches A, B, C and feedback on a language model"),
)}

DEFAULT_METHOD = "examples"

METHODS = tuple(REGISTRY)


def get_method(name: str) -> Method:
    """The registered method ``name``; unknown names raise ValueError listing the choices."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r} (choose from {', '.join(REGISTRY)})") from None


def get_segmenter(name: str, **params) -> Segmenter:
    """Construct a segmenter by name; unknown names raise ValueError listing the choices."""
    return get_method(name).estimator(**params)


__all__ = ["Example", "Segmenter", "Method", "Param", "REGISTRY", "clone", "get_method",
           "get_segmenter", "METHODS", "DEFAULT_METHOD"]

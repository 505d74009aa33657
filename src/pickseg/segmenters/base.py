"""The uniform estimator interface every segmentation method follows (scikit-learn's conventions).

Parameters go to ``__init__`` as explicit keywords and are stored unchanged under their own
names; learning happens in :meth:`Segmenter.fit` (on labelled examples the caller passes in,
possibly none: ``fit`` reads no files); answers come from :meth:`Segmenter.predict`. Learned
state ends in ``_``. No work at construction, no global state: two segmenters built alike answer
alike, :func:`clone` makes an unfitted copy, and a segmenter pickles (``segment --jobs`` sends it
to worker processes).
"""

from __future__ import annotations

import copy
import inspect
from typing import Iterable, Sequence

from ..errors import param
from ..types import LABELS, NONE, Example, Motion, Segmentation
from .params import Param

__all__ = ["Example", "Segmenter", "clone"]


class Segmenter:
    """Base class: subclasses set ``name`` and ``PARAMS`` and implement ``predict`` (and ``fit``)."""

    name = "base"
    vocabulary_: tuple[str, ...] = LABELS
    """The primitives the method can name (besides ``none``): Table I's five unless it learned
    others in ``fit``."""
    PARAMS: tuple[Param, ...] = ()

    @property
    def reads_fruit_frame(self) -> bool:
        """Whether answers rest on motion expressed in the fruit frame {F} (Table I's axes),
        so that a recording plainly not in {F} deserves the frame advice. A model of the
        user's own primitives, learned from recordings in their own frame, does not."""
        return True

    def fit(self, examples: Sequence[Example] = ()) -> "Segmenter":
        return self

    def predict(self, motion: Motion) -> Segmentation:  # pragma: no cover - abstract
        raise NotImplementedError

    def fit_predict(self, motion: Motion, examples: Sequence[Example] = ()) -> Segmentation:
        return self.fit(examples).predict(motion)

    # -- parameters -----------------------------------------------------------------------------
    @classmethod
    def _param_names(cls) -> list[str]:
        """The keywords of ``__init__``: the parameters, by definition."""
        sig = inspect.signature(cls.__init__)
        return [p.name for p in sig.parameters.values() if p.name != "self"
                and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]

    def get_params(self) -> dict:
        """Constructor parameters and their values (from the signature, as scikit-learn does)."""
        return {k: getattr(self, k) for k in self._param_names()}

    def set_params(self, **params) -> "Segmenter":
        """Change parameters (the fitted state is kept until the next ``fit``)."""
        valid = set(self._param_names())
        for key, value in params.items():
            if key not in valid:
                raise ValueError(f"{type(self).__name__} has no parameter {key!r} "
                                 f"(it has {', '.join(sorted(valid))})")
            setattr(self, key, value)
        return self

    def __repr__(self) -> str:
        """``ExamplesSegmenter(seed=3)``: the parameters that differ from their defaults."""
        sig = inspect.signature(type(self).__init__).parameters
        changed = []
        for key, value in self.get_params().items():
            default = sig[key].default
            try:
                same = default is not inspect.Parameter.empty and bool(value == default)
            except Exception:  # noqa: BLE001 - arrays and the like compare element-wise
                same = False
            if not same:
                text = repr(value)
                changed.append(f"{key}={text if len(text) <= 60 else text[:57] + '...'}")
        return f"{type(self).__name__}({', '.join(changed)})"


def clone(segmenter: Segmenter) -> Segmenter:
    """A new, unfitted segmenter with the same parameters (nested segmenters cloned too)."""
    params = {k: clone(v) if isinstance(v, Segmenter) else copy.deepcopy(v)
              for k, v in segmenter.get_params().items()}
    return type(segmenter)(**params)


def vocabulary_message(method: str, vocabulary: Iterable[str], labels: Iterable[str], source: str) -> str | None:
    """One line saying which of ``source``'s labels a method that names only ``vocabulary``
    cannot produce (or None when it can produce them all): a user should be told, rather than
    find them missing from every result."""
    vocabulary = tuple(vocabulary)
    missing = sorted(set(labels) - set(vocabulary) - {NONE})
    if not missing:
        return None
    shown = ", ".join(missing[:8]) + (f" and {len(missing) - 8} more" if len(missing) > 8 else "")
    builtin = vocabulary == LABELS
    return (f"{method} names only {'Table I' + chr(39) + 's ' if builtin else ''}{', '.join(vocabulary)}: "
            f"it cannot produce {shown} ({source})" + (f"; {param('method', 'examples')} learns them" if builtin else ""))

"""The uniform estimator interface every segmentation method follows.

Parameters go to ``__init__``, learning happens in :meth:`Segmenter.fit` (on labelled examples,
possibly none), answers come from :meth:`Segmenter.predict`. No work at construction, no global
state: two segmenters built alike answer alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

from ..types import LABELS, NONE, Motion, Segmentation


@dataclass
class Example:
    """A labelled motion: the unit of training data (a train/ recording, a correction, …)."""

    motion: Motion
    truth: Segmentation


class Segmenter:
    """Base class: subclasses set ``name`` and implement ``predict`` (and ``fit`` if they learn)."""

    name = "base"
    vocabulary_: tuple[str, ...] = LABELS
    """The primitives the method can name (besides ``none``): Table I's five unless it learned
    others in ``fit``."""

    def fit(self, examples: Sequence[Example] = ()) -> "Segmenter":
        return self

    def predict(self, motion: Motion) -> Segmentation:  # pragma: no cover - abstract
        raise NotImplementedError

    def fit_predict(self, motion: Motion, examples: Sequence[Example] = ()) -> Segmentation:
        return self.fit(examples).predict(motion)

    def get_params(self) -> dict:
        """Constructor parameters, for logs and reports (scikit-learn style)."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_") and not k.endswith("_")}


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
            f"it cannot produce {shown} ({source})" + ("; --method examples learns them" if builtin else ""))

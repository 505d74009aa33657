"""The uniform estimator interface every segmentation method follows.

Parameters go to ``__init__``, learning happens in :meth:`Segmenter.fit` (on labelled examples,
possibly none), answers come from :meth:`Segmenter.predict`. No work at construction, no global
state: two segmenters built alike answer alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from ..types import Motion, Segmentation


@dataclass
class Example:
    """A labelled motion: the unit of training data (a train/ recording, a correction, …)."""

    motion: Motion
    truth: Segmentation


class Segmenter:
    """Base class: subclasses set ``name`` and implement ``predict`` (and ``fit`` if they learn)."""

    name = "base"

    def fit(self, examples: Sequence[Example] = ()) -> "Segmenter":
        return self

    def predict(self, motion: Motion) -> Segmentation:  # pragma: no cover - abstract
        raise NotImplementedError

    def fit_predict(self, motion: Motion, examples: Sequence[Example] = ()) -> Segmentation:
        return self.fit(examples).predict(motion)

    def get_params(self) -> dict:
        """Constructor parameters, for logs and reports (scikit-learn style)."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_") and not k.endswith("_")}

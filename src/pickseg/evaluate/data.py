"""Loading what an evaluation reads: labelled training examples and labelled test cases.

All loading goes through :mod:`pickseg.io`; this module only pairs each recording with its
labels sidecar on the processed grid.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import PicksegError
from ..io.options import InputOptions
from ..types import Example, Motion, Segmentation


@dataclass
class Case:
    """A labelled test recording."""

    name: str  # file stem: names the prediction cache file and the plot
    path: Path
    motion: Motion
    truth: Segmentation
    digest: str = ""  # of the motion: changed data invalidates its cached predictions


def content_digest(motion: Motion, truth: Segmentation | None = None) -> str:
    """Digest of what a method sees (the velocity series, and the labels for training data).

    Content rather than file bytes: a MAT file rewritten with identical data (new header
    time stamp) keeps its cached predictions, changed data never does.
    """
    h = hashlib.sha1()
    for a in (motion.t, motion.v, motion.w):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    if truth is not None:
        h.update(json.dumps(truth.to_dict()["segments"]).encode())
    return h.hexdigest()


def training_digest(examples: list[Example]) -> str:
    """One digest of all training examples: learned methods' predictions depend on it."""
    h = hashlib.sha1()
    for ex in examples:
        h.update(content_digest(ex.motion, ex.truth).encode())
    return h.hexdigest()


def load_case(path: Path, opts: InputOptions) -> Case:
    """A test recording with its labels (the shared loader's rule, but a missing sidecar is an
    error here: a case cannot be scored without one)."""
    from .. import io

    path = Path(path)
    ex = io.load_example(path, opts)
    if ex is None:
        raise PicksegError(path, f"no ground truth: {io.labels_path(path).name} is missing")
    return Case(path.stem, path, ex.motion, ex.truth, content_digest(ex.motion))

"""Loading what an evaluation reads: labelled training examples and labelled test cases.

All loading goes through :mod:`pickseg.io`; this module only pairs each recording with its
labels sidecar on the processed grid.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..errors import PicksegError
from ..segmenters.base import Example
from ..types import Motion, Segmentation


@dataclass(frozen=True)
class InputOptions:
    """How a recording becomes a Motion (the shared ``--input/--rate/--sigma/--frame``)."""

    input: str = "auto"
    rate_hz: float = 20.0
    sigma_s: float = 0.1
    frame: str | None = None

    def load(self, path: Path) -> Motion:
        from .. import io

        return io.load_motion(path, input=self.input, rate_hz=self.rate_hz,
                              sigma_s=self.sigma_s, frame=self.frame)

    def to_dict(self) -> dict:
        return {k: (None if v is None else v if isinstance(v, (int, float)) else str(v))
                for k, v in asdict(self).items()}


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


def read_truth(path: Path, motion: Motion) -> Segmentation:
    """The sidecar labels of ``path`` on the motion's grid; PicksegError when there are none."""
    from .. import io

    sidecar = io.labels_path(path)
    truth = io.read_labels(sidecar, len(motion), motion.rate_hz)
    if truth is None:
        raise PicksegError(path, f"no ground truth: {sidecar.name} is missing")
    truth.recording = Path(path).name
    return truth


def training_digest(examples: list[Example]) -> str:
    """One digest of all training examples: learned methods' predictions depend on it."""
    h = hashlib.sha1()
    for ex in examples:
        h.update(content_digest(ex.motion, ex.truth).encode())
    return h.hexdigest()


def load_case(path: Path, opts: InputOptions) -> Case:
    from .. import io

    path = Path(path)
    if not io.labels_path(path).exists():  # before the (costly) preprocessing
        raise PicksegError(path, f"no ground truth: {io.labels_path(path).name} is missing")
    motion = opts.load(path)
    return Case(path.stem, path, motion, read_truth(path, motion), content_digest(motion))


def load_examples(paths: list[Path], opts: InputOptions) -> list[Example]:
    """Labelled training examples (a bad one is fatal: training data must be trusted)."""
    out = []
    for p in paths:
        case = load_case(p, opts)
        out.append(Example(case.motion, case.truth))
    return out

"""Typed containers shared by every part of pickseg.

A :class:`Recording` is what a logger wrote (poses at their real time stamps), a
:class:`Motion` is its preprocessed velocity series on a uniform grid, and a
:class:`Segmentation` is the answer: contiguous, inclusive index ranges that cover the motion.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

LABELS: tuple[str, ...] = ("pull", "slide", "swing", "tilt", "twist")
"""The five primitive actions of the paper, in a fixed order (class indices): the built-in
vocabulary. A user's own primitives may carry any other names (see :func:`check_label`)."""

LABEL_INDEX = {name: i for i, name in enumerate(LABELS)}

NONE = "none"
"""The reserved label of a span that is none of the primitives (a pause, a grasp, a gap in a
labels file). It is never a primitive of a vocabulary, and any segmentation may carry it."""

MAX_LABEL_LEN = 64
_LABEL_RE = re.compile(r"[^\W_][\w.\-]*")


def check_label(name: object) -> str:
    """``name`` if it can be a label, else ValueError saying why.

    A label is 1 to 64 characters: letters (any script), digits, ``_``, ``-`` and ``.``, starting
    with a letter or digit, so it reads the same in JSON, the text form, a markdown table and a
    command line. ``none`` is reserved (see :data:`NONE`); other spellings of it are refused
    rather than silently becoming a primitive called "None".
    """
    if not isinstance(name, str):
        raise ValueError(f"label must be a string, got {name!r}")
    if not name:
        raise ValueError("label is empty")
    if len(name) > MAX_LABEL_LEN:
        raise ValueError(f"label {name[:20]!r}… is {len(name)} characters long (at most {MAX_LABEL_LEN})")
    if not _LABEL_RE.fullmatch(name):
        raise ValueError(f"label {name!r} may hold only letters, digits, '_', '-' and '.', "
                         "and must start with a letter or digit")
    if name != NONE and name.lower() == NONE:
        raise ValueError(f"label {name!r}: the label of no primitive is spelled {NONE!r}")
    return name


def vocabulary_of(labels: Iterable[str]) -> tuple[str, ...]:
    """The primitives named in ``labels`` as a vocabulary: sorted, without ``none``.

    Sorted so that the class indices do not depend on the order examples were read in; Table
    I's five sort into :data:`LABELS` order, so the built-in vocabulary keeps its indices.
    """
    return tuple(sorted({check_label(x) for x in labels} - {NONE}))

CHANNELS: tuple[str, ...] = ("p_1", "p_2", "p_3", "w_1", "w_2", "w_3")
"""Column names of the velocity table (docs/formats.md, Inputs)."""


@dataclass
class Recording:
    """End-effector poses at their logged time stamps (seconds from the first sample).

    ``q`` is a unit quaternion per row, scalar first, sign-continuous. ``repairs`` lists the
    harmless defects the loader fixed, so a caller can tell the user.
    """

    t: np.ndarray  # (N,)
    p: np.ndarray  # (N, 3)
    q: np.ndarray  # (N, 4) scalar first
    path: Path | None = None
    repairs: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.path.name if self.path is not None else "<memory>"

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class Motion:
    """Generalised velocity on a uniform grid: the series every segmenter reads.

    ``v`` is linear velocity (m/s) and ``w`` angular velocity (rad/s), both in {F}.
    ``p``/``q`` are the smoothed poses on the same grid when known (None for a velocity table).
    """

    t: np.ndarray  # (M,)
    v: np.ndarray  # (M, 3)
    w: np.ndarray  # (M, 3)
    rate_hz: float
    p: np.ndarray | None = None
    q: np.ndarray | None = None
    path: Path | None = None
    repairs: list[str] = field(default_factory=list)
    advice: list[str] = field(default_factory=list)  # what looks wrong with the input, and the fix

    @property
    def name(self) -> str:
        return self.path.name if self.path is not None else "<memory>"

    @property
    def velocity(self) -> np.ndarray:
        """The (M, 6) table ``p_1 p_2 p_3 w_1 w_2 w_3``."""
        return np.hstack([self.v, self.w])

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class Segment:
    """One primitive (or ``none``): inclusive sample indices at the processed rate.

    ``label`` is any name :func:`check_label` accepts: Table I's five or a user's own.
    """

    label: str
    start: int
    end: int
    confidence: float | None = None

    def __post_init__(self) -> None:
        check_label(self.label)
        if self.end < self.start:
            raise ValueError(f"segment {self.label} ends ({self.end}) before it starts ({self.start})")

    @property
    def length(self) -> int:
        return self.end - self.start + 1


@dataclass
class Segmentation:
    """A contiguous labelling of a whole motion (docs/formats.md, Output)."""

    segments: list[Segment]
    n_samples: int
    rate_hz: float
    method: str = ""
    recording: str = ""
    notes: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        check_contiguous(self.segments, self.n_samples)

    @property
    def labels(self) -> list[str]:
        return [s.label for s in self.segments]

    @property
    def boundaries_s(self) -> list[float]:
        """Times of the internal boundaries: the start of every segment but the first."""
        return [s.start / self.rate_hz for s in self.segments[1:]]

    def frame_labels(self, vocabulary: Sequence[str] = LABELS) -> np.ndarray:
        """Class index per sample: the label's position in ``vocabulary``, -1 for ``none``.

        ``none`` takes its position when the vocabulary lists it. A label the vocabulary does
        not hold is a ValueError (a class index must mean the same thing on both sides).
        """
        index = {name: i for i, name in enumerate(vocabulary)}
        index.setdefault(NONE, -1)
        missing = sorted({s.label for s in self.segments} - index.keys())
        if missing:
            raise ValueError(f"label(s) {', '.join(missing)} not in the vocabulary ({', '.join(vocabulary)})")
        out = np.empty(self.n_samples, dtype=np.int64)
        for s in self.segments:
            out[s.start : s.end + 1] = index[s.label]
        return out

    def to_text(self) -> str:
        """The paper's form: ``twist (Index 0–62), pull (Index 63–170)``."""
        return ", ".join(f"{s.label} (Index {s.start}\u2013{s.end})" for s in self.segments)

    def to_dict(self) -> dict:
        segs = []
        for s in self.segments:
            d = {
                "label": s.label,
                "start": s.start,
                "end": s.end,
                "start_s": round(s.start / self.rate_hz, 6),
                "end_s": round(s.end / self.rate_hz, 6),
            }
            if s.confidence is not None:
                d["confidence"] = round(float(s.confidence), 4)
            segs.append(d)
        out = {
            "recording": self.recording,
            "method": self.method,
            "rate_hz": self.rate_hz,
            "n_samples": self.n_samples,
            "segments": segs,
        }
        if self.notes:
            out["notes"] = list(self.notes)
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Segmentation":
        """Inverse of :meth:`to_dict` (raises KeyError/ValueError/TypeError on a bad object)."""
        segs = [Segment(s["label"], int(s["start"]), int(s["end"]), s.get("confidence")) for s in d["segments"]]
        return cls(segs, int(d["n_samples"]), float(d["rate_hz"]), d.get("method", ""),
                   d.get("recording", ""), list(d.get("notes", [])))

    @classmethod
    def from_labels(
        cls, labels: np.ndarray, rate_hz: float, method: str = "", recording: str = "",
        confidence: np.ndarray | None = None, vocabulary: Sequence[str] = LABELS,
    ) -> "Segmentation":
        """Run-length encode a per-sample class-index array (same label runs merge).

        Index ``i`` names ``vocabulary[i]``; -1 is ``none`` (the inverse of :meth:`frame_labels`).
        """
        labels = np.asarray(labels)
        names = tuple(vocabulary)
        change = np.flatnonzero(np.diff(labels)) + 1
        starts = np.r_[0, change]
        ends = np.r_[change - 1, len(labels) - 1]
        segs = []
        for a, b in zip(starts, ends):
            conf = None if confidence is None else float(np.mean(confidence[a : b + 1]))
            c = int(labels[a])
            segs.append(Segment(NONE if c == -1 else names[c], int(a), int(b), conf))
        return cls(segs, len(labels), rate_hz, method, recording)

    @classmethod
    def from_times(
        cls, spans: list[tuple[str, float, float]], n_samples: int, rate_hz: float,
        method: str = "truth", recording: str = "",
    ) -> "Segmentation":
        """Build from time-ordered (label, start_s, end_s) spans, e.g. a labels sidecar.

        A span covers the samples from ``round(start_s·rate)`` up to, not including,
        ``round(end_s·rate)``. A stretch no span covers (a gap between two spans, or before the
        first or after the last) becomes a ``none`` segment when it holds at least two samples;
        a one-sample gap is rounding, and belongs to the span before it (or, at the very start,
        the first one). Spans that start at or past the end are dropped, and a span that rounds
        to no sample keeps one, so the result always tiles the motion. Overlapping spans are the
        caller's to refuse (see :func:`pickseg.io.read_labels`); here a later start wins.
        """
        if not spans:
            raise ValueError("no segments")
        if n_samples <= 0:
            raise ValueError("a segmentation needs at least one sample")
        marks: list[tuple[str, int]] = []  # (label, first sample), in time order
        covered_to = 0  # first sample after the previous span (exclusive end)
        for label, s0, s1 in spans:
            a, e = int(round(s0 * rate_hz)), int(round(s1 * rate_hz))
            if a - covered_to >= 2:
                marks.append((NONE, covered_to))
            elif not marks:
                a = 0
            marks.append((label, a))
            covered_to = max(e, a)
        if n_samples - covered_to >= 2:
            marks.append((NONE, covered_to))
        # make starts strictly increasing (a zero-length span after rounding keeps one sample),
        # drop those at or past the end, and let the last run to the final sample
        fixed_starts: list[tuple[str, int]] = []
        for label, a in marks:
            a = max(a, fixed_starts[-1][1] + 1) if fixed_starts else 0
            if a > n_samples - 1:
                break
            if fixed_starts and label == NONE == fixed_starts[-1][0]:
                continue  # a gap next to a span labelled none: one none segment
            fixed_starts.append((label, a))
        fixed = []
        for i, (label, a) in enumerate(fixed_starts):
            b = fixed_starts[i + 1][1] - 1 if i + 1 < len(fixed_starts) else n_samples - 1
            fixed.append(Segment(label, a, b))
        return cls(fixed, n_samples, rate_hz, method, recording)


def check_contiguous(segments: list[Segment], n_samples: int) -> None:
    """Raise ValueError unless ``segments`` tile ``0 … n_samples-1`` exactly."""
    if n_samples <= 0:
        raise ValueError("a segmentation needs at least one sample")
    if not segments:
        raise ValueError("a segmentation needs at least one segment")
    if segments[0].start != 0:
        raise ValueError(f"first segment starts at {segments[0].start}, not 0")
    for a, b in zip(segments, segments[1:]):
        if b.start != a.end + 1:
            raise ValueError(f"segments {a.label} (…{a.end}) and {b.label} ({b.start}…) are not contiguous")
    if segments[-1].end != n_samples - 1:
        raise ValueError(f"last segment ends at {segments[-1].end}, not {n_samples - 1}")


@dataclass
class Example:
    """A labelled motion: the unit of training data (a train/ recording, a correction, …).

    Here rather than in ``segmenters`` because producers of training data (the feedback store,
    the loaders) sit below the methods that learn from it.
    """

    motion: Motion
    truth: Segmentation

"""Typed containers shared by every part of pickseg.

A :class:`Recording` is what a logger wrote (poses at their real time stamps), a
:class:`Motion` is its preprocessed velocity series on a uniform grid, and a
:class:`Segmentation` is the answer: contiguous, inclusive index ranges that cover the motion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

LABELS: tuple[str, ...] = ("pull", "slide", "swing", "tilt", "twist")
"""The five primitive actions of the paper, in a fixed order (class indices)."""

LABEL_INDEX = {name: i for i, name in enumerate(LABELS)}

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
    """One primitive: inclusive sample indices at the processed rate."""

    label: str
    start: int
    end: int
    confidence: float | None = None

    def __post_init__(self) -> None:
        if self.label not in LABEL_INDEX:
            raise ValueError(f"unknown label {self.label!r} (expected one of {', '.join(LABELS)})")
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

    def frame_labels(self) -> np.ndarray:
        """Class index per sample (see :data:`LABELS`)."""
        out = np.empty(self.n_samples, dtype=np.int64)
        for s in self.segments:
            out[s.start : s.end + 1] = LABEL_INDEX[s.label]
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
        confidence: np.ndarray | None = None,
    ) -> "Segmentation":
        """Run-length encode a per-sample class-index array (same label runs merge)."""
        labels = np.asarray(labels)
        change = np.flatnonzero(np.diff(labels)) + 1
        starts = np.r_[0, change]
        ends = np.r_[change - 1, len(labels) - 1]
        segs = []
        for a, b in zip(starts, ends):
            conf = None if confidence is None else float(np.mean(confidence[a : b + 1]))
            segs.append(Segment(LABELS[int(labels[a])], int(a), int(b), conf))
        return cls(segs, len(labels), rate_hz, method, recording)

    @classmethod
    def from_times(
        cls, spans: list[tuple[str, float, float]], n_samples: int, rate_hz: float,
        method: str = "truth", recording: str = "",
    ) -> "Segmentation":
        """Build from (label, start_s, end_s) spans, e.g. a labels sidecar (docs/formats.md, Labels and sidecars).

        Boundaries are rounded to the nearest sample; the first segment starts at 0 and the
        last ends at the final sample whatever the sidecar says, so the result always covers.
        """
        if not spans:
            raise ValueError("no segments")
        if n_samples <= 0:
            raise ValueError("a segmentation needs at least one sample")
        starts = [0]
        for _, s0, _ in spans[1:]:
            starts.append(int(round(s0 * rate_hz)))
        # segments that start at or past the end cannot hold a sample: drop them first
        kept = [(label, a) for (label, _, _), a in zip(spans, starts) if a <= n_samples - 1]
        # then make starts strictly increasing (a zero-length span after rounding keeps one
        # sample), dropping any pushed past the end, and let the last run to the final sample
        fixed_starts: list[tuple[str, int]] = []
        for label, a in kept:
            a = max(a, fixed_starts[-1][1] + 1) if fixed_starts else 0
            if a > n_samples - 1:
                break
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

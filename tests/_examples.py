"""Labelled single-primitive training sets for the LLM tests (each test file shapes its motions)."""

from __future__ import annotations

from pickseg.types import LABELS, Example, Segment, Segmentation


def single_primitive_examples(motion_of, rng, length_range: tuple[int, int], per_label: int = 5) -> list[Example]:
    """``per_label`` one-segment examples of every primitive, lengths drawn from ``length_range``."""
    out = []
    for label in LABELS:
        for _ in range(per_label):
            m = motion_of(label, int(rng.integers(*length_range)), rng)
            out.append(Example(m, Segmentation([Segment(label, 0, len(m) - 1)], len(m), m.rate_hz)))
    return out

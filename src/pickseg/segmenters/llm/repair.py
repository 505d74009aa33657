"""Turn a model's triples into a contiguous segmentation, repairing only what is unambiguous.

Indices past the end are clipped (a negative start to 0), unsorted segments sorted, gaps closed by extending the
earlier segment, overlaps resolved in favour of the earlier one, and empty or swallowed
segments dropped; each repair is reported in words. A label outside the vocabulary, or nothing
left at all, is not guessable: :class:`~.parse.ReplyError`, so the caller can ask again.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

from ...types import LABELS, Segment
from .parse import RawSegment, ReplyError


MAX_REPAIR_LINES = 12  # a reply of thousands of broken segments is summed up, not listed


def cap_lines(lines: list[str], limit: int = MAX_REPAIR_LINES) -> list[str]:
    """The first ``limit`` lines, then "… and N more" for the rest."""
    if len(lines) <= limit:
        return list(lines)
    return list(lines[:limit]) + [f"… and {len(lines) - limit} more"]


def _swap_fits(raw: list[RawSegment], i: int) -> bool:
    """A reversed range may be swapped when the swapped range lies between its written neighbours."""
    lo, hi = raw[i].end, raw[i].start
    before = raw[i - 1] if i > 0 else None
    after = raw[i + 1] if i + 1 < len(raw) else None
    return ((before is None or max(before.start, before.end) < lo)
            and (after is None or hi < min(after.start, after.end)))


def repair(raw: list[RawSegment], n_samples: int, vocabulary: Sequence[str] = LABELS, *,
           allow_drop: bool = True) -> tuple[list[Segment], list[str]]:
    """Contiguous segments covering ``0 … n_samples-1`` and the list of repairs made.

    Labels must be in ``vocabulary`` (compared lower-cased, answered in its own spelling).
    A negative start is clipped to 0 and a reversed range swapped only when the swap fits
    between its neighbours; a segment wholly before 0, or a reversed range that would overlap,
    is refused rather than guessed. ``allow_drop=False`` (a person's correction) also refuses
    what would otherwise be dropped (a segment past the end, or inside another): nothing a
    person typed disappears silently.
    """
    if n_samples <= 0:
        raise ReplyError("the series is empty")
    known = {v.lower(): v for v in vocabulary}
    bad = sorted({r.label for r in raw if r.label.lower() not in known})
    if bad:
        raise ReplyError(f"unknown label(s) {', '.join(map(repr, bad))} "
                         f"(expected one of {', '.join(vocabulary)})")
    raw = [replace(r, label=known[r.label.lower()]) for r in raw]
    if not raw:
        raise ReplyError("no segments")
    last = n_samples - 1
    repairs: list[str] = []
    spans: list[list] = []
    for i, r in enumerate(raw):
        a, b = r.start, r.end
        if b < a:
            if not _swap_fits(raw, i):
                raise ReplyError(f"{r.label} ({a}–{b}) ends before it starts, and its swapped range "
                                 "would overlap the segments around it")
            repairs.append(f"swapped reversed range of {r.label} ({a}–{b})")
            a, b = b, a
        if b < 0:
            raise ReplyError(f"{r.label} ({r.start}–{r.end}) lies wholly before index 0")
        if a > last:
            if not allow_drop:
                raise ReplyError(f"{r.label} ({a}–{b}) starts past the last index {last}")
            repairs.append(f"dropped {r.label} ({a}–{b}): starts past the last index {last}")
            continue
        if b > last or a < 0:
            repairs.append(f"clipped {r.label} ({a}–{b}) to {max(a, 0)}–{min(b, last)}")
            a, b = max(a, 0), min(b, last)
        spans.append([r.label, a, b])
    if not spans:
        raise ReplyError(f"every segment lies past the last index {last}")
    ordered = sorted(spans, key=lambda s: (s[1], s[2]))
    if ordered != spans:
        repairs.append("sorted the segments into chronological order")
    out: list[list] = []
    for label, a, b in ordered:
        if out:
            prev = out[-1]
            if b <= prev[2]:
                if not allow_drop:
                    raise ReplyError(f"{label} ({a}–{b}) lies inside {prev[0]} ({prev[1]}–{prev[2]})")
                repairs.append(f"dropped {label} ({a}–{b}): inside {prev[0]} ({prev[1]}–{prev[2]})")
                continue
            if a <= prev[2]:
                repairs.append(f"overlap of {prev[0]} and {label}: {label} now starts at {prev[2] + 1}")
                a = prev[2] + 1
            elif a > prev[2] + 1:
                repairs.append(f"closed the gap {prev[2] + 1}–{a - 1} by extending {prev[0]}")
                prev[2] = a - 1
        out.append([label, a, b])
    if out[0][1] > 0:
        repairs.append(f"extended {out[0][0]} to start at 0 (was {out[0][1]})")
        out[0][1] = 0
    if out[-1][2] < last:
        repairs.append(f"extended {out[-1][0]} to the last index {last} (was {out[-1][2]})")
        out[-1][2] = last
    return [Segment(label, a, b) for label, a, b in out], cap_lines(repairs)

"""Ground-truth sidecars ``NAME.labels.json``: read, validate, write.

Labels may be any names (:func:`pickseg.types.check_label`): Table I's five or a user's own.
Segments are in time order and do not overlap; a gap between them is none of the labels and
becomes a ``none`` segment of the ground truth (:meth:`Segmentation.from_times`). See
docs/formats.md, "Labels and sidecars".
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import PicksegError
from ..types import Segmentation, check_label
from .atomic import atomic_write_text
from ..jsonsafe import load_file

SUFFIX = ".labels.json"
OVERLAP_TOLERANCE_S = 1e-6
"""Segments may touch (one ends where the next starts) but not overlap beyond float noise."""


def labels_path(rec_path: str | Path) -> Path:
    """``dir/NAME.mat`` → ``dir/NAME.labels.json`` (a sidecar path is returned unchanged)."""
    rec_path = Path(rec_path)
    if rec_path.name.endswith(SUFFIX):
        return rec_path
    return rec_path.with_name(rec_path.stem + SUFFIX) if rec_path.suffix else rec_path.with_name(rec_path.name + SUFFIX)


def read_label_spans(path: str | Path, as_given: bool = False) -> list[tuple[str, float, float]] | None:
    """The validated (label, start_s, end_s) spans of a sidecar, or None when there is none.

    ``path`` may be the recording or its sidecar; ``as_given``: ``path`` is the labels file
    itself, whatever its name (``feedback add --labels FILE``), and must exist.
    """
    side = Path(path) if as_given else labels_path(path)
    if not as_given and not side.exists():
        return None
    doc = load_file(side, "labels file")
    if not isinstance(doc, dict) or not isinstance(doc.get("segments"), list):
        raise PicksegError(side, 'expected {"segments": [{"label", "start_s", "end_s"}, …]}')
    if not doc["segments"]:
        raise PicksegError(side, "segments is empty")
    spans = [_span(side, i, s) for i, s in enumerate(doc["segments"])]
    for i in range(1, len(spans)):
        if spans[i][1] < spans[i - 1][1]:
            raise PicksegError(side, f"segment {i} starts at {spans[i][1]} s, before segment {i - 1} "
                                     f"({spans[i - 1][1]} s): segments must be sorted by time")
        if spans[i][1] < spans[i - 1][2] - OVERLAP_TOLERANCE_S:
            raise PicksegError(side, f"segment {i} ({spans[i][0]}) starts at {spans[i][1]} s, before segment "
                                     f"{i - 1} ({spans[i - 1][0]}) ends at {spans[i - 1][2]} s: "
                                     "segments must not overlap")
    return spans


def read_labels(path: str | Path, n_samples: int, rate_hz: float, as_given: bool = False) -> Segmentation | None:
    """The sidecar of ``path`` as a Segmentation at ``rate_hz`` over ``n_samples``, or None.

    Gaps become ``none`` segments. A segment that ends past the recording is refused (the labels
    belong to a longer recording, or another one); the tolerance is one and a half sample
    periods after the last processed sample, since the true end lies up to one period after it.
    """
    spans = read_label_spans(path, as_given)
    if spans is None:
        return None
    side = Path(path) if as_given else labels_path(path)
    last_s = (n_samples - 1) / rate_hz
    for i, (label, _, end) in enumerate(spans):
        if end > last_s + 1.5 / rate_hz:
            raise PicksegError(side, f"segment {i} ({label}) ends at {end} s, past the end of the "
                                     f"recording ({last_s:.6g} s)")
    rec = Path(path)
    name = rec.name[: -len(SUFFIX)] if rec.name.endswith(SUFFIX) else rec.name
    try:
        return Segmentation.from_times(spans, n_samples, rate_hz, method="truth", recording=name)
    except ValueError as exc:
        raise PicksegError(side, str(exc)) from None


def labels_json(segmentation: Segmentation) -> str:
    """Sidecar text: each segment ends where the next starts; the last ends at the last sample."""
    rate, segs = segmentation.rate_hz, segmentation.segments
    out = []
    for i, s in enumerate(segs):
        end = segs[i + 1].start if i + 1 < len(segs) else segmentation.n_samples - 1
        out.append({"label": s.label, "start_s": round(s.start / rate, 6), "end_s": round(end / rate, 6)})
    return json.dumps({"segments": out}, indent=1) + "\n"


def write_labels(path: str | Path, segmentation: Segmentation) -> Path:
    """Write the sidecar of ``path`` (a recording or a ``.labels.json``) atomically."""
    return atomic_write_text(labels_path(path), labels_json(segmentation))


def _span(side: Path, i: int, seg: object) -> tuple[str, float, float]:
    if not isinstance(seg, dict):
        raise PicksegError(side, f"segment {i} is not an object with label, start_s, end_s")
    try:
        label = check_label(seg.get("label"))
    except ValueError as exc:
        raise PicksegError(side, f"segment {i}: {exc}") from None
    vals = []
    for key in ("start_s", "end_s"):
        v = seg.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise PicksegError(side, f"segment {i}: {key} must be a finite number, got {v!r}")
        vals.append(float(v))
    start, end = vals
    if start < 0:
        raise PicksegError(side, f"segment {i}: start_s {start} is negative")
    if end < start:
        raise PicksegError(side, f"segment {i}: end_s {end} is before start_s {start}")
    return label, start, end

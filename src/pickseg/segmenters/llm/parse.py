"""Read a model's answer: the JSON the schema asks for, or the paper's text form.

Both shapes arrive wrapped in prose, markdown or code fences, sometimes truncated; this module
only extracts ``(label, start, end)`` triples. Whether they form a valid segmentation is
:mod:`.repair`'s job.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Sequence

from ...jsonsafe import JSONLimitError, check_limits
from ...types import LABELS


class ReplyError(ValueError):
    """The reply holds no segmentation we can read or repair (the message says why)."""


@dataclass(frozen=True)
class RawSegment:
    """A segment as the model wrote it: label lower-cased but not yet checked."""

    label: str
    start: int
    end: int


def segmentation_schema(max_segments: int | None = None, n_samples: int | None = None,
                        labels: Sequence[str] = LABELS) -> dict:
    """The JSON schema of an answer: ``{"segments": [{"start", "end", "label"}]}``.

    ``max_segments`` and ``n_samples`` bound the list and the indices (``0 … n_samples-1``, as an
    integer enum): for a grammar-constrained backend, where they stop a small model from
    listing segments forever or writing indices the series does not have. OpenAI's strict mode
    rejects such bounds, so remote requests go without them. ``labels`` are those the answer
    may use (the prompt's vocabulary).
    """
    index: dict = {"type": "integer"}
    if n_samples:
        index = {"type": "integer", "enum": list(range(int(n_samples)))}
    items = {
        "type": "object",
        # the range before the label: a grammar-bound model writes keys in this order, and a
        # label chosen after its range can attend to the summary line that range came from
        "properties": {
            "start": index,
            "end": index,
            "label": {"type": "string", "enum": list(labels)},
        },
        "required": ["start", "end", "label"],
        "additionalProperties": False,
    }
    arr: dict = {"type": "array", "items": items}
    if max_segments:
        arr.update(minItems=1, maxItems=int(max_segments))
    return {"type": "object", "properties": {"segments": arr}, "required": ["segments"],
            "additionalProperties": False}


_FENCE = re.compile(r"```[a-zA-Z]*")
_NUM = r'\s*:\s*"?(-?\d+)"?'
_JSON_ITEM = re.compile(r'\{\s*"label"\s*:\s*"([^"]*)"\s*,\s*"start"' + _NUM + r'\s*,\s*"end"' + _NUM)
_JSON_ITEM_RANGE_FIRST = re.compile(  # the order our schema asks for
    r'\{\s*"start"' + _NUM + r'\s*,\s*"end"' + _NUM + r'\s*,\s*"label"\s*:\s*"([^"]*)"')
_DASH = r"(?:\u2013|\u2014|\u2012|\u2212|-|to)"
_RANGE = rf"[\s:]*(\(\s*)?(indices|index|idx)?\s*:?\s*(-?\d+)\s*{_DASH}\s*(-?\d+)"
_TEXT = re.compile(rf"\b([A-Za-z]+)\b{_RANGE}", re.IGNORECASE)
# a user's own labels (pickseg.types.check_label): digits, '_', '-' and inner '.' too
_TEXT_ANY = re.compile(rf"(?<![\w\-.])([^\W_][\w\-]*(?:\.[\w\-]+)*){_RANGE}", re.IGNORECASE)


def parse_reply(text: str, vocabulary: Sequence[str] = LABELS) -> list[RawSegment]:
    """Triples in the order written; JSON first, the paper's text form otherwise.

    ``vocabulary`` says which words name a segment in prose (labels are compared lower-cased).
    """
    if not text or not text.strip():
        raise ReplyError("the reply is empty")
    try:  # json and int() recurse / go quadratic on such input: refuse before parsing
        check_limits(text.encode("utf-8", "replace"))
    except JSONLimitError as exc:
        raise ReplyError(f"the reply {exc}") from None
    cleaned = _FENCE.sub(" ", text).replace("*", "").replace("`", "")
    found = _from_json(cleaned)
    if found is None:
        found = [RawSegment(lab.lower(), int(a), int(b)) for lab, a, b in _JSON_ITEM.findall(cleaned)]
        found = found or [RawSegment(lab.lower(), int(a), int(b))
                          for a, b, lab in _JSON_ITEM_RANGE_FIRST.findall(cleaned)]
    if not found:
        found = _from_text(cleaned, vocabulary)
    if not found:
        snippet = " ".join(text.split())[:120]
        raise ReplyError(f"no segments found in the reply {snippet!r}")
    return found


def _from_json(text: str) -> list[RawSegment] | None:
    decoder = json.JSONDecoder()
    for m in re.finditer(r"[\[{]", text):
        try:
            obj, _ = decoder.raw_decode(text, m.start())
        except json.JSONDecodeError:
            continue
        items = obj.get("segments") if isinstance(obj, dict) else obj
        if not isinstance(items, list) or not items:
            continue
        out = []
        for it in items:
            if not isinstance(it, dict) or not {"label", "start", "end"} <= set(it):
                break
            try:
                out.append(RawSegment(str(it["label"]).strip().lower(), int(it["start"]), int(it["end"])))
            except (TypeError, ValueError):
                break
        else:
            return out
    return None


def _from_text(text: str, vocabulary: Sequence[str] = LABELS) -> list[RawSegment]:
    known = {v.lower() for v in vocabulary}
    pattern = _TEXT if tuple(vocabulary) == LABELS else _TEXT_ANY
    out = []
    for m in pattern.finditer(text):
        word = m.group(1).lower()
        explicit = bool(m.group(2) or m.group(3))  # "(Index a–b)" names a segment, whatever the word
        if word in known or (explicit and word not in _PROSE):
            out.append(RawSegment(word, int(m.group(4)), int(m.group(5))))
    return out


# words that precede an index range in prose without naming a primitive
_PROSE = {"from", "samples", "sample", "rows", "row", "series", "range", "between", "is", "at", "and",
          "segment", "segments", "the", "in", "of", "for", "with", "frames", "frame", "index",
          "indices"}

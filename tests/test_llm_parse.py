"""The answer parser on every shape a model writes, and the repair of each defect."""

from __future__ import annotations

import json

import pytest

from pickseg.segmenters.llm.parse import RawSegment, ReplyError, parse_reply, segmentation_schema
from pickseg.segmenters.llm.repair import repair

THREE = [("twist", 0, 62), ("tilt", 63, 112), ("pull", 113, 170)]


def triples(text):
    return [(r.label, r.start, r.end) for r in parse_reply(text)]


@pytest.mark.parametrize("text", [
    "twist (Index 0–62), tilt (Index 63–112), pull (Index 113–170)",
    "twist (Index 0-62), tilt (Index 63-112), pull (Index 113-170)",
    "twist (index 0 to 62), tilt (indices 63 to 112), pull (Index 113 — 170)",
    "Sure! Looking at the series from 0 to 170:\n1. **Twist** (Index 0–62)\n2. Tilt: index 63–112\n"
    "3. `pull` (Index 113–170)\nLet me know if you need more.",
    "```\nTWIST (Index 0–62), TILT (Index 63–112), PULL (Index 113–170)\n```",
    json.dumps({"segments": [{"label": l, "start": a, "end": b} for l, a, b in THREE]}),
    "```json\n" + json.dumps({"segments": [{"label": l.capitalize(), "start": a, "end": b}
                                          for l, a, b in THREE]}, indent=2) + "\n```",
    "The answer is " + json.dumps([{"label": l, "start": str(a), "end": b} for l, a, b in THREE]) + ".",
])
def test_every_shape_parses_to_the_same_triples(text):
    assert triples(text) == THREE


def test_truncated_json_keeps_the_complete_items():
    text = '{"segments": [{"label": "twist", "start": 0, "end": 62}, {"label": "pull", "start": 63, "en'
    assert triples(text) == [("twist", 0, 62)]
    ranged_first = '{"segments": [{"start": 0, "end": 62, "label": "twist"}, {"start": 63, "end": 112, "lab'
    assert triples(ranged_first) == [("twist", 0, 62)]


def test_out_of_vocabulary_label_in_index_form_is_kept_for_validation():
    assert triples("push (Index 0–80), pull (Index 81–170)") == [("push", 0, 80), ("pull", 81, 170)]
    with pytest.raises(ReplyError, match="unknown label.*'push'"):
        repair(parse_reply("push (Index 0–80), pull (Index 81–170)"), 171)


@pytest.mark.parametrize("text", ["", "   ", "I am not sure what this motion is.", "{}"])
def test_nothing_to_read_is_an_error(text):
    with pytest.raises(ReplyError):
        parse_reply(text)


def fix(raw, n=171):
    segs, repairs = repair([RawSegment(*r) for r in raw], n)
    assert segs[0].start == 0 and segs[-1].end == n - 1
    assert all(b.start == a.end + 1 for a, b in zip(segs, segs[1:]))
    return [(s.label, s.start, s.end) for s in segs], repairs


def test_valid_answer_needs_no_repair():
    assert fix(THREE) == (THREE, [])


def test_indices_past_the_end_are_clipped_and_segments_past_it_dropped():
    out, rep = fix([("twist", 0, 62), ("pull", 63, 300), ("tilt", 301, 400)])
    assert out == [("twist", 0, 62), ("pull", 63, 170)]
    assert any("clipped pull" in r for r in rep) and any("dropped tilt" in r for r in rep)


def test_unsorted_segments_are_sorted():
    out, rep = fix([THREE[2], THREE[0], THREE[1]])
    assert out == THREE and rep == ["sorted the segments into chronological order"]


def test_gaps_extend_the_earlier_segment():
    out, rep = fix([("twist", 5, 50), ("tilt", 63, 112), ("pull", 113, 160)])
    assert out == [("twist", 0, 62), ("tilt", 63, 112), ("pull", 113, 170)]
    assert len(rep) == 3 and any("gap 51–62" in r for r in rep)


def test_overlaps_favour_the_earlier_and_swallowed_segments_drop():
    out, rep = fix([("twist", 0, 70), ("tilt", 63, 112), ("swing", 80, 90), ("pull", 113, 170)])
    assert out == [("twist", 0, 70), ("tilt", 71, 112), ("pull", 113, 170)]
    assert any("overlap" in r for r in rep) and any("dropped swing" in r for r in rep)


def test_two_identical_primitives_in_a_row_are_legal_and_kept():
    out, rep = fix([("pull", 0, 80), ("pull", 81, 170)])
    assert out == [("pull", 0, 80), ("pull", 81, 170)] and rep == []


def test_reversed_range_is_swapped():
    out, rep = fix([("twist", 62, 0), ("pull", 63, 170)])
    assert out == [("twist", 0, 62), ("pull", 63, 170)] and "swapped" in rep[0]


def test_empty_or_all_past_the_end_is_an_error():
    with pytest.raises(ReplyError):
        repair([], 171)
    with pytest.raises(ReplyError, match="past the last index"):
        repair([RawSegment("pull", 500, 600)], 171)


def test_schema_names_the_five_labels_and_bounds_only_on_request():
    s = segmentation_schema()
    item = s["properties"]["segments"]["items"]
    assert item["properties"]["label"]["enum"] == ["pull", "slide", "swing", "tilt", "twist"]
    assert "maxItems" not in s["properties"]["segments"]
    assert segmentation_schema(16)["properties"]["segments"]["maxItems"] == 16

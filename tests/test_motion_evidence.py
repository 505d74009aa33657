"""Motion structure (strokes, speed minima, pauses, turns) and the segment model of a user's
own vocabulary, on small synthetic motions whose answer is known by construction."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pickseg.metrics.changepoints import change_points, match_counts, nearest_distances, prf
from pickseg.segmenters.motion import combined_speed, direction_turn, motion_evidence, pauses, strokes
from pickseg.segmenters.segment_model import NONE, SegmentModel, Span
from pickseg.types import Motion

RATE = 20.0


def bell(n: int) -> np.ndarray:
    """Minimum-jerk speed profile over n frames (zero at both ends)."""
    tau = np.linspace(0, 1, n)
    return 30 * tau**2 * (1 - tau) ** 2


def make_motion(parts, rng=None, noise=0.0) -> tuple[Motion, list[Span]]:
    """Concatenate (label, direction or None for rest, seconds, metres) parts into a Motion."""
    vs, spans, k = [], [], 0
    for label, direction, secs, size in parts:
        n = int(round(secs * RATE))
        if direction is None:
            v = np.zeros((n, 3))
        else:
            d = np.asarray(direction, float) / np.linalg.norm(direction)
            v = np.outer(bell(n) * size / secs, d)
        vs.append(v)
        spans.append(Span(label, k, k + n - 1))
        k += n
    v = np.vstack(vs)
    if noise:
        v = v + (rng or np.random.default_rng(0)).normal(0, noise, v.shape)
    w = 0.05 * np.roll(v, 1, axis=1) / 0.1  # a little rotation with every stroke, as a hand does
    t = np.arange(len(v)) / RATE
    return Motion(t=t, v=v, w=w, rate_hz=RATE), spans


def test_minima_between_two_strokes_and_none_inside_one():
    m, spans = make_motion([("a", [1, 0, 0], 1.0, 0.3), ("b", [0, 1, 0], 1.2, 0.3)])
    ev = motion_evidence(m)
    mins = np.flatnonzero(ev.minima)
    assert len(mins) == 1 and abs(mins[0] - spans[1].start) <= 1  # the valley between the strokes
    assert len(strokes(ev)) == 2
    one, _ = make_motion([("a", [1, 0, 0], 2.0, 0.5)])
    assert not motion_evidence(one).minima.any()  # a single bell has no inner minimum


def test_pauses_are_runs_below_the_level():
    s = np.array([1, 1, 0.01, 0.01, 0.01, 1, 0.02, 1, 0.0, 0.0])
    assert pauses(s, 0.05) == [(2, 4), (8, 9)]  # a one-frame dip is not a pause
    assert pauses(s, 0.05, min_frames=1) == [(2, 4), (6, 6), (8, 9)]


def test_direction_turn_is_zero_on_a_line_and_two_at_a_reversal():
    m, spans = make_motion([("a", [1, 0, 0], 1.0, 0.3), ("b", [-1, 0, 0], 1.0, 0.3)])
    turn = direction_turn(m)
    assert turn[spans[1].start] > 1.8
    assert turn[5] < 0.05
    speed = combined_speed(m)
    assert speed.max() == pytest.approx(1.0, abs=0.1) and speed[spans[1].start] < 0.05


def test_change_point_scoring_counts_both_edges_of_a_gap():
    truth = change_points([0.0, 1.0, 1.6, 3.0])  # a, gap (none) from 1.0 to 1.6, b, c
    assert truth.tolist() == [1.0, 1.6, 3.0]
    assert match_counts(truth, [1.3], 0.5) == (1, 0, 2)  # one cut in the gap matches one edge only
    assert match_counts(truth, [1.1, 1.5, 2.9, 4.0], 0.25) == (3, 1, 0)
    assert prf(3, 1, 0)["f1"] == pytest.approx(6 / 7)
    assert nearest_distances(truth, [1.1]).tolist() == pytest.approx([0.1, 0.5, 1.9])


def task(rng, tempo=1.0, pause=True):
    """A fixed-order task of three units with a rest (a gap, none) between the first two."""
    j = lambda: rng.uniform(0.9, 1.1)  # noqa: E731
    parts = [("reach", [1, 0, 0.3], 1.2 * tempo * j(), 0.4 * j())]
    if pause:
        parts.append((NONE, None, 0.6 * tempo * j(), 0))
    parts += [("lift", [0, 0, 1], 1.0 * tempo * j(), 0.3 * j()),
              ("back", [-1, 0, -0.5], 1.4 * tempo * j(), 0.5 * j())]
    return make_motion(parts, rng, noise=0.003)


def test_segment_model_learns_labels_order_and_none():
    rng = np.random.default_rng(1)
    model = SegmentModel().fit([task(rng) for _ in range(6)])
    assert set(model.labels_) == {"reach", "lift", "back", NONE} and NONE in model.pause_labels_
    motion, truth = task(rng, tempo=1.15)
    pred = model.decode(motion)
    assert [lab for lab, _, _ in pred] == ["reach", NONE, "lift", "back"]
    for (_, a, _), s in zip(pred, truth):
        assert abs(a - s.start) <= 0.25 * RATE
    # contiguous cover of every frame
    assert pred[0][1] == 0 and pred[-1][2] == len(motion) - 1
    assert all(b + 1 == a for (_, _, b), (_, a, _) in zip(pred, pred[1:]))


def test_segment_model_does_not_invent_a_gap_where_none_is():
    rng = np.random.default_rng(2)
    model = SegmentModel().fit([task(rng) for _ in range(5)] + [task(rng, pause=False) for _ in range(3)])
    motion, _ = task(rng, pause=False)
    assert [lab for lab, _, _ in model.decode(motion)] == ["reach", "lift", "back"]


def test_one_stroke_stays_one_segment():
    """Two labels seen only as single strokes: one long stroke whose direction drifts slowly
    is one segment, not two."""
    rng = np.random.default_rng(3)
    recs = [make_motion([("push", [1, 0, 0], 1.0, 0.3)], rng, 0.002) for _ in range(4)]
    recs += [make_motion([("push", [1, 0, 0], 1.0, 0.3), ("push", [1, 0.3, 0], 1.0, 0.3)], rng, 0.002)
             for _ in range(4)]
    model = SegmentModel().fit(recs)
    motion, _ = make_motion([("push", [1, 0.15, 0], 1.6, 0.5)], rng, 0.002)
    assert len(model.decode(motion)) == 1
    two, spans = make_motion([("push", [1, 0, 0], 1.0, 0.3), ("push", [1, 0.3, 0], 1.0, 0.3)], rng, 0.002)
    pred = model.decode(two)
    assert len(pred) == 2 and abs(pred[1][1] - spans[1].start) <= 2


def test_model_round_trips_through_a_dict():
    rng = np.random.default_rng(4)
    model = SegmentModel().fit([task(rng) for _ in range(4)])
    again = SegmentModel.from_dict(json.loads(json.dumps(model.to_dict())))
    motion, _ = task(rng)
    assert again.decode(motion) == model.decode(motion)


def test_single_primitive_examples_still_segment_a_sequence():
    """Examples that each hold one primitive teach no order: a sequence of them is still cut."""
    rng = np.random.default_rng(5)
    recs = [make_motion([(lab, d, 1.0 * rng.uniform(0.9, 1.1), 0.3)], rng, 0.002)
            for lab, d in (("reach", [1, 0, 0]), ("lift", [0, 0, 1])) for _ in range(4)]
    model = SegmentModel().fit(recs)
    motion, spans = make_motion([("reach", [1, 0, 0], 1.0, 0.3), ("lift", [0, 0, 1], 1.0, 0.3),
                                 ("reach", [1, 0, 0], 1.0, 0.3)], rng, 0.002)
    pred = model.decode(motion)
    assert [lab for lab, _, _ in pred] == ["reach", "lift", "reach"]


def test_decoder_changes_class_where_the_change_is_cheap():
    from pickseg.segmenters.decode import decode_free

    ll = np.zeros((40, 2))
    ll[:18, 0] = ll[22:, 1] = 1.0  # the evidence is ambiguous on frames 18-21
    pen = np.full(40, 50.0)
    pen[21] = 1.0
    out = decode_free(ll, 3, pen)
    assert out[20] == 0 and out[21] == 1  # the change happens exactly where it is cheap


def drifting_stroke() -> Motion:
    """One bell of speed whose direction turns by 72° from x (pull) towards y (slide)."""
    n = 60
    tau = np.linspace(0, 1, n)
    speed = 6 * tau**2 * (1 - tau) ** 2
    ang = np.linspace(0, 0.4 * np.pi, n)
    v = np.vstack([np.zeros((10, 3)), np.stack([speed * np.cos(ang), speed * np.sin(ang), 0 * speed], 1),
                   np.zeros((10, 3))])
    return Motion(t=np.arange(len(v)) / RATE, v=v, w=np.full_like(v, 1e-4), rate_hz=RATE)


@pytest.mark.parametrize("method", ["examples"])
def test_one_drifting_stroke_is_one_table_i_primitive(method):
    from pickseg.segmenters import get_segmenter

    m = drifting_stroke()
    assert len(get_segmenter(method).fit().predict(m).segments) == 1
    assert len(get_segmenter("rules", stroke_weight=10.0).fit().predict(m).segments) == 1
    # without the stroke evidence its axis shares' drift is read as a second primitive
    assert len(get_segmenter(method, stroke_weight=0.0).fit().predict(m).segments) == 2


def test_per_frame_penalties_give_the_same_answer_on_both_decoder_paths():
    from pickseg.segmenters.decode import _decode_free_ring, _decode_free_shift

    rng = np.random.default_rng(0)
    ll = rng.normal(size=(120, 4))
    pen = rng.uniform(0.5, 20, 120)
    assert np.array_equal(_decode_free_ring(ll, 6, pen, np.zeros(4)), _decode_free_shift(ll, 6, pen, np.zeros(4)))


def test_a_lab_turned_about_the_vertical_is_read_in_the_learned_frame():
    from pickseg.segmenters.segment_model import _yawed

    rng = np.random.default_rng(6)
    model = SegmentModel().fit([task(rng) for _ in range(6)])
    motion, _ = task(rng)
    turned = _yawed(motion, 90.0, np.array([0.0, 0.0, 1.0]))
    assert [lab for lab, _, _ in model.decode(turned)] == ["reach", NONE, "lift", "back"]
    assert model.frame_yaw_ == -90.0  # turned back by the search
    model.decode(motion)
    assert model.frame_yaw_ == 0.0


def test_untaught_none_is_what_no_label_explains():
    """Single-primitive examples with no gap: a movement like none of them becomes none."""
    rng = np.random.default_rng(7)
    recs = [make_motion([(lab, d, rng.uniform(0.9, 1.1), 0.3)], rng, 0.002)
            for lab, d in (("reach", [1, 0, 0]), ("lift", [0, 0, 1])) for _ in range(5)]
    model = SegmentModel().fit(recs)
    assert NONE in model.labels_
    motion, _ = make_motion([("reach", [1, 0, 0], 1.0, 0.3), ("x", [0, 1, 0], 1.0, 0.3),
                             ("lift", [0, 0, 1], 1.0, 0.3)], rng, 0.002)
    assert [lab for lab, _, _ in model.decode(motion)] == ["reach", NONE, "lift"]
    again, _ = make_motion([("reach", [1, 0, 0], 1.0, 0.3), ("lift", [0, 0, 1], 1.0, 0.3)], rng, 0.002)
    assert [lab for lab, _, _ in model.decode(again)] == ["reach", "lift"]
    strict = SegmentModel(none_threshold=None).fit(recs)
    assert NONE not in strict.labels_


def test_a_rest_takes_the_taught_pause_label_and_none_is_kept_for_the_rest():
    """Examples whose rests are sometimes labelled idle and sometimes left as gaps: a rest is
    answered idle (a taught label covers it); with name_pauses=None the more frequent none."""
    rng = np.random.default_rng(8)
    recs = []
    for i in range(8):
        motion, spans = task(rng)
        if i % 3 == 0:
            spans = [Span("idle" if s.label == NONE else s.label, s.start, s.end) for s in spans]
        recs.append((motion, spans))
    motion, _ = task(rng)
    named = [lab for lab, _, _ in SegmentModel().fit(recs).decode(motion)]
    assert named == ["reach", "idle", "lift", "back"]
    kept = [lab for lab, _, _ in SegmentModel(name_pauses=None).fit(recs).decode(motion)]
    assert kept == ["reach", NONE, "lift", "back"]


def test_a_mirrored_task_is_read_mirrored_and_a_familiar_one_is_not_searched():
    from pickseg.segmenters.segment_model import _yawed

    rng = np.random.default_rng(9)
    model = SegmentModel().fit([task(rng) for _ in range(6)])
    motion, _ = task(rng)
    other_hand = _yawed(motion, 0.0, np.array([0.0, 0.0, 1.0]), mirrored=True)
    assert [lab for lab, _, _ in model.decode(other_hand)] == ["reach", NONE, "lift", "back"]
    assert model.frame_mirrored_
    model.decode(motion)
    assert not model.frame_mirrored_ and model.frame_yaw_ == 0.0
    assert model.score_ >= model.frame_search_below * model.typical_score_per_s_ * len(motion) / RATE

"""The per-frame methods (rules, examples, guided) and their decoders."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pickseg.errors import PicksegError
from pickseg.preprocess import preprocess
from pickseg.segmenters import get_segmenter
from pickseg.segmenters.decode import decode_free, decode_sequence, runs
from pickseg.segmenters.examples import ExamplesSegmenter
from pickseg.segmenters.instructions import parse_instruction
from pickseg.synth import generate
from pickseg.synth.tiers import TIERS
from pickseg.types import LABELS, Motion, Segmentation


@pytest.fixture(scope="module")
def examples_seg():
    return get_segmenter("examples").fit()


def _motion(labels, seed, tier="realistic"):
    rec, spans = generate(labels, seed, tier=tier)
    m = preprocess(rec)
    return m, Segmentation.from_times(spans, len(m), m.rate_hz)


# ----------------------------------------------------------------- decoders
def test_decode_free_respects_min_len_and_follows_evidence():
    ll = np.zeros((30, 3))
    ll[:12, 0] = 1.0
    ll[12:14, 1] = 5.0  # a 2-frame blip: too short for min_len 4
    ll[14:, 2] = 1.0
    out = decode_free(ll, min_len=4, switch_penalty=0.5)
    segs = runs(out)
    assert all(b - a + 1 >= 4 for _, a, b in segs)
    assert segs[0][0] == 0 and segs[-1][0] == 2


def test_decode_sequence_places_boundary_at_evidence_change():
    ll = np.full((40, 2), -1.0)
    ll[:25, 0] = 0.0
    ll[25:, 1] = 0.0
    pos, total = decode_sequence(ll, [0, 1], min_len=3)
    assert pos[24] == 0 and pos[25] == 1
    assert total == pytest.approx(0.0)


def test_decode_sequence_keeps_identical_neighbours_apart():
    ll = np.zeros((20, 2))
    pos, _ = decode_sequence(ll, [0, 0, 1], min_len=2)
    assert sorted(set(pos.tolist())) == [0, 1, 2]


# ----------------------------------------------------------------- rules and examples on Table I physics
_CLEAN = [["twist", "pull"], ["tilt", "slide"], ["swing", "tilt", "pull"], ["twist", "tilt", "swing", "pull"]]


@pytest.mark.parametrize("method,need", [("rules", 0.8), ("examples", 1.0)])
def test_clean_sequences_are_recognised(method, need, examples_seg):
    seg = examples_seg if method == "examples" else get_segmenter("rules")
    exact, errors = 0, []
    for labels in _CLEAN:
        for seed in range(3):
            m, truth = _motion(labels, seed, tier="clean")
            pred = seg.predict(m)
            if pred.labels == labels:
                exact += 1
                errors += list(np.abs(np.array(pred.boundaries_s) - np.array(truth.boundaries_s)))
    assert exact >= need * len(_CLEAN) * 3
    assert np.median(errors) <= 0.12


def test_back_and_forth_twist_is_one_segment(examples_seg):
    from dataclasses import replace

    tier = replace(TIERS["realistic"], p_back_and_forth=1.0, reversals=(2, 3), misalign_deg=(0.0, 0.0))
    hits = 0
    for seed in range(6):
        m, _ = _motion(["twist", "pull"], seed, tier=tier)
        hits += examples_seg.predict(m).labels == ["twist", "pull"]
    assert hits >= 5


def test_two_identical_primitives_in_a_row(examples_seg):
    hits = 0
    for seed in range(6):
        m, truth = _motion(["swing", "swing", "slide"], seed, tier="clean")
        pred = examples_seg.predict(m)
        hits += pred.labels == ["swing", "swing", "slide"]
    assert hits >= 5


@pytest.mark.parametrize("deg", [10.0, 15.0])
def test_misaligned_frame(deg, examples_seg):
    from dataclasses import replace

    tier = replace(TIERS["clean"], misalign_deg=(deg, deg))
    ok = 0
    for seed in range(5):
        m, truth = _motion(["tilt", "twist", "pull"], seed, tier=tier)
        ok += examples_seg.predict(m).labels == truth.labels
    assert ok >= 4


def test_confidence_is_reported_per_segment(examples_seg):
    m, _ = _motion(["twist", "pull"], 1)
    pred = examples_seg.predict(m)
    assert all(s.confidence is not None and 0.0 <= s.confidence <= 1.0 for s in pred.segments)
    assert "confidence" in pred.to_dict()["segments"][0]


def test_examples_model_round_trip(tmp_path, examples_seg):
    path = tmp_path / "model.json"
    examples_seg.save(path)
    doc = json.loads(path.read_text())
    assert doc["format"].startswith("pickseg-examples-model")
    loaded = ExamplesSegmenter.load(path)
    m, _ = _motion(["tilt", "pull"], 3)
    assert loaded.predict(m).to_dict() == examples_seg.predict(m).to_dict()


def test_examples_model_refuses_foreign_files(tmp_path):
    bad = tmp_path / "model.json"
    bad.write_text('{"format": "something else"}')
    with pytest.raises(PicksegError, match="not a pickseg model"):
        ExamplesSegmenter.load(bad)
    bad.write_bytes(b"\x80\x04pickle")
    with pytest.raises(PicksegError):
        ExamplesSegmenter.load(bad)


def test_examples_learn_from_few_examples():
    """One demonstration per primitive already separates the five."""
    from pickseg.segmenters.default_examples import default_examples

    few = default_examples(per_primitive=1)
    seg = ExamplesSegmenter().fit(few)
    m, truth = _motion(["twist", "tilt", "pull"], 4, tier="clean")
    assert seg.predict(m).labels == truth.labels


def test_same_seed_same_model():
    a = ExamplesSegmenter(seed=3).fit()
    b = ExamplesSegmenter(seed=3).fit()
    np.testing.assert_array_equal(a.means_, b.means_)


# ----------------------------------------------------------------- guided
def test_guided_twist_then_pull():
    g = get_segmenter("guided", instruction="To detach the fruit, you firstly have to twist it and then pull it.").fit()
    for seed in range(3):
        m, truth = _motion(["twist", "pull"], seed)
        pred = g.predict(m)
        assert pred.labels == ["twist", "pull"]
        assert abs(pred.boundaries_s[0] - truth.boundaries_s[0]) <= 0.1 + 1e-9
        assert not pred.notes


def test_guided_warns_on_wrong_sentence():
    g = get_segmenter("guided", instruction="twist it and then pull it").fit()
    m, _ = _motion(["tilt", "slide"], 2)
    pred = g.predict(m)
    assert pred.labels == ["twist", "pull"]  # the instruction is followed …
    assert any("contradict" in n for n in pred.notes)  # … and doubted
    assert g.contradiction_ is not None and g.contradiction_.labels == ["tilt", "slide"]


def test_guided_needs_an_instruction():
    with pytest.raises(PicksegError, match="instruction"):
        get_segmenter("guided").fit()


@pytest.mark.parametrize("text,expected", [
    ("twist it and then pull it", ["twist", "pull"]),
    ("Rotate the fruit, bend it, then yank it off", ["twist", "tilt", "pull"]),
    ("pull it after twisting it", ["twist", "pull"]),
    ("Before pulling, twist it.", ["twist", "pull"]),
    ("sway it twice and slide it off", ["swing", "swing", "slide"]),
    ("tip it. Then tug.", ["tilt", "pull"]),
])
def test_instruction_parser(text, expected):
    assert parse_instruction(text) == expected


def test_instruction_without_primitive_is_refused():
    with pytest.raises(PicksegError, match="names no primitive"):
        parse_instruction("be gentle with it")


# ----------------------------------------------------------------- properties: any valid input
_velocity = st.integers(min_value=1, max_value=120).flatmap(
    lambda n: st.tuples(
        st.just(n),
        st.lists(st.floats(-2.0, 2.0, allow_nan=False, width=32), min_size=6 * n, max_size=6 * n),
    )
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=_velocity, method=st.sampled_from(["rules", "examples", "guided"]))
def test_any_motion_gets_a_contiguous_covering_segmentation(data, method, examples_seg):
    n, flat = data
    arr = np.asarray(flat, float).reshape(n, 6)
    m = Motion(t=np.arange(n) / 20.0, v=arr[:, :3], w=arr[:, 3:], rate_hz=20.0)
    if method == "examples":
        seg = examples_seg
    elif method == "guided":
        seg = get_segmenter("guided", sequence=["twist", "pull"], base=examples_seg).fit()
        if n < 2:
            with pytest.raises(PicksegError):
                seg.predict(m)
            return
    else:
        seg = get_segmenter("rules")
    out = seg.predict(m)
    assert out.segments[0].start == 0 and out.segments[-1].end == n - 1
    for a, b in zip(out.segments, out.segments[1:]):
        assert b.start == a.end + 1
    assert all(s.label in LABELS for s in out.segments)

"""Any vocabulary: a user's own label names travel from the labels file to every output."""

from __future__ import annotations

import numpy as np
import pytest

from pickseg.errors import PicksegError
from pickseg.io import read_labels
from pickseg.types import LABELS, NONE, Segment, Segmentation, check_label, vocabulary_of


@pytest.mark.parametrize("name", ["approach_forward", "move-obj.2", "Greifen", "zupfen_ä", "x", "a" * 64, NONE])
def test_any_sane_name_is_a_label(name):
    assert check_label(name) == name
    assert Segment(name, 0, 3).label == name


@pytest.mark.parametrize("name, why", [
    ("", "empty"), ("a" * 65, "at most 64"), ("grab it", "only letters"), ("_x", "start with"),
    ("a|b", "only letters"), ("x\n", "only letters"), ("None", "spelled 'none'"), (7, "must be a string"),
])
def test_empty_absurd_and_misspelt_none_labels_are_refused(name, why):
    with pytest.raises(ValueError, match=why):
        Segment(name, 0, 3)


def test_vocabulary_is_sorted_without_none_and_table_one_keeps_its_order():
    assert vocabulary_of(["twist", "pull", NONE, "tilt", "slide", "swing", "pull"]) == LABELS
    assert vocabulary_of(["move_obj", "approach", NONE]) == ("approach", "move_obj")


def test_frame_labels_index_the_given_vocabulary_and_none_is_minus_one():
    seg = Segmentation([Segment("b", 0, 1), Segment(NONE, 2, 2), Segment("a", 3, 4)], 5, 20.0)
    assert seg.frame_labels(("a", "b")).tolist() == [1, 1, -1, 0, 0]
    assert seg.frame_labels(("a", "b", NONE)).tolist() == [1, 1, 2, 0, 0]
    with pytest.raises(ValueError, match="not in the vocabulary"):
        seg.frame_labels()  # Table I's five do not hold a or b
    back = Segmentation.from_labels(seg.frame_labels(("a", "b")), 20.0, vocabulary=("a", "b"))
    assert back.segments == [Segment(s.label, s.start, s.end) for s in seg.segments]


def test_gaps_between_spans_become_none_and_a_one_sample_gap_is_rounding():
    spans = [("approach", 0.0, 1.0), ("move", 1.5, 2.0), ("rest", 2.05, 3.0)]
    seg = Segmentation.from_times(spans, n_samples=81, rate_hz=20.0)  # 0 … 4.0 s
    assert [(s.label, s.start, s.end) for s in seg.segments] == [
        ("approach", 0, 19), (NONE, 20, 29), ("move", 30, 40), ("rest", 41, 59), (NONE, 60, 80)]
    # a gap before the first span, too; an explicit none next to a gap stays one none segment
    seg = Segmentation.from_times([("a", 0.5, 1.0), (NONE, 1.0, 1.5), ("b", 2.0, 4.0)], 81, 20.0)
    assert [(s.label, s.start, s.end) for s in seg.segments] == [
        (NONE, 0, 9), ("a", 10, 19), (NONE, 20, 39), ("b", 40, 80)]
    # contiguous spans (the paper's sidecars) are unchanged: no none anywhere
    seg = Segmentation.from_times([("twist", 0.0, 3.1), ("pull", 3.1, 8.5)], 171, 20.0)
    assert [(s.label, s.start, s.end) for s in seg.segments] == [("twist", 0, 61), ("pull", 62, 170)]


def _sidecar(tmp_path, segments):
    import json

    (tmp_path / "r.labels.json").write_text(json.dumps({"segments": segments}))
    return tmp_path / "r.csv"


def test_a_sidecar_with_foreign_labels_and_gaps_reads_with_none_in_the_gaps(tmp_path):
    rec = _sidecar(tmp_path, [{"label": "approach_forward", "start_s": 0.0, "end_s": 1.7833},
                              {"label": "move_obj_table", "start_s": 2.1667, "end_s": 3.7},
                              {"label": "idle", "start_s": 3.7, "end_s": 5.0}])
    seg = read_labels(rec, 101, 20.0)
    assert seg.labels == ["approach_forward", NONE, "move_obj_table", "idle"]
    assert seg.segments[-1].end == 100


def test_a_sidecar_may_end_within_one_sample_period_of_the_end_but_not_beyond(tmp_path):
    rec = _sidecar(tmp_path, [{"label": "a", "start_s": 0.0, "end_s": 5.07}])
    assert read_labels(rec, 101, 20.0).labels == ["a"]  # the last sample is at 5.0 s
    rec = _sidecar(tmp_path, [{"label": "a", "start_s": 0.0, "end_s": 2.0}, {"label": "b", "start_s": 2.0, "end_s": 5.2}])
    with pytest.raises(PicksegError, match=r"segment 1 \(b\) ends at 5.2 s, past the end of the recording \(5 s\)"):
        read_labels(rec, 101, 20.0)


def test_overlapping_segments_are_refused_touching_ones_are_not(tmp_path):
    rec = _sidecar(tmp_path, [{"label": "a", "start_s": 0.0, "end_s": 2.0}, {"label": "b", "start_s": 2.0, "end_s": 4.0}])
    assert read_labels(rec, 101, 20.0).labels == ["a", "b", NONE]
    rec = _sidecar(tmp_path, [{"label": "a", "start_s": 0.0, "end_s": 2.5}, {"label": "b", "start_s": 2.0, "end_s": 4.0}])
    with pytest.raises(PicksegError, match="must not overlap"):
        read_labels(rec, 101, 20.0)


def test_frame_labels_of_a_contiguous_table_one_truth_are_unchanged():
    seg = Segmentation.from_times([("twist", 0.0, 1.0), ("pull", 1.0, 2.0)], 41, 20.0)
    assert np.array_equal(seg.frame_labels(), np.r_[np.full(20, 4), np.full(21, 0)])


# ------------------------------------------------------------------ learning a user's own names
RENAME = {"pull": "reach_out", "slide": "shift_left", "swing": "wave", "tilt": "nod", "twist": "screw_in"}


def _renamed(examples):
    from pickseg.segmenters.base import Example

    return [Example(ex.motion, Segmentation([Segment(RENAME[s.label], s.start, s.end) for s in ex.truth.segments],
                                            ex.truth.n_samples, ex.truth.rate_hz)) for ex in examples]


@pytest.fixture(scope="module")
def foreign_model():
    from pickseg.segmenters import get_segmenter
    from pickseg.segmenters.default_examples import default_examples

    return get_segmenter("examples").fit(_renamed(default_examples()))


def test_examples_learn_foreign_names_and_answer_in_them(foreign_model):
    from pickseg.preprocess import preprocess
    from pickseg.synth import generate

    assert foreign_model.vocabulary_ == tuple(sorted(RENAME.values()))
    rec, spans = generate(["twist", "pull"], 3, tier="realistic")
    out = foreign_model.predict(preprocess(rec))
    assert set(out.labels) <= set(RENAME.values()) | {NONE}
    assert [x for x in out.labels if x != NONE][:1] == ["screw_in"] and "reach_out" in out.labels


def test_a_model_with_foreign_labels_round_trips(foreign_model, tmp_path):
    import json

    from pickseg.preprocess import preprocess
    from pickseg.segmenters.examples import ExamplesSegmenter
    from pickseg.synth import generate

    foreign_model.save(tmp_path / "m.json")
    assert json.loads((tmp_path / "m.json").read_text())["labels"] == sorted(RENAME.values())
    again = ExamplesSegmenter.load(tmp_path / "m.json")
    assert again.vocabulary_ == foreign_model.vocabulary_
    motion = preprocess(generate(["tilt", "slide"], 5, tier="realistic")[0])
    assert again.predict(motion).to_dict() == foreign_model.predict(motion).to_dict()


@pytest.mark.parametrize("labels, why", [(["b", "a"], "distinct, sorted"), (["a", "a"], "distinct, sorted"),
                                         (["a", "none"], "distinct, sorted"), (["a b"], "only letters"),
                                         ([], "no labels"), (["a"], "wrong shape for its 1 primitives")])
def test_a_model_with_bad_labels_is_refused(foreign_model, tmp_path, labels, why):
    import json

    from pickseg.segmenters.examples import ExamplesSegmenter

    foreign_model.save(tmp_path / "m.json")
    doc = json.loads((tmp_path / "m.json").read_text())
    doc["labels"] = labels
    (tmp_path / "m.json").write_text(json.dumps(doc))
    with pytest.raises(PicksegError, match=why):
        ExamplesSegmenter.load(tmp_path / "m.json")


def test_guided_aligns_to_the_users_own_names_in_the_sentence(foreign_model):
    from pickseg.preprocess import preprocess
    from pickseg.segmenters.guided import GuidedSegmenter
    from pickseg.synth import generate

    motion = preprocess(generate(["twist", "pull"], 3, tier="realistic")[0])
    guided = GuidedSegmenter(instruction="screw in, then reach out", base=foreign_model).fit()
    assert guided.sequence_ == ["screw_in", "reach_out"] and guided.vocabulary_ == foreign_model.vocabulary_
    out = guided.predict(motion)
    assert out.labels == ["screw_in", "reach_out"]
    assert guided.predict(motion, ["nod", "wave"]).labels == ["nod", "wave"]  # the order is the sentence's
    with pytest.raises(PicksegError, match="unknown primitive.*twist.*the examples teach nod, reach_out"):
        guided.predict(motion, ["twist"])
    with pytest.raises(PicksegError, match="names no primitive .name the primitives: nod, reach_out"):
        GuidedSegmenter(instruction="twist it, then pull it", base=foreign_model).fit()


def test_rules_stays_table_one_and_the_message_names_what_it_cannot_produce():
    from pickseg.segmenters import get_segmenter
    from pickseg.segmenters.base import vocabulary_message
    from pickseg.segmenters.default_examples import default_examples

    rules = get_segmenter("rules").fit(_renamed(default_examples()[:2]))
    assert rules.vocabulary_ == LABELS
    msg = vocabulary_message("rules", rules.vocabulary_, ["reach_out", NONE, "pull", "nod"], "the labels of DIR")
    assert msg == ("rules names only Table I's pull, slide, swing, tilt, twist: it cannot produce nod, reach_out "
                   "(the labels of DIR); `method=examples` learns them")  # the library names the parameter
    from pickseg.cli.common import cli_text

    assert cli_text(msg).endswith("(the labels of DIR); --method examples learns them")  # the CLI, its flag
    assert vocabulary_message("rules", LABELS, ["pull", NONE], "x") is None


def test_the_sentence_model_is_asked_for_and_answered_in_the_users_names():
    from pickseg.segmenters.llm.instruction import SYSTEM, parse_primitives, schema, system_prompt

    own = ("approach_forward", "move_obj_table", "v1.2")
    assert system_prompt(LABELS) == SYSTEM  # Table I: the paper's description, unchanged
    prompt = system_prompt(own)
    assert "The only primitives are: approach_forward, move_obj_table, v1.2." in prompt and "twist" not in prompt
    assert schema(own)["properties"]["primitives"]["items"]["enum"] == list(own)
    assert parse_primitives('{"primitives": ["move_obj_table", "approach_forward"]}', own) == \
        ["move_obj_table", "approach_forward"]
    assert parse_primitives('{"primitives": ["twist"]}', own) == []  # not in the vocabulary: not taken
    assert parse_primitives("First APPROACH_FORWARD, then v1.2. Done.", own) == ["approach_forward", "v1.2"]
    assert parse_primitives("First Twist, then pull.") == ["twist", "pull"]


def test_the_feedback_prompt_lists_the_labels_of_its_corrections_too():
    from pickseg.feedback.store import Correction
    from pickseg.segmenters.default_examples import default_examples
    from pickseg.segmenters.llm.prompt import PromptBuilder

    examples = default_examples()[:10]
    ex = examples[0]
    fix = Correction.from_motion(ex.motion, Segmentation([Segment("reach_out", 0, len(ex.motion) - 1)],
                                                         len(ex.motion), ex.motion.rate_hz))
    assert PromptBuilder("feedback", examples=examples).vocabulary == LABELS
    builder = PromptBuilder("feedback", examples=examples, corrections=[fix])
    assert builder.vocabulary == ("pull", "reach_out", "slide")  # the ten examples show pull and slide
    system = builder.build(ex.motion)[0]["content"]
    assert "reach_out" in system.split("\n")[0]  # the role names it among the primitives
    assert builder.answer_labels[-1] == NONE

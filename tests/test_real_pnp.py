"""Real, manually segmented human motion (``shared/data/pnp-mocap``): learned from some runs,
scored on another, through what a user runs (labelled recordings in a folder, ``--examples``).

Thresholds are the leave-one-run-out figures measured with ``benchmarks/real/pnp_mocap.py``
on these folds, less a margin (see benchmarks/real/README.md).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pickseg.io import load_motion, read_labels
from pickseg.metrics import segment_marks
from pickseg.metrics.changepoints import change_points, match_counts, prf
from pickseg.segmenters import get_segmenter
from pickseg.io import load_examples
from pickseg.types import NONE

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("PICKSEG_PNP_MOCAP", ROOT.parent / "shared" / "data" / "pnp-mocap"))
RUNS = sorted(DATA.glob("*.csv")) if DATA.is_dir() else []

pytestmark = pytest.mark.skipif(len(RUNS) < 9, reason="the pnp-mocap recordings are not present")


def fold(test: Path):
    train = [p for p in RUNS if p != test]
    seg = get_segmenter("examples").fit(load_examples(train))
    motion = load_motion(test)
    truth = read_labels(test, len(motion), motion.rate_hz)
    return seg, seg.predict(motion), truth


@pytest.fixture(scope="module")
def folds():
    return [fold(RUNS[i]) for i in (1, 4, 8)]  # runs 2, 5 and 9: no gap, gaps and idle, three idles


def test_learned_vocabulary_is_the_annotators(folds):
    seg = folds[0][0]
    assert set(seg.vocabulary_) == {"approach_forward", "move_obj_table", "move_to_rest_right",
                                    "approach_right", "move_obj_shelf", "move_to_rest_down", "idle"}


def test_held_out_runs_are_cut_where_the_annotators_cut(folds):
    tp = fp = fn = 0
    for _, pred, truth in folds:
        c = match_counts(change_points([s.start / truth.rate_hz for s in truth.segments]),
                         change_points([s.start / pred.rate_hz for s in pred.segments]), 0.5)
        tp, fp, fn = tp + c[0], fp + c[1], fn + c[2]
    assert prf(tp, fp, fn)["f1"] >= 0.88  # measured 0.96 on these three folds


def test_held_out_runs_are_named_as_the_annotators_named_them(folds):
    named = [m for (_, pred, truth) in folds for m, s in zip(segment_marks(truth, pred), truth.segments)
             if s.label not in (NONE, "idle")]
    assert sum(named) == len(named)  # every movement unit named right (measured: all 18)
    idle = [m for (_, pred, truth) in folds for m, s in zip(segment_marks(truth, pred), truth.segments)
            if s.label == "idle"]
    assert sum(idle) >= len(idle) - 1  # the annotators' idle pauses (measured: 4 of 4)


TASK = ["approach_forward", "move_obj_table", "move_to_rest_right", "approach_right", "move_obj_shelf",
        "move_to_rest_down"]


def test_pauses_are_none_segments_not_forced_into_a_unit(folds):
    exact = 0
    for _, pred, _ in folds:
        assert {NONE, "idle"} & set(pred.labels)  # pauses and gaps are answered as such
        units = [lab for lab in pred.labels if lab not in (NONE, "idle")]
        it = iter(units)
        assert all(u in it for u in TASK)  # the task's order, in order
        exact += units == TASK
    # run 5 has a 1.3 s gap in which the hand moves back and forth: read as one more unit
    assert exact >= 2


def test_segment_command_learns_from_a_folder_of_whole_sequences(tmp_path):
    examples = tmp_path / "examples"
    examples.mkdir()
    for p in RUNS[:-1]:
        shutil.copy(p, examples / p.name)
        shutil.copy(p.with_name(p.stem + ".labels.json"), examples)
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg", PICKSEG_HOME=str(tmp_path / "home"))
    proc = subprocess.run([sys.executable, "-m", "pickseg", "segment", str(RUNS[-1]), "--examples", str(examples),
                           "--format", "json"], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    segs = doc["segments"]
    assert segs[0]["start"] == 0 and segs[-1]["end"] == doc["n_samples"] - 1
    assert all(a["end"] + 1 == b["start"] for a, b in zip(segs, segs[1:]))
    assert [s["label"] for s in segs if s["label"] not in (NONE, "idle")][0] == "approach_forward"
    assert all(0.0 <= s["confidence"] <= 1.0 for s in segs)


def test_guided_aligns_a_run_to_the_annotators_order_and_says_when_it_does_not_fit(folds):
    from pickseg.segmenters.guided import GuidedSegmenter

    seg, free, truth = folds[0]
    motion = load_motion(RUNS[1])
    guided = GuidedSegmenter(sequence=TASK, base=seg).fit()
    pred = guided.predict(motion)
    assert [lab for lab in pred.labels if lab not in (NONE, "idle")] == TASK
    assert guided.contradiction_ is None and pred.to_text() == free.to_text()
    wrong = GuidedSegmenter(sequence=["approach_forward", "move_obj_shelf"], base=seg).fit()
    out = wrong.predict(motion)
    assert [lab for lab in out.labels if lab not in (NONE, "idle")] == ["approach_forward", "move_obj_shelf"]
    assert wrong.contradiction_ is not None and "contradict" in out.notes[0]

"""A user's own primitives end to end, on real labelled motion capture (pnp-mocap).

The annotators' labels (approach_forward, move_obj_table, …, idle) and the gaps they left go from
the sidecars through fit, segment, evaluate, plot and the review page without being refused, and
rules, which knows only Table I, says what it cannot produce.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from _paths import PNP_MOCAP

from pickseg.io import load_motion, read_label_spans, read_labels
from pickseg.types import NONE

SRC = Path(__file__).resolve().parents[1] / "src"
RUNS = [f"subject1_run{i}" for i in range(1, 10)]
OWN = {"approach_forward", "approach_right", "idle", "move_obj_shelf", "move_obj_table",
       "move_to_rest_down", "move_to_rest_right"}

pytestmark = pytest.mark.skipif(not (PNP_MOCAP / f"{RUNS[0]}.csv").is_file(),
                                reason=f"the shared real recordings are not at {PNP_MOCAP}")


def test_all_nine_labelled_runs_load_with_their_own_labels_and_gaps_as_none():
    n_gaps = 0
    for run in RUNS:
        rec = PNP_MOCAP / f"{run}.csv"
        spans = read_label_spans(rec)
        motion = load_motion(rec)
        truth = read_labels(rec, len(motion), motion.rate_hz)
        named = [s for s in truth.segments if s.label != NONE]
        assert [s.label for s in named] == [label for label, _, _ in spans]  # every span kept, in order
        assert {s.label for s in named} <= OWN
        gaps = sum(1 for a, b in zip(spans, spans[1:]) if (b[1] - a[2]) * motion.rate_hz >= 2)
        assert truth.labels.count(NONE) == gaps  # a gap of two samples or more is a none segment
        n_gaps += gaps
        assert truth.segments[-1].end == len(motion) - 1
    assert n_gaps >= 20  # the annotators left gaps while grasping in every run


def _cli(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(SRC), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "pickseg", *map(str, args)], capture_output=True,
                          text=True, timeout=300, env=env, cwd=cwd)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """Runs 1–6 to learn from, 7–9 to score."""
    root = tmp_path_factory.mktemp("pnp")
    for i, run in enumerate(RUNS):
        sub = root / ("train" if i < 6 else "test")
        sub.mkdir(exist_ok=True)
        for suffix in (".csv", ".labels.json"):
            shutil.copy(PNP_MOCAP / f"{run}{suffix}", sub / f"{run}{suffix}")
    return root


def test_fit_segment_evaluate_plot_and_page_speak_the_users_labels(dataset, tmp_path):
    model = tmp_path / "model.json"
    done = _cli("fit", dataset, "-o", model, "-q")
    assert done.returncode == 0, done.stderr
    assert set(json.loads(model.read_text())["labels"]) == OWN

    done = _cli("segment", dataset / "test" / "subject1_run7.csv", "--model", model, "--format", "json")
    assert done.returncode == 0, done.stderr
    labels = {s["label"] for s in json.loads(done.stdout)["segments"]}
    assert labels <= OWN | {NONE} and len(labels & OWN) >= 3

    out = tmp_path / "eval"
    done = _cli("evaluate", dataset, "--method", "examples", "--out", out, "--no-progress")
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "metrics.json").read_text())["results"]["examples"]["summary"]
    confusion = summary["confusion"]
    assert confusion["labels"] == sorted(OWN) + [NONE]  # truth and prediction together, none last
    assert sum(map(sum, confusion["matrix"])) == summary["segments"] + summary["none_segments"]
    assert summary["segments"] == sum(len(read_label_spans(p)) for p in (dataset / "test").glob("*.csv"))
    assert summary["correct"] >= summary["segments"] // 2  # learned from six runs: most are named right
    report = (out / "report.md").read_text()
    assert "| true \\ predicted | approach_forward | approach_right | idle |" in report
    assert sorted(p.name for p in (out / "plots").iterdir()) == [f"{r}.png" for r in RUNS[6:]]

    png = tmp_path / "run8.png"
    done = _cli("plot", dataset / "test" / "subject1_run8.csv", "--method", "examples", "--examples",
                dataset / "train", "-o", png)
    assert done.returncode == 0, done.stderr
    assert png.stat().st_size > 10_000



def test_the_review_page_offers_and_reads_the_users_labels(dataset):
    pytest.importorskip("fastapi")
    from fastapi.testclient import TestClient

    from pickseg.web.app import create_app

    client = TestClient(create_app(dataset), base_url="http://127.0.0.1")
    page = client.get("/api/recording", params={"path": "test/subject1_run9.csv"}).json()
    assert page["labels"] == sorted(OWN) + [NONE]  # the label drop-down
    assert NONE in [s["label"] for s in page["truth"]["segments"]]
    last = page["n_samples"] - 1
    r = client.post("/api/parse", json={"path": "test/subject1_run9.csv",
                                         "text": f"approach_forward (Index 0–99), idle (Index 100–{last})"})
    assert r.status_code == 200 and [s["label"] for s in r.json()["segments"]] == ["approach_forward", "idle"]
    r = client.post("/api/parse", json={"path": "test/subject1_run9.csv", "text": f"twist (Index 0–{last})"})
    assert r.status_code == 400 and "unknown label" in r.json()["error"]


def test_rules_says_in_one_line_which_of_the_users_labels_it_cannot_produce(dataset, tmp_path):
    done = _cli("segment", dataset / "test" / "subject1_run7.csv", "--method", "rules", "--examples",
                dataset / "train")
    assert done.returncode == 0
    warning = [ln for ln in done.stderr.splitlines() if "cannot produce" in ln]
    assert len(warning) == 1
    assert warning[0].startswith("pickseg: warning: rules names only Table I's pull, slide, swing, tilt, "
                                 "twist: it cannot produce approach_forward, approach_right, idle")
    done = _cli("evaluate", dataset, "--method", "rules", "--out", tmp_path / "ev", "--no-progress", "--no-plots")
    warning = [ln for ln in done.stderr.splitlines() if "cannot produce" in ln]
    assert len(warning) == 1 and "approach_forward" in warning[0] and "labels of the test recordings" in warning[0]
    assert "cannot produce approach_forward" in (tmp_path / "ev" / "report.md").read_text()


@pytest.mark.parametrize("change, needle", [
    (lambda segs: segs[1].update(start_s=segs[0]["end_s"] - 0.5), "must not overlap"),
    (lambda segs: segs[-1].update(end_s=segs[-1]["end_s"] + 2.0), "past the end of the recording"),
])
def test_a_labels_file_with_overlaps_or_past_the_end_is_one_line_exit_2(tmp_path, change, needle):
    shutil.copy(PNP_MOCAP / "subject1_run1.csv", tmp_path / "run.csv")
    doc = json.loads((PNP_MOCAP / "subject1_run1.labels.json").read_text())
    change(doc["segments"])
    (tmp_path / "run.labels.json").write_text(json.dumps(doc))
    for args in (("fit", tmp_path, "-o", tmp_path / "m.json", "-q"), ("plot", tmp_path / "run.csv", "-o", tmp_path / "p.png")):
        done = _cli(*args)
        assert done.returncode == 2 and done.stdout == ""
        errors = [ln for ln in done.stderr.splitlines() if not ln.startswith("pickseg: warning: ")]
        assert len(errors) == 1 and errors[0].startswith(f"pickseg: error: {tmp_path / 'run.labels.json'}: segment ")
        assert needle in errors[0] and "Traceback" not in done.stderr
    assert not (tmp_path / "m.json").exists() and not (tmp_path / "p.png").exists()


def test_guided_on_real_runs_takes_the_annotators_names_from_the_sentence(dataset):
    done = _cli("segment", dataset / "test" / "subject1_run8.csv", "--method", "guided", "--examples",
                dataset / "train", "--instruction", "approach forward, then move obj table, then move to rest right",
                "--format", "json")
    assert done.returncode == 0, done.stderr
    segs = json.loads(done.stdout)["segments"]
    # pauses (none, or the taught idle) may sit between the instructed units and after them
    units = [s["label"] for s in segs if s["label"] not in ("none", "idle")]
    assert units == ["approach_forward", "move_obj_table", "move_to_rest_right"]


def test_explain_says_a_none_segment_is_none_of_the_learned_primitives(dataset):
    done = _cli("segment", dataset / "test" / "subject1_run7.csv", "--examples", dataset / "train", "--explain")
    assert done.returncode == 0, done.stderr
    assert "'none' is not one of" not in done.stdout
    assert "the method found it to be none of the primitives it knows" in done.stdout
    assert "'approach_forward' is not one of Table I's primitives (learned from examples)" in done.stdout

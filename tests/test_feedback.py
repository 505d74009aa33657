"""The feedback store (SQLite round trip) and 'pickseg feedback add|list|remove'."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pickseg.cli import main
from pickseg.errors import PicksegError
from pickseg.feedback import Correction, FeedbackStore
from pickseg.types import Motion, Segment, Segmentation


@pytest.fixture(autouse=True)
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("PICKSEG_HOME", str(tmp_path))
    return tmp_path


def motion(n=171, seed=0):
    rng = np.random.default_rng(seed)
    return Motion(np.arange(n) / 20.0, rng.normal(0, 0.1, (n, 3)), rng.normal(0, 1.0, (n, 3)), 20.0)


def truth(n=171):
    return Segmentation([Segment("twist", 0, 62), Segment("pull", 63, n - 1)], n, 20.0)


def test_store_round_trip_keeps_velocity_truth_and_answer(home):
    m = motion()
    store = FeedbackStore()
    cid = store.add(Correction.from_motion(m, truth(), "pull (Index 0–170)", "C", "seq_01.mat"))
    assert (home / "feedback.sqlite3").exists()
    [c] = store.list()
    assert c.id == cid and c.recording == "seq_01.mat" and c.approach == "C"
    assert np.array_equal(c.velocity, m.velocity) and c.rate_hz == 20.0
    assert c.correct.to_text() == "twist (Index 0–62), pull (Index 63–170)"
    assert c.model_answer == "pull (Index 0–170)"
    [ex] = store.examples()
    assert np.array_equal(ex.motion.w, m.w) and ex.truth.labels == ["twist", "pull"]
    assert ex.motion.rate_hz == 20.0 and np.isclose(ex.motion.t[-1], 170 / 20.0)
    store.remove(cid)
    assert store.list() == []
    with pytest.raises(PicksegError, match="no correction with id"):
        store.remove(cid)


def test_correction_must_cover_the_recording():
    with pytest.raises(PicksegError, match="covers 100 samples"):
        Correction.from_motion(motion(171), truth(100))


@pytest.fixture
def recording(tmp_path):
    from pickseg.io import write_velocity_csv

    path = tmp_path / "seq_01.csv"
    write_velocity_csv(path, motion())
    return path


def test_cli_add_list_remove(recording, home, capsys):
    store = str(home / "fb.sqlite3")
    rc = main(["feedback", "add", str(recording), "--correct", "twist (Index 0–62), pull (Index 63–170)",
               "--answer", "tilt (Index 0–170)", "--store", store])
    assert rc == 0 and "stored correction 1" in capsys.readouterr().out
    assert main(["feedback", "list", "--json", "--store", store]) == 0
    [row] = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert row["correct"] == "twist (Index 0–62), pull (Index 63–170)"
    assert row["model_answer"] == "tilt (Index 0–170)" and row["n_samples"] == 171
    assert main(["feedback", "remove", "1", "--store", store]) == 0
    assert main(["feedback", "list", "--store", store]) == 0
    assert "no corrections stored" in capsys.readouterr().out


def test_cli_add_repairs_and_reports_a_sloppy_correction(recording, capsys):
    assert main(["feedback", "add", str(recording), "--correct", "twist (Index 0-60), pull (Index 63-200)"]) == 0
    err = capsys.readouterr().err
    assert "closed the gap" in err and "clipped pull" in err
    [c] = FeedbackStore().list()
    assert [(s.start, s.end) for s in c.correct.segments] == [(0, 62), (63, 170)]


def test_cli_add_takes_the_answer_from_the_call_log(recording, home, capsys):
    from pickseg.segmenters.llm.log import CallLog

    CallLog().add(backend="openai", model="m", params={}, messages=[], req_hash="h",
                  response="slide (Index 0–170)", approach="B", recording="seq_01.csv")
    assert main(["feedback", "add", str(recording), "--correct", "twist (Index 0–62), pull (Index 63–170)"]) == 0
    [c] = FeedbackStore().list()
    assert c.model_answer == "slide (Index 0–170)" and c.approach == "B"


def test_cli_add_with_labels_file(recording, tmp_path):
    labels = tmp_path / "seq_01.labels.json"
    labels.write_text(json.dumps({"segments": [{"label": "tilt", "start_s": 0.0, "end_s": 4.0},
                                               {"label": "swing", "start_s": 4.0, "end_s": 8.5}]}))
    assert main(["feedback", "add", str(recording), "--labels", str(labels)]) == 0
    [c] = FeedbackStore().list()
    assert c.correct.labels == ["tilt", "swing"] and c.correct.segments[1].start == 80


@pytest.mark.parametrize("argv, message", [
    (["feedback", "add", "REC", "--correct", "hop (Index 0–170)"], "unknown label"),
    (["feedback", "add", "REC", "--correct", "nothing here"], "no segments found"),
    (["feedback", "remove", "42"], "no correction with id 42"),
    (["feedback"], "say what to do"),
])
def test_cli_errors_exit_2_with_one_line(recording, capsys, argv, message):
    argv = [str(recording) if a == "REC" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("pickseg: error:") and message in err and "Traceback" not in err


def test_llm_log_command_lists_calls(home, capsys):
    from pickseg.segmenters.llm.log import CallLog

    log = CallLog()
    cid = log.add(backend="openai", model="gpt-4-turbo", params={"seed": 0}, messages=[], req_hash="h",
                  response="pull (Index 0–9)", prompt_tokens=1200, completion_tokens=12, latency_s=1.5,
                  approach="A", recording="seq_02.mat")
    log.set_repairs(cid, ["clipped pull (0–12) to 0–9"])
    assert main(["llm", "log"]) == 0
    out = capsys.readouterr().out
    assert "openai/gpt-4-turbo" in out and "1200+12" in out and "clipped pull" in out
    assert main(["llm", "log", "--json", "--limit", "1"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["approach"] == "A" and row["cached"] is False and "messages" not in row


def test_llm_templates_command_copies_editable_prompts(tmp_path, capsys):
    out = tmp_path / "prompts"
    assert main(["llm", "templates", str(out)]) == 0
    assert "Translation along x-axis" in (out / "explanation.md").read_text()
    assert main(["llm", "templates", str(out)]) == 2  # refuses to overwrite
    assert "--force" in capsys.readouterr().err

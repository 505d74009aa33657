"""pickseg segment / fit from the outside: the contract's output, models, guided, corrections."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pickseg.synth import generate
from pickseg.synth.dataset import write_demo

SRC = Path(__file__).resolve().parents[1] / "src"


def run(*args, cwd=None, home=None):
    env = dict(os.environ, PYTHONPATH=str(SRC), MPLBACKEND="Agg")
    if home is not None:
        env["PICKSEG_HOME"] = str(home)
    return subprocess.run([sys.executable, "-m", "pickseg", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli")
    for i, label in enumerate(["pull", "slide", "swing", "tilt", "twist"]):
        rec, truth = generate([label], seed=10 + i, tier="realistic")
        write_demo(root / "train" / f"{label}_01.mat", rec, truth, "mat")
    rec, truth = generate(["twist", "pull"], seed=3, tier="realistic")
    write_demo(root / "test" / "twist_pull.mat", rec, truth, "mat")
    rec, truth = generate(["tilt", "slide"], seed=4, tier="realistic")
    write_demo(root / "test" / "tilt_slide.mat", rec, truth, "mat")
    return root


def test_json_output_follows_the_contract(data):
    r = run("segment", data / "test" / "twist_pull.mat", "--format", "json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["recording"] == "twist_pull.mat" and doc["rate_hz"] == 20.0
    segs = doc["segments"]
    assert [s["label"] for s in segs] == ["twist", "pull"]
    assert segs[0]["start"] == 0 and segs[-1]["end"] == doc["n_samples"] - 1
    for a, b in zip(segs, segs[1:]):
        assert b["start"] == a["end"] + 1
        assert b["start_s"] == pytest.approx(b["start"] / 20.0)


def test_text_output_is_the_papers_form(data):
    r = run("segment", data / "test" / "tilt_slide.mat", "--method", "rules")
    assert r.returncode == 0, r.stderr
    line = r.stdout.strip()
    assert line.startswith("tilt (Index 0–") and ", slide (Index " in line and line.endswith(")")


def test_fit_then_segment_with_the_model(data, tmp_path):
    model = tmp_path / "model.json"
    r = run("fit", data, "-o", model)
    assert r.returncode == 0, r.stderr
    assert json.loads(model.read_text())["format"].startswith("pickseg-examples-model")
    a = run("segment", data / "test" / "twist_pull.mat", "--model", model, "--format", "json")
    b = run("segment", data / "test" / "twist_pull.mat", "--examples", data, "--format", "json")
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    assert json.loads(a.stdout)["segments"] == json.loads(b.stdout)["segments"]


def test_model_file_that_is_not_a_model_is_refused(tmp_path, data):
    bad = tmp_path / "model.json"
    bad.write_text("[1, 2, 3]")
    r = run("segment", data / "test" / "twist_pull.mat", "--model", bad)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [f"pickseg: error: {bad}: not a pickseg model (expected format "
                                             "pickseg-examples-model/1)"]


def test_guided_follows_the_sentence_and_warns_when_contradicted(data):
    ok = run("segment", data / "test" / "twist_pull.mat", "--method", "guided",
             "--instruction", "To detach the fruit, you firstly have to twist it and then pull it from the branch.")
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.startswith("twist (Index 0–") and "contradict" not in ok.stderr
    wrong = run("segment", data / "test" / "tilt_slide.mat", "--method", "guided",
                "--instruction", "twist it and then pull it")
    assert wrong.returncode == 0
    assert wrong.stdout.startswith("twist (Index 0–")
    assert "contradict" in wrong.stderr and "tilt" in wrong.stderr


def test_a_correction_teaches_the_examples_method(data, tmp_path):
    """The paper's feedback loop without an LLM: a stored correction becomes a training sequence."""
    home = tmp_path / "home"
    rec = data / "test" / "tilt_slide.mat"
    first = run("segment", rec, "--format", "json", home=home)
    n = json.loads(first.stdout)["n_samples"]
    cut = n // 2
    added = run("feedback", "add", rec, "--correct", f"tilt (Index 0–{cut - 1}), slide (Index {cut}–{n - 1})",
                home=home)
    assert added.returncode == 0, added.stderr
    listed = run("feedback", "list", "--json", home=home)
    rows = [json.loads(line) for line in listed.stdout.splitlines() if line.strip()]
    assert len(rows) == 1 and rows[0]["correct"].startswith("tilt (Index 0–")
    model = tmp_path / "m.json"
    fitted = run("fit", data / "train", "-o", model, "--use-feedback", home=home)
    assert fitted.returncode == 0, fitted.stderr
    assert "6 recording(s)" in fitted.stderr  # five demonstrations + the correction


def test_bad_usage_and_unsafe_outputs_are_one_line_refusals(data, tmp_path):
    rec = data / "test" / "twist_pull.mat"
    cases = [
        ("segment", rec, "--method", "nope"),
        ("preprocess", rec, "-o", rec),                      # would overwrite the input
        ("preprocess", rec, "-o", tmp_path / "out.mat"),     # not a CSV path
    ]
    other = tmp_path / "elsewhere"
    other.mkdir()
    (other / "twist_pull.mat").write_bytes(rec.read_bytes())
    cases.append(("segment", rec, other / "twist_pull.mat", "--out", tmp_path / "o"))  # same output name
    before = rec.read_bytes()
    for args in cases:
        r = run(*args)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2, (args, r.stderr)
        assert len(lines) == 1 and lines[0].startswith("pickseg: error: "), (args, r.stderr)
        assert "Traceback" not in r.stderr
    assert rec.read_bytes() == before
    assert not (tmp_path / "o" / "twist_pull.json").exists()


def test_a_dataset_folder_means_its_test_recordings(data):
    r = run("segment", data, "--method", "rules")
    assert r.returncode == 0, r.stderr
    names = sorted(line.split(":")[0] for line in r.stdout.splitlines())
    assert names == ["tilt_slide.mat", "twist_pull.mat"]


def test_a_still_recording_is_segmented_with_a_warning(tmp_path):
    import numpy as np
    import scipy.io as sio

    t = np.arange(0, 4, 0.002)[:, None]
    sio.savemat(tmp_path / "still.mat", {"t": t, "x": np.tile([0.1, 0.2, 0.3, 1, 0, 0, 0], (len(t), 1))})
    r = run("segment", tmp_path / "still.mat", "--method", "rules")
    assert r.returncode == 0
    assert "barely moves" in r.stderr

"""evaluate on labelled whole sequences with no train/: leave-one-recording-out cross-validation
(fitting the built-in Table I examples would score a user's own labels at zero); an explicit
train/ is still what the methods learn from. Also: the frame advice is not given when the
segmenter is the own-vocabulary model, which learned the recordings' own frame."""

from __future__ import annotations

import json
import shutil

import pytest

from _paths import PNP_MOCAP
from pickseg.evaluate import MethodSpec, evaluate_dataset

RUNS = [f"subject1_run{i}" for i in (1, 2, 3, 4)]


@pytest.fixture
def pnp_small(tmp_path):
    if not all((PNP_MOCAP / f"{r}.csv").is_file() for r in RUNS):
        pytest.skip("pnp-mocap recordings not available")
    root = tmp_path / "pnp"
    root.mkdir()
    for r in RUNS:
        for suffix in (".csv", ".labels.json"):
            shutil.copy(PNP_MOCAP / f"{r}{suffix}", root / f"{r}{suffix}")
    return root


def test_no_train_folder_means_leave_one_out(pnp_small, tmp_path, capsys):
    from pickseg.cli import main

    code = main(["evaluate", str(pnp_small), "--method", "examples,rules", "-o", str(tmp_path / "out"),
                 "--no-plots", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 0
    line = [ln for ln in err.splitlines() if "leave-one-recording-out" in ln]
    assert len(line) == 1 and "examples" in line[0] and "rules" not in line[0]  # rules learn nothing
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["protocol"] == "leave-one-out"
    examples = metrics["results"]["examples"]
    assert all(r["protocol"] == "leave-one-out" for r in examples["recordings"].values())
    s = examples["summary"]
    # measured 22 / 27 named segments (fits on 3 runs each); the built-in examples score 0
    assert s["segments"] == 27 and s["correct"] >= 18, s["segments_text"]
    assert metrics["results"]["rules"]["summary"]["correct"] == 0  # rules learn nothing: unchanged
    assert "leave-one-recording-out" in (tmp_path / "out" / "report.md").read_text()
    assert main(["evaluate", str(pnp_small), "--method", "examples", "-o", str(tmp_path / "out"),
                 "--no-plots", "--no-progress"]) == 0
    again = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert again["protocol"] == "leave-one-out" and again["results"]["examples"]["computed"] == 0  # cached
    assert again["results"]["examples"]["summary"]["correct"] == s["correct"]


def test_explicit_train_folder_is_used_not_cross_validated(tmp_path):
    from pickseg.synth import generate
    from pickseg.synth.dataset import write_demo

    root = tmp_path / "ds"
    for part, seqs in (("train", [["twist", "pull"], ["tilt", "pull"]]),
                       ("test", [["twist", "pull"], ["tilt", "pull"], ["twist", "pull"]])):
        (root / part).mkdir(parents=True)
        for i, seq in enumerate(seqs):
            rec, truth = generate(seq, seed=10 * i + len(part))
            write_demo(root / part / f"{part}_{i}.mat", rec, truth, "mat")
    result = evaluate_dataset(root, [MethodSpec("examples")], tmp_path / "out", progress=False, plots=False)
    assert result.protocol == "train"
    assert "fitted on train/" in result.protocol_line
    assert all("protocol" not in i for i in result.runs["examples"].info.values())
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["protocol"] == "train"


def test_frame_advice_is_not_given_for_the_own_vocabulary_model(pnp_small, tmp_path, capsys):
    from pickseg.cli import main

    examples = tmp_path / "examples"
    examples.mkdir()
    for f in pnp_small.iterdir():
        if not f.name.startswith(RUNS[0]):
            shutil.copy(f, examples / f.name)
    target = str(pnp_small / f"{RUNS[0]}.csv")
    assert main(["segment", target]) == 0  # Table I's default examples: the advice applies
    assert "base frame" in capsys.readouterr().err
    assert main(["segment", target, "--method", "examples", "--examples", str(examples)]) == 0
    out = capsys.readouterr()
    assert "approach_forward" in out.out and "base frame" not in out.err


def test_explicit_examples_are_used_not_cross_validated(pnp_small, tmp_path, capsys):
    from pickseg.cli import main

    examples = tmp_path / "examples"
    examples.mkdir()
    for f in pnp_small.iterdir():
        if f.name.startswith(RUNS[-1]):
            shutil.move(str(f), examples / f.name)
    assert main(["evaluate", str(pnp_small), "--method", "examples", "--examples", str(examples),
                 "-o", str(tmp_path / "out"), "--no-plots", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "leave-one-recording-out" not in err and f"fitted on {examples}" in err
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["protocol"] == "train" and len(metrics["recordings"]) == len(RUNS) - 1
    assert metrics["results"]["examples"]["summary"]["correct"] > 0  # the user's vocabulary, learned

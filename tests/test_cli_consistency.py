"""One set of flags with one meaning across commands, batches that report once, no litter."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from pickseg.cli import build_parser, main
from pickseg.synth import generate
from pickseg.synth.dataset import write_demo

WRITERS = ("segment", "evaluate", "demo", "plot", "preprocess", "fit")


def _subparsers(parser):
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def _leaves(p):
    subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
    return [q for a in subs for q in a.choices.values()] or [p]


def test_every_command_takes_quiet_and_no_progress_and_writers_take_o_out():
    commands = _subparsers(build_parser())
    for name, p in commands.items():
        for leaf in _leaves(p):
            assert {"-q", "--quiet", "--no-progress"} <= set(leaf._option_string_actions), name
    for name in WRITERS:
        opts = commands[name]._option_string_actions
        assert opts["-o"] is opts["--out"], name  # one option, two spellings


def test_help_texts_print_no_format_escapes(capsys):
    for name in _subparsers(build_parser()):
        with pytest.raises(SystemExit):
            main([name, "--help"])
        assert "%%" not in capsys.readouterr().out, name


@pytest.fixture
def nested(tmp_path):
    """Three recordings in two subfolders (nothing directly in the top folder)."""
    for sub, seed in (("day1", 1), ("day1", 2), ("day2", 3)):
        rec, truth = generate(["twist", "pull"], seed)
        write_demo(tmp_path / "logs" / sub / f"r{seed}.mat", rec, truth, "mat")
    return tmp_path / "logs"


def test_segment_folder_recursive_with_one_summary_of_repairs(nested, tmp_path, capsys):
    assert main(["segment", str(nested), "--method", "rules"]) == 2
    assert "3 in its subfolders: pass -r" in capsys.readouterr().err
    out = tmp_path / "seg"
    assert main(["segment", str(nested), "-r", "--method", "rules", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["r1.json", "r2.json", "r3.json"]
    assert err.count("repaired") == 1 and "repaired 3 recording(s)" in err  # one line, not one per file
    assert main(["segment", str(nested), "-r", "--method", "rules", "-q", "--force", "-o", str(out)]) == 0
    assert capsys.readouterr().err == ""


def test_no_output_folder_when_every_recording_fails(tmp_path, capsys):
    bad = tmp_path / "bad.mat"
    bad.write_bytes(b"not a mat file at all")
    out = tmp_path / "never"
    assert main(["segment", str(bad), "-o", str(out)]) == 2
    assert not out.exists()
    assert "bad.mat" in capsys.readouterr().err


def test_fit_learns_from_train_only_and_says_so(tmp_path, capsys):
    for part, labels, n in (("train", ["twist"], 2), ("train", ["pull"], 2), ("test", ["twist", "pull"], 2)):
        for i in range(n):
            rec, truth = generate(labels, hash((part, labels[0], i)) % 1000)
            write_demo(tmp_path / "ds" / part / f"{labels[0]}_{part}_{i}.mat", rec, truth, "mat")
    model = tmp_path / "m.json"
    assert main(["fit", str(tmp_path / "ds"), "-o", str(model)]) == 0
    err = capsys.readouterr().err
    assert "fitted on 4 recording(s)" in err and "test left out" in err
    assert json.loads(model.read_text())["n_examples"] == 4
    assert main(["fit", str(tmp_path / "ds"), "--out", str(model), "--include-test"]) == 0
    assert "fitted on 6 recording(s)" in capsys.readouterr().err
    assert np.isfinite(np.asarray(json.loads(model.read_text())["means"], float)).all()

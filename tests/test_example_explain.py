"""``pickseg example`` writes the quickstart's recording; ``--explain`` shows why each label."""

from __future__ import annotations

import json

import pytest

from pickseg.cli import main
from pickseg.explain import explain
from pickseg.io import load_motion, read_labels
from pickseg.types import Segment, Segmentation


@pytest.fixture
def demo(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["example"]) == 0
    assert "wrote demo.mat" in capsys.readouterr().out
    return tmp_path / "demo.mat"


def test_example_is_the_packaged_recording_with_its_labels(demo, capsys):
    assert (demo.parent / "demo.labels.json").exists()
    assert main(["example"]) == 2  # never overwrites silently
    assert "exists; pass --force" in capsys.readouterr().err
    assert main(["example", "demo.csv"]) == 0
    a, b = load_motion(demo), load_motion(demo.parent / "demo.csv")
    assert len(a) == len(b) and abs(a.v - b.v).max() < 1e-6
    assert a.repairs == [] and a.advice == []  # the quickstart's file needs no repair and no --frame
    truth = read_labels(demo, len(a), a.rate_hz)
    assert [s.label for s in truth.segments] == ["twist", "tilt", "pull"]


def test_base_frame_example_warns(demo, capsys):
    assert main(["example", "base.mat", "--base-frame"]) == 0
    capsys.readouterr()
    assert main(["segment", "base.mat", "--method", "rules"]) == 0
    assert "base frame" in capsys.readouterr().err


def test_explain_reads_table_one_off_each_segment(demo):
    m = load_motion(demo)
    truth = read_labels(demo, len(m), m.rate_hz)
    ev = explain(m, truth)
    assert [e.label for e in ev] == ["twist", "tilt", "pull"]
    assert all("agrees with the label" in e.reason for e in ev)
    twist, tilt, pull = ev
    assert twist.rotation > 0.5 and twist.angular_axes[0] > 0.8
    assert tilt.angular_axes[1] > 0.8 and pull.rotation < 0.5 and pull.linear_axes[0] > 0.8
    wrong = Segmentation([Segment("twist", s.start, s.end) for s in truth.segments[:2]]
                         + [Segment("swing", truth.segments[2].start, truth.segments[2].end)],
                         len(m), m.rate_hz)
    flagged = explain(m, wrong)[2]
    assert "check this segment" in flagged.reason and "Table I says pull" in flagged.reason


def test_segment_explain_text_and_json(demo, capsys):
    assert main(["segment", "demo.mat", "--explain"]) == 0
    out = capsys.readouterr().out
    assert out.count("Table I's vote") == 3 and "→ rotation dominates" in out
    assert main(["segment", "demo.mat", "--explain", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["evidence"]) == len(doc["segments"])
    assert set(doc["evidence"][0]["angular_axes"]) == {"x", "y", "z"}

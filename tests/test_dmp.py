"""``pickseg dmp``: one Cartesian DMP per segment, the chained reproduction, scaling parts of it."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from _robotlogs import heldout_demo, write_all_forms
from pickseg.cli import main
from pickseg.dmp import DMPSequence
from pickseg.dmp.edits import parse_goals, parse_scales
from pickseg.dmp.trajectory import rotation_angle
from pickseg.errors import PicksegError
from pickseg.io import load_motion, load_recording, read_labels
from pickseg.segmenters import get_segmenter
from pickseg.types import Segmentation

LABELS = ["twist", "tilt", "pull"]


def one_error(err: str) -> bool:
    """Exactly one ``pickseg: error:`` line, the last (repair warnings may come before it)."""
    lines = err.splitlines()
    return bool(lines) and lines[-1].startswith("pickseg: error: ") and sum("error" in ln for ln in lines) == 1


def cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def demo_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("dmp")
    return write_all_forms(folder, heldout_demo(LABELS, seed=3))


@pytest.fixture(scope="module")
def learned(demo_files, tmp_path_factory):
    """``pickseg dmp`` on the demonstration as a ROS 1 bag (no --topic), and with --scale twist=1.5."""
    out = tmp_path_factory.mktemp("dmp_out")
    plain = cli("dmp", str(demo_files["ros1"]), "--out", str(out / "plain"))
    scaled = cli("dmp", str(demo_files["ros1"]), "--out", str(out / "scaled"), "--scale", "twist=1.5", "--no-plot")
    return out, plain, scaled


def _csv(path):
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert path.read_text().splitlines()[0] == "t,px,py,pz,qw,qx,qy,qz"
    return data[:, 0], data[:, 1:4], data[:, 4:]


def test_every_primitive_reproduces_its_demonstration(learned, demo_files):
    out, (code, stdout, err), _ = learned
    assert code == 0, err
    doc = json.loads((out / "plain" / "demo.dmp.json").read_text())
    assert [p["label"] for p in doc["primitives"]] == LABELS
    assert doc["segmentation"]["source"] == "labels"
    for prim in doc["primitives"]:
        e = prim["reproduction_error"]
        assert e["rms_position_mm"] <= 2.0 and e["rms_orientation_deg"] <= 1.0, prim["label"]
        n = prim["parameters"]["n_weights_per_dim"]
        assert np.array(prim["weights"]["position"]).shape == (3, n)
        assert np.array(prim["weights"]["orientation"]).shape == (3, n)
        assert len(prim["start"]["position"]) == 3 and len(prim["goal"]["quaternion"]) == 4
    # one line per primitive with its errors
    lines = [ln for ln in stdout.splitlines() if "RMS" in ln]
    assert len(lines) == 3 and all(" mm " in ln and "°" in ln for ln in lines)
    assert "provenance" in doc and doc["provenance"]["pickseg"]
    assert (out / "plain" / "demo.dmp.png").stat().st_size > 10_000


def test_the_reproduction_is_a_recording_at_the_original_rate_that_segments_alike(learned, demo_files):
    out, _, _ = learned
    repro = out / "plain" / "demo.reproduction.csv"
    t, p, q = _csv(repro)
    rec = load_recording(demo_files["mat"])
    logged = 1.0 / np.median(np.diff(rec.t))  # the logger's own rate (its clock runs a little off 250 Hz)
    assert abs(1.0 / np.median(np.diff(t)) - round(logged)) < 1e-3 and abs(logged - 250) < 3
    assert abs(t[-1] - rec.duration) < 2 / 250.0
    seg = get_segmenter("examples").fit([])
    want = seg.predict(load_motion(demo_files["mat"]))
    got = seg.predict(load_motion(repro))
    assert got.labels == want.labels == LABELS


def test_scale_turns_the_twist_further_and_keeps_the_pull(learned):
    out, _, (code, stdout, err) = learned
    assert code == 0, err
    assert "scale ×1.5" in stdout
    doc = json.loads((out / "scaled" / "demo.dmp.json").read_text())
    assert [p["scale"] for p in doc["primitives"]] == [1.5, 1.0, 1.0]
    assert not (out / "scaled" / "demo.dmp.png").exists()
    _, p0, q0 = _csv(out / "plain" / "demo.reproduction.csv")
    _, p1, q1 = _csv(out / "scaled" / "demo.reproduction.csv")
    rate = doc["rate_hz"]
    span = {pr["label"]: (round(pr["start_s"] * rate), round(pr["end_s"] * rate)) for pr in doc["primitives"]}
    a, b = span["twist"]
    turn0 = rotation_angle(q0[a:b + 1], q0[a]).max()
    turn1 = rotation_angle(q1[a:b + 1], q1[a]).max()
    assert np.degrees(turn0) > 10
    assert 1.35 <= turn1 / turn0 <= 1.65
    a, b = span["pull"]
    travel0 = np.linalg.norm(p0[b] - p0[a])
    travel1 = np.linalg.norm(p1[b] - p1[a])
    assert travel0 > 0.05 and 0.9 <= travel1 / travel0 <= 1.1
    # continuous at the joins: the step into a join sample is like the steps around it
    steps_p = np.linalg.norm(np.diff(p1, axis=0), axis=1)
    steps_q = rotation_angle(q1[1:], q1[:-1])
    for pr in doc["primitives"][1:]:
        j = round(pr["start_s"] * rate)
        for steps in (steps_p, steps_q):
            around = np.r_[steps[j - 6: j - 1], steps[j: j + 5]]
            assert steps[j - 1] <= 1.5 * around.max() + 1e-7


def test_scale_by_segment_number_and_a_new_goal(demo_files, tmp_path):
    rec = load_recording(demo_files["mat"])
    truth = read_labels(demo_files["mat"], int(np.floor(rec.duration * 20 + 1e-9)) + 1, 20.0)
    seq = DMPSequence().fit(rec, truth)
    scales = parse_scales(["2=0.5"], seq_labels(seq))
    assert scales == {1: 0.5}
    half = seq.reproduce(scales)
    tilt = seq.primitives_[1]
    a, b = tilt.first, tilt.last
    base = rotation_angle(seq.reproduction_.q[a:b + 1], seq.reproduction_.q[a]).max()
    got = rotation_angle(half.q[a:b + 1], half.q[a]).max()
    assert 0.4 <= got / base <= 0.6
    assert np.allclose(half.p[: tilt.first + 1], seq.reproduction_.p[: tilt.first + 1])  # before: as learned
    goal = seq.demonstration_.p[-1] + np.array([0.0, 0.05, 0.0])
    moved = seq.reproduce(goals=parse_goals(["pull=" + ",".join(map(str, goal))], seq_labels(seq)))
    assert np.linalg.norm(moved.p[-1] - goal) < 3e-3
    # deterministic, and scale 1 is the learned reproduction itself
    assert np.array_equal(seq.reproduce({0: 1.0}).p, seq.reproduction_.p)


def seq_labels(seq):
    return [p.label for p in seq.primitives_]


def test_segments_from_a_segment_json(demo_files, tmp_path):
    code, stdout, err = cli("segment", str(demo_files["sqlite3"]), "--method", "rules", "--format", "json")
    assert code == 0, err
    seg_file = tmp_path / "seg.json"
    seg_file.write_text(stdout)
    code, stdout, err = cli("dmp", str(demo_files["sqlite3"]), "--out", str(tmp_path / "o"), "--segments",
                            str(seg_file), "--no-plot")
    assert code == 0, err
    doc = json.loads((tmp_path / "o" / "demo_ros2.dmp.json").read_text())
    want = Segmentation.from_dict(json.loads(seg_file.read_text()))
    assert [p["label"] for p in doc["primitives"]] == want.labels
    assert doc["segmentation"] == {"source": "file", "file": "seg.json", "method": "rules"}


@pytest.mark.parametrize("extra, needle", [
    (["--scale", "swing=2"], "no segment is labelled 'swing'"),
    (["--scale", "twist=abc"], "not a number"),
    (["--scale", "twist"], "LABEL=VALUE"),
    (["--scale", "7=2"], "there are 3 segments"),
    (["--scale", "twist=-1"], "between 0 and"),
    (["--goal", "pull=1,2"], "expected 3"),
    (["--weights-per-s", "0"], "must be positive"),
    (["--smooth", "nan"], "--smooth must be between"),
])
def test_bad_options_are_one_line_errors(demo_files, tmp_path, extra, needle):
    out = tmp_path / "o"
    code, _, err = cli("dmp", str(demo_files["mat"]), "--out", str(out), "--no-plot", *extra)
    assert code == 2 and one_error(err), err
    assert needle in err
    if extra[0] in ("--scale", "--goal"):  # checked against the recording's segments: names it
        assert str(demo_files["mat"]) in err.splitlines()[-1]
    assert not out.exists() or not any(out.iterdir())


def test_bad_inputs_are_one_line_errors(demo_files, tmp_path):
    vel = tmp_path / "v.csv"
    assert cli("preprocess", str(demo_files["mat"]), "-o", str(vel))[0] == 0
    code, _, err = cli("dmp", str(vel), "--out", str(tmp_path / "o"))
    assert code == 2 and "velocity table" in err and one_error(err)
    seg = tmp_path / "short.json"
    seg.write_text(json.dumps({"recording": "x", "method": "m", "rate_hz": 20.0, "n_samples": 10,
                               "segments": [{"label": "pull", "start": 0, "end": 9}]}))
    code, _, err = cli("dmp", str(demo_files["mat"]), "--out", str(tmp_path / "o"), "--segments", str(seg))
    assert code == 2 and "covers 10 samples" in err and one_error(err)
    not_dir = tmp_path / "file"
    not_dir.write_text("x")
    code, _, err = cli("dmp", str(demo_files["mat"]), "--out", str(not_dir))
    assert code == 2 and "--out must be a directory" in err
    assert not (tmp_path / "o").exists()


def test_a_segment_too_short_for_a_primitive_is_refused(demo_files):
    rec = load_recording(demo_files["mat"])
    n = int(np.floor(rec.duration * 1000 + 1e-9)) + 1
    seg = Segmentation.from_times([("twist", 0, 1.0), ("pull", 1.0, 1.001), ("tilt", 1.001, rec.duration)], n, 1000.0)
    with pytest.raises(PicksegError, match="segment 2 \\(pull\\) is too short"):
        DMPSequence().fit(rec, seg)


def test_the_readme_example(tmp_path):
    """scripts/example_bag.py and the README's commands, with what the README says they print."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("example_bag", root / "scripts" / "example_bag.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    with contextlib.redirect_stdout(io.StringIO()):
        assert mod.main([str(tmp_path / "ex")]) == 0
    readme = (root / "README.md").read_text(encoding="utf-8")
    code, seg_bag, err = cli("segment", str(tmp_path / "ex" / "pick.bag"))
    assert code == 0, err
    assert f"pickseg segment ex/pick.bag               # → {seg_bag.strip()}" in readme
    code, seg_rtde, err = cli("segment", str(tmp_path / "ex" / "pick_rtde.csv"))
    assert code == 0 and seg_rtde == seg_bag, err
    code, out, err = cli("dmp", str(tmp_path / "ex" / "pick.bag"), "--out", str(tmp_path / "t15"),
                         "--scale", "twist=1.5", "--no-plot")
    assert code == 0, err
    doc = json.loads((tmp_path / "t15" / "pick.dmp.json").read_text())
    (t0, t1), (d0, d1) = doc["primitives"][0]["changed"]["turn_deg"], doc["primitives"][2]["changed"]["travel_mm"]
    assert 1.35 <= t1 / t0 <= 1.65 and 0.9 <= d1 / d0 <= 1.1
    assert f"turn {t0:.1f}° → {t1:.1f}°" in out
    code, seg_repro, err = cli("segment", str(tmp_path / "t15" / "pick.reproduction.csv"))
    assert code == 0 and [s.split(" (")[0] for s in seg_repro.split(", ")] == ["twist", "tilt", "pull"]


def test_a_primitive_started_elsewhere_moves_as_demonstrated_from_there(demo_files):
    """Re-anchoring is a symmetry: a shifted, turned start gives the same motion shifted and turned."""
    from pickseg.preprocess.quaternion import from_axis_angle, qmul

    rec = load_recording(demo_files["mat"])
    truth = read_labels(demo_files["mat"], int(np.floor(rec.duration * 20 + 1e-9)) + 1, 20.0)
    seq = DMPSequence().fit(rec, truth)
    prim = seq.primitives_[0]
    y0 = seq.smoothed_.y[prim.first]
    base, _ = prim.run(y0, np.zeros(6))
    turn = from_axis_angle(np.array([0.3, 0.9, -0.2]), 0.7)
    y1 = np.r_[y0[:3] + [0.1, -0.05, 0.2], qmul(y0[3:], turn)]  # start turned by `turn` (right-multiplied)
    moved, _ = prim.run(y1, np.zeros(6))
    assert np.allclose(moved[:, :3] - y1[:3], base[:, :3] - y0[:3], atol=1e-6)
    want_q = qmul(base[:, 3:], np.broadcast_to(turn, (len(base), 4)))
    assert np.allclose(np.abs(np.sum(moved[:, 3:] * want_q, axis=1)), 1.0, atol=1e-8)
    # and a scale of 2 doubles the travel from the start
    doubled, _ = prim.run(y0, np.zeros(6), scale=2.0)
    assert np.allclose(doubled[:, :3] - y0[:3], 2 * (base[:, :3] - y0[:3]), atol=1e-6)

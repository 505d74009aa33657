"""Loaders, sidecars, atomic writes and dataset discovery of pickseg.io."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from _paths import REAL_DATA
from pickseg.errors import PicksegError
from pickseg.io import (
    Dataset, atomic_write_text, find_recordings, labels_path, load_dataset, load_motion,
    load_recording, read_labels, velocity_csv_text, write_labels, write_velocity_csv,
)
from pickseg.preprocess.quaternion import from_axis_angle
from pickseg.types import Motion, Segment, Segmentation

REAL = REAL_DATA
REAL_POSE = sorted(p for p in REAL.glob("*.mat") if not p.name.startswith("p-only"))
REAL_PONLY = sorted(REAL.glob("p-only_*.mat"))
SRC = Path(__file__).resolve().parents[1] / "src"


def pose(n: int = 1000, rate: float = 500.0, t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """t (n,) and x (n, 7): a slow ramp in position, a rotation about a tilted axis."""
    t = t0 + np.arange(n) / rate
    p = np.column_stack([0.1 * t, 0.02 * np.sin(t), np.full(n, 0.3)])
    q = from_axis_angle(np.array([0.3, -0.5, 0.8]), 0.4 * (t - t0) + 0.2)
    return t, np.hstack([p, q])


def write_csv(path: Path, t: np.ndarray, x: np.ndarray, order=None, extra=False) -> Path:
    cols = ["t", "px", "py", "pz", "qw", "qx", "qy", "qz"]
    data = np.column_stack([t, x])
    order = order or list(range(8))
    header = [cols[i] for i in order] + (["note"] if extra else [])
    lines = [" , ".join(header)]
    for row in data:
        cells = [repr(float(row[i])) for i in order] + (["free text"] if extra else [])
        lines.append(", ".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(SRC))
    return subprocess.run([sys.executable, "-m", "pickseg", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=60)


# --- loaders, one per format ------------------------------------------------------------------


def test_mat_loader_reads_t_and_x(tmp_path):
    t, x = pose()
    f = tmp_path / "a.mat"
    scipy.io.savemat(f, {"t": t[:, None], "x": x, "p": x[:, :3]})
    rec = load_recording(f)
    assert rec.p.shape == (1000, 3) and rec.q.shape == (1000, 4)
    np.testing.assert_allclose(rec.t, t)
    np.testing.assert_allclose(rec.p, x[:, :3])
    np.testing.assert_allclose(rec.q, x[:, 3:])
    assert rec.repairs == [] and rec.path == f


def test_mat_loader_accepts_row_time_and_transposed_pose(tmp_path):
    t, x = pose()
    f = tmp_path / "b.mat"
    scipy.io.savemat(f, {"t": t[None, :], "x": x.T})
    rec = load_recording(f)
    np.testing.assert_allclose(rec.p, x[:, :3])
    assert any("transposed" in r for r in rec.repairs)


def test_npz_loader(tmp_path):
    t, x = pose()
    f = tmp_path / "c.npz"
    np.savez(f, t=t, x=x)
    rec = load_recording(f)
    np.testing.assert_allclose(rec.q, x[:, 3:])


def test_npz_refuses_pickled_objects(tmp_path):
    f = tmp_path / "evil.npz"
    np.savez(f, t=np.arange(10.0), x=np.array([{"a": 1}] * 10, dtype=object))
    with pytest.raises(PicksegError, match="not a readable .npz"):
        load_recording(f)


def test_csv_any_column_order_whitespace_and_extra_columns(tmp_path):
    t, x = pose()
    f = write_csv(tmp_path / "d.csv", t, x, order=[4, 0, 3, 1, 2, 7, 5, 6], extra=True)
    rec = load_recording(f)
    np.testing.assert_allclose(rec.p, x[:, :3])
    np.testing.assert_allclose(rec.q, x[:, 3:])


def test_csv_missing_columns_are_named(tmp_path):
    f = tmp_path / "e.csv"
    f.write_text("t,px,py,qw,qx,qy\n0,0,0,1,0,0\n")
    with pytest.raises(PicksegError, match="missing columns pz, qz"):
        load_recording(f)


def test_csv_text_in_number_column_names_line(tmp_path):
    t, x = pose(300)
    f = write_csv(tmp_path / "f.csv", t, x)
    lines = f.read_text().splitlines()
    cells = lines[7].split(",")
    cells[2] = " oops"
    lines[7] = ",".join(cells)
    f.write_text("\n".join(lines))
    with pytest.raises(PicksegError, match=r"line 8: column py holds 'oops'"):
        load_recording(f)


def test_velocity_table_loads_as_motion_with_rate_from_t(tmp_path):
    n = 60
    v = np.random.default_rng(0).normal(size=(n, 6))
    m = Motion(t=np.arange(n) / 50.0, v=v[:, :3], w=v[:, 3:], rate_hz=50.0)
    f = write_velocity_csv(tmp_path / "v.csv", m)
    got = load_motion(f, rate_hz=20.0)  # auto-detected; rate read from t, not the default 20
    assert got.rate_hz == pytest.approx(50.0)
    np.testing.assert_allclose(got.velocity, v, rtol=1e-8)
    assert got.p is None


def test_velocity_table_without_t_uses_given_rate(tmp_path):
    f = tmp_path / "v.csv"
    rows = "\n".join(",".join(["0.1"] * 6) for _ in range(20))
    f.write_text("p_1,p_2,p_3,w_1,w_2,w_3\n" + rows + "\n")
    m = load_motion(f, input="velocity", rate_hz=10.0)
    assert m.rate_hz == 10.0 and len(m) == 20 and m.t[-1] == pytest.approx(1.9)


def test_pose_input_refuses_velocity_table_with_hint(tmp_path):
    f = tmp_path / "v.csv"
    f.write_text("p_1,p_2,p_3,w_1,w_2,w_3\n" + "0,0,0,0,0,0\n" * 20)
    with pytest.raises(PicksegError, match="use `input=velocity`"):  # the parameter; the CLI's flag:
        load_motion(f, input="pose")
    from pickseg.cli.common import cli_text

    assert cli_text("not poses; use `input=velocity`") == "not poses; use --input velocity"


def test_velocity_csv_round_trip_precision(tmp_path):
    t, x = pose()
    f = tmp_path / "r.npz"
    np.savez(f, t=t, x=x)
    m = load_motion(f)
    back = load_motion(write_velocity_csv(tmp_path / "r.csv", m))
    assert velocity_csv_text(m).splitlines()[0] == "t,p_1,p_2,p_3,w_1,w_2,w_3"
    np.testing.assert_allclose(back.velocity, m.velocity, rtol=1e-8, atol=1e-15)
    assert back.rate_hz == pytest.approx(20.0)


# --- repairs ----------------------------------------------------------------------------------


def test_repairs_sign_flips_norms_duplicates_offset_and_nans(tmp_path):
    t, x = pose(1000, t0=12.5)
    x[100:200, 3:] *= -1  # sign flips
    x[300, 3:] *= 1.01  # non-unit
    t = np.insert(t, 400, t[400])  # duplicate stamp, same pose
    x = np.insert(x, 400, x[400], axis=0)
    x[600, 0] = np.nan  # a few NaNs
    x[601, 4] = np.inf
    f = tmp_path / "g.mat"
    scipy.io.savemat(f, {"t": t[:, None], "x": x})
    rec = load_recording(f)
    text = "; ".join(rec.repairs)
    for phrase in ("sign flips", "normalised 1 non-unit", "duplicate time", "shifted time", "interpolated 2"):
        assert phrase in text
    assert rec.t[0] == 0 and np.all(np.diff(rec.t) > 0) and len(rec) == 1000
    np.testing.assert_allclose(np.linalg.norm(rec.q, axis=1), 1.0, atol=1e-12)
    ref_t, ref_x = pose(1000, t0=12.5)
    np.testing.assert_allclose(rec.t, ref_t - 12.5, atol=1e-12)
    np.testing.assert_allclose(rec.p, ref_x[:, :3], atol=1e-7)  # one NaN sample interpolated
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", rec.q, ref_x[:, 3:])), 1.0, atol=1e-6)
    assert np.all(np.einsum("ij,ij->i", rec.q[1:], rec.q[:-1]) > 0)


def test_unit_quaternions_within_tolerance_are_not_reported(tmp_path):
    t, x = pose()
    x[:, 3:] *= 1 + 5e-7
    f = tmp_path / "h.npz"
    np.savez(f, t=t, x=x)
    rec = load_recording(f)
    assert rec.repairs == []
    np.testing.assert_allclose(np.linalg.norm(rec.q, axis=1), 1.0, atol=1e-14)


def test_dropped_samples_keep_their_real_time_stamps(tmp_path):
    t, x = pose()
    keep = np.ones(len(t), bool)
    keep[[50, 51, 300, 777]] = False
    f = tmp_path / "i.npz"
    np.savez(f, t=t[keep], x=x[keep])
    rec = load_recording(f)
    np.testing.assert_allclose(rec.t, t[keep])
    assert rec.repairs == []


# --- real UR recordings -----------------------------------------------------------------------


@pytest.mark.skipif(not REAL.exists(), reason="real recordings not present")
def test_real_files_are_all_there():
    assert len(REAL_POSE) == 13 and len(REAL_PONLY) == 6


@pytest.mark.parametrize("path", REAL_POSE, ids=lambda p: p.name)
def test_real_pose_recordings_load(path):
    rec = load_recording(path)
    raw = scipy.io.loadmat(path)
    assert rec.p.shape == (raw["x"].shape[0], 3) and rec.q.shape == (raw["x"].shape[0], 4)
    assert rec.t[0] == 0.0 and np.all(np.diff(rec.t) > 0)
    np.testing.assert_allclose(np.linalg.norm(rec.q, axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(rec.p, raw["x"][:, :3])


@pytest.mark.parametrize("path", REAL_PONLY, ids=lambda p: p.name)
def test_real_p_only_recordings_refuse(path):
    with pytest.raises(PicksegError, match="no orientation") as exc:
        load_recording(path)
    assert exc.value.path == str(path)


@pytest.mark.parametrize("path", REAL_POSE + REAL_PONLY, ids=lambda p: p.name)
def test_real_recordings_via_cli(path, tmp_path):
    out = tmp_path / "v.csv"
    r = run_cli("preprocess", str(path), "-o", str(out))
    assert "Traceback" not in r.stderr
    if path.name.startswith("p-only"):
        assert r.returncode == 2
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("pickseg: error: ")
        assert path.name in lines[0] and "no orientation" in lines[0]
        assert not out.exists()
    else:
        assert r.returncode == 0, r.stderr
        rows = out.read_text().splitlines()
        assert rows[0] == "t,p_1,p_2,p_3,w_1,w_2,w_3"
        data = np.loadtxt(out, delimiter=",", skiprows=1)
        duration = scipy.io.loadmat(path)["t"].ravel()[-1]
        assert data.shape == (int(np.floor(duration * 20 + 1e-9)) + 1, 7)
        np.testing.assert_allclose(np.diff(data[:, 0]), 0.05, atol=1e-9)
        assert np.all(np.isfinite(data))


def test_cli_preprocess_writes_stdout_when_no_output():
    r = run_cli("preprocess", str(REAL_POSE[0]))
    assert r.returncode == 0 and r.stdout.startswith("t,p_1,p_2,p_3,w_1,w_2,w_3\n")
    assert len(r.stdout.splitlines()) > 10


# --- labels sidecars --------------------------------------------------------------------------


def test_labels_path_next_to_recording():
    assert labels_path("/d/seq_01.mat") == Path("/d/seq_01.labels.json")
    assert labels_path("/d/seq.v2.csv") == Path("/d/seq.v2.labels.json")
    assert labels_path("/d/seq_01.labels.json") == Path("/d/seq_01.labels.json")


def test_labels_round_trip_and_contract_example(tmp_path):
    rec = tmp_path / "seq_01.mat"
    labels_path(rec).write_text(json.dumps({"segments": [
        {"label": "twist", "start_s": 0.0, "end_s": 3.1},
        {"label": "tilt", "start_s": 3.15, "end_s": 5.6},
        {"label": "pull", "start_s": 5.65, "end_s": 8.5}]}))
    seg = read_labels(rec, 171, 20.0)
    assert [(s.label, s.start, s.end) for s in seg.segments] == [("twist", 0, 62), ("tilt", 63, 112), ("pull", 113, 170)]
    assert seg.recording == "seq_01.mat"
    write_labels(rec, seg)
    again = read_labels(rec, 171, 20.0)
    assert again.segments == seg.segments
    doc = json.loads(labels_path(rec).read_text())
    assert doc["segments"][0] == {"label": "twist", "start_s": 0.0, "end_s": 3.15}
    assert doc["segments"][-1]["end_s"] == 8.5


def test_read_labels_none_without_sidecar(tmp_path):
    assert read_labels(tmp_path / "x.mat", 10, 20.0) is None


@pytest.mark.parametrize("doc, msg", [
    ("{not json", "not valid JSON"),
    ('{"segs": []}', "expected"),
    ('{"segments": []}', "empty"),
    ('{"segments": [{"label": "grab it", "start_s": 0, "end_s": 1}]}', "'grab it' may hold only letters"),
    ('{"segments": [{"label": "", "start_s": 0, "end_s": 1}]}', "label is empty"),
    ('{"segments": [{"label": "None", "start_s": 0, "end_s": 1}]}', "spelled 'none'"),
    ('{"segments": [{"label": "pull", "start_s": 0, "end_s": 2}, {"label": "tilt", "start_s": 1.9, "end_s": 3}]}',
     "segment 1 .tilt. starts at 1.9 s, before segment 0 .pull. ends at 2.0 s: segments must not overlap"),
    ('{"segments": [{"label": "pull", "start_s": 0, "end_s": 2}, {"label": "tilt", "start_s": 2, "end_s": 5.1}]}',
     r"segment 1 .tilt. ends at 5.1 s, past the end of the recording .4.95 s."),
    ('{"segments": [{"label": "pull", "start_s": NaN, "end_s": 1}]}', "finite number"),
    ('{"segments": [{"label": "pull", "start_s": "0", "end_s": 1}]}', "finite number"),
    ('{"segments": [{"label": "pull", "start_s": 2, "end_s": 1}]}', "before start_s"),
    ('{"segments": [{"label": "pull", "start_s": 2, "end_s": 3}, {"label": "tilt", "start_s": 1, "end_s": 2}]}',
     "sorted"),
])
def test_bad_labels_name_the_sidecar(tmp_path, doc, msg):
    side = tmp_path / "r.labels.json"
    side.write_text(doc)
    with pytest.raises(PicksegError, match=msg) as exc:
        read_labels(tmp_path / "r.mat", 100, 20.0)
    assert exc.value.path == str(side)


# --- atomic writes ----------------------------------------------------------------------------


def test_atomic_write_replaces_and_leaves_no_temp(tmp_path):
    f = tmp_path / "sub" / "out.txt"
    atomic_write_text(f, "one")
    atomic_write_text(f, "two")
    assert f.read_text() == "two"
    assert sorted(p.name for p in f.parent.iterdir()) == ["out.txt"]
    assert (f.stat().st_mode & 0o777) == 0o666 & ~_umask()


def test_atomic_write_failure_keeps_old_content(tmp_path, monkeypatch):
    f = tmp_path / "out.txt"
    f.write_text("old")

    def boom(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(PicksegError, match="No space left"):
        atomic_write_text(f, "new")
    assert f.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


# --- datasets ---------------------------------------------------------------------------------


def test_find_recordings_natural_sort_and_filters(tmp_path):
    for name in ["seq_10.mat", "seq_2.mat", "seq_1.csv", "seq_3.npz", "seq_2.labels.json", "notes.txt",
                 ".seq_4.mat.tmp", ".hidden.mat"]:
        (tmp_path / name).write_text("x")
    (tmp_path / "dir.mat").mkdir()
    assert [p.name for p in find_recordings(tmp_path)] == ["seq_1.csv", "seq_2.mat", "seq_3.npz", "seq_10.mat"]


def test_load_dataset_split_and_flat(tmp_path):
    (tmp_path / "train").mkdir()
    (tmp_path / "test").mkdir()
    (tmp_path / "train" / "pull_1.mat").write_text("x")
    (tmp_path / "test" / "seq_1.mat").write_text("x")
    ds = load_dataset(tmp_path)
    assert isinstance(ds, Dataset) and ds.root == tmp_path
    assert [p.name for p in ds.train] == ["pull_1.mat"] and [p.name for p in ds.test] == ["seq_1.mat"]
    flat = tmp_path / "flat"
    flat.mkdir()
    (flat / "a.csv").write_text("x")
    ds = load_dataset(flat)
    assert ds.train == [] and [p.name for p in ds.test] == ["a.csv"]


def test_load_dataset_refuses_empty_and_missing(tmp_path):
    with pytest.raises(PicksegError, match="no recordings"):
        load_dataset(tmp_path)
    with pytest.raises(PicksegError, match="no such directory"):
        load_dataset(tmp_path / "nope")


def test_segmentation_written_by_write_labels_is_contiguous(tmp_path):
    seg = Segmentation([Segment("pull", 0, 9), Segment("swing", 10, 10), Segment("twist", 11, 30)], 31, 20.0)
    write_labels(tmp_path / "z.npz", seg)
    assert read_labels(tmp_path / "z.npz", 31, 20.0).segments == seg.segments


# --- review fixes: npz sniffing, rounded velocity rate, sidecar spans past the end, time gaps ----


def test_text_file_named_npz_is_not_a_zip_archive(tmp_path):
    f = tmp_path / "rec.npz"
    f.write_text("t,px,py,pz,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n")
    with pytest.raises(PicksegError) as exc:
        load_recording(f)
    assert exc.value.message == "not an .npz (zip) archive"


def test_long_reasons_are_cut_at_a_word_boundary():
    from pickseg.io.mat import shorten

    msg = ("This file contains pickled (object) data. If you trust the file you can load it unsafely "
           "using the `allow_pickle=` keyword argument or `pickle.load()`.")
    short = shorten(msg)
    assert len(short) <= 120 and short.endswith("…")
    assert msg.startswith(short[:-1]) and msg[len(short) - 1] == " "  # the cut falls before a space
    assert shorten("short reason") == "short reason"


def test_velocity_rate_from_t_is_rounded_and_a_different_given_rate_is_reported(tmp_path):
    n = 60
    v = np.random.default_rng(0).normal(size=(n, 6))
    f = write_velocity_csv(tmp_path / "v.csv", Motion(t=np.arange(n) / 20.0, v=v[:, :3], w=v[:, 3:], rate_hz=20.0))
    same = load_motion(f, input="velocity", rate_hz=20.0)
    assert same.rate_hz == 20.0 and same.repairs == []  # exactly, not 20.000000000000014
    assert json.dumps({"rate_hz": same.rate_hz}) == '{"rate_hz": 20.0}'
    near = load_motion(f, input="velocity", rate_hz=20.1)  # within 1 %: nothing to say
    assert near.rate_hz == 20.0 and near.repairs == []
    other = load_motion(f, input="velocity", rate_hz=50.0)
    assert other.rate_hz == 20.0
    assert other.repairs == ["used the t column's rate 20 Hz, not the given 50 Hz"]


def test_segmentation_from_times_drops_spans_that_start_past_the_end():
    spans = [("pull", 0.0, 1.0), ("tilt", 1.0, 1.5), ("slide", 1.5, 4.0), ("twist", 4.0, 5.0)]
    seg = Segmentation.from_times(spans, n_samples=20, rate_hz=20.0)  # the recording ends at 0.95 s
    assert [(s.label, s.start, s.end) for s in seg.segments] == [("pull", 0, 19)]
    seg = Segmentation.from_times(spans, n_samples=21, rate_hz=20.0)  # tilt starts on the last sample
    assert [(s.label, s.start, s.end) for s in seg.segments] == [("pull", 0, 19), ("tilt", 20, 20)]
    # starts that collapse onto each other near the end keep one sample each, or are dropped
    spans = [("pull", 0.0, 0.9), ("tilt", 0.9, 0.92), ("slide", 0.92, 0.94), ("twist", 0.94, 1.0)]
    seg = Segmentation.from_times(spans, n_samples=19, rate_hz=20.0)
    assert [(s.label, s.start, s.end) for s in seg.segments] == [("pull", 0, 17), ("tilt", 18, 18)]


def test_segmentation_from_times_is_always_contiguous_and_covering():
    rng = np.random.default_rng(7)
    labels = ["pull", "tilt", "slide", "twist"]
    for _ in range(300):
        k = int(rng.integers(1, 6))
        starts = np.sort(rng.uniform(0, 3.0, k))
        spans = [(labels[i % 4], float(a), float(a) + 0.1) for i, a in enumerate(starts)]
        n = int(rng.integers(1, 50))
        seg = Segmentation.from_times(spans, n_samples=n, rate_hz=20.0)  # the constructor checks tiling
        assert seg.segments[0].start == 0 and seg.segments[-1].end == n - 1
        assert all(b.start == a.end + 1 for a, b in zip(seg.segments, seg.segments[1:]))


def test_long_time_gap_is_reported_as_a_repair(tmp_path):
    t, x = pose(1000, rate=100.0)
    t[600:] += 2.5  # a 2.51 s hole
    t[800:] += 1.2  # and a 1.21 s one
    rec = load_recording(write_csv(tmp_path / "g.csv", t, x))
    assert "2 gap(s) in the time stamps, the longest 2.51 s: interpolated across" in rec.repairs
    t, x = pose(1000, rate=100.0)
    t[600:] += 0.9  # under a second: silent
    assert not any("gap" in r for r in load_recording(write_csv(tmp_path / "h.csv", t, x)).repairs)

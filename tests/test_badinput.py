"""The bad-input catalogue: every refusal is exit 2 with one 'pickseg: error: FILE: …' line.

Each case builds one broken input in tmp_path and runs the real command line on it; then
hypothesis throws random bytes and random arrays at the loaders, where only PicksegError may
escape and anything accepted must satisfy the Recording invariants.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from _paths import REAL_DATA
from pickseg.errors import PicksegError
from pickseg.io import load_motion, load_recording, read_labels
from pickseg.preprocess.quaternion import from_axis_angle
from pickseg.types import Recording, Segmentation

SRC = Path(__file__).resolve().parents[1] / "src"
REAL_PONLY = REAL_DATA / "p-only_test1_demo.mat"


def pose(n: int = 1000, rate: float = 500.0) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) / rate
    q = from_axis_angle(np.array([0.0, 1.0, 0.2]), 0.5 * t)
    return t, np.hstack([np.column_stack([0.1 * t, 0 * t, 0 * t + 0.2]), q])


def mat(tmp: Path, name: str = "rec.mat", **arrays) -> Path:
    f = tmp / name
    scipy.io.savemat(f, arrays)
    return f


def csv(tmp: Path, text: str, name: str = "rec.csv") -> Path:
    f = tmp / name
    f.write_text(text)
    return f


def good_csv_text(n: int = 300) -> str:
    t, x = pose(n)
    rows = "\n".join(",".join(repr(float(v)) for v in r) for r in np.column_stack([t, x]))
    return "t,px,py,pz,qw,qx,qy,qz\n" + rows + "\n"


def _with_nans(n_bad: int, run: bool, n: int = 5000):
    t, x = pose(n)
    idx = np.arange(1000, 1000 + n_bad) if run else np.linspace(100, n - 100, n_bad).astype(int)
    x[idx, 1] = np.nan
    return t[:, None], x


def _truncated_mat(tmp: Path) -> Path:
    t, x = pose()
    full = mat(tmp, "full.mat", t=t[:, None], x=x).read_bytes()
    f = tmp / "rec.mat"
    f.write_bytes(full[: len(full) // 2])
    return f


def _truncated_npz(tmp: Path) -> Path:
    t, x = pose()
    np.savez(tmp / "full.npz", t=t, x=x)
    f = tmp / "rec.npz"
    f.write_bytes((tmp / "full.npz").read_bytes()[:3000])
    return f


def _hdf5_mat(tmp: Path) -> Path:
    head = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    f = tmp / "rec.mat"
    f.write_bytes(head.ljust(512, b" ") + b"\x89HDF\r\n\x1a\n" + bytes(600))
    return f


def _backwards(tmp: Path) -> Path:
    t, x = pose()
    t[500] = t[400]
    return mat(tmp, t=t[:, None], x=x)


def _zero_quat(tmp: Path) -> Path:
    t, x = pose()
    x[10, 3:] = 0
    return mat(tmp, t=t[:, None], x=x)


def _npy_as_npz(tmp: Path) -> Path:
    np.save(tmp / "a.npy", np.zeros((10, 8)))
    f = tmp / "rec.npz"
    os.replace(tmp / "a.npy", f)
    return f


def _pickled_npz(tmp: Path) -> Path:
    f = tmp / "rec.npz"
    np.savez(f, t=np.arange(1000) / 500, x=np.array([None] * 1000, dtype=object))
    return f


def _velocity_with_nan(tmp: Path) -> Path:
    rows = ["0.05,0.1,0,0,0,0,0"] * 20
    rows[7] = "0.4,nan,0,0,0,0,0"
    return csv(tmp, "t,p_1,p_2,p_3,w_1,w_2,w_3\n" + "\n".join(rows) + "\n")


def _text_cell(tmp: Path) -> Path:
    lines = good_csv_text().splitlines()
    cells = lines[5].split(",")
    cells[1] = "abc"  # the px cell of file line 6
    lines[5] = ",".join(cells)
    return csv(tmp, "\n".join(lines) + "\n")


def _truncated_csv(tmp: Path) -> Path:
    text = good_csv_text()
    return csv(tmp, text[: len(text) // 2 + 7])


t0, x0 = pose()


def _with_frame(tmp: Path, text: str) -> Path:
    """A good recording, and next to it the frame file f.json holding ``text``."""
    csv(tmp, text, "f.json")
    return mat(tmp, t=t0[:, None], x=x0)

# (id, build(tmp) -> path, extra CLI args, phrase the error must contain)
CATALOGUE = [
    ("missing-file", lambda d: d / "nope.mat", [], "no such file"),
    ("directory", lambda d: (d / "rec.mat").mkdir() or d / "rec.mat", [], "is a directory"),
    ("empty-mat", lambda d: csv(d, "", "rec.mat"), [], "is empty"),
    ("empty-csv", lambda d: csv(d, ""), [], "is empty"),
    ("blank-csv", lambda d: csv(d, "\n\n  \n"), [], "is empty"),
    ("truncated-mat", _truncated_mat, [], "not a readable MATLAB v5 file"),
    ("truncated-npz", _truncated_npz, [], "not an .npz (zip) archive"),
    ("text-named-npz", lambda d: csv(d, good_csv_text(), "rec.npz"), [], "not an .npz (zip) archive"),
    ("random-bytes-mat", lambda d: (d / "rec.mat").write_bytes(np.random.default_rng(1).bytes(4096)) and d / "rec.mat",
     [], "not a readable MATLAB v5 file"),
    ("random-bytes-npz", lambda d: (d / "rec.npz").write_bytes(np.random.default_rng(2).bytes(4096)) and d / "rec.npz",
     [], "not an .npz (zip) archive"),
    ("random-bytes-csv", lambda d: (d / "rec.csv").write_bytes(np.random.default_rng(3).bytes(4096)) and d / "rec.csv",
     [], "not a"),
    ("latin1-csv", lambda d: (d / "rec.csv").write_bytes("t,px,caf\xe9\n".encode("latin-1")) and d / "rec.csv",
     [], "not a UTF-8 text CSV"),
    ("unknown-extension", lambda d: csv(d, good_csv_text(), "rec.txt"), [], "supported: .mat, .csv, .npz"),
    ("no-extension", lambda d: csv(d, good_csv_text(), "rec"), [], "unknown file type"),
    ("matlab-v7.3", _hdf5_mat, [], "v7.3 (HDF5)"),
    ("missing-t", lambda d: mat(d, x=x0), [], "no time variable t"),
    ("missing-x", lambda d: mat(d, t=t0[:, None], pose=x0), [], "no pose variable x"),
    ("p-only", lambda d: mat(d, t=t0[:, None], p=x0[:, :3]), [], "no orientation"),
    ("x-6-columns", lambda d: mat(d, t=t0[:, None], x=x0[:, :6]), [], "x has 6 columns, expected 7"),
    ("x-3d", lambda d: mat(d, t=t0[:, None], x=x0.reshape(10, 100, 7)), [], "expected N×7"),
    ("t-matrix", lambda d: mat(d, t=np.column_stack([t0, t0]), x=x0), [], "t has shape 1000×2"),
    ("length-mismatch", lambda d: mat(d, t=t0[:900, None], x=x0), [], "t has 900 samples but x has 1000"),
    ("x-text", lambda d: mat(d, t=t0[:, None], x="hello"), [], "x is not a numeric array"),
    ("x-complex", lambda d: mat(d, t=t0[:, None], x=x0 * 1j), [], "complex"),
    ("x-cell", lambda d: mat(d, t=t0[:, None], x=np.array([[1.0], "a"], dtype=object)), [], "not a numeric array"),
    ("nan-too-many", lambda d: mat(d, **dict(zip("tx", _with_nans(150, run=False)))), [], "at most 2 %"),
    ("nan-long-gap", lambda d: mat(d, **dict(zip("tx", _with_nans(60, run=True)))), [], "cannot be interpolated"),
    ("all-nan", lambda d: mat(d, t=t0[:, None], x=np.full_like(x0, np.nan)), [], "every sample is NaN"),
    ("time-backwards", _backwards, [], "time goes backwards at sample 500"),
    ("zero-quaternion", _zero_quat, [], "quaternion at sample 10 has zero norm"),
    ("too-short-duration", lambda d: mat(d, t=t0[:150, None], x=x0[:150]), [], "too short to segment"),
    ("too-few-samples", lambda d: mat(d, t=np.array([[0.0], [0.3], [0.6], [0.9]]), x=x0[:4]), [], "too short"),
    ("huge-positions", lambda d: mat(d, t=t0[:, None], x=np.c_[x0[:, :3] + 1e300, x0[:, 3:]]), [], "must be in metres"),
    ("time-in-ms", lambda d: mat(d, t=np.arange(20000.0)[:, None] * 2.0, x=np.tile(x0[:1], (20000, 1))), [],
     "is it in milliseconds?"),
    ("rate-absurd", lambda d: mat(d, t=t0[:, None], x=x0), ["--rate", "1e9"], "would give more than"),
    ("csv-no-header", lambda d: csv(d, "\n".join(good_csv_text().splitlines()[1:])), [], "no header row"),
    ("csv-missing-columns", lambda d: csv(d, "t,px,py,pz,qw\n0,0,0,0,1\n"), [], "missing columns qx, qy, qz"),
    ("csv-text-cell", _text_cell, [], "line 6: column px holds 'abc'"),
    ("csv-truncated-row", _truncated_csv, [], "fields, the header has 8"),
    ("csv-header-only", lambda d: csv(d, "t,px,py,pz,qw,qx,qy,qz\n"), [], "no data rows"),
    ("csv-duplicate-column", lambda d: csv(d, "t,px,px,py,pz,qw,qx,qy,qz\n"), [], "appears more than once"),
    ("npy-named-npz", _npy_as_npz, [], "single .npy array"),
    ("pickled-npz", _pickled_npz, [], "not a readable .npz"),
    ("velocity-nan", _velocity_with_nan, [], "line 9: velocity is missing, NaN"),
    ("velocity-from-mat", lambda d: mat(d, t=t0[:, None], x=x0), ["--input", "velocity"], "must be a .csv"),
    ("frame-on-velocity", lambda d: csv(d, "p_1,p_2,p_3,w_1,w_2,w_3\n" + "0,0,0,0,0,0\n" * 20),
     ["--frame", "initial"], "--frame needs poses"),
    ("frame-3-numbers", lambda d: mat(d, t=t0[:, None], x=x0), ["--frame", "1,2,3"], "7 numbers"),
    ("frame-zero-quat", lambda d: mat(d, t=t0[:, None], x=x0), ["--frame", "0,0,0,0,0,0,0"], "non-zero"),
    ("frame-bad-json", lambda d: _with_frame(d, "{"), ["--frame", "f.json"], "not JSON: expecting property name"),
    ("frame-missing", lambda d: mat(d, t=t0[:, None], x=x0), ["--frame", "f.json"], "f.json: no such file"),
    ("frame-not-object", lambda d: _with_frame(d, "[1, 2, 3]"), ["--frame", "f.json"], "must be a JSON object"),
    ("frame-origin-2", lambda d: _with_frame(d, '{"origin": [1, 2], "quat": [1, 0, 0, 0]}'), ["--frame", "f.json"],
     "origin must be 3 finite numbers"),
    ("frame-origin-nan", lambda d: _with_frame(d, '{"origin": [1, NaN, 0], "quat": [1, 0, 0, 0]}'),
     ["--frame", "f.json"], "origin must be 3 finite numbers"),
    ("frame-origin-text", lambda d: _with_frame(d, '{"origin": ["1", 2, 3], "quat": [1, 0, 0, 0]}'),
     ["--frame", "f.json"], "origin must be 3 finite numbers"),
    ("frame-quat-3", lambda d: _with_frame(d, '{"quat": [1, 0, 0]}'), ["--frame", "f.json"],
     "quat must be 4 finite numbers"),
    ("frame-rotation-2x3", lambda d: _with_frame(d, '{"rotation": [[1, 0, 0], [0, 1, 0]]}'), ["--frame", "f.json"],
     "rotation must be a 3×3 matrix"),
    ("frame-rotation-skew", lambda d: _with_frame(d, '{"rotation": [[2, 0, 0], [0, 1, 0], [0, 0, 1]]}'),
     ["--frame", "f.json"], "not a rotation matrix"),
    ("frame-no-orientation", lambda d: _with_frame(d, '{"origin": [0, 0, 0]}'), ["--frame", "f.json"],
     "has neither quat (4 numbers) nor rotation (3×3)"),
    ("frame-zero-quat-json", lambda d: _with_frame(d, '{"quat": [0, 0, 0, 0]}'), ["--frame", "f.json"], "non-zero"),
    ("rate-zero", lambda d: mat(d, t=t0[:, None], x=x0), ["--rate", "0"], "rate must be positive"),
    ("sigma-negative", lambda d: mat(d, t=t0[:, None], x=x0), ["--sigma=-0.1"], "sigma must be positive"),
    ("output-is-directory", lambda d: (d / "out.csv").mkdir() or mat(d, t=t0[:, None], x=x0),
     ["-o", "out.csv"], "is a directory, cannot write"),
]


# cases where the file at fault is not the recording
NAMED = {"output-is-directory": "out.csv", **{c[0]: "f.json" for c in CATALOGUE if "f.json" in c[2]}}


@pytest.mark.parametrize("case, build, extra, phrase", CATALOGUE, ids=[c[0] for c in CATALOGUE])
def test_catalogue_via_cli(tmp_path, case, build, extra, phrase):
    path = build(tmp_path)
    at_fault = NAMED.get(case, path)
    r = subprocess.run([sys.executable, "-m", "pickseg", "preprocess", str(path), *extra],
                       capture_output=True, text=True, cwd=tmp_path, timeout=60,
                       env=dict(os.environ, PYTHONPATH=str(SRC)))
    assert r.returncode == 2, (r.stdout[-300:], r.stderr)
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"pickseg: error: {at_fault}: "), lines[0]
    assert phrase in lines[0], lines[0]
    assert r.stdout == ""


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files whatever their mode")
def test_unreadable_file_via_cli(tmp_path):
    f = mat(tmp_path, t=t0[:, None], x=x0)
    f.chmod(0)
    r = subprocess.run([sys.executable, "-m", "pickseg", "preprocess", str(f)], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(SRC)), timeout=60)
    assert r.returncode == 2 and "permission denied" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_unreadable_file_refused(tmp_path, monkeypatch):
    """Where the test runs as root, simulate the permission check failing."""
    f = mat(tmp_path, t=t0[:, None], x=x0)
    monkeypatch.setattr(os, "access", lambda *a, **k: False)
    with pytest.raises(PicksegError, match="permission denied"):
        load_recording(f)


def test_repairs_print_one_warning_line_and_succeed(tmp_path):
    t, x = pose()
    x[::7, 3:] *= -1
    f = mat(tmp_path, t=(t + 3.0)[:, None], x=x)
    r = subprocess.run([sys.executable, "-m", "pickseg", "preprocess", str(f)], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(SRC)), timeout=60)
    assert r.returncode == 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"pickseg: warning: {f}: repaired ")
    assert "sign flips" in lines[0] and "shifted time" in lines[0]


def test_nans_at_the_limit_are_repaired(tmp_path):
    """Exactly 2 % isolated NaNs, and a 0.1 s run at 500 Hz (49 samples), are both interpolated."""
    t, x = _with_nans(100, run=False)
    assert "interpolated 100" in "; ".join(load_recording(mat(tmp_path, "a.mat", t=t, x=x)).repairs)
    t, x = _with_nans(49, run=True)
    assert "interpolated 49" in "; ".join(load_recording(mat(tmp_path, "b.mat", t=t, x=x)).repairs)


def test_regression_complex_flag_without_imaginary_part(tmp_path):
    """Found by test_fuzz_corrupted_mat: scipy's reader segfaulted on this (flags byte 0x08)."""
    t, x = pose(400)
    f = mat(tmp_path, "c.mat", t=t[:, None], x=x)
    raw = bytearray(f.read_bytes())
    assert raw[144] == 6  # first variable's array flags: class mxDOUBLE
    raw[145] = 0x08  # the complex bit, but the file holds no imaginary part
    f.write_bytes(bytes(raw))
    with pytest.raises(PicksegError, match="data parts, its flags promise 2"):
        load_recording(f)


def test_compressed_and_v4_mat_files_load(tmp_path):
    t, x = pose(400)
    extra = {"meta": {"who": "me"}, "c": np.array([1 + 2j])}
    a = mat(tmp_path, "a.mat", t=t[:, None], x=x, **extra)
    scipy.io.savemat(tmp_path / "b.mat", {"t": t[:, None], "x": x, **extra}, do_compression=True)
    scipy.io.savemat(tmp_path / "c.mat", {"t": t[:, None], "x": x}, format="4")
    for f in (a, tmp_path / "b.mat", tmp_path / "c.mat"):
        np.testing.assert_allclose(load_recording(f).q, x[:, 3:])


def test_regression_huge_quaternion_components_do_not_overflow(tmp_path):
    """Found by test_fuzz_random_arrays: norms of 1e200-sized quaternions overflowed to inf."""
    t, x = pose(400)
    x[:, 3:] *= 1e200
    rec = load_recording(mat(tmp_path, t=t[:, None], x=x))
    np.testing.assert_allclose(rec.q, pose(400)[1][:, 3:], atol=1e-12)


# --- hypothesis fuzzing ---------------------------------------------------------------------

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def check_invariants(rec: Recording) -> None:
    assert rec.t[0] == 0.0 and np.all(np.diff(rec.t) > 0)
    assert rec.p.shape == (len(rec.t), 3) and rec.q.shape == (len(rec.t), 4)
    assert np.all(np.isfinite(rec.p)) and np.all(np.isfinite(rec.q)) and np.all(np.isfinite(rec.t))
    np.testing.assert_allclose(np.linalg.norm(rec.q, axis=1), 1.0, atol=1e-9)
    assert np.all(np.einsum("ij,ij->i", rec.q[1:], rec.q[:-1]) >= 0)
    assert len(rec) >= 5 and rec.duration >= 0.4


def load_or_refuse(path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns on odd headers; that is not a failure
        try:
            rec = load_recording(path)
        except PicksegError as exc:
            assert exc.path == str(path) and exc.message and not exc.message[0].isupper()
            return
    check_invariants(rec)


@FUZZ
@given(data=st.binary(max_size=3000), ext=st.sampled_from([".mat", ".npz", ".csv"]))
def test_fuzz_random_bytes(tmp_path, data, ext):
    f = tmp_path / f"fuzz{ext}"
    f.write_bytes(data)
    load_or_refuse(f)


@FUZZ
@given(data=st.binary(min_size=1, max_size=400), where=st.integers(0, 10_000))
def test_fuzz_corrupted_mat(tmp_path, data, where):
    """A valid .mat file with a stretch of its bytes overwritten."""
    t, x = pose(400)
    f = mat(tmp_path, "c.mat", t=t[:, None], x=x)
    raw = bytearray(f.read_bytes())
    where %= len(raw)
    raw[where: where + len(data)] = data
    f.write_bytes(bytes(raw))
    load_or_refuse(f)


_floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@st.composite
def pose_arrays(draw):
    """t and x with random length, orientation, scale and sprinkled NaN/inf/zero rows."""
    n = draw(st.integers(0, 60))
    rate = draw(st.sampled_from([5.0, 20.0, 100.0, 500.0]))
    t = np.arange(n) / rate + draw(st.floats(-1e3, 1e3))
    if draw(st.booleans()):
        t = t + draw(hnp.arrays(np.float64, n, elements=st.floats(-0.01, 0.01)))
    x = draw(hnp.arrays(np.float64, (n, 7), elements=st.floats(-2, 2) | st.sampled_from([1e200, -1e-200, 1e7])))
    for _ in range(draw(st.integers(0, 3))):
        if n:
            x[draw(st.integers(0, n - 1)), draw(st.integers(0, 6))] = draw(st.sampled_from([np.nan, np.inf, 0.0]))
    if n and draw(st.booleans()):
        t[draw(st.integers(0, n - 1))] = draw(_floats)
    shape = draw(st.sampled_from(["ok", "row-t", "x-T", "x-cols", "len"]))
    if shape == "row-t":
        t = t[None, :]
    elif shape == "x-T":
        x = x.T
    elif shape == "x-cols":
        x = x[:, : draw(st.integers(0, 6))]
    elif shape == "len" and n:
        x = x[: draw(st.integers(0, n - 1))]
    return t, x


@FUZZ
@given(arrays=pose_arrays(), fmt=st.sampled_from(["mat", "npz", "csv"]))
def test_fuzz_random_arrays(tmp_path, arrays, fmt):
    t, x = arrays
    f = tmp_path / f"arr.{fmt}"
    if fmt == "mat":
        scipy.io.savemat(f, {"t": t.reshape(-1, 1) if t.ndim == 1 else t, "x": x})
    elif fmt == "npz":
        np.savez(f, t=t, x=x)
    else:
        tt, xx = t.reshape(-1), x[:, :7]
        n = min(len(tt), len(xx))
        cols = ["t", "px", "py", "pz", "qw", "qx", "qy", "qz"][: 1 + xx.shape[1]]
        body = "\n".join(",".join(repr(float(v)) for v in np.r_[tt[i], xx[i]][: len(cols)]) for i in range(n))
        f.write_text(",".join(cols) + "\n" + body)
    load_or_refuse(f)


@FUZZ
@given(text=st.text(alphabet=st.sampled_from(list("0123456789.,-e+natifNT \n#;pxyzqw_")), max_size=400))
def test_fuzz_csv_text(tmp_path, text):
    f = tmp_path / "t.csv"
    f.write_text("t,px,py,pz,qw,qx,qy,qz\n" + text)
    load_or_refuse(f)
    try:
        load_motion(f)  # auto detection and the preprocessing must refuse cleanly too
    except PicksegError:
        pass


_json = st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | st.sampled_from(
    ["pull", "tilt", "grab", "start_s", "end_s", "label"]),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(
        st.sampled_from(["segments", "label", "start_s", "end_s", "x"]), kids, max_size=4), max_leaves=12)


@FUZZ
@given(doc=_json)
def test_fuzz_labels(tmp_path, doc):
    side = tmp_path / "r.labels.json"
    side.write_text(json.dumps({"segments": doc} if not isinstance(doc, dict) else doc))
    try:
        seg = read_labels(tmp_path / "r.mat", 50, 20.0)
    except PicksegError as exc:
        assert exc.path == str(side)
        return
    assert isinstance(seg, Segmentation) and seg.segments[-1].end == 49

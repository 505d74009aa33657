"""Batch segmentation (issues 5.2–5.5): parallel, resumable after a kill, atomic, one bad file isolated.

Each test drives the real command line in a subprocess, as a user's shell would.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pickseg.synth import generate, random_sequence
from pickseg.synth.dataset import recording_bytes

ROOT = Path(__file__).resolve().parents[1]
N_GOOD = 24
BAD = "rec_07_bad.mat"  # sorts into the middle of the batch


def _cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "pickseg", "segment", *args]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    return env


@pytest.fixture(scope="module")
def batch(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("batch")
    rng = np.random.default_rng(123)
    for i in range(N_GOOD):
        rec, _ = generate(random_sequence(rng), seed=1000 + i)
        (d / f"rec_{i:02d}.mat").write_bytes(recording_bytes(rec, "mat"))
    (d / BAD).write_bytes(b"MATLAB 5.0 MAT-file, but then garbage" + bytes(range(256)))
    return d


def _outputs(out: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in sorted(out.glob("*.json"))}


@pytest.fixture(scope="module")
def reference(batch, tmp_path_factory):
    """One uninterrupted parallel run."""
    out = tmp_path_factory.mktemp("ref")
    res = subprocess.run(_cmd(str(batch), "--out", str(out), "--jobs", "2"), capture_output=True, text=True,
                         env=_env(), timeout=120)
    return res, out


def test_bad_file_fails_alone(reference, batch):
    res, out = reference
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("pickseg: error:")]
    assert len(errors) == 1 and BAD in errors[0], res.stderr
    outputs = _outputs(out)
    assert len(outputs) == N_GOOD and f"{Path(BAD).stem}.json" not in outputs
    assert f"{N_GOOD + 1} recording(s): {N_GOOD} segmented, 0 already done, 1 failed" in res.stderr
    for name, text in outputs.items():
        doc = json.loads(text)
        assert doc["recording"] == name.replace(".json", ".mat")
        segs = doc["segments"]
        assert segs[0]["start"] == 0 and segs[-1]["end"] == doc["n_samples"] - 1
        assert all(b["start"] == a["end"] + 1 for a, b in zip(segs, segs[1:]))


def test_killed_batch_resumes_to_the_same_outputs(reference, batch, tmp_path):
    _, ref_out = reference
    out = tmp_path / "seg"
    proc = subprocess.Popen(_cmd(str(batch), "--out", str(out), "--jobs", "2"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=_env(), start_new_session=True)
    deadline = time.monotonic() + 120
    try:
        while not (out.is_dir() and any(out.glob("*.json"))):
            assert proc.poll() is None, "the batch ended before writing anything"
            assert time.monotonic() < deadline, "no output appeared"
            time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the command and its pool workers, mid-batch
        proc.wait()
    partial = _outputs(out)
    assert 0 < len(partial) < N_GOOD, f"kill landed after {len(partial)} outputs: not mid-batch"
    for text in partial.values():  # atomic writes: whatever exists is complete
        json.loads(text)

    res = subprocess.run(_cmd(str(batch), "--out", str(out), "--jobs", "2"), capture_output=True, text=True,
                         env=_env(), timeout=120)
    assert res.returncode == 2  # the bad file still fails, and says so
    assert f"{len(partial)} already done" in res.stderr
    assert _outputs(out) == _outputs(ref_out)
    visible = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    assert visible == set(_outputs(ref_out))  # a kill may leave a hidden .NAME.json.*.tmp, never a bad NAME.json


def test_force_recomputes_identically(reference, batch, tmp_path):
    _, ref_out = reference
    good = sorted(batch.glob("rec_0[0-2].mat"))
    out = tmp_path / "seg"
    out.mkdir()
    stale = out / "rec_00.json"
    stale.write_text('{"stale": true}\n')
    redone = subprocess.run(_cmd(*map(str, good), "--out", str(out)), capture_output=True, text=True, env=_env(),
                            timeout=120)
    # an output that is no segmentation of its recording is not "done": it is redone
    assert redone.returncode == 0 and "3 segmented, 0 already done" in redone.stderr
    assert json.loads(stale.read_text())["recording"] == "rec_00.mat"
    kept = subprocess.run(_cmd(*map(str, good), "--out", str(out)), capture_output=True, text=True, env=_env(),
                          timeout=120)
    assert kept.returncode == 0 and "3 already done" in kept.stderr
    forced = subprocess.run(_cmd(*map(str, good), "--out", str(out), "--force"), capture_output=True, text=True,
                            env=_env(), timeout=120)
    assert forced.returncode == 0 and "0 already done" in forced.stderr
    assert _outputs(out) == {k: v for k, v in _outputs(ref_out).items() if k in _outputs(out)}
    assert len(_outputs(out)) == 3


def test_serial_and_parallel_agree(reference, batch, tmp_path):
    _, ref_out = reference
    some = sorted(batch.glob("rec_1[0-3].mat"))
    out = tmp_path / "serial"
    res = subprocess.run(_cmd(*map(str, some), "--out", str(out), "--jobs", "1"), capture_output=True, text=True,
                         env=_env(), timeout=120)
    assert res.returncode == 0, res.stderr
    ref = _outputs(ref_out)
    assert _outputs(out) == {k: ref[k] for k in _outputs(out)} and len(_outputs(out)) == 4


def test_stale_temporaries_of_a_killed_run_are_removed(tmp_path):
    """A temporary file left by a killed writer disappears at the next run; a fresh one stays."""
    import os
    import subprocess
    import sys
    import time

    from pickseg.synth import generate
    from pickseg.synth.dataset import write_demo

    rec, truth = generate(["twist", "pull"], seed=1, tier="clean")
    write_demo(tmp_path / "in" / "a.mat", rec, truth, "mat")
    out = tmp_path / "out"
    out.mkdir()
    stale, fresh = out / ".a.json.x1.tmp", out / ".b.json.x2.tmp"
    stale.write_text("{")
    fresh.write_text("{")
    old = time.time() - 3600
    os.utime(stale, (old, old))
    src = Path(__file__).resolve().parents[1] / "src"
    r = subprocess.run([sys.executable, "-m", "pickseg", "segment", str(tmp_path / "in" / "a.mat"), "--method", "rules",
                        "--out", str(out)], capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(src)))
    assert r.returncode == 0, r.stderr
    assert not stale.exists() and fresh.exists()
    assert (out / "a.json").exists()

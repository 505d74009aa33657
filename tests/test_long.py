"""Long recordings (issue 5.5): the joined synthetic recordings the scaling benchmark uses are
faithful, and the truncated kernel agrees with the dense form the timings are compared with.
(Timings themselves are a benchmark, ``benchmarks/speed.py``, not a test.)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from longrec import concatenate, long_recording  # noqa: E402
from speed import preprocess_dense  # noqa: E402

from pickseg.metrics import score  # noqa: E402
from pickseg.preprocess import preprocess  # noqa: E402
from pickseg.preprocess.quaternion import qconj, qmul  # noqa: E402
from pickseg.segmenters import get_segmenter  # noqa: E402
from pickseg.synth import generate  # noqa: E402
from pickseg.types import Segmentation  # noqa: E402


def test_concatenation_is_continuous_and_keeps_velocities():
    a, b = generate(["twist", "pull"], seed=1), generate(["tilt", "slide"], seed=2)
    rec, spans = concatenate([a, b])
    n = len(a[0])
    assert np.all(np.diff(rec.t) > 0) and rec.t[0] == 0.0
    assert np.linalg.norm(rec.p[n] - rec.p[n - 1]) < 1e-3  # no jump at the junction
    assert min(np.linalg.norm(rec.q[n] - rec.q[n - 1]), np.linalg.norm(rec.q[n] + rec.q[n - 1])) < 1e-2
    assert [s[0] for s in spans] == ["twist", "pull", "tilt", "slide"]
    # the second part's motion in {F} is unchanged by the re-anchoring: same steps of position and
    # the same spatial rotation step q[k+1] ⊗ q[k]* (up to the sign of q), sample for sample
    part = b[0]
    assert np.allclose(np.diff(rec.p[n:], axis=0), np.diff(part.p, axis=0), atol=1e-12)
    step_joined = qmul(rec.q[n + 1 :], qconj(rec.q[n:-1]))
    step_alone = qmul(part.q[1:], qconj(part.q[:-1]))
    sign = np.sign(np.sum(step_joined * step_alone, axis=1, keepdims=True))
    assert np.allclose(step_joined, sign * step_alone, atol=1e-9)


def test_long_recording_has_the_asked_length_and_segments_well():
    rec, spans = long_recording(60.0, seed=3)
    assert abs(rec.duration - 60.0) < 0.01 and len(rec) > 0.95 * 60 * 500
    motion = preprocess(rec)
    truth = Segmentation.from_times(spans, len(motion), motion.rate_hz)
    s = score(truth, get_segmenter("examples").fit().predict(motion))
    assert s["n_correct"] / s["n_segments"] >= 0.85, s["n_correct"]


def test_truncated_kernel_matches_the_dense_form():
    rec, _ = long_recording(20.0, seed=4)
    fast = preprocess(rec)
    p, q, v, w = preprocess_dense(rec)
    for a, b in ((fast.p, p), (fast.q, q), (fast.v, v), (fast.w, w)):
        assert np.max(np.abs(a - b)) / np.max(np.abs(b)) < 1e-6

"""The paper's preprocessing pinned to hand-computed values (NW kernel, centred differences, ω)."""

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
from pickseg.io import load_motion, load_recording
from pickseg.preprocess import nadaraya_watson, nadaraya_watson_dense, preprocess
from pickseg.preprocess.quaternion import from_axis_angle, qmul, to_matrix
from pickseg.types import Recording

SRC = Path(__file__).resolve().parents[1] / "src"
REAL = REAL_DATA / "te122_demo.mat"


def test_nadaraya_watson_at_a_point_matches_hand_sum():
    # weights exp(-(0.15 - t_i)^2 / (2 * 0.1^2)) = e^-1.125, e^-0.125, e^-0.5, e^-1.125
    t = np.array([0.0, 0.1, 0.25, 0.3])
    y = np.array([1.0, 2.0, 4.0, 3.0])
    w = np.array([0.32465247, 0.88249690, 0.60653066, 0.32465247])
    hand = (w @ y) / w.sum()
    assert hand == pytest.approx(2.5672931, abs=1e-7)
    assert nadaraya_watson(t, y, np.array([0.15]), 0.1)[0] == pytest.approx(hand, rel=1e-7)
    assert nadaraya_watson_dense(t, y, np.array([0.15]), 0.1)[0] == pytest.approx(hand, rel=1e-7)


def test_truncated_kernel_matches_dense_with_dropped_samples():
    rng = np.random.default_rng(3)
    t = np.arange(2500) / 500.0
    t = t[rng.random(len(t)) > 0.05]  # ~5 % dropped samples, irregular steps
    y = np.column_stack([np.sin(3 * t), np.cos(1.3 * t) + 0.1 * t, rng.normal(size=len(t))])
    grid = np.arange(0, t[-1], 0.05)
    a = nadaraya_watson(t, y, grid, 0.1)
    b = nadaraya_watson_dense(t, y, grid, 0.1)
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6 * np.abs(b).max())


def _recording(t, p, q) -> Recording:
    return Recording(t=t, p=p, q=q)


def test_linear_velocity_of_a_ramp():
    t = np.arange(3000) / 500.0
    v = np.array([0.05, -0.02, 0.01])
    p = np.array([0.3, 0.1, 0.5]) + t[:, None] * v
    q = np.tile(from_axis_angle(np.array([0, 0, 1.0]), 0.7), (len(t), 1))
    m = preprocess(_recording(t, p, q))
    inner = slice(14, -14)  # beyond 6σ from both ends, where NW of a line is the line
    np.testing.assert_allclose(m.v[inner], np.broadcast_to(v, m.v[inner].shape), atol=1e-9)
    np.testing.assert_allclose(m.w, 0.0, atol=1e-12)


def _rotation_about_x(w: float, q0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """q(t) = exp(w t x̂ / 2) ⊗ q0: spinning about {F}'s x axis from orientation q0."""
    return qmul(from_axis_angle(np.array([1.0, 0, 0]), w * t), np.broadcast_to(q0, (len(t), 4)))


def test_constant_rotation_about_x_from_non_identity_orientation():
    w = 0.8
    t = np.arange(2500) / 500.0
    q0 = from_axis_angle(np.array([0.2, 1.0, -0.4]), 1.1)
    q = _rotation_about_x(w, q0, t)
    q[::3] *= -1  # sign flips must not matter
    m = preprocess(_recording(t, np.zeros((len(t), 3)), q))
    inner = slice(10, -10)  # NW's boundary bias reaches ~6σ = 0.6 s into the recording
    np.testing.assert_allclose(m.w[inner], np.broadcast_to([w, 0, 0], m.w[inner].shape), atol=1e-3 * w)
    # the paper's J_Q as printed, read with Hamilton products, is the BODY rate Rᵀ·(w,0,0); pin that
    # pickseg reports the {F} (spatial) rate, which Table I's axes refer to
    body = np.einsum("nji,j->ni", to_matrix(m.q), np.array([w, 0, 0]))
    assert np.abs(body[inner] - m.w[inner]).max() > 0.3 * w


def _frame_case():
    """A motion in {F} (pull along x, twist about x) and the same motion logged in a base frame."""
    t = np.arange(2000) / 500.0
    vx, wx = 0.04, 0.6
    p_f = np.column_stack([vx * t, 0 * t, 0 * t])
    q_f = from_axis_angle(np.array([1.0, 0, 0]), wx * t)
    origin = np.array([0.4, -0.2, 0.3])
    quat = from_axis_angle(np.array([0.3, 0.4, 1.0]), 2.0)
    p_b = origin + p_f @ to_matrix(quat).T
    q_b = qmul(np.broadcast_to(quat, q_f.shape), q_f)
    return t, np.hstack([p_b, q_b]), origin, quat, vx, wx


@pytest.mark.parametrize("spec", ["initial", "numbers"])
def test_frame_option_re_expresses_base_frame_poses(tmp_path, spec):
    t, x, origin, quat, vx, wx = _frame_case()
    f = tmp_path / "base.mat"
    scipy.io.savemat(f, {"t": t[:, None], "x": x})
    frame = "initial" if spec == "initial" else ",".join(repr(float(v)) for v in np.r_[origin, quat])
    m = load_motion(f, frame=frame)
    inner = slice(14, -14)
    np.testing.assert_allclose(m.v[inner], np.broadcast_to([vx, 0, 0], m.v[inner].shape), atol=1e-6)
    np.testing.assert_allclose(m.w[inner], np.broadcast_to([wx, 0, 0], m.w[inner].shape), atol=1e-3 * wx)
    expected_p = np.column_stack([vx * m.t, 0 * m.t, 0 * m.t])  # {F} positions: origin at the start
    np.testing.assert_allclose(m.p[inner], expected_p[inner], atol=1e-6)
    raw = load_motion(f)  # without --frame, the base-frame axes show instead
    assert np.abs(raw.v[inner, 0] - vx).max() > 0.01


def dense_reference(t, p, q, rate=20.0, sigma=0.1):
    """The paper's equations written out directly: dense NW, centred differences, ω = 2 J̃ᵀ Q̇."""
    grid = np.arange(int(np.floor(t[-1] * rate + 1e-9)) + 1) / rate
    q = q.copy()
    for i in range(1, len(q)):  # sign-continuous, one sample at a time
        if q[i] @ q[i - 1] < 0:
            q[i:] *= -1
    P = nadaraya_watson_dense(t, p, grid, sigma)
    Q = nadaraya_watson_dense(t, q, grid, sigma)
    Q /= np.linalg.norm(Q, axis=1, keepdims=True)
    dt = 1.0 / rate
    v = (P[2:] - P[:-2]) / (2 * dt)
    Qd = (Q[2:] - Q[:-2]) / (2 * dt)
    eta, eps, eta_d, eps_d = Q[1:-1, 0], Q[1:-1, 1:], Qd[:, 0], Qd[:, 1:]
    w = 2 * (eta[:, None] * eps_d - eta_d[:, None] * eps + np.cross(eps, eps_d))  # 2 vec(Q̇ ⊗ Q*)
    return grid[1:-1], v, w


def _cli_table(path: Path, tmp: Path) -> np.ndarray:
    out = tmp / "v.csv"
    r = subprocess.run([sys.executable, "-m", "pickseg", "preprocess", str(path), "-o", str(out)],
                       capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(SRC)), timeout=60)
    assert r.returncode == 0, r.stderr
    return np.loadtxt(out, delimiter=",", skiprows=1)


def _agree(table, t_ref, v_ref, w_ref, edge=3):
    got = table[1:-1]
    np.testing.assert_allclose(got[:, 0], t_ref, atol=1e-9)
    inner = slice(edge, -edge)
    for cols, ref in ((slice(1, 4), v_ref), (slice(4, 7), w_ref)):
        err = np.abs(got[inner, cols] - ref[inner]).max()
        assert err <= 0.03 * np.abs(ref[inner]).max(), err


@pytest.mark.skipif(not REAL.exists(), reason="real recording not present")
def test_cli_preprocess_agrees_with_dense_paper_equations_on_real_data(tmp_path):
    raw = scipy.io.loadmat(REAL)
    t, x = raw["t"].ravel(), raw["x"]
    _agree(_cli_table(REAL, tmp_path), *dense_reference(t - t[0], x[:, :3], x[:, 3:]))


def test_cli_preprocess_agrees_with_dense_on_dropped_samples_and_flips(tmp_path):
    rng = np.random.default_rng(5)
    t = np.arange(3000) / 500.0
    keep = rng.random(len(t)) > 0.03
    t = t[keep]
    p = np.column_stack([0.05 * np.sin(t), 0.02 * t, 0.01 * np.cos(2 * t)])
    q = qmul(from_axis_angle(np.array([0.0, 1.0, 0.3]), 0.9 * np.sin(0.7 * t)),
             np.broadcast_to(from_axis_angle(np.array([1.0, 0, 0]), 0.5), (len(t), 4)))
    q[rng.random(len(t)) < 0.2] *= -1
    f = tmp_path / "s.npz"
    np.savez(f, t=t, x=np.hstack([p, q]))
    _agree(_cli_table(f, tmp_path), *dense_reference(t, p, q))
    assert any("sign flips" in r for r in load_recording(f).repairs)


def test_frame_file_quat_rotation_and_number_list_agree(tmp_path):
    from pickseg.preprocess.frame import parse_frame

    q = from_axis_angle(np.array([0.2, -0.4, 0.9]), 0.7)
    q = q / np.linalg.norm(q)
    (tmp_path / "q.json").write_text(json.dumps({"origin": [0.1, 0.2, 0.3], "quat": list(q)}))
    (tmp_path / "r.json").write_text(json.dumps({"origin": [0.1, 0.2, 0.3], "rotation": to_matrix(q).tolist()}))
    (tmp_path / "o.json").write_text(json.dumps({"quat": [2, 0, 0, 0]}))  # origin defaults to 0
    a, b = parse_frame(str(tmp_path / "q.json")), parse_frame(str(tmp_path / "r.json"))
    c = parse_frame(",".join(str(v) for v in [0.1, 0.2, 0.3, *q]))
    for f in (b, c):
        np.testing.assert_allclose(f.origin, a.origin)
        np.testing.assert_allclose(abs(np.dot(f.quat, a.quat)), 1.0, atol=1e-12)
    o = parse_frame(str(tmp_path / "o.json"))
    np.testing.assert_array_equal(o.origin, 0.0)
    np.testing.assert_array_equal(o.quat, [1.0, 0, 0, 0])

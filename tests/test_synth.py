"""The synthetic generator: determinism, ground truth, Table I physics and the nuisances."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pickseg.errors import PicksegError
from pickseg.preprocess import preprocess
from pickseg.preprocess.quaternion import make_continuous, qmul
from pickseg.synth import (SAMPLE_HZ, TABLE_II, TIERS, VALIDATION, generate, minjerk,
                           minjerk_rate, random_sequence, simulate)
from pickseg.synth.kinematics import cumulative_left_product, integrate_pose, quat_exp
from pickseg.synth.minjerk import strokes
from pickseg.types import LABELS, Segmentation

DT = 1.0 / SAMPLE_HZ


def rotation_angle(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Angle (rad) of the rotation between two quaternion series, sign-agnostic."""
    d = np.abs(np.sum(qa * qb, axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def reversals(x: np.ndarray, frac: float = 0.2) -> int:
    """Sign changes of ``x`` counted with hysteresis at ``frac`` of its peak."""
    thr = frac * np.max(np.abs(x))
    signs = np.sign(x[np.abs(x) > thr])
    return int(np.count_nonzero(np.diff(signs)))


# --- building blocks ---------------------------------------------------------------------------

def test_minjerk_profile_starts_and_ends_at_rest():
    tau = np.linspace(0, 1, 2001)
    s, r = minjerk(tau), minjerk_rate(tau)
    assert s[0] == 0 and s[-1] == pytest.approx(1.0)
    assert r[0] == 0 and r[-1] == pytest.approx(0.0) and r.max() == pytest.approx(1.875, rel=1e-4)
    assert np.trapezoid(r, tau) == pytest.approx(1.0, rel=1e-6)
    assert np.all(np.diff(s) >= 0)


def test_strokes_reach_the_sum_of_their_increments():
    t = np.arange(0, 2.0 + DT / 2, DT)
    s, sdot = strokes(t, 2.0, np.array([1.0, -1.5, 1.2]), overlap=0.2)
    assert s[-1] == pytest.approx(0.7, abs=1e-9)
    assert np.trapezoid(sdot, t) == pytest.approx(0.7, abs=1e-4)
    assert reversals(sdot) == 2


def test_prefix_product_matches_a_sequential_loop():
    rng = np.random.default_rng(3)
    steps = quat_exp(rng.normal(0, 0.3, size=(37, 3)))
    seq = [steps[0]]
    for s in steps[1:]:
        seq.append(qmul(s, seq[-1]))
    assert np.allclose(cumulative_left_product(steps), np.array(seq), atol=1e-12)


def test_integration_of_a_constant_spin_is_exact():
    n = 501
    w = np.tile([0.0, 0.0, 1.2], (n, 1))
    v = np.tile([0.1, 0.0, 0.0], (n, 1))
    q0 = np.array([0.5, 0.5, 0.5, 0.5])
    p, q = integrate_pose(v, w, DT, np.zeros(3), q0)
    assert p[-1] == pytest.approx([0.1, 0.0, 0.0], abs=1e-12)
    expected = qmul(quat_exp(np.array([0.0, 0.0, 1.2])), q0)  # 1 s at 1.2 rad/s about z
    assert rotation_angle(q[-1], expected) < 1e-9


# --- sequences and ground truth -----------------------------------------------------------------

def test_table_ii_has_the_papers_twenty_sequences():
    assert len(TABLE_II) == 20 and sum(map(len, TABLE_II)) == 56
    assert [len(s) for s in TABLE_II].count(2) == 6 and [len(s) for s in TABLE_II].count(4) == 2
    assert TABLE_II[12] == ["swing", "swing", "slide"] and TABLE_II[18] == ["twist", "tilt", "swing", "pull"]
    assert VALIDATION == (1, 5, 10, 14, 16)


def test_random_sequence_follows_the_papers_rule():
    rng = np.random.default_rng(0)
    seqs = [random_sequence(rng) for _ in range(300)]
    assert {len(s) for s in seqs} == {2, 3, 4}
    assert all(s[-1] in ("pull", "slide") and set(s[:-1]) <= {"swing", "tilt", "twist"} for s in seqs)


def test_same_seed_same_recording_other_seed_other_recording():
    a, ta = generate(TABLE_II[18], seed=11)
    b, tb = generate(TABLE_II[18], seed=np.random.default_rng(11))
    c, tc = generate(TABLE_II[18], rng=np.random.default_rng(12))
    assert np.array_equal(a.t, b.t) and np.array_equal(a.p, b.p) and np.array_equal(a.q, b.q)
    assert ta == tb
    assert ta != tc and not (len(a) == len(c) and np.allclose(a.p, c.p))


@pytest.mark.parametrize("tier", list(TIERS))
def test_truth_is_contiguous_and_covers_the_recording(tier):
    rng = np.random.default_rng(5)
    for seq in [TABLE_II[0], TABLE_II[12], TABLE_II[19], random_sequence(rng)]:
        rec, truth = generate(seq, seed=rng, tier=tier)
        assert [lab for lab, _, _ in truth] == seq
        assert truth[0][1] == 0.0
        assert truth[-1][2] == pytest.approx(rec.t[-1] - rec.t[0], abs=1e-6)
        for (_, a, b), (_, c, _) in zip(truth, truth[1:]):
            assert b == c and b > a
        seg = Segmentation.from_times(truth, int((rec.t[-1] - rec.t[0]) * 20) + 1, 20.0)
        assert seg.labels == seq


def test_boundaries_are_onsets_rests_belong_to_the_end_segments():
    demo = simulate(TABLE_II[6], 4, "realistic")
    starts = [a for _, a, _ in demo.truth]
    assert starts[1:] == pytest.approx(list(demo.onsets[1:]), abs=1e-6)
    assert demo.onsets[0] >= TIERS["realistic"].rest_s[0]  # rest before the first is in segment 1
    speed = np.linalg.norm(demo.w, axis=1) + np.linalg.norm(demo.v, axis=1) / 0.1
    moving = demo.t[speed > 0.05 * speed.max()]
    assert moving[0] > demo.onsets[0] and moving[-1] < demo.truth[-1][2]  # rest at the end too


def test_no_primitive_moves_before_its_onset():
    tier = replace(TIERS["hard"], p_back_and_forth=1.0)
    for seed in range(5):
        for prim in simulate(["twist", "swing", "tilt", "pull", "slide"], seed, tier).primitives:
            before = np.linspace(-1.0, -1e-9, 200)
            after = np.linspace(prim.duration * 1.1 + 1e-6, prim.duration * 1.1 + 1.0, 200)
            for t in (before, after):
                v, w = prim.velocity(t)
                assert not np.any(v) and not np.any(w)
            v, w = prim.velocity(np.linspace(0, prim.duration, 200))
            assert np.abs(np.hstack([v, w])).max() > 0


def test_two_swings_in_a_row_are_separated_by_a_dwell():
    for seed in range(6):
        demo = simulate(TABLE_II[12], seed, "realistic")
        first, second = demo.primitives[:2]
        end1, on2 = demo.onsets[0] + first.duration, demo.onsets[1]
        assert on2 - end1 >= 0.25
        yaw_rate = np.abs(demo.w[:, 2])
        gap = (demo.t > end1 + 0.1) & (demo.t < on2)
        assert yaw_rate[gap].min() < 0.1 * yaw_rate.max()


# --- Table I physics, clean tier ----------------------------------------------------------------

def energy_share(x: np.ndarray) -> np.ndarray:
    e = np.sum(x**2, axis=0)
    return e / e.sum()


@pytest.mark.parametrize("label", LABELS)
def test_clean_primitives_move_along_the_axes_of_table_i(label):
    for seed in range(4):
        demo = simulate([label], seed, "clean")
        rec = demo.recording
        m = preprocess(rec)
        lin, ang = energy_share(m.v), energy_share(m.w)
        travel = np.ptp(rec.p, axis=0).max()
        turn = rotation_angle(rec.q, rec.q[:1]).max()
        if label == "pull":
            assert lin[0] > 0.95 and travel > 0.025 and np.degrees(turn) < 5
        elif label == "slide":
            assert lin[1] + lin[2] > 0.95 and travel > 0.015 and np.degrees(turn) < 5
        elif label == "swing":
            assert lin[1] > max(lin[0], lin[2]) and ang[2] > 0.95 and np.degrees(turn) > 8
        elif label == "tilt":
            assert ang[1] > 0.95 and lin[2] > 0.8 and travel < 0.03 and np.degrees(turn) > 8
        else:  # twist
            assert ang[0] > 0.95 and travel < 0.01 and np.degrees(turn) > 12


# --- nuisances ----------------------------------------------------------------------------------

def test_back_and_forth_twists_and_swings_reverse():
    tier = replace(TIERS["clean"], p_back_and_forth=1.0, reversals=(1, 3))
    seen = set()
    for seed in range(8):
        for label, axis in (("twist", 0), ("swing", 2)):
            demo = simulate([label], seed, tier)
            n_rev = demo.primitives[0].reversals
            seen.add(n_rev)
            assert 1 <= n_rev <= 3
            assert reversals(demo.w[:, axis]) == n_rev
            m = preprocess(demo.recording)  # still visible after the paper's smoothing
            assert reversals(m.w[:, axis]) == n_rev
    assert seen == {1, 2, 3}


def test_clean_tier_has_no_back_and_forth_drops_flips_or_offset():
    for seed in range(3):
        demo = simulate(["twist", "swing", "pull"], seed, "clean")
        rec = demo.recording
        assert all(p.reversals == 0 for p in demo.primitives)
        assert np.allclose(np.diff(rec.t), DT) and rec.t[0] == 0.0
        assert np.all(np.sum(rec.q[1:] * rec.q[:-1], axis=1) > 0)
        assert np.allclose(demo.misalignment, [1, 0, 0, 0])


def test_realistic_tier_drops_samples_but_keeps_their_stamps():
    demo = simulate(TABLE_II[19], 2, "realistic")
    rec, n_full = demo.recording, len(demo.t)
    gaps = np.diff(rec.t)
    assert rec.t[0] > 0.5  # the logger's clock does not start at 0
    assert np.all(gaps > 0) and gaps.max() > 1.5 * DT
    assert n_full - len(rec) == demo.dropped and 0.01 <= demo.dropped / n_full <= 0.045
    assert np.round(gaps / DT).sum() == n_full - 1  # every stamp is a real 500 Hz tick


def test_realistic_tier_flips_quaternion_signs_of_the_same_rotation():
    demo = simulate(TABLE_II[4], 6, "realistic")
    q = demo.recording.q
    assert np.count_nonzero(np.sum(q[1:] * q[:-1], axis=1) < 0) == demo.sign_changes > 0
    fixed, undone = make_continuous(q)
    assert undone == demo.sign_changes
    assert rotation_angle(fixed[1:], fixed[:-1]).max() < 0.05  # a flip is not a jump in rotation


def test_realistic_frame_is_misaligned_by_five_to_fifteen_degrees():
    angles = [np.degrees(rotation_angle(simulate(["pull"], s, "realistic").misalignment,
                                        np.array([1.0, 0, 0, 0]))) for s in range(10)]
    assert min(angles) >= 5 - 1e-9 and max(angles) <= 15 + 1e-9


def test_noise_level_scales_noise_without_changing_the_motion():
    quiet = simulate(TABLE_II[9], 3, "realistic", noise=0.0)
    loud = simulate(TABLE_II[9], 3, "realistic", noise=3.0)
    assert quiet.truth == loud.truth and np.array_equal(quiet.recording.t, loud.recording.t)
    diff = np.abs(quiet.recording.p - loud.recording.p)
    assert 1e-5 < diff.std() < 1e-3  # tremor and sensor noise: tens of micrometres, not centimetres
    hard = simulate(TABLE_II[9], 3, "hard")
    assert np.degrees(rotation_angle(hard.misalignment, np.array([1.0, 0, 0, 0]))) >= 10 - 1e-9


def test_generated_recordings_preprocess_without_repairs_to_report():
    rec, _ = generate(TABLE_II[0], seed=0, tier="hard")
    m = preprocess(rec)
    assert np.all(np.isfinite(m.v)) and np.all(np.isfinite(m.w)) and len(m) > 20


@pytest.mark.parametrize("bad", [dict(labels=[]), dict(labels=["jump"]), dict(labels="pull"),
                                 dict(labels=["pull"], noise=-1.0), dict(labels=["pull"], noise=float("nan")),
                                 dict(labels=["pull"], tier="medium")])
def test_bad_arguments_are_refused_clearly(bad):
    kw = dict(seed=0)
    kw.update(bad)
    with pytest.raises(PicksegError):
        generate(kw.pop("labels"), **kw)

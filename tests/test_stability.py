"""Stability on the real UR recordings and determinism (issue 5.4).

The perturbation machinery lives in ``benchmarks/stability.py`` (which prints the per-perturbation
table for the README); these tests hold the default method to the issue's bar: for each
perturbation, ≥ 80 % of the 13 files keep their label sequence and move no boundary > 0.25 s.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import stability as S  # noqa: E402

from pickseg.preprocess import preprocess  # noqa: E402
from pickseg.segmenters import get_segmenter  # noqa: E402
from pickseg.synth import generate  # noqa: E402
from pickseg.types import Segment, Segmentation  # noqa: E402

pytestmark = pytest.mark.skipif(not S.REAL_DIR.is_dir(), reason="real recordings not present")


@pytest.fixture(scope="module")
def recordings():
    recs = S.real_recordings()
    assert len(recs) == 13, "the shared data set has 13 recordings with orientation"
    return recs


@pytest.fixture(scope="module")
def outcomes(recordings):
    return S.run(get_segmenter("examples").fit(), recordings, seed=0)


@pytest.mark.parametrize("kind", ["noise", "drop"])
def test_small_perturbations_keep_the_answer(outcomes, kind):
    frac = S.stable_fraction(outcomes, kind)
    unstable = [(o.name, o.same_sequence, o.max_shift_s) for o in outcomes if o.kind == kind and not o.stable]
    assert frac >= 0.8, f"{kind}: only {frac:.0%} stable; unstable: {unstable}"


def test_another_output_rate_keeps_the_answer(outcomes):
    assert S.stable_fraction(outcomes, "rate") >= 0.8


def test_perturbations_change_the_input(recordings):
    rec = recordings[0]
    rng = np.random.default_rng(0)
    noisy = S.perturb(rec, "noise", rng)
    dp = np.abs(noisy.p - rec.p)
    assert 5e-6 < np.median(dp) < 1e-4  # micrometre-level, as a sensor
    assert np.allclose(np.linalg.norm(noisy.q, axis=1), 1.0)
    dropped = S.perturb(rec, "drop", rng)
    assert len(rec) - len(dropped) == round(0.02 * len(rec))
    assert dropped.t[0] == rec.t[0] and dropped.t[-1] == rec.t[-1]


def test_compare_detects_sequence_changes_and_shifts():
    a = Segmentation([Segment("twist", 0, 39), Segment("pull", 40, 99)], 100, 20.0)
    b = Segmentation([Segment("twist", 0, 45), Segment("pull", 46, 99)], 100, 20.0)
    c = Segmentation([Segment("tilt", 0, 39), Segment("pull", 40, 99)], 100, 20.0)
    assert S.compare(a, b) == (True, pytest.approx(0.3))
    assert S.compare(a, c) == (False, float("inf"))
    # a split into two same-label segments is the same answer
    d = Segmentation([Segment("twist", 0, 19), Segment("twist", 20, 39), Segment("pull", 40, 99)], 100, 20.0)
    assert S.compare(a, d) == (True, 0.0)


def test_same_input_and_seed_give_the_same_output(recordings):
    rec_a, _ = generate(["twist", "tilt", "pull"], seed=7)
    rec_b, _ = generate(["twist", "tilt", "pull"], seed=7)
    assert np.array_equal(rec_a.t, rec_b.t) and np.array_equal(rec_a.q, rec_b.q)
    one = get_segmenter("examples", seed=3).fit()
    two = get_segmenter("examples", seed=3).fit()
    assert np.array_equal(one.means_, two.means_) and np.array_equal(one.covs_, two.covs_)
    for rec in (rec_a, recordings[0]):
        assert one.predict(preprocess(rec)).to_dict() == two.predict(preprocess(rec)).to_dict()
    other = get_segmenter("examples", seed=4).fit()
    assert not np.array_equal(one.means_, other.means_), "the seed must drive the augmentation"

"""The peers of ``benchmarks/`` are real, working baselines (not strawmen) and deterministic."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_data import test_cases as make_cases, train_examples, validation_cases  # noqa: E402
from harness import evaluate, select  # noqa: E402
from peer_methods import ChangePointPeer, DTWWindows, NearestCentroid, peer_signal  # noqa: E402

from pickseg.types import LABELS  # noqa: E402


@pytest.fixture(scope="module")
def train():
    return train_examples(2, seed=5)


@pytest.fixture(scope="module")
def cases():
    return make_cases(seed=5, extra=0)[:6]


def test_nearest_centroid_names_held_out_single_primitives(train):
    clf = NearestCentroid().fit(train)
    held_out = train_examples(2, seed=5, offset=2)
    got = [clf.predict(ex.motion, 0, len(ex.motion) - 1) for ex in held_out]
    want = [ex.truth.labels[0] for ex in held_out]
    assert sum(g == w for g, w in zip(got, want)) >= 8, list(zip(want, got))


def test_peer_signal_is_sign_and_scale_free(cases):
    m = cases[0].motion
    from dataclasses import replace

    flipped = replace(m, v=-3.0 * m.v, w=-0.5 * m.w)
    assert np.allclose(peer_signal(m), peer_signal(flipped))
    assert peer_signal(m).shape == (len(m), 6) and np.all(peer_signal(m) >= 0)


@pytest.mark.parametrize("detector", ["kernel", "pelt"])
def test_change_point_peers_segment_sensibly(train, cases, detector):
    peer = ChangePointPeer(detector).fit(train)
    for c in cases:
        pred = peer.predict(c.motion, len(c.truth.segments))
        assert pred.n_samples == len(c.motion) and set(pred.labels) <= set(LABELS)
        if detector == "kernel":  # the oracle count is honoured
            assert len(pred.segments) == len(c.truth.segments)
    s = evaluate(peer, cases).summary
    assert s["segment_accuracy"] >= 60.0, s["segments_text"]


def test_dtw_windows_segment_and_are_deterministic(train, cases):
    a = DTWWindows(width_s=0.5).fit(train)
    b = DTWWindows(width_s=0.5).fit(train)
    for c in cases[:3]:
        assert a.predict(c.motion).to_dict() == b.predict(c.motion).to_dict()
    assert evaluate(a, cases).summary["segment_accuracy"] >= 60.0


def test_select_uses_validation_and_returns_the_best(train):
    valid = validation_cases(4, seed=5)
    params, seg = select(lambda **p: ChangePointPeer("pelt", **p), {"pen": [0.01, 5.0]}, train, valid)
    scores = {pen: evaluate(ChangePointPeer("pelt", pen=pen).fit(train), valid).summary["segment_accuracy"]
              for pen in (0.01, 5.0)}
    assert scores[params["pen"]] == max(scores.values()) and seg.pen == params["pen"]

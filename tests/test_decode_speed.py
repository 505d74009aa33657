"""The ring-buffer Viterbi gives the shifting chain's answer exactly, ties included, and fast."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pickseg.segmenters.decode import _decode_free_ring, _decode_free_shift, decode_free


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("d", [2, 3, 6])
def test_ring_and_shift_decoders_agree_exactly(seed, d):
    rng = np.random.default_rng(seed)
    m, k = 400, 5
    ll = np.round(rng.normal(size=(m, k)) * 2, 1 if seed % 2 else 8)  # coarse values: many ties
    ll[:, 3] = ll[:, 1]  # two classes with identical evidence
    ll[100:150] = 0.0  # a rest: every class equal
    prior = np.zeros(k) if seed < 3 else rng.normal(size=k)
    a = _decode_free_ring(ll, d, 4.0, prior)
    b = _decode_free_shift(ll, d, 4.0, prior)
    np.testing.assert_array_equal(a, b)


def test_decode_free_keeps_non_finite_evidence_on_the_plain_path():
    ll = np.zeros((50, 3))
    ll[10, 1] = np.nan
    out = decode_free(ll, 4, 2.0)
    assert out.shape == (50,)


def test_ring_decoder_is_faster_on_a_long_recording():
    rng = np.random.default_rng(0)
    ll = rng.normal(size=(6000, 5))
    t0 = time.perf_counter()
    a = _decode_free_ring(ll, 6, 4.0, np.zeros(5))
    ring_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    b = _decode_free_shift(ll, 6, 4.0, np.zeros(5))
    shift_s = time.perf_counter() - t0
    np.testing.assert_array_equal(a, b)
    assert ring_s < shift_s


def test_ring_and_shift_agree_with_a_penalty_per_frame():
    rng = np.random.default_rng(9)
    ll = np.round(rng.normal(size=(300, 5)), 2)
    pen = np.where(rng.random(300) < 0.3, 40.0, 4.0)  # switching inside a stroke costs more
    np.testing.assert_array_equal(_decode_free_ring(ll, 6, pen, np.zeros(5)),
                                  _decode_free_shift(ll, 6, pen, np.zeros(5)))

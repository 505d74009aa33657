"""Decoders that turn per-frame class scores into contiguous segments.

Both are Viterbi searches over an explicit-duration chain (each segment expanded into ``min_len``
states, the last of which repeats), so a segment shorter than the shortest plausible primitive is
impossible rather than patched away afterwards:

- :func:`decode_free` lets any class follow any other, at a switching cost;
- :func:`decode_sequence` forces a given order of primitives (an instructed sequence).

Cost is O(M·K·min_len) time and O(M·K) memory for M frames and K classes.
"""

from __future__ import annotations

import numpy as np

NEG = -1e18


def _chain_len(m: int, n_segments: int, min_len: int) -> int:
    return int(max(1, min(min_len, m // max(n_segments, 1))))


def decode_free(
    loglik: np.ndarray, min_len: int, switch_penalty: float | np.ndarray, log_prior: np.ndarray | None = None
) -> np.ndarray:
    """Best class per frame, in runs of at least ``min_len`` frames.

    ``loglik`` is (M, K); returns (M,) class indices. ``switch_penalty`` is paid per change
    of class, which is what keeps noisy frames from fragmenting a primitive; an (M,) array
    makes a change at frame t cost ``switch_penalty[t]`` (cheap between strokes, dear inside one).
    """
    loglik = np.asarray(loglik, float)
    m, k = loglik.shape
    if m == 0:
        return np.zeros(0, dtype=np.int64)
    d = _chain_len(m, 1, min_len)
    penalty = np.broadcast_to(np.asarray(switch_penalty, float), (m,))
    prior = np.zeros(k) if log_prior is None else np.asarray(log_prior, float)
    if d > 1 and k > 1 and np.all(np.isfinite(loglik)) and np.all(np.isfinite(prior)):
        return _decode_free_ring(loglik, d, penalty, prior)
    return _decode_free_shift(loglik, d, penalty, prior)


def _decode_free_shift(loglik: np.ndarray, d: int, penalty: np.ndarray, prior: np.ndarray) -> np.ndarray:
    """:func:`decode_free` as the chain is written: every state shifted one place per frame
    (``penalty``: the switch penalty, one number or one per frame)."""
    m, k = loglik.shape
    penalty = np.broadcast_to(np.asarray(penalty, float), (m,))
    score = np.full((k, d), NEG)
    score[:, 0] = loglik[0] + prior
    enter_from = np.zeros((m, k), dtype=np.int64)  # previous class when a segment starts at t
    stayed = np.zeros((m, k), dtype=bool)  # in the last chain state: came from itself?
    cls = np.arange(k)
    for t in range(1, m):
        done = score[:, d - 1]
        order = np.argsort(-done, kind="stable")
        best, second = order[0], (order[1] if k > 1 else order[0])
        prev = np.where(cls == best, second, best)
        enter = done[prev] - penalty[t] + prior
        new = np.empty((k, d))
        if d == 1:
            stay = score[:, 0]
            take = stay >= enter
            new[:, 0] = np.where(take, stay, enter)
            stayed[t] = take
        else:
            new[:, 0] = enter
            new[:, 1 : d - 1] = score[:, 0 : d - 2]
            stay, adv = score[:, d - 1], score[:, d - 2]
            take = stay >= adv
            new[:, d - 1] = np.where(take, stay, adv)
            stayed[t] = take
        enter_from[t] = prev
        score = new + loglik[t][:, None]
    return _backtrack(score, enter_from, stayed, d, np.arange(k), free=True)


def _decode_free_ring(loglik: np.ndarray, d: int, penalty: np.ndarray, prior: np.ndarray) -> np.ndarray:
    """:func:`_decode_free_shift` with the same additions in the same order, so the same answer
    to the last bit, in a third of the time: the chain's first d−1 states live in a ring buffer
    (the state that leaves the chain's middle makes room for the one that enters), so a frame
    costs a dozen operations on K-vectors instead of building a new K×d matrix.

    At frame t the slot ``t % (d−1)`` holds chain state d−2 of frame t−1, which either completes
    into the last state or is overwritten by the segment that starts at t.
    """
    m, k = loglik.shape
    pens = np.broadcast_to(np.asarray(penalty, float), (m,)).tolist()
    chain = np.full((k, d), NEG)  # columns 0..d-2: the ring; column d-1: the last (repeating) state
    chain[:, 0] = loglik[0] + prior
    last = chain[:, d - 1]
    slots = [chain[:, j] for j in range(d - 1)]
    rows = loglik[:, :, None]
    priors = prior.tolist()
    bests = np.zeros(m, dtype=np.int64)
    seconds = np.zeros(m, dtype=np.int64)
    stayed = np.zeros((m, k), dtype=bool)
    neg_inf = -np.inf
    for t in range(1, m):
        switch_penalty = pens[t]
        adv = slots[t % (d - 1)]
        best = int(last.argmax())
        top = float(last[best])
        last[best] = neg_inf
        second = int(last.argmax())
        last[best] = top
        bests[t] = best
        seconds[t] = second
        np.greater_equal(last, adv, out=stayed[t])
        enter_best = (float(last[second]) - switch_penalty) + priors[best]
        np.maximum(last, adv, out=last)
        np.add(top - switch_penalty, prior, out=adv)  # adv is the slot's view: the new state 0
        adv[best] = enter_best
        chain += rows[t]  # every state, the ring and the last, gains the frame's evidence
    enter_from = np.repeat(bests[:, None], k, axis=1)
    enter_from[np.arange(m), bests] = seconds
    score = np.empty((k, d))
    score[:, d - 1] = last
    for j in range(d - 1):
        score[:, j] = chain[:, (m - 1 - j) % (d - 1)]
    return _backtrack(score, enter_from, stayed, d, np.arange(k), free=True)


def decode_sequence(loglik: np.ndarray, sequence: list[int], min_len: int) -> tuple[np.ndarray, float]:
    """Align the frames to a fixed order of classes (each entry used once, in order).

    Returns the per-frame *position in the sequence* (so two identical neighbours stay apart)
    and the total log-likelihood of the alignment.
    """
    loglik = np.asarray(loglik, float)
    m = loglik.shape[0]
    n = len(sequence)
    if n == 0:
        raise ValueError("empty sequence")
    if m < n:
        raise ValueError(f"{m} frames cannot hold {n} segments")
    d = _chain_len(m, n, min_len)
    seq = np.asarray(sequence, dtype=np.int64)
    ll = loglik[:, seq]  # (M, n): score of segment s's class at each frame
    score = np.full((n, d), NEG)
    score[0, 0] = ll[0, 0]
    enter_from = np.zeros((m, n), dtype=np.int64)
    stayed = np.zeros((m, n), dtype=bool)
    for t in range(1, m):
        new = np.full((n, d), NEG)
        new[1:, 0] = score[:-1, d - 1]
        if d == 1:
            stay = score[:, 0]
            take = stay >= np.r_[NEG, score[:-1, 0]]
            new[:, 0] = np.where(take, stay, new[:, 0])
            stayed[t] = take
        else:
            new[:, 1 : d - 1] = score[:, 0 : d - 2]
            stay, adv = score[:, d - 1], score[:, d - 2]
            take = stay >= adv
            new[:, d - 1] = np.where(take, stay, adv)
            stayed[t] = take
        enter_from[t] = np.arange(n) - 1
        score = new + ll[t][None, :].T
    total = float(score[n - 1, d - 1])
    positions = _backtrack(score, enter_from, stayed, d, np.arange(n), free=False)
    return positions, total


def _backtrack(score, enter_from, stayed, d, classes, free: bool) -> np.ndarray:
    """Walk the stored decisions back from the best final state (always a completed chain)."""
    m = enter_from.shape[0]
    out = np.empty(m, dtype=np.int64)
    s = int(np.argmax(score[:, d - 1])) if free else score.shape[0] - 1
    j = d - 1
    for t in range(m - 1, -1, -1):
        out[t] = classes[s]
        if t == 0:
            break
        if d == 1:
            if not stayed[t, s]:
                s = int(enter_from[t, s])
        elif j == 0:
            s = int(enter_from[t, s])
            j = d - 1
        elif j == d - 1:
            if not stayed[t, s]:
                j = d - 2
        else:
            j -= 1
    return out


def runs(labels: np.ndarray) -> list[tuple[int, int, int]]:
    """(class, start, end inclusive) for each run of equal labels."""
    labels = np.asarray(labels)
    if labels.size == 0:
        return []
    change = np.flatnonzero(np.diff(labels)) + 1
    starts = np.r_[0, change]
    ends = np.r_[change - 1, len(labels) - 1]
    return [(int(labels[a]), int(a), int(b)) for a, b in zip(starts, ends)]

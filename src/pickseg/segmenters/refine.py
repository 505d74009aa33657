"""Post-decoding steps shared by the methods: onsets, repeated primitives, segment confidence.

The paper's rule is that "each primitive began at the point where its characteristic movement
pattern first emerged", so a boundary is moved to the onset of the next primitive's own channel;
a decoder alone would put it anywhere in a rest. Two identical primitives in a row (Table II,
seq. 13) leave one run of one class; they are told apart from a single back-and-forth primitive
by a rest between the two strokes.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..types import LABELS, Motion

# index of the class in LABELS -> function of (v, w) giving its characteristic magnitude
_PULL, _SLIDE, _SWING, _TILT, _TWIST = (LABELS.index(n) for n in ("pull", "slide", "swing", "tilt", "twist"))


def channel(motion: Motion, cls: int) -> np.ndarray:
    """Magnitude of the movement that defines class ``cls`` (Table I), per frame."""
    v, w = np.asarray(motion.v), np.asarray(motion.w)
    if cls == _PULL:
        return np.abs(v[:, 0])
    if cls == _SLIDE:
        return np.hypot(v[:, 1], v[:, 2])
    if cls == _SWING:
        return np.abs(w[:, 2])
    if cls == _TILT:
        return np.abs(w[:, 1])
    return np.abs(w[:, 0])


def refine_onsets(
    motion: Motion, labels: np.ndarray, min_len: int, threshold: float = 0.04, max_shift_s: float = 1.5,
    noise_factor: float = 3.0, classes: list[int] | None = None, residual: bool = True,
) -> np.ndarray:
    """Move each boundary to where the next segment's characteristic movement emerges.

    From the peak of the next segment's channel, walk back while the channel stays above
    ``threshold`` × that peak; the onset is the first frame above it. The shift never crosses the
    previous segment's own peak (co-articulation allows overlap, not a primitive swallowing its
    predecessor) and keeps both segments at least ``min_len`` frames long. ``labels`` are class
    indices, or segment ids when ``classes`` maps each id to its class.
    """
    from .decode import runs

    labels = np.array(labels, copy=True)
    segs = runs(labels)
    if len(segs) < 2:
        return labels
    rate = motion.rate_hz
    max_shift = int(round(max_shift_s * rate))
    starts = [s[1] for s in segs]
    cls_of = (lambda x: x) if classes is None else (lambda x: classes[x])
    chans: dict[int, np.ndarray] = {}
    floors: dict[int, float] = {}
    scales = (max(float(np.abs(motion.v).max(initial=0)), 1e-9), max(float(np.abs(motion.w).max(initial=0)), 1e-9))

    def chan(c: int) -> np.ndarray:  # each class's channel and resting level once
        if c not in chans:
            chans[c] = channel(motion, c)
            floors[c] = float(np.percentile(chans[c], 10))
        return chans[c]

    for i in range(1, len(segs)):
        c_prev, c = cls_of(segs[i - 1][0]), cls_of(segs[i][0])
        if c == c_prev:
            continue
        # work on the two segments' frames only, so the whole pass stays linear in length
        w0, (_, a, b) = starts[i - 1], segs[i]
        e_prev = chan(c_prev)[w0 : b + 1]
        A, B = a - w0, b - w0
        if residual:
            # the previous primitive leaks into this one's channel (coupled translation of a
            # swing or tilt, a misaligned frame): only motion it does not explain marks an onset
            e = _residual_channel(motion, c, e_prev, A, w0, b + 1, scales)
            floor = float(np.percentile(e, 10))
        else:
            e = chan(c)[w0 : b + 1]
            floor = floors[c]
        peak = A + _first_strong(e[A : B + 1])
        prev_peak = _last_strong(e_prev[:A]) if A > 0 else 0
        lo = max(prev_peak + 1, min_len, A - max_shift)
        hi = min(peak, B - min_len + 1)
        if hi <= lo:
            continue
        # never below the channel's resting level: tremor and noise are not an onset
        level = max(threshold * e[peak], noise_factor * floor)
        below = np.flatnonzero(e[lo : hi + 1] < level)
        if below.size == 0:
            continue  # the channel never rests between the two: keep the decoder's boundary
        onset = _extrapolated_onset(e, lo + int(below[-1]) + 1, peak, level)
        starts[i] = w0 + int(min(max(onset, lo), hi))
    out = np.empty_like(labels)
    bounds = starts + [len(labels)]
    for i, (c, _, _) in enumerate(segs):
        out[bounds[i] : bounds[i + 1]] = c
    return out


def _residual_channel(motion: Motion, cls: int, e_prev: np.ndarray, a: int, w0: int, w1: int,
                      scales: tuple[float, float]) -> np.ndarray:
    """Class ``cls``'s channel on frames w0…w1−1 once the previous primitive's own direction of
    motion is removed (``e_prev`` and ``a``, the start of the next segment, are local to w0).

    That direction is the principal axis of the six normalised velocities where the previous
    primitive moves strongly (its back-and-forth strokes share it); projecting it out of every
    frame leaves what the next primitive adds.
    """
    sv, sw = scales
    v, w = np.asarray(motion.v)[w0:w1], np.asarray(motion.w)[w0:w1]
    sub = replace(motion, v=v, w=w)
    head = e_prev[:a]
    core = np.flatnonzero(head >= 0.3 * head.max(initial=0)) if head.size else head.astype(int)
    if core.size < 3:
        return channel(sub, cls)
    x = np.hstack([v / sv, w / sw])
    _, _, vt = np.linalg.svd(x[core], full_matrices=False)
    u = vt[0]
    r = x - np.outer(x @ u, u)
    return channel(replace(sub, v=r[:, :3] * sv, w=r[:, 3:] * sw), cls)


def _first_strong(e: np.ndarray, frac: float = 0.5) -> int:
    """Peak of the first stroke that reaches ``frac`` of the maximum (a back-and-forth primitive's
    later strokes must not hide where it began)."""
    if e.size == 0:
        return 0
    strong = np.flatnonzero(e >= frac * e.max())
    i = int(strong[0])
    while i + 1 < len(e) and e[i + 1] >= e[i]:
        i += 1
    return i


def _last_strong(e: np.ndarray, frac: float = 0.8) -> int:
    """Last frame where a segment's own movement is still near its maximum."""
    if e.size == 0:
        return 0
    return int(np.flatnonzero(e >= frac * e.max())[-1])


def _crossing(e: np.ndarray, i: int, level: float) -> float:
    """Fractional frame where ``e`` rises through ``level`` between frames i−1 and i."""
    if i <= 0:
        return float(i)
    a, b = e[i - 1], e[i]
    return float(i - 1 + (level - a) / (b - a)) if b > a else float(i)


def _minjerk_tau(fraction: float) -> float:
    """Phase τ at which a minimum-jerk speed profile 16τ²(1−τ)² first reaches ``fraction`` of its peak."""
    f = min(max(fraction, 1e-6), 1.0)
    return 0.5 * (1.0 - np.sqrt(max(1.0 - np.sqrt(f), 0.0)))


def _extrapolated_onset(e: np.ndarray, first_above: int, peak: int, level: float, damping: float = 0.4) -> int:
    """Where the rise that crosses ``level`` at ``first_above`` actually began.

    A threshold crossing always lags a smooth onset. Reading the rise at two levels (the
    threshold and a quarter of the peak) and assuming a minimum-jerk shape places the start
    (τ = 0) whatever the primitive's duration; ``damping`` < 1 hedges against rises that are
    steeper than minimum jerk (smoothing and lag already spread them).
    """
    top = e[peak]
    quarter = 0.25 * top
    if top <= 0 or level >= quarter:
        return first_above
    above = np.flatnonzero(e[first_above : peak + 1] >= quarter)
    if above.size == 0:
        return first_above
    t_lo = _crossing(e, first_above, level)
    t_q = _crossing(e, first_above + int(above[0]), quarter)
    tau_lo, tau_q = _minjerk_tau(level / top), _minjerk_tau(0.25)
    back = damping * tau_lo / (tau_q - tau_lo) * max(t_q - t_lo, 0.0)
    return int(round(t_lo - back))


def absorb_tails(motion: Motion, labels: np.ndarray, max_len_s: float = 1.2, head: float = 0.25) -> np.ndarray:
    """Give back to a primitive the short segment that is only its own decay.

    A swing's translation can outlast its yaw, a tilt's drop its pitch: the decoder then sees a
    short translation "without significant rotation" and names it slide or pull. A real primitive's
    channel rises and falls inside its segment; this one's is highest at its first frames and only
    fades, so it joins the segment before it.
    """
    from .decode import runs

    labels = np.array(labels, copy=True)
    segs = runs(labels)
    max_len = int(round(max_len_s * motion.rate_hz))
    chans = {c: channel(motion, c) for c in (_PULL, _SLIDE)}
    for i in range(1, len(segs)):
        c, a, b = segs[i]
        if b - a + 1 > max_len or c not in (_PULL, _SLIDE) or segs[i - 1][0] not in (_SWING, _TILT):
            continue
        e = chans[c][a : b + 1]
        top = int(np.argmax(e))
        if top <= head * (len(e) - 1) and e[0] >= 0.5 * e[top] and e[-1] <= 0.5 * e[top]:
            labels[a : b + 1] = labels[a - 1]
            segs[i] = (int(labels[a - 1]), a, b)
    return labels


def split_repeats(
    motion: Motion,
    labels: np.ndarray,
    min_len: int,
    rest_level: float = 0.12,
    min_gap_s: float = 0.2,
    min_peak: float = 0.1,
    min_stroke: float = 0.15,
) -> list[tuple[int, int, int]]:
    """Runs of one class, split wherever two strokes are separated by a rest.

    Returns (class, start, end) segments. Each split puts the boundary at the onset of the later
    stroke, and both halves are examined again, so three twists in a row become three segments.
    A back-and-forth twist reverses without resting, so it stays one segment.
    """
    from .decode import runs

    out: list[tuple[int, int, int]] = []
    min_gap = max(2, int(round(min_gap_s * motion.rate_hz)))
    chans: dict[int, tuple[np.ndarray, float]] = {}  # each class's channel and its peak, once
    for c, a, b in runs(labels):
        if c not in chans:
            e = channel(motion, c)
            chans[c] = e, float(e.max(initial=0))
        e, top = chans[c]
        peak = float(e[a : b + 1].max()) if b >= a else 0.0
        # a stroke is a movement, not the hand's drift: at least min_stroke of the channel's peak
        least = max(min_peak * peak, min_stroke * top)
        out.extend((c, s, t) for s, t in _split_run(e, a, b, peak, min_len, min_gap, rest_level, least))
    return out


def _split_run(e, a, b, peak, min_len, min_gap, rest_level, least) -> list[tuple[int, int]]:
    """Recursive half of :func:`split_repeats` on frames a…b of channel ``e``."""
    if peak <= 0 or (b - a + 1) < 2 * min_len + min_gap:
        return [(a, b)]
    seg = e[a : b + 1]
    cut = _longest_inner_gap(seg < rest_level * peak, min_gap)
    if cut is None:
        return [(a, b)]
    g0, g1 = cut
    left, right = seg[:g0], seg[g1 + 1 :]
    # the later piece must be a movement of its own: one that rises and falls, or the run's main
    # stroke cut short by the next primitive's start (co-articulation)
    whole = _is_stroke(right) or right.max(initial=0) >= 0.5 * peak
    if not (left.size >= min_len and right.size >= min_len and left.max(initial=0) >= least
            and right.max(initial=0) >= least and whole):
        return [(a, b)]
    top = a + g1 + 1 + _first_strong(right)
    # its onset, read against its own peak: walk back from it to the last frame of rest
    level = 0.04 * e[top]
    calm = np.flatnonzero(e[a + g0 : top + 1] < level)
    first_above = a + g0 + int(calm[-1]) + 1 if calm.size else a + g1 + 1
    split = _extrapolated_onset(e, first_above, top, level)
    split = int(min(max(split, a + g0 + 1), a + g1 + 1))
    if split - a < min_len or b - split + 1 < min_len:
        return [(a, b)]
    return (_split_run(e, a, split - 1, peak, min_len, min_gap, rest_level, least)
            + _split_run(e, split, b, peak, min_len, min_gap, rest_level, least))


def forced_split(motion: Motion, cls: int, a: int, b: int, min_len: int) -> int:
    """Start of the second of two same-class strokes known to lie in frames a…b.

    The onset after the deepest rest between the two strokes: where the channel, having fallen
    to its minimum between them, rises again above 10 % of the later stroke's peak.
    """
    e = channel(motion, cls)[a : b + 1]
    n = len(e)
    lo, hi = min_len, n - min_len
    if hi <= lo:
        return a + n // 2
    # the valley between the strokes: lowest point with a fair share of the movement either side
    mass = np.cumsum(e) / max(float(e.sum()), 1e-12)
    inner = np.flatnonzero((mass >= 0.15) & (mass <= 0.85) & (np.arange(n) >= lo) & (np.arange(n) < hi))
    dip = int(inner[np.argmin(e[inner])]) if inner.size else lo + int(np.argmin(e[lo:hi]))
    after = e[dip:]
    level = max(0.04 * float(after.max(initial=0)), 3.0 * float(np.percentile(e, 10)))
    rising = np.flatnonzero(after[: hi - dip] >= level)
    onset = dip + (int(rising[0]) if rising.size else 0)
    return a + int(min(max(onset, lo), hi))


def _is_stroke(e: np.ndarray) -> bool:
    """A whole movement rises and falls inside the piece; the rising edge of the *next*
    primitive's leakage into this channel does not (it peaks at the piece's end)."""
    top = int(np.argmax(e))
    return top < len(e) - 2 and e[-1] <= 0.5 * e[top]


def _longest_inner_gap(quiet: np.ndarray, min_gap: int) -> tuple[int, int] | None:
    """Longest run of True not touching either end, if at least ``min_gap`` long."""
    best = None
    n = len(quiet)
    i = 0
    while i < n:
        if quiet[i]:
            j = i
            while j + 1 < n and quiet[j + 1]:
                j += 1
            if i > 0 and j < n - 1 and (j - i + 1) >= min_gap:
                if best is None or (j - i) > (best[1] - best[0]):
                    best = (i, j)
            i = j + 1
        else:
            i += 1
    return best


def segment_confidence(post: np.ndarray, segs: list[tuple[int, int, int]], weight: np.ndarray) -> list[float]:
    """Mean posterior of the chosen class over a segment, weighted by activity (rest says little)."""
    out = []
    for c, a, b in segs:
        w = weight[a : b + 1] + 1e-6
        out.append(float(np.sum(post[a : b + 1, c] * w) / np.sum(w)))
    return out

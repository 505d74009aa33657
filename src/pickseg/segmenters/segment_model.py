"""A user's own primitives, learned from labelled recordings: a segment-level hidden
semi-Markov model over any vocabulary, with ``none`` for what no label covers.

Real movement units are whole strokes, so they are modelled whole. A span of frames is scored
as each learned label by what it does as a unit — its duration, speed profile, the direction
and size of its displacement in the recording's frame, its net rotation, its strokes and its
Table I axis shares — against how an arbitrary span of the same recordings looks (a likelihood
ratio, so that segmentations with more or fewer segments compare fairly). A boundary is scored
by the motion at it — speed, depth of the speed valley, rising or falling, turn of the
direction of motion, change of axis shares — learned separately for the cuts between two
movements, into a pause and out of one. The order of the units is learned as transitions
between movement labels that see through pauses (a grasp between two units does not hide which
unit came before). A Viterbi search over all segmentations with durations up to the longest
learned unit (×2) gives the answer.

Pauses and gaps: a gap between labelled segments is ``none``; a label whose segments barely
move (an annotator's ``idle``) is a pause label too. Nothing here depends on absolute position,
so a lab frame offset or another person's reach does not matter; directions are augmented with
small rotations of the frame and durations with changes of tempo.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..types import NONE, Motion
from .features import FeatureConfig, frame_features
from .motion import MotionEvidence, motion_evidence, pauses


NONE_MOVING = "none~moving"  # internal: a gap in which the hand moves; answered as none
NEG = -1e18
EPS = 1e-9

SPAN_GROUPS = {
    "duration": [0],
    "speed": [1, 2],
    "displacement": [3, 4, 5, 6, 7],
    "rotation": [8, 9, 10, 11],
    "strokes": [12, 13],
    "axes": [14, 15, 16, 17, 18, 19],
}
CUT_GROUPS = {
    "pauses": [0, 1],
    "minima": [2, 3],
    "turns": [4],
    "axes": [5],
}
EVIDENCE = ("strokes", "minima", "pauses", "turns", "axes")
"""Pieces of motion evidence that can be switched off (for the ablation in benchmarks/real)."""

CUT_TYPES = ("move-move", "move-pause", "pause-move", "pause-pause")


@dataclass
class Span:
    """A labelled stretch of one training recording: frames start…end inclusive."""

    label: str
    start: int
    end: int


class _Cumulative:
    """Prefix sums of the per-frame quantities a span's features are made of."""

    def __init__(self, motion: Motion, ev: MotionEvidence, config: FeatureConfig) -> None:
        dt = 1.0 / motion.rate_hz
        v, w = np.asarray(motion.v, float), np.asarray(motion.w, float)
        f = frame_features(motion, config)
        act = f.activity + 1e-3
        cols = np.column_stack([
            v * dt,  # 0-2 displacement
            w * dt,  # 3-5 integrated rotation
            f.speed_v * dt,  # 6 path length
            f.speed_w * dt,  # 7 angle travelled
            ev.speed,  # 8 mean speed
            ev.peaks.astype(float),  # 9 strokes
            act[:, None] * f.v_share,  # 10-12 axis shares, weighted by activity (Table I)
            act[:, None] * f.w_share,  # 13-15
            act,  # 16
            ev.minima.astype(float),  # 17 inner minima
        ])
        self.c = np.vstack([np.zeros((1, cols.shape[1])), np.cumsum(cols, axis=0)])
        self.speed = ev.speed
        self.dt = dt
        # sparse table of speed maxima: the peak of any span in two look-ups
        self._max = [np.asarray(ev.speed, float)]
        while 2 ** len(self._max) <= len(ev.speed):
            prev, h = self._max[-1], 2 ** (len(self._max) - 1)
            self._max.append(np.maximum(prev[:-h], prev[h:]))

    def peak(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Highest speed on frames starts … ends−1 (each span at least one frame)."""
        n = ends - starts
        k = np.floor(np.log2(np.maximum(n, 1))).astype(np.int64)
        out = np.empty(len(starts))
        for lev in np.unique(k):
            sel = k == lev
            tab = self._max[lev]
            out[sel] = np.maximum(tab[starts[sel]], tab[ends[sel] - 2 ** lev])
        return out

    def features(self, starts: np.ndarray, ends) -> np.ndarray:
        """Span features of frames starts[i] … ends[i]−1, one row per span (see SPAN_GROUPS)."""
        starts = np.asarray(starts, dtype=np.int64)
        ends = np.broadcast_to(np.asarray(ends, dtype=np.int64), starts.shape)
        n = (ends - starts).astype(float)
        tot = self.c[ends] - self.c[starts]
        disp = tot[:, 0:3]
        dist = np.linalg.norm(disp, axis=1)
        rot = tot[:, 3:6]
        peak = self.peak(starts, ends)
        act = tot[:, 16:17]
        inner_min = tot[:, 17] - self._is(starts, 17)
        return np.column_stack([
            np.log(n * self.dt),
            tot[:, 8] / n,
            peak,
            disp / (dist[:, None] + 1e-3),
            np.log(dist + 1e-3),
            dist / (tot[:, 6] + 1e-3),
            np.clip(rot, -np.pi, np.pi),
            np.log(tot[:, 7] + 1e-2),
            tot[:, 9],
            inner_min,
            tot[:, 10:13] / act,
            tot[:, 13:16] / act,
        ])

    def _is(self, starts: np.ndarray, col: int) -> np.ndarray:
        return self.c[starts + 1, col] - self.c[starts, col]


def cut_features(motion: Motion, ev: MotionEvidence, config: FeatureConfig, window_s: float = 0.4) -> np.ndarray:
    """(M, 6) evidence for a boundary at each frame (a segment starting there), see CUT_GROUPS."""
    m = len(ev.speed)
    idx = np.flatnonzero(ev.minima)
    t = np.arange(m)
    if idx.size:
        pos = np.searchsorted(idx, t)
        left = idx[np.clip(pos - 1, 0, idx.size - 1)]
        right = idx[np.clip(pos, 0, idx.size - 1)]
        dist = np.minimum(np.abs(t - left), np.abs(right - t)) / motion.rate_hz
    else:
        dist = np.full(m, 2.0)
    f = frame_features(motion, config)
    k = max(1, int(round(window_s * motion.rate_hz)))
    sh = np.hstack([f.v_share, f.w_share]) * f.activity[:, None]
    c = np.vstack([np.zeros((1, 6)), np.cumsum(sh, axis=0)])
    wa = np.r_[0.0, np.cumsum(f.activity)]
    lo, hi = np.clip(t - k, 0, m), np.clip(t + k, 0, m)
    before = (c[t] - c[lo]) / (wa[t] - wa[lo] + 1e-3)[:, None]
    after = (c[hi] - c[t]) / (wa[hi] - wa[t] + 1e-3)[:, None]
    return np.column_stack([
        np.log(ev.speed + 0.02),
        np.clip(ev.slope, -5, 5),
        ev.local_depth,
        np.minimum(dist, 1.0),
        ev.turn,
        0.5 * np.abs(before - after).sum(1),
    ])


@dataclass
class _Gauss:
    """Diagonal Gaussian; log density up to a shared constant."""

    mean: np.ndarray
    var: np.ndarray

    def logpdf(self, x: np.ndarray) -> np.ndarray:
        return -0.5 * (((x - self.mean) ** 2) / self.var + np.log(self.var)).sum(-1)

    @classmethod
    def fit(cls, x: np.ndarray, floor: np.ndarray) -> "_Gauss":
        return cls(x.mean(0), np.maximum(x.var(0), floor))

    def to_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "var": self.var.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> "_Gauss":
        return cls(np.asarray(d["mean"], float), np.asarray(d["var"], float))


def _rotations(rng: np.random.Generator, n: int, max_deg: float) -> np.ndarray:
    from ..preprocess.quaternion import from_axis_angle, to_matrix

    if n == 0:
        return np.zeros((0, 3, 3))
    return to_matrix(from_axis_angle(rng.normal(size=(n, 3)), np.deg2rad(rng.uniform(0, max_deg, n))))


@dataclass
class SegmentModel:
    """Learned primitives of any vocabulary, decoded as a semi-Markov chain (see module doc).

    Parameters
    ----------
    span_weight, cut_weight, transition_weight: weights of the three kinds of evidence.
    pause_speed: a label whose segments move on average slower than this (relative to the
        recording's peak speed) is a pause label, like ``none``.
    augment, max_misalignment_deg, tempo_range, size_range: copies of each training span with
        the frame rotated, the tempo and the size changed (other people, other labs).
    smoothing: pseudo-count of every transition, so an order never seen is unlikely, not impossible.
    spread: least variance of a learned label's span features, as a share of the variance of
        arbitrary spans: what one person's few examples cannot show of how others vary.
    disabled: pieces of motion evidence left out (any of :data:`EVIDENCE`), for ablations.
    none_threshold, none_rate: when the examples show no gap, a span is ``none`` where no label
        explains it better than an arbitrary span by ``none_threshold`` (log-likelihood), and
        ``none_rate`` is how often one follows a unit (None: never answer none untaught).
    name_pauses: a rest decoded as ``none`` takes a taught pause label (``idle``) that explains
        it within this much log-likelihood of ``none`` (None: keep ``none``).
    frame_search, frame_margin, frame_search_below: turns (degrees about the vertical) under
        which a recording is also read, plain and mirrored; how much better (log-likelihood per
        second) a turned reading must explain it to be taken; and the search is made only when
        the recording as recorded scores below ``frame_search_below`` × what the model scores
        on its own sequences.
    """

    span_weight: float = 0.5
    cut_weight: float = 3.0
    transition_weight: float = 1.0
    pause_speed: float = 0.15
    augment: int = 20
    max_misalignment_deg: float = 15.0
    tempo_range: tuple[float, float] = (0.75, 1.33)
    size_range: tuple[float, float] = (0.8, 1.25)
    smoothing: float = 0.5
    spread: float = 0.02
    disabled: tuple[str, ...] = ()
    angular_weight: float = 0.0
    frame_search: tuple[float, ...] = (0.0, 45.0, 90.0, 135.0, 180.0, -135.0, -90.0, -45.0)
    frame_margin: float = 5.0
    frame_search_below: float = 0.8
    none_threshold: float | None = 8.0
    none_rate: float = 0.05
    name_pauses: float | None = 10.0
    pause_levels: tuple[float, ...] = (0.6, 1.0, 1.6)
    seed: int = 0
    config: FeatureConfig = field(default_factory=FeatureConfig)

    # ------------------------------------------------------------------ learning
    def _span_cols(self) -> np.ndarray:
        off = {g for g in self.disabled if g in SPAN_GROUPS}
        return np.array([i for g, ix in SPAN_GROUPS.items() if g not in off for i in ix])

    def _cut_cols(self) -> np.ndarray:
        off = {g for g in self.disabled if g in CUT_GROUPS}
        return np.array([i for g, ix in CUT_GROUPS.items() if g not in off for i in ix], dtype=np.int64)

    def _evidence(self, motion: Motion) -> tuple[_Cumulative, np.ndarray, MotionEvidence]:
        ev = motion_evidence(motion, config=self.config, angular_weight=self.angular_weight)
        return _Cumulative(motion, ev, self.config), cut_features(motion, ev, self.config), ev

    def candidates(self, ev: MotionEvidence) -> np.ndarray:
        """Frames where a segment may start: speed minima, both edges of every pause (at the
        learned level and around it) and sharp turns of the direction of motion."""
        m = len(ev.speed)
        ok = np.zeros(m + 1, dtype=bool)
        ok[0] = True
        if "minima" not in self.disabled:
            ok[:m] |= ev.minima
        if "pauses" not in self.disabled:
            for f in self.pause_levels:
                for a, b in pauses(ev.speed, f * self.pause_level_):
                    ok[a] = ok[min(b + 1, m)] = True
        if "turns" not in self.disabled:
            from .motion import prominent_peaks

            turns = prominent_peaks(ev.turn, 0.2)
            ok[turns[ev.turn[turns] >= 0.5]] = True
        if not ok[1:m].any():  # no evidence at all: every frame is a candidate
            ok[:] = True
        return ok

    def fit(self, recordings: Sequence[tuple[Motion, Sequence[Span]]]) -> "SegmentModel":
        """Learn from labelled recordings: whole sequences (gaps as ``none`` spans) or single
        primitives (one span each)."""
        rng = np.random.default_rng(self.seed)
        spans_x: dict[str, list[np.ndarray]] = {}
        cuts: list[tuple[str, str, np.ndarray]] = []
        seqs, durations, speeds, evidence, levels = [], {}, {}, [], []
        for motion, spans in recordings:
            spans = [s for s in spans if s.end >= s.start]
            if not spans:
                continue
            cum, cutf, ev = self._evidence(motion)
            levels += [ev.speed[s.start] for s in spans if s.label == NONE and s.start > 0]
            levels += [ev.speed[s.end + 1] for s in spans if s.label == NONE and s.end + 1 < len(motion)]
            evidence.append((len(motion), motion.rate_hz, cum, cutf))
            seq = []
            for s in spans:
                x = cum.features(np.array([s.start]), s.end + 1)[0]
                seq.append((s.label, float(x[1])))
                spans_x.setdefault(s.label, []).append(x)
                durations.setdefault(s.label, []).append((s.end - s.start + 1) / motion.rate_hz)
                speeds.setdefault(s.label, []).append(float(x[1]))
            seqs.append(seq)
            cuts += [(a, b, cutf[s.start]) for a, b, s in zip(seq, seq[1:], spans[1:])]
        if not seqs:
            raise ValueError("no labelled spans to learn from")
        # a gap that moves (a transit nobody named) is learned apart from one that rests
        for lab, xs in list(spans_x.items()):
            if lab == NONE:
                moving = [x for x in xs if x[1] >= self.pause_speed]
                resting = [x for x in xs if x[1] < self.pause_speed]
                if len(moving) >= 2 and len(resting) >= 2 and NONE_MOVING not in spans_x:
                    spans_x[NONE], spans_x[NONE_MOVING] = resting, moving
                    durations[NONE_MOVING] = durations[NONE]
                    speeds[NONE_MOVING] = [x[1] for x in moving]
        self._pause = {lab for lab, v in speeds.items()
                       if lab in (NONE, NONE_MOVING) or np.mean(v) < self.pause_speed}
        # what an arbitrary span and an arbitrary frame of these recordings look like
        longest = min(6.0, 2 * max(max(v) for v in durations.values()))
        bg_span, bg_cut = [], []
        for m, rate, cum, cutf in evidence:
            dmax = max(2, int(round(longest * rate)))
            e, d = np.meshgrid(np.arange(2, m + 1, 2), np.arange(2, dmax + 1, 2), indexing="ij")
            keep = e - d >= 0
            bg_span.append(cum.features((e - d)[keep], e[keep]))
            bg_cut.append(cutf)
        split = NONE_MOVING in spans_x

        def name(item: tuple[str, float]) -> str:
            return NONE_MOVING if split and item[0] == NONE and item[1] >= self.pause_speed else item[0]

        seqs = [[name(it) for it in seq] for seq in seqs]
        cuts_x: dict[str, list[np.ndarray]] = {t: [] for t in CUT_TYPES}
        for a, b, x in cuts:
            cuts_x[self._cut_type(name(a), name(b))].append(x)
        self.pause_level_ = float(np.clip(np.median(levels), 0.02, 0.3)) if levels else 0.08
        untaught = NONE not in spans_x and self.none_threshold is not None
        if untaught:  # no gap in the examples: none is what no label explains
            self._pause.add(NONE)
            durations[NONE] = [0.4, max(max(v) for v in durations.values())]
        self.labels_ = tuple(sorted(set(spans_x) | ({NONE} if untaught else set())))
        self.pause_labels_ = tuple(sorted(self._pause))
        bg = np.vstack(bg_span)
        bgc = np.vstack(bg_cut)
        self.bg_span_ = _Gauss.fit(bg, 1e-4 * np.ones(bg.shape[1]))
        self.bg_cut_ = _Gauss.fit(bgc, 1e-4 * np.ones(bgc.shape[1]))
        floor = self.spread * self.bg_span_.var + 1e-3
        self.span_models_ = {}
        for lab, xs in spans_x.items():
            self.span_models_[lab] = _Gauss.fit(self._augment(np.array(xs), rng), floor)
        self.span_bias_ = {lab: 0.0 for lab in self.labels_}
        cfloor = 0.05 * self.bg_cut_.var + 1e-3
        self.cut_models_ = {t: _Gauss.fit(np.array(x), cfloor) for t, x in cuts_x.items() if len(x) >= 3}
        # "any span" is the mixture of all: never narrower than one of its parts, or a span unlike
        # every example would score far above them all for being unlike the background too
        for bg, parts in ((self.bg_span_, self.span_models_), (self.bg_cut_, self.cut_models_)):
            if parts:
                bg.var = np.maximum(bg.var, np.max([g.var for g in parts.values()], axis=0))
        lo = {lab: min(v) for lab, v in durations.items()}
        hi = {lab: max(v) for lab, v in durations.items()}
        self.min_duration_s_ = {lab: 0.75 * lo[lab] for lab in self.labels_}
        self.max_duration_s_ = {lab: min(2.0 * hi[lab] + 0.5, 30.0) for lab in self.labels_}
        if untaught:
            self.span_models_[NONE] = _Gauss(self.bg_span_.mean.copy(), self.bg_span_.var.copy())
            self.span_bias_[NONE] = -float(self.none_threshold)
        self._fit_transitions(seqs)
        if untaught:  # a rare answer: after any unit, as often as the smoothing allows at most
            col = self.pause_labels_.index(NONE)
            P = np.exp(self.log_P_)
            P[:, col] = 0.0
            P *= (1 - self.none_rate) / P.sum(1, keepdims=True)
            P[:, col] = self.none_rate
            self.log_P_ = np.log(P)
        self.vertical_ = np.array([0.0, 0.0, 1.0])
        # how well the model explains its own sequences (a few), per second: a recording read far
        # worse than that may be in another frame, and only then is the frame searched
        seqs_in = [m for m, spans in recordings if sum(x.label not in self._pause for x in spans) >= 2][:3]
        self.typical_score_per_s_ = (float(np.median([self._viterbi(m)[1] * m.rate_hz / len(m) for m in seqs_in]))
                                     if seqs_in else None)
        return self

    def _cut_type(self, a: str, b: str) -> str:
        return f"{'pause' if a in self._pause else 'move'}-{'pause' if b in self._pause else 'move'}"

    def _augment(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Copies of span features with the frame rotated and tempo and size changed."""
        n = len(x) * self.augment
        if n == 0:
            return x
        rep = np.repeat(x, self.augment, axis=0)
        R = _rotations(rng, n, self.max_misalignment_deg)
        rep[:, 3:6] = np.einsum("nij,nj->ni", R, rep[:, 3:6])
        rep[:, 8:11] = np.einsum("nij,nj->ni", R, rep[:, 8:11])
        tempo = np.exp(rng.uniform(*np.log(self.tempo_range), n))
        size = np.exp(rng.uniform(*np.log(self.size_range), n))
        rep[:, 0] += np.log(tempo)
        rep[:, 6] += np.log(size)
        rep[:, 8:11] *= size[:, None]
        return np.vstack([x, rep])

    def _fit_transitions(self, seqs: list[list[str]]) -> None:
        """Order of movement labels (pauses see-through), and where pauses come.

        Only recordings of two or more movement units teach an order: single-primitive
        examples say nothing of what follows what, so without sequences every order (and the
        end) is equally likely.
        """
        moves = [lab for lab in self.labels_ if lab not in self._pause]
        ctx = ["<start>"] + moves
        nxt = moves + ["<end>"]
        a = self.smoothing
        T = np.full((len(ctx), len(nxt)), a)
        P = np.full((len(ctx), len(self.pause_labels_) + 1), a)  # last column: no pause follows
        for seq in seqs:
            if sum(lab not in self._pause for lab in seq) < 2:
                continue
            prev = "<start>"
            pending = None
            for lab in seq + ["<end>"]:
                if lab in self._pause:
                    pending = lab
                    continue
                if lab != "<end>" or pending is not None:
                    P[ctx.index(prev), self.pause_labels_.index(pending) if pending else -1] += 1
                T[ctx.index(prev), nxt.index(lab)] += 1
                prev, pending = lab, None
        self.moves_ = tuple(moves)
        self.log_T_ = np.log(T / T.sum(1, keepdims=True))
        self.log_P_ = np.log(P / P.sum(1, keepdims=True))

    # ------------------------------------------------------------------ answering
    def _states(self) -> list[tuple[str, int]]:
        """(label, context): a movement label is its own context; a pause label remembers the
        movement before it (index into ['<start>'] + moves)."""
        out = [(lab, 1 + i) for i, lab in enumerate(self.moves_)]
        for p in self.pause_labels_:
            out += [(p, c) for c in range(len(self.moves_) + 1)]
        return out

    def decode(self, motion: Motion, sequence: Sequence[str] | None = None) -> list[tuple[str, int, int]]:
        """The most likely segmentation: (label, start, end inclusive) covering every frame.

        With ``frame_search``, the recording is also read turned about the vertical by each of
        those angles (another lab, a person facing elsewhere) and the reading that the model
        explains best wins, by at least ``frame_margin`` per second over the frame as recorded.
        """
        if sequence is not None:
            unknown = [lab for lab in sequence if lab not in self.labels_ or lab == NONE_MOVING]
            if unknown or not sequence:
                raise ValueError(f"cannot align to {', '.join(unknown) or 'an empty sequence'}")
        segs, best = self._viterbi(motion, sequence)
        self.frame_yaw_, self.frame_mirrored_, read = 0.0, False, motion
        seconds = len(motion) / motion.rate_hz
        typical = getattr(self, "typical_score_per_s_", None)
        if not (typical and best >= self.frame_search_below * typical * seconds):
            margin = self.frame_margin * seconds
            for mirrored in (False, True):
                for deg in self.frame_search:
                    if deg == 0 and not mirrored:
                        continue
                    turned = _yawed(motion, deg, self.vertical_, mirrored)
                    cand, score = self._viterbi(turned, sequence)
                    if score > best + margin:
                        segs, best, read = cand, score, turned
                        self.frame_yaw_, self.frame_mirrored_ = float(deg), mirrored
        self.score_ = best
        if self.name_pauses is not None:
            segs = self._name_pauses(read, segs)
        return _merge([(NONE if lab == NONE_MOVING else lab, a, b) for lab, a, b in segs])

    def _name_pauses(self, motion: Motion, segs: list[tuple[str, int, int]]) -> list[tuple[str, int, int]]:
        """A rest answered ``none`` that a taught pause label (an annotator's ``idle``) explains
        about as well — within ``name_pauses`` log-likelihood — takes that label: ``none`` is
        for what no label covers, and the examples named such pauses."""
        named = [lab for lab in self.pause_labels_ if lab not in (NONE, NONE_MOVING)]
        if not named or NONE not in self.span_models_:
            return segs
        cum, _, _ = self._evidence(motion)
        cols = self._span_cols()
        out = []
        for lab, a, b in segs:
            if lab == NONE:
                x = cum.features(np.array([a]), b + 1)[:, cols]
                score = {k: _sub(self.span_models_[k], cols).logpdf(x)[0] * self.span_weight
                         + self.span_bias_.get(k, 0.0) for k in [NONE, *named]}
                best = max(named, key=score.get)
                if score[best] >= score[NONE] - self.name_pauses:
                    lab = best
            out.append((lab, a, b))
        return out

    def _chain(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
        """States (their labels), transitions, start and end scores of the learned order."""
        states = self._states()
        S = len(states)
        labs = [lab for lab, _ in states]
        ctxs = np.array([c for _, c in states])
        is_pause = np.array([lab in self._pause for lab in labs])
        nmov = len(self.moves_)
        A = np.full((S, S), NEG)
        for i, (li, ci) in enumerate(states):
            for j, (lj, cj) in enumerate(states):
                if not is_pause[j]:
                    v = self.log_T_[ci, self.moves_.index(lj)]
                    if not is_pause[i]:
                        v += self.log_P_[ci, -1]
                    A[i, j] = v
                elif not is_pause[i] and cj == ci:
                    A[i, j] = self.log_P_[ci, self.pause_labels_.index(lj)]
        start = np.full(S, NEG)
        for j, (lj, cj) in enumerate(states):
            if not is_pause[j]:
                start[j] = self.log_T_[0, self.moves_.index(lj)] + self.log_P_[0, -1]
            elif cj == 0:
                start[j] = self.log_P_[0, self.pause_labels_.index(lj)]
        end = np.array([self.log_T_[c, nmov] for c in ctxs])
        w = self.transition_weight
        return labs, A * w, start * w, end * w

    def _sequence_chain(self, sequence: Sequence[str]) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
        """States of a given order of labels, each used once, with a pause allowed between two
        (and before the first, after the last), as often as the examples pause there."""
        n = len(sequence)
        pauses = [p for p in self.pause_labels_ if p not in sequence]
        labs = list(sequence) + [p for _ in range(n + 1) for p in pauses]
        S = len(labs)
        pause_at = lambda k, p: n + k * len(pauses) + pauses.index(p)  # noqa: E731  k: after position k−1

        def ctx(lab: str | None) -> int:
            return 0 if lab is None or lab not in self.moves_ else 1 + self.moves_.index(lab)

        def p_log(k: int, p: str | None) -> float:  # a pause p (None: no pause) after position k−1
            row = self.log_P_[ctx(sequence[k - 1] if k > 0 else None)]
            return float(row[-1] if p is None else row[self.pause_labels_.index(p)])

        A = np.full((S, S), NEG)
        start, end = np.full(S, NEG), np.full(S, NEG)
        start[0] = p_log(0, None)
        end[n - 1] = 0.0
        for p in pauses:
            start[pause_at(0, p)] = p_log(0, p)
            end[pause_at(n, p)] = 0.0
        for k in range(1, n + 1):
            for p in pauses:
                A[k - 1, pause_at(k, p)] = p_log(k, p)
                if k < n:
                    A[pause_at(k, p), k] = 0.0
            if k < n:
                A[k - 1, k] = p_log(k, None)
        for p in pauses:
            A[pause_at(0, p), 0] = 0.0
        w = self.transition_weight
        return labs, A * w, start * w, end * w

    def _viterbi(self, motion: Motion, sequence: Sequence[str] | None = None) -> tuple[list[tuple[str, int, int]], float]:
        m = len(motion)
        cum, cutf, ev = self._evidence(motion)
        allowed = self.candidates(ev)
        labs, A, start, end = self._chain() if sequence is None else self._sequence_chain(sequence)
        S = len(labs)
        is_pause = np.array([lab in self._pause for lab in labs])
        rate = motion.rate_hz
        # cut score per frame and type, and which type each state pair is
        cut = self._cut_scores(cutf)  # (M, 4)
        ctype = (2 * is_pause[:, None] + is_pause[None, :]).astype(int)  # move-move 0 … pause-pause 3
        span_cols = self._span_cols()
        models = [self.span_models_[lab] for lab in self.labels_]
        lab_of_state = np.array([self.labels_.index(lab) for lab in labs])
        dmin = np.array([max(1, int(np.floor(self.min_duration_s_[lab] * rate))) for lab in self.labels_])
        dmax = np.array([max(2, int(np.ceil(self.max_duration_s_[lab] * rate))) for lab in self.labels_])
        D = int(min(dmax.max(), m))
        F = np.full((m + 1, S), NEG)
        G = np.full((m + 1, S), NEG)  # best score of entering state j with a segment starting at t
        G[0] = start
        back_d = np.zeros((m + 1, S), dtype=np.int64)
        enter_from = np.full((m + 1, S), -1, dtype=np.int64)
        bg = self.bg_span_
        bias = np.array([self.span_bias_.get(lab, 0.0) for lab in self.labels_])
        emit = _Emissions(cum, [_sub(g, span_cols) for g in models], _sub(bg, span_cols), span_cols,
                          self.span_weight, dmin, dmax, D, m, bias)
        for t in range(1, m + 1):
            st = np.arange(max(0, t - D), t)
            d = t - st
            E = emit.at(t)[:, lab_of_state]  # (len(st), S)
            tot = G[st] + E
            k = np.argmax(tot, axis=0)
            F[t] = tot[k, np.arange(S)]
            back_d[t] = d[k]
            if t < m and allowed[t]:
                # a segment starting at t after state i: transition plus the cut's evidence
                cand = F[t][:, None] + A + cut[t][ctype]
                enter_from[t] = np.argmax(cand, axis=0)
                G[t] = cand[enter_from[t], np.arange(S)]
        final = F[m] + end
        j = int(np.argmax(final))
        out = []
        t = m
        while t > 0:
            d = int(back_d[t, j])
            a = t - d
            out.append((labs[j], a, t - 1))
            if a > 0:
                j = int(enter_from[a, j])
            t = a
        out.reverse()
        return out, float(final.max())

    def confidence(self, motion: Motion, segs: Sequence[tuple[str, int, int]]) -> list[float]:
        """Per segment, the share of its span evidence that the chosen label holds (a softmax of
        the labels' span scores: 1 when no other label explains the span nearly as well)."""
        cum, _, _ = self._evidence(motion)
        cols = self._span_cols()
        out = []
        for lab, a, b in segs:
            x = cum.features(np.array([a]), b + 1)[:, cols]
            ll = np.array([_sub(self.span_models_[k], cols).logpdf(x)[0] * self.span_weight
                           + self.span_bias_.get(k, 0.0) for k in self.labels_])
            p = np.exp(ll - ll.max())
            p /= p.sum()
            names = [NONE if k == NONE_MOVING else k for k in self.labels_]
            out.append(float(sum(pi for pi, k in zip(p, names) if k == lab)))
        return out

    def _cut_scores(self, cutf: np.ndarray) -> np.ndarray:
        """(M, 4) log-likelihood ratio of a boundary of each type at each frame."""
        cols = self._cut_cols()
        out = np.zeros((len(cutf), len(CUT_TYPES)))
        if cols.size == 0:
            return out
        x = cutf[:, cols]
        ref = _sub(self.bg_cut_, cols).logpdf(x)
        fallback = None
        for i, t in enumerate(CUT_TYPES):
            g = self.cut_models_.get(t)
            if g is None:
                if fallback is None:
                    fallback = self._generic_cut(cutf)
                out[:, i] = fallback
            else:
                out[:, i] = _sub(g, cols).logpdf(x) - ref
        return self.cut_weight * out

    def _generic_cut(self, cutf: np.ndarray) -> np.ndarray:
        """Without labelled cuts of a kind: units meet where the hand is slow, in a valley."""
        return -3.0 * np.clip(cutf[:, 2], 0, 1) - 1.0

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict:
        return {
            "labels": list(self.labels_), "pause_labels": list(self.pause_labels_), "moves": list(self.moves_),
            "bg_span": self.bg_span_.to_dict(), "bg_cut": self.bg_cut_.to_dict(),
            "span_models": {k: g.to_dict() for k, g in self.span_models_.items()},
            "cut_models": {k: g.to_dict() for k, g in self.cut_models_.items()},
            "vertical": self.vertical_.tolist(), "span_bias": self.span_bias_,
            "typical_score_per_s": self.typical_score_per_s_, "pause_level": self.pause_level_, "min_duration_s": self.min_duration_s_, "max_duration_s": self.max_duration_s_,
            "log_T": self.log_T_.tolist(), "log_P": self.log_P_.tolist(),
            "params": {"span_weight": self.span_weight, "cut_weight": self.cut_weight,
                       "transition_weight": self.transition_weight, "pause_speed": self.pause_speed,
                       "disabled": list(self.disabled), "angular_weight": self.angular_weight,
                       "pause_levels": list(self.pause_levels), "frame_search": list(self.frame_search),
                       "frame_margin": self.frame_margin, "frame_search_below": self.frame_search_below,
                       "none_threshold": self.none_threshold,
                       "none_rate": self.none_rate, "name_pauses": self.name_pauses},
        }

    @classmethod
    def from_dict(cls, d: dict) -> "SegmentModel":
        p = dict(d["params"])
        for key in ("disabled", "pause_levels", "frame_search"):
            if key in p:
                p[key] = tuple(p[key])
        self = cls(**p)
        self.labels_ = tuple(d["labels"])
        self.pause_labels_ = tuple(d["pause_labels"])
        self._pause = set(self.pause_labels_)
        self.moves_ = tuple(d["moves"])
        self.bg_span_ = _Gauss.from_dict(d["bg_span"])
        self.bg_cut_ = _Gauss.from_dict(d["bg_cut"])
        self.span_models_ = {k: _Gauss.from_dict(g) for k, g in d["span_models"].items()}
        self.cut_models_ = {k: _Gauss.from_dict(g) for k, g in d["cut_models"].items()}
        self.pause_level_ = float(d["pause_level"])
        self.vertical_ = np.asarray(d["vertical"], float)
        self.span_bias_ = {k: float(v) for k, v in d.get("span_bias", {}).items()}
        typical = d.get("typical_score_per_s")
        self.typical_score_per_s_ = None if typical is None else float(typical)
        self.min_duration_s_ = {k: float(v) for k, v in d["min_duration_s"].items()}
        self.max_duration_s_ = {k: float(v) for k, v in d["max_duration_s"].items()}
        self.log_T_ = np.asarray(d["log_T"], float)
        self.log_P_ = np.asarray(d["log_P"], float)
        if set(self.span_models_) != set(self.labels_) or self.log_T_.shape != (len(self.moves_) + 1, len(self.moves_) + 1):
            raise ValueError("inconsistent segment model")
        return self


class _Emissions:
    """Span scores of every label for all spans ending at t (lengths 1 … D), computed for a
    block of ends at once (vectorised) and handed out one end at a time."""

    BLOCK = 128

    def __init__(self, cum, models, bg, cols, weight, dmin, dmax, D, m, bias) -> None:
        self.cum, self.models, self.bg, self.cols, self.weight = cum, models, bg, cols, weight
        self.bias = bias
        # every label's log density minus the background's as two matrix products:
        # −½ Σ (x−μ)²/σ² + log σ²  =  x²·a + x·b + c
        inv = np.array([1.0 / g.var for g in models])  # (K, F)
        mu = np.array([g.mean for g in models])
        inv_bg, mu_bg = 1.0 / bg.var, bg.mean
        self._a = (-0.5 * (inv - inv_bg[None, :])).T
        self._b = (inv * mu - (inv_bg * mu_bg)[None, :]).T
        self._c = (-0.5 * ((inv * mu * mu).sum(1) + np.log(np.array([g.var for g in models])).sum(1))
                   + 0.5 * ((inv_bg * mu_bg * mu_bg).sum() + np.log(bg.var).sum()))
        self.dmin, self.dmax, self.D, self.m = dmin, dmax, D, m
        self.lo = self.hi = 1
        self.block = None

    def at(self, t: int) -> np.ndarray:
        if not self.lo <= t < self.hi:
            self._fill(t)
        row = self.block[t - self.lo]
        return row[self.D - min(self.D, t):]  # starts max(0, t−D) … t−1

    def _fill(self, t0: int) -> None:
        t1 = min(self.m + 1, t0 + self.BLOCK)
        ends = np.repeat(np.arange(t0, t1), self.D)
        d = np.tile(np.arange(self.D, 0, -1), t1 - t0)  # starts from t−D up to t−1
        starts = ends - d
        valid = starts >= 0
        out = np.full((len(ends), len(self.models)), NEG)
        x = self.cum.features(starts[valid], ends[valid])[:, self.cols]
        ll = ((x * x) @ self._a + x @ self._b + self._c) * self.weight + self.bias
        dv = d[valid][:, None]
        out[valid] = np.where((dv >= self.dmin[None, :]) & (dv <= self.dmax[None, :]), ll, NEG)
        self.block = out.reshape(t1 - t0, self.D, len(self.models))
        self.lo, self.hi = t0, t1


def _yawed(motion: Motion, deg: float, axis: np.ndarray, mirrored: bool = False) -> Motion:
    """``motion`` with its velocities turned by ``deg`` about ``axis`` (a unit vector), after
    a mirror through a plane holding that axis when ``mirrored`` (the other hand doing the task:
    the angular velocity, an axial vector, flips with it)."""
    from dataclasses import replace as _replace

    from ..preprocess.quaternion import from_axis_angle, to_matrix

    axis = np.asarray(axis, float)
    R = to_matrix(from_axis_angle(axis[None], np.deg2rad([deg])))[0]
    if mirrored:
        side = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
        side /= np.linalg.norm(side)
        R = R @ (np.eye(3) - 2.0 * np.outer(side, side))
    sign = -1.0 if mirrored else 1.0
    return _replace(motion, v=np.asarray(motion.v) @ R.T, w=sign * (np.asarray(motion.w) @ R.T))


def _sub(g: _Gauss, cols: np.ndarray) -> _Gauss:
    return _Gauss(g.mean[cols], g.var[cols])


def _merge(segs: list[tuple[str, int, int]]) -> list[tuple[str, int, int]]:
    """Join neighbours of one pause label (two pauses in a row are one pause)."""
    out: list[tuple[str, int, int]] = []
    for lab, a, b in segs:
        if out and out[-1][0] == lab == NONE:
            out[-1] = (lab, out[-1][1], b)
        else:
            out.append((lab, a, b))
    return out

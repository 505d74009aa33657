"""The established tools pickseg is compared with, wrapped as pickseg segmenters.

Change-point detectors (ruptures' KernelCPD and Pelt, ClaSP from ``claspy``) only say *where*
a recording changes, so each is followed by the same per-segment classifier
(:class:`NearestCentroid`) trained on the same examples as pickseg, which makes their labels
comparable. :class:`DTWWindows` is the classic template matcher: 1-nearest-neighbour DTW over
sliding windows, each frame taking the majority label of the windows that cover it.

All peers read one signal, :func:`peer_signal`: per-axis |v| and |ω|, each domain divided by the
recording's robust peak. It is sign-free (a back-and-forth twist is one motion, not many) and
scale-free, i.e. it already hands the peers pickseg's insight about which axes move.
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np

from pickseg.segmenters import Example, Segmenter
from pickseg.segmenters.features import FeatureConfig
from pickseg.types import LABELS, Motion, Segment, Segmentation

LEVER_M = FeatureConfig.lever_m  # rad/s → m/s, as pickseg's features (same physics for all)


def peer_signal(motion: Motion) -> np.ndarray:
    """(M, 6) sign-free, per-recording normalised velocity: |v_i|/peak_v, |ω_i|/peak_ω."""
    cfg = FeatureConfig()
    v, w = np.abs(np.asarray(motion.v, float)), np.abs(np.asarray(motion.w, float))
    pv = max(float(np.percentile(np.linalg.norm(v, axis=1), 98)), cfg.v_floor) if len(v) else 1.0
    pw = max(float(np.percentile(np.linalg.norm(w, axis=1), 98)), cfg.w_floor) if len(w) else 1.0
    return np.hstack([v / pv, w / pw])


def segment_features(motion: Motion, a: int, b: int) -> np.ndarray:
    """Axis shares of mean |v| and of mean |ω| over frames a…b, and the rotation/translation balance."""
    va = np.abs(motion.v[a : b + 1]).mean(0)
    wa = np.abs(motion.w[a : b + 1]).mean(0)
    sv, sw = va.sum(), wa.sum()
    balance = LEVER_M * np.linalg.norm(wa) / (np.linalg.norm(va) + LEVER_M * np.linalg.norm(wa) + 1e-12)
    return np.r_[va / (sv + 1e-12), wa / (sw + 1e-12), balance]


class NearestCentroid:
    """Label a segment by the nearest class centroid of :func:`segment_features` (Euclidean)."""

    def fit(self, examples: Sequence[Example]) -> "NearestCentroid":
        feats: dict[str, list[np.ndarray]] = {lab: [] for lab in LABELS}
        for ex in examples:
            for s in ex.truth.segments:
                feats[s.label].append(segment_features(ex.motion, s.start, s.end))
        present = [lab for lab in LABELS if feats[lab]]
        if not present:
            raise ValueError("NearestCentroid needs at least one labelled example")
        self.labels_ = present
        self.centroids_ = np.array([np.mean(feats[lab], axis=0) for lab in present])
        return self

    def predict(self, motion: Motion, a: int, b: int) -> str:
        d = np.linalg.norm(self.centroids_ - segment_features(motion, a, b), axis=1)
        return self.labels_[int(np.argmin(d))]


def _labelled(motion: Motion, bkps: Sequence[int], clf: NearestCentroid, method: str) -> Segmentation:
    """Breakpoints (segment ends, exclusive, ruptures style) → classified contiguous segments."""
    m = len(motion)
    ends = sorted({int(e) for e in bkps if 0 < int(e) < m}) + [m]
    segs, start = [], 0
    for e in ends:
        segs.append(Segment(clf.predict(motion, start, e - 1), start, e - 1))
        start = e
    return Segmentation(segs, m, motion.rate_hz, method=method, recording=motion.name)


class ChangePointPeer(Segmenter):
    """A change-point detector followed by :class:`NearestCentroid`.

    Parameters
    ----------
    detector: ``kernel`` (ruptures KernelCPD, rbf), ``pelt`` (ruptures Pelt, rbf) or ``clasp``.
    pen: Pelt's penalty per change point.
    min_size_s: least segment length the detectors may return.
    window_size, excl_radius, k_neighbours: ClaSP's parameters (frames).
    ``kernel`` and ``clasp`` are given the true number of segments at ``predict`` (an oracle that
    favours them); ``pelt`` has to find it.
    """

    def __init__(self, detector: str = "kernel", pen: float = 5.0, min_size_s: float = 0.2,
                 window_size: int = 8, excl_radius: int = 3, k_neighbours: int = 2) -> None:
        if detector not in ("kernel", "pelt", "clasp"):
            raise ValueError(f"unknown detector {detector!r}")
        self.detector = detector
        self.pen = pen
        self.min_size_s = min_size_s
        self.window_size = window_size
        self.excl_radius = excl_radius
        self.k_neighbours = k_neighbours
        self.name = {"kernel": "ruptures-KernelCPD", "pelt": "ruptures-Pelt", "clasp": "ClaSP"}[detector]

    @property
    def needs_oracle(self) -> bool:
        return self.detector != "pelt"

    def fit(self, examples: Sequence[Example] = ()) -> "ChangePointPeer":
        self.classifier_ = NearestCentroid().fit(examples)
        return self

    def breakpoints(self, motion: Motion, n_segments: int | None = None) -> list[int]:
        import ruptures as rpt

        x = peer_signal(motion)
        min_size = max(2, int(round(self.min_size_s * motion.rate_hz)))
        if self.detector == "pelt":
            return rpt.Pelt(model="rbf", min_size=min_size, jump=1).fit(x).predict(pen=self.pen)
        if n_segments is None:
            raise ValueError(f"{self.name} needs the number of segments (n_segments)")
        if self.detector == "kernel":
            n_bkps = min(n_segments - 1, len(x) // min_size - 1)
            if n_bkps < 1:
                return [len(x)]
            return rpt.KernelCPD(kernel="rbf", min_size=min_size).fit(x).predict(n_bkps=n_bkps)
        from claspy.segmentation import BinaryClaSPSegmentation

        clasp = BinaryClaSPSegmentation(
            n_segments=n_segments, window_size=self.window_size, excl_radius=self.excl_radius,
            k_neighbours=self.k_neighbours, validation=None, n_jobs=1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "too short to segment": it then returns no change point
            try:
                return [int(c) for c in clasp.fit_predict(x)]
            except (ValueError, IndexError):  # claspy refuses series shorter than a few windows
                return []

    def predict(self, motion: Motion, n_segments: int | None = None) -> Segmentation:
        return _labelled(motion, self.breakpoints(motion, n_segments), self.classifier_, self.name)


class DTWWindows(Segmenter):
    """1-NN DTW over sliding windows (dtaidistance, multivariate, C implementation).

    Training windows are cut from the examples' labelled segments with the same width and hop as
    the test windows. Each test frame takes the majority label of the windows covering it.
    """

    name = "DTW-1NN"

    def __init__(self, width_s: float = 1.0, hop_s: float = 0.25, band_s: float | None = 0.25) -> None:
        self.width_s = width_s
        self.hop_s = hop_s
        self.band_s = band_s

    def _grid(self, rate_hz: float) -> tuple[int, int, int | None]:
        width = max(2, int(round(self.width_s * rate_hz)))
        hop = max(1, int(round(self.hop_s * rate_hz)))
        band = None if self.band_s is None else max(1, int(round(self.band_s * rate_hz)))
        return width, hop, band

    @staticmethod
    def _starts(n: int, width: int, hop: int) -> np.ndarray:
        if n <= width:
            return np.array([0])
        s = np.arange(0, n - width + 1, hop)
        return s if s[-1] == n - width else np.r_[s, n - width]

    def fit(self, examples: Sequence[Example] = ()) -> "DTWWindows":
        windows, labels = [], []
        for ex in examples:
            width, hop, _ = self._grid(ex.motion.rate_hz)
            x = peer_signal(ex.motion)
            for s in ex.truth.segments:
                seg = x[s.start : s.end + 1]
                for a in self._starts(len(seg), width, hop):
                    windows.append(np.ascontiguousarray(seg[a : a + width], dtype=np.double))
                    labels.append(s.label)
        if not windows:
            raise ValueError("DTWWindows needs at least one labelled example")
        self.windows_, self.labels_ = windows, np.array([LABELS.index(x) for x in labels])
        return self

    def predict(self, motion: Motion) -> Segmentation:
        from dtaidistance import dtw_ndim

        width, hop, band = self._grid(motion.rate_hz)
        x = peer_signal(motion)
        starts = self._starts(len(x), width, hop)
        test = [np.ascontiguousarray(x[a : a + width], dtype=np.double) for a in starts]
        nt, nr = len(test), len(self.windows_)
        d = dtw_ndim.distance_matrix_fast(test + self.windows_, window=band, block=((0, nt), (nt, nt + nr)),
                                          parallel=False)[:nt, nt:]
        win_label = self.labels_[np.argmin(d, axis=1)]
        votes = np.zeros((len(x), len(LABELS)))
        for a, lab in zip(starts, win_label):
            votes[a : a + width, lab] += 1
        frames = np.argmax(votes, axis=1)
        return Segmentation.from_labels(frames, motion.rate_hz, method=self.name, recording=motion.name)

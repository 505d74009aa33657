"""Table I as an analytic method: axis evidence per frame, decoded with durations.

Per frame: is the motion mainly rotation (then its axis names twist, tilt or swing) or mainly
translation (then x names pull, the y–z plane slide)? That soft evidence, weighted by how much the
arm moves at that frame, is decoded by a duration-constrained Viterbi, then each boundary is moved
to the onset of the next primitive and repeated primitives separated by a rest are split.
"""

from __future__ import annotations

import numpy as np

from ..types import LABELS, Motion, Segment, Segmentation
from .base import Segmenter
from .decode import decode_free
from .features import FeatureConfig, Frames, frame_features
from .refine import refine_onsets, segment_confidence, split_repeats

_IDX = {n: i for i, n in enumerate(LABELS)}
REFERENCE_RATE_HZ = 20.0  # the paper's rate: gains and penalties are tuned at it


def rules_posterior(f: Frames, rot_threshold: float = 0.2, rot_softness: float = 0.05) -> np.ndarray:
    """P(class | frame) from Table I alone: (M, 5) in LABELS order."""
    rot = 1.0 / (1.0 + np.exp(-(f.rot_ratio - rot_threshold) / rot_softness))
    # a rotation far below the recording's own rotation peak is leakage, not a primitive
    rot = rot * np.clip(f.act_w / 0.2, 0.0, 1.0)
    trans = 1.0 - rot
    p = np.empty((len(rot), len(LABELS)))
    p[:, _IDX["twist"]] = rot * f.w_share[:, 0]
    p[:, _IDX["tilt"]] = rot * f.w_share[:, 1]
    p[:, _IDX["swing"]] = rot * f.w_share[:, 2]
    p[:, _IDX["pull"]] = trans * f.v_share[:, 0]
    p[:, _IDX["slide"]] = trans * (f.v_share[:, 1] + f.v_share[:, 2])
    p += 1e-3
    return p / p.sum(1, keepdims=True)


class RulesSegmenter(Segmenter):
    """Analytic segmentation from the kinematic characteristics of Table I (needs no examples).

    Parameters
    ----------
    min_duration_s: shortest primitive the decoder may produce.
    switch_penalty: log-likelihood cost of a change of primitive.
    rot_threshold: share of rotation (ω·lever against linear speed) above which a frame counts
        as rotating.
    onset_threshold: fraction of a primitive's peak that marks its onset.
    split_gap_s: a rest at least this long splits two identical primitives in a row.
    """

    name = "rules"

    def __init__(
        self,
        min_duration_s: float = 0.3,
        switch_penalty: float = 4.0,
        rot_threshold: float = 0.13,
        lever_m: float = 0.1,
        gain: float = 3.0,
        onset_threshold: float = 0.04,
        split_gap_s: float = 0.2,
    ) -> None:
        self.min_duration_s = min_duration_s
        self.switch_penalty = switch_penalty
        self.rot_threshold = rot_threshold
        self.lever_m = lever_m
        self.gain = gain
        self.onset_threshold = onset_threshold
        self.split_gap_s = split_gap_s

    def posterior(self, motion: Motion) -> tuple[np.ndarray, Frames]:
        f = frame_features(motion, FeatureConfig(lever_m=self.lever_m))
        return rules_posterior(f, self.rot_threshold), f

    def predict(self, motion: Motion) -> Segmentation:
        post, f = self.posterior(motion)
        return decode_posterior(self, motion, post, f, self.name)


def decode_posterior(seg: Segmenter, motion: Motion, post: np.ndarray, f: Frames, method: str) -> Segmentation:
    """Shared back half of the per-frame methods: weight, decode, refine, split, package."""
    min_len = max(1, int(round(seg.min_duration_s * motion.rate_hz)))
    weight = f.activity
    # evidence per second, not per frame, so the output rate does not change the answer
    loglik = seg.gain * (REFERENCE_RATE_HZ / motion.rate_hz) * weight[:, None] * np.log(post)
    labels = decode_free(loglik, min_len, seg.switch_penalty)
    labels = refine_onsets(motion, labels, min_len, seg.onset_threshold)
    segs = split_repeats(motion, labels, f, min_len, min_gap_s=seg.split_gap_s)
    conf = segment_confidence(post, segs, weight)
    return Segmentation(
        [Segment(LABELS[c], a, b, round(p, 4)) for (c, a, b), p in zip(segs, conf)],
        n_samples=len(motion),
        rate_hz=motion.rate_hz,
        method=method,
        recording=motion.name,
    )

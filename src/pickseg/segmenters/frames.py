"""The shared back half of the per-frame methods (rules, examples, guided).

A subclass says how likely each primitive is at each frame (:meth:`FrameSegmenter.posterior`);
this class weighs that evidence by activity, decodes it into segments of plausible duration,
moves boundaries to onsets and splits repeated primitives.
"""

from __future__ import annotations

import numpy as np

from ..types import LABELS, NONE, Motion, Segment, Segmentation
from .base import Segmenter
from .params import Param
from .decode import decode_free
from .features import FeatureConfig, Frames
from .refine import absorb_tails, refine_onsets, segment_confidence, split_repeats

REFERENCE_RATE_HZ = 20.0  # the paper's rate: gains and penalties are tuned at it


class FrameSegmenter(Segmenter):
    """Base of the methods that score every frame, then decode.

    Parameters
    ----------
    min_duration_s: shortest primitive the decoder may produce.
    switch_penalty: log-likelihood cost of a change of primitive.
    rot_threshold: share of rotation (ω·lever against linear speed) above which a frame counts
        as rotating (Table I's "without significant rotation").
    lever_m: the lever that turns rotation into an equivalent translation speed.
    gain: weight of the per-frame evidence against the switching cost.
    onset_threshold: fraction of a primitive's peak that marks its onset.
    split_gap_s: a rest at least this long splits two identical primitives in a row.
    stroke_weight: how much dearer a change of primitive is inside a stroke (at the speed peak)
        than between two (at a speed minimum or in a rest): a real hand's axis shares drift
        within one stroke, and that drift is no new primitive.

    ``vocabulary_`` names the posterior's columns (class index -> label; index -1 is ``none``):
    Table I's five unless a subclass learned other primitives in ``fit``.
    """

    PARAMS = (
        Param("min_duration_s", float, "shortest primitive the decoder may produce (s)"),
        Param("switch_penalty", float, "log-likelihood cost of a change of primitive"),
        Param("rot_threshold", float, "share of rotation above which a frame counts as rotating"),
        Param("lever_m", float, "lever (m) that turns rotation into an equivalent translation speed"),
        Param("gain", float, "weight of the per-frame evidence against the switching cost"),
        Param("onset_threshold", float, "fraction of a primitive's peak that marks its onset"),
        Param("split_gap_s", float, "a rest at least this long (s) splits two identical primitives"),
        Param("stroke_weight", float, "how much dearer a change of primitive is inside a stroke than "
              "between two"),
    )

    def __init__(
        self,
        min_duration_s: float = 0.3,
        switch_penalty: float = 4.0,
        rot_threshold: float = 0.13,
        lever_m: float = 0.1,
        gain: float = 3.0,
        onset_threshold: float = 0.04,
        split_gap_s: float = 0.2,
        stroke_weight: float = 0.0,
    ) -> None:
        self.min_duration_s = min_duration_s
        self.switch_penalty = switch_penalty
        self.rot_threshold = rot_threshold
        self.lever_m = lever_m
        self.gain = gain
        self.onset_threshold = onset_threshold
        self.split_gap_s = split_gap_s
        self.stroke_weight = stroke_weight

    def posterior(self, motion: Motion) -> tuple[np.ndarray, Frames]:  # pragma: no cover - abstract
        """P(primitive | frame), (M, K) in ``vocabulary_`` order, and the frame features."""
        raise NotImplementedError

    def loglik(self, motion: Motion, post: np.ndarray, f: Frames) -> np.ndarray:
        """Per-frame evidence: activity-weighted log posterior, per second rather than per frame
        so that the output rate does not change the answer."""
        return self.gain * (REFERENCE_RATE_HZ / motion.rate_hz) * f.activity[:, None] * np.log(post)

    def switch_penalties(self, motion: Motion) -> np.ndarray | float:
        """Cost of a change of primitive at each frame: the switch penalty, raised by up to
        ``stroke_weight`` times inside a stroke, and left as it is in a valley of speed between
        two strokes or where the hand rests (see :func:`~pickseg.segmenters.motion.in_stroke`)."""
        if self.stroke_weight <= 0 or len(motion) < 3:
            return self.switch_penalty
        from .motion import combined_speed, in_stroke

        inside = in_stroke(combined_speed(motion, angular_weight=1.0), motion.rate_hz)
        return self.switch_penalty * (1.0 + self.stroke_weight * inside)

    def min_len(self, motion: Motion) -> int:
        return max(1, int(round(self.min_duration_s * motion.rate_hz)))

    def predict(self, motion: Motion) -> Segmentation:
        post, f = self.posterior(motion)
        min_len = self.min_len(motion)
        labels = decode_free(self.loglik(motion, post, f), min_len, self.switch_penalties(motion))
        if self.vocabulary_ == LABELS:  # onsets and repeats are read from Table I's channels
            labels = refine_onsets(motion, labels, min_len, self.onset_threshold)
            labels = absorb_tails(motion, labels)
            segs = split_repeats(motion, labels, min_len, min_gap_s=self.split_gap_s)
        else:
            from .decode import runs

            segs = runs(labels)
        conf = segment_confidence(post, segs, f.activity)
        names = self.vocabulary_
        result = Segmentation(
            [Segment(NONE if c < 0 else names[c], a, b, round(p, 4)) for (c, a, b), p in zip(segs, conf)],
            n_samples=len(motion), rate_hz=motion.rate_hz, method=self.name, recording=motion.name,
        )
        cfg = FeatureConfig(lever_m=self.lever_m)
        peak_v = float(np.percentile(f.speed_v, 98)) if len(f.speed_v) else 0.0
        peak_w = float(np.percentile(f.speed_w, 98)) if len(f.speed_w) else 0.0
        if peak_v < cfg.v_floor and peak_w < cfg.w_floor:
            result.notes.append(f"the recording barely moves (peak {peak_v * 1000:.1f} mm/s, "
                                f"{np.degrees(peak_w):.1f} °/s): this segmentation is a guess")
        return result

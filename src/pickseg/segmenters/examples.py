"""Learning from labelled recordings: a per-frame Gaussian classifier fused with Table I.

Five examples per primitive are few, so the learned part is deliberately simple (one regularised
Gaussian per primitive over the kinematic features of :mod:`.features`) and is multiplied with the
rules' posterior, which carries the physics the examples may not cover. The training frames are
augmented with small rotations of the frame (a fruit frame is never known to better than 10–15°)
and with speed changes (the same primitive done faster or slower), then the same duration-aware
decoder as the rules turns the posterior into segments. Models save to JSON: nothing executable.

The examples may carry any labels: the primitives they name are the model's ``vocabulary_``
(Table I's five whenever they are among those). Table I's posterior is fused in only for that
built-in vocabulary; a user's own primitives are recognised from what the examples show.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import PicksegError
from ..types import LABELS, NONE, Example, Motion, Segment, Segmentation, check_label, vocabulary_of
from .features import FeatureConfig, frame_features
from .frames import FrameSegmenter
from .params import SEED, Param
from .rules import rules_posterior
from .segment_model import NONE_MOVING, SegmentModel, Span

MODEL_FORMAT = "pickseg-examples-model/1"
STROKE_WEIGHT = 10.0
"""A change of primitive inside one stroke costs this many times more than between two: the
learned evidence is sure enough to use where strokes are (Table I's rules alone keep 0)."""


def _random_rotations(rng: np.random.Generator, n: int, max_deg: float) -> np.ndarray:
    """n rotation matrices about random axes by angles uniform in [0, max_deg]."""
    from ..preprocess.quaternion import from_axis_angle, to_matrix

    axes = rng.normal(size=(n, 3))
    angles = np.deg2rad(rng.uniform(0, max_deg, n))
    return to_matrix(from_axis_angle(axes, angles))


class ExamplesSegmenter(FrameSegmenter):
    """Segment by comparing each frame with labelled example frames.

    Parameters
    ----------
    learned_weight: share of the learned posterior in the fused posterior (the rest is Table I).
    augment: rotated and re-timed copies made of each example.
    max_misalignment_deg: largest frame rotation used in augmentation.
    speed_range: factors by which example speeds are scaled in augmentation.
    shrinkage: ridge added to each class covariance (the features are O(1)).
    min_activity: frames moving less than this (relative to the recording's peak) are not
        learned from: a rest says nothing about which primitive it belongs to.
    seed: for the augmentation (the same seed gives the same model).
    The rest are the decoding parameters of :class:`~pickseg.segmenters.frames.FrameSegmenter`
    (``stroke_weight`` defaults to :data:`STROKE_WEIGHT` here).

    Corrections from a feedback store are examples like any other: the caller reads the store
    (:meth:`pickseg.feedback.FeedbackStore.examples`) and passes them to :meth:`fit`.
    """

    name = "examples"
    PARAMS = (
        Param("learned_weight", float, "share of the learned posterior in the fused one (the rest is Table I)"),
        Param("augment", int, "rotated and re-timed copies made of each example"),
        Param("max_misalignment_deg", float, "largest frame rotation used in augmentation (degrees)"),
        Param("speed_range", None, "factors by which example speeds are scaled in augmentation"),
        Param("shrinkage", float, "ridge added to each class covariance"),
        Param("min_activity", float, "frames moving less than this share of the peak are not learned from"),
        SEED,
        *FrameSegmenter.PARAMS,
    )

    def __init__(
        self,
        learned_weight: float = 0.6,
        augment: int = 6,
        max_misalignment_deg: float = 15.0,
        speed_range: tuple[float, float] = (0.5, 2.0),
        shrinkage: float = 0.02,
        min_activity: float = 0.2,
        seed: int = 0,
        min_duration_s: float = 0.3,
        switch_penalty: float = 4.0,
        rot_threshold: float = 0.13,
        lever_m: float = 0.1,
        gain: float = 3.0,
        onset_threshold: float = 0.04,
        split_gap_s: float = 0.2,
        stroke_weight: float = STROKE_WEIGHT,
    ) -> None:
        super().__init__(min_duration_s=min_duration_s, switch_penalty=switch_penalty,
                         rot_threshold=rot_threshold, lever_m=lever_m, gain=gain,
                         onset_threshold=onset_threshold, split_gap_s=split_gap_s,
                         stroke_weight=stroke_weight)
        self.learned_weight = learned_weight
        self.augment = augment
        self.max_misalignment_deg = max_misalignment_deg
        self.speed_range = speed_range
        self.shrinkage = shrinkage
        self.min_activity = min_activity
        self.seed = seed

    # ------------------------------------------------------------------ learning
    def _config(self) -> FeatureConfig:
        return FeatureConfig(lever_m=self.lever_m)

    def _frames(self, motion: Motion, labels: np.ndarray, rng: np.random.Generator):
        """Feature rows and labels of one example and its augmented copies."""
        xs, ys = [], []
        variants = [(np.eye(3), 1.0)]
        if self.augment > 0:
            rots = _random_rotations(rng, self.augment, self.max_misalignment_deg)
            lo, hi = np.log(self.speed_range[0]), np.log(self.speed_range[1])
            speeds = np.exp(rng.uniform(lo, hi, self.augment))
            variants += list(zip(rots, speeds))
        for R, s in variants:
            m = replace(motion, v=(motion.v @ R.T) * s, w=(motion.w @ R.T) * s)
            f = frame_features(m, self._config())
            keep = f.activity >= self.min_activity
            xs.append(f.matrix()[keep])
            ys.append(labels[keep])
        return np.vstack(xs), np.concatenate(ys)

    def fit(self, examples: Sequence[Example] = ()) -> "ExamplesSegmenter":
        examples = list(examples)
        if not examples:  # the built-in demonstrations (made in memory; the caller may cache the
            from .default_examples import default_examples  # fit: builtin_cache.builtin_segmenter)

            examples = default_examples()
        vocabulary = vocabulary_of(lab for ex in examples for lab in ex.truth.labels)
        if not vocabulary:
            raise PicksegError(None, "the examples name no primitive (every segment is none)")
        self.vocabulary_ = LABELS if set(vocabulary) <= set(LABELS) else vocabulary
        rng = np.random.default_rng(self.seed)
        xs, ys = [], []
        for ex in examples:
            x, y = self._frames(ex.motion, ex.truth.frame_labels(self.vocabulary_), rng)
            xs.append(x)
            ys.append(y)
        X, y = np.vstack(xs), np.concatenate(ys)
        k, dim = len(self.vocabulary_), X.shape[1]
        means = np.zeros((k, dim))
        covs = np.tile(np.eye(dim), (k, 1, 1))
        present = np.zeros(k, dtype=bool)
        for c in range(k):
            xc = X[y == c]
            if len(xc) >= 2:
                present[c] = True
                means[c] = xc.mean(0)
                covs[c] = np.cov(xc, rowvar=False) + self.shrinkage * np.eye(dim)
        self.means_, self.covs_, self.present_ = means, covs, present
        self.n_examples_ = len(examples)
        self.n_frames_ = int(len(y))
        self.segment_model_ = None
        if self.vocabulary_ != LABELS:
            self.segment_model_ = self._fit_segment_model(examples)
        return self

    def _fit_segment_model(self, examples: list[Example]) -> SegmentModel:
        """A user's own primitives are learned whole, as units of motion (strokes, pauses,
        displacement, order), with ``none`` for their gaps: see :mod:`.segment_model`. The
        per-frame Gaussians above stay for what reads posteriors (``guided``, ``--explain``)."""
        recs = [(ex.motion, [Span(s.label, s.start, s.end) for s in ex.truth.segments]) for ex in examples]
        return SegmentModel(seed=self.seed, max_misalignment_deg=self.max_misalignment_deg).fit(recs)

    @property
    def reads_fruit_frame(self) -> bool:
        """Table I's vocabulary reads {F}'s axes; the own-vocabulary segment model learned the
        examples' frame as it is (and turns or mirrors it where that fits better)."""
        return getattr(self, "segment_model_", None) is None

    # ------------------------------------------------------------------ answering
    def predict(self, motion: Motion) -> Segmentation:
        """Table I's vocabulary: the per-frame decoding of :class:`FrameSegmenter`; any other:
        the segment model's, every segment with the share of its evidence its label holds."""
        model = getattr(self, "segment_model_", None)
        if model is None:
            return super().predict(motion)
        segs = model.decode(motion)
        conf = model.confidence(motion, segs)
        result = Segmentation([Segment(lab, a, b, round(c, 4)) for (lab, a, b), c in zip(segs, conf)],
                              n_samples=len(motion), rate_hz=motion.rate_hz, method=self.name,
                              recording=motion.name)
        if model.frame_yaw_ or model.frame_mirrored_:
            how = f"turned {model.frame_yaw_:+.0f}° about the vertical" + (", mirrored" if model.frame_mirrored_ else "")
            result.notes.append(f"read with the lab frame {how} (the examples' frame explains it better that way)")
        return result

    def _check_fitted(self) -> None:
        if not hasattr(self, "means_"):
            raise PicksegError(None, "the examples method must be fitted (or loaded from a saved model) before predicting")

    def learned_posterior(self, motion: Motion) -> np.ndarray:
        self._check_fitted()
        f = frame_features(motion, self._config())
        X = f.matrix()
        k = len(self.vocabulary_)
        logp = np.full((len(X), k), -1e9)
        for c in range(k):
            if not self.present_[c]:
                continue
            diff = X - self.means_[c]
            inv = np.linalg.inv(self.covs_[c])
            _, logdet = np.linalg.slogdet(self.covs_[c])
            maha = np.einsum("ij,jk,ik->i", diff, inv, diff)
            logp[:, c] = -0.5 * (maha + logdet)
        logp -= logp.max(1, keepdims=True)
        p = np.exp(logp)
        return p / p.sum(1, keepdims=True)

    def posterior(self, motion: Motion):
        f = frame_features(motion, self._config())
        pl = self.learned_posterior(motion)
        if self.vocabulary_ != LABELS:  # Table I knows nothing of the user's own primitives
            p = pl + 1e-4
            return p / p.sum(1, keepdims=True), f
        pr = rules_posterior(f, self.rot_threshold)
        a = self.learned_weight
        logp = a * np.log(pl + 1e-4) + (1 - a) * np.log(pr)
        logp -= logp.max(1, keepdims=True)
        p = np.exp(logp)
        return p / p.sum(1, keepdims=True), f

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | Path) -> None:
        """Write the fitted model as JSON (parameters and class statistics only)."""
        self._check_fitted()
        from ..io import atomic_write_text

        params = self.get_params()
        params["speed_range"] = list(self.speed_range)
        doc = {
            "format": MODEL_FORMAT,
            "labels": list(self.vocabulary_),
            "params": params,
            "means": self.means_.tolist(),
            "covs": self.covs_.tolist(),
            "present": self.present_.tolist(),
            "n_examples": self.n_examples_,
            "n_frames": self.n_frames_,
        }
        if getattr(self, "segment_model_", None) is not None:
            doc["segment_model"] = self.segment_model_.to_dict()
        atomic_write_text(Path(path), json.dumps(doc))

    @classmethod
    def load(cls, path: str | Path) -> "ExamplesSegmenter":
        from ..jsonsafe import load_file

        try:
            doc = load_file(path, "pickseg model")
        except PicksegError as exc:
            if exc.message == "no such file":
                raise
            raise PicksegError(path, f"not a pickseg model ({exc.message})") from None
        if not isinstance(doc, dict) or doc.get("format") != MODEL_FORMAT:
            raise PicksegError(path, f"not a pickseg model (expected format {MODEL_FORMAT})")
        try:
            params = dict(doc["params"])
            params.pop("feedback_path", None)  # older models: the store is the caller's now
            if "speed_range" in params:
                params["speed_range"] = tuple(params["speed_range"])
            seg = cls(**params)
            seg.means_ = np.asarray(doc["means"], float)
            seg.covs_ = np.asarray(doc["covs"], float)
            seg.present_ = np.asarray(doc["present"], bool)
            seg.n_examples_ = int(doc.get("n_examples", 0))
            seg.n_frames_ = int(doc.get("n_frames", 0))
            labels = doc.get("labels")
            if not isinstance(labels, list) or not labels:
                raise ValueError("no labels list")
            vocabulary = tuple(check_label(x) for x in labels)
            if vocabulary != vocabulary_of(vocabulary):
                raise ValueError("labels must be distinct, sorted, and not none")
            seg.vocabulary_ = vocabulary
        except (KeyError, TypeError, ValueError) as exc:
            raise PicksegError(path, f"model file is damaged ({exc})") from None
        k = len(vocabulary)
        dim = seg.means_.shape[1] if seg.means_.ndim == 2 else -1
        if (seg.means_.shape[0] != k or seg.covs_.shape != (k, dim, dim) or seg.present_.shape != (k,)):
            raise PicksegError(path, f"model file has the wrong shape for its {k} primitives")
        seg.segment_model_ = None
        if "segment_model" in doc:
            try:
                seg.segment_model_ = SegmentModel.from_dict(doc["segment_model"])
            except (KeyError, TypeError, ValueError, AttributeError) as exc:
                raise PicksegError(path, f"model file is damaged (segment model: {exc})") from None
            if set(seg.segment_model_.labels_) - {NONE, NONE_MOVING} != set(vocabulary):
                raise PicksegError(path, "model file is damaged (the segment model's labels are not its vocabulary)")
        return seg

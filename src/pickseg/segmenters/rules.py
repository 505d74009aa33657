"""Table I as an analytic method: axis evidence per frame, decoded with durations.

Per frame: is the motion mainly rotation (then its axis names twist, tilt or swing) or mainly
translation (then x names pull, the y–z plane slide)? That soft evidence, weighted by how much the
arm moves at that frame, is decoded by a duration-constrained Viterbi, then each boundary is moved
to the onset of the next primitive and repeated primitives separated by a rest are split.
"""

from __future__ import annotations

import numpy as np

from ..types import LABELS, Motion
from .features import FeatureConfig, Frames, frame_features
from .frames import FrameSegmenter

_IDX = {n: i for i, n in enumerate(LABELS)}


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


class RulesSegmenter(FrameSegmenter):
    """Analytic segmentation from the kinematic characteristics of Table I (needs no examples).

    Parameters are those of :class:`~pickseg.segmenters.frames.FrameSegmenter`.
    """

    name = "rules"

    def posterior(self, motion: Motion) -> tuple[np.ndarray, Frames]:
        f = frame_features(motion, FeatureConfig(lever_m=self.lever_m))
        return rules_posterior(f, self.rot_threshold), f

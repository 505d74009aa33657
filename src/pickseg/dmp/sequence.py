"""A demonstration as a chain of DMPs, one per segment: learn, reproduce, change parts of it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PicksegError
from ..types import Recording, Segmentation
from .primitive import DMPParams, Primitive, fit_primitive, start_velocity
from .trajectory import Trajectory, pose_errors, resample, smoothed, spans_on_grid


@dataclass
class PrimitiveError:
    """How closely one primitive reproduces its demonstration."""

    label: str
    rms_position_mm: float
    rms_orientation_deg: float

    def to_dict(self) -> dict:
        return {"rms_position_mm": round(self.rms_position_mm, 4),
                "rms_orientation_deg": round(self.rms_orientation_deg, 4)}


class DMPSequence:
    """One Cartesian DMP per segment of a demonstration, chained.

    Parameters go in ``__init__``; :meth:`fit` learns the primitives of a recording cut by a
    segmentation; :meth:`reproduce` runs them one after another, each from the pose and velocity
    the previous one ended with, optionally scaling some primitives' displacement or moving
    their goals; later primitives then start where the changed one ends and move as demonstrated.
    """

    def __init__(self, weights_per_s: float = 10.0, min_weights: int = 10, alpha_y: float = 25.0,
                 beta_y: float = 6.25, regularization: float = 1e-6, smooth_s: float = 0.02,
                 rate_hz: float | None = None) -> None:
        self.weights_per_s = weights_per_s
        self.min_weights = min_weights
        self.alpha_y = alpha_y
        self.beta_y = beta_y
        self.regularization = regularization
        self.smooth_s = smooth_s
        self.rate_hz = rate_hz

    def get_params(self) -> dict:
        """The constructor's parameters as given (scikit-learn's convention)."""
        return {"weights_per_s": self.weights_per_s, "min_weights": self.min_weights, "alpha_y": self.alpha_y,
                "beta_y": self.beta_y, "regularization": self.regularization, "smooth_s": self.smooth_s,
                "rate_hz": self.rate_hz}

    @property
    def params(self) -> DMPParams:
        return DMPParams(self.weights_per_s, self.min_weights, self.alpha_y, self.beta_y, self.regularization)

    def fit(self, recording: Recording, segmentation: Segmentation) -> "DMPSequence":
        """Learn ``primitives_`` from the recording (at its own rate) cut where the segmentation cuts.

        The primitives learn the recording smoothed by ``smooth_s`` (sensor noise out); their
        errors are measured against the recording as logged (resampled to its grid).
        """
        if self.weights_per_s <= 0 or self.min_weights < 2:
            raise PicksegError(None, "weights_per_s must be positive and min_weights at least 2")
        self.demonstration_ = resample(recording, self.rate_hz)
        spans = spans_on_grid(segmentation, self.demonstration_, recording.name)
        self.smoothed_ = smoothed(self.demonstration_, self.smooth_s)
        y = self.smoothed_.y
        rate = self.demonstration_.rate_hz
        self.primitives_: list[Primitive] = [fit_primitive(lab, y, a, b, rate, self.params) for lab, a, b in spans]
        self.start_velocity_ = start_velocity(y, 0, rate)
        self.reproduction_ = self.reproduce()
        self.errors_ = [PrimitiveError(p.label, *pose_errors(self.reproduction_, self.demonstration_, p.first, p.last))
                        for p in self.primitives_]
        return self

    def reproduce(self, scales: dict[int, float] | None = None,
                  goals: dict[int, np.ndarray] | None = None) -> Trajectory:
        """The whole trajectory on the demonstration's grid; keys are 0-based primitive indices.

        ``scales[i]`` multiplies primitive i's displacement (travel, rotation angle); ``goals[i]``
        (7,) is its new goal pose. The others move as demonstrated from where their predecessor
        ended, so the chain stays continuous in pose and velocity.
        """
        scales, goals = scales or {}, goals or {}
        bad = sorted(k for k in (*scales, *goals) if not 0 <= k < len(self.primitives_))
        if bad:
            raise PicksegError(None, f"no primitive {bad[0]} (there are {len(self.primitives_)}, indexed from 0)")
        demo = self.demonstration_
        out = np.empty((len(demo), 7))
        y, yd = self.smoothed_.y[0].copy(), self.start_velocity_.copy()
        anchor = y.copy()  # where the (changed) demonstration has the next primitive start
        out[0] = y
        for i, prim in enumerate(self.primitives_):
            scale, goal = scales.get(i, 1.0), goals.get(i)
            poses, yd = prim.run(y, yd, scale=scale, goal=goal, anchor=anchor)
            anchor = prim.target(anchor, scale, goal)
            out[prim.first: prim.last + 1] = poses
            y = poses[-1]
        q = out[:, 3:] / np.linalg.norm(out[:, 3:], axis=1, keepdims=True)
        return Trajectory(out[:, :3], q, demo.rate_hz)

    def to_dict(self) -> dict:
        """The learned primitives (JSON-ready), each with its reproduction error."""
        prims = []
        for i, (p, e) in enumerate(zip(self.primitives_, self.errors_)):
            prims.append({"index": i + 1, **p.to_dict(), "reproduction_error": e.to_dict()})
        return {"rate_hz": self.demonstration_.rate_hz, "n_samples": len(self.demonstration_),
                "library": _library(), "primitives": prims}


def _library() -> str:
    try:
        from importlib.metadata import version

        return f"movement_primitives {version('movement_primitives')} CartesianDMP"
    except Exception:  # noqa: BLE001 - metadata missing in an odd install
        return "movement_primitives CartesianDMP"

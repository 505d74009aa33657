"""One segment as a Cartesian DMP (movement_primitives' ``CartesianDMP``, Ude et al. 2014).

Position and orientation (a unit quaternion) each follow a spring-damper towards the goal
plus a learned forcing term. pickseg runs the DMP step by step from the state the previous
primitive left (pose and velocity), so a chain of primitives is continuous in pose and velocity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..preprocess.quaternion import from_rotvec, qconj, qmul, to_rotvec


@dataclass(frozen=True)
class DMPParams:
    """Shape parameters of every primitive (movement_primitives' names and defaults)."""

    weights_per_s: float = 10.0  # radial basis functions per second of the segment, per dimension
    min_weights: int = 10
    alpha_y: float = 25.0
    beta_y: float = 6.25
    regularization: float = 1e-6  # ridge coefficient of the weight regression

    def n_weights(self, duration_s: float) -> int:
        return max(self.min_weights, int(round(self.weights_per_s * duration_s)))


@dataclass
class Primitive:
    """A learned DMP of one segment, with the demonstration's start and goal poses."""

    label: str
    first: int  # grid indices of the segment, inclusive; neighbours share the join sample
    last: int
    rate_hz: float
    start: np.ndarray  # (7,) px py pz qw qx qy qz
    goal: np.ndarray
    weights: np.ndarray  # (6, n): three position rows, then three orientation rows
    params: DMPParams = field(default_factory=DMPParams)

    @property
    def duration_s(self) -> float:
        return (self.last - self.first) / self.rate_hz

    @property
    def n_weights(self) -> int:
        return self.weights.shape[1]

    def make_dmp(self, weights: np.ndarray | None = None):
        """A movement_primitives CartesianDMP with this primitive's timing and weights."""
        from movement_primitives.dmp import CartesianDMP

        dmp = CartesianDMP(execution_time=self.duration_s, dt=1.0 / self.rate_hz, n_weights_per_dim=self.n_weights,
                           int_dt=min(0.001, 1.0 / self.rate_hz), alpha_y=self.params.alpha_y,
                           beta_y=self.params.beta_y)
        dmp.set_weights(np.ravel(self.weights if weights is None else weights))
        return dmp

    def target(self, anchor: np.ndarray, scale: float = 1.0, goal: np.ndarray | None = None) -> np.ndarray:
        """The goal (7,) when the primitive is meant to start at ``anchor``.

        The demonstration is re-anchored: its goal moves with the start (position shifted,
        orientation turned by the same rotation), so the primitive does what was demonstrated
        from wherever it starts. ``scale`` multiplies the displacement (travel and rotation
        angle); ``goal`` replaces the goal pose (7,) or only its position (3,; the rotation stays
        as demonstrated).
        """
        g = anchored_goal(self.start, self.goal, anchor, scale)
        if goal is not None:
            g[: len(goal)] = goal
        return g

    def run(self, y0: np.ndarray, yd0: np.ndarray, scale: float = 1.0, goal: np.ndarray | None = None,
            anchor: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The primitive's poses (n, 7) from state ``y0``/``yd0``, and the velocity it ends with.

        ``anchor`` is where the primitive is meant to start (default ``y0``); the goal is placed
        relative to it (see :meth:`target`), so that a chain's small reproduction errors at the
        joins do not add up from one primitive to the next. ``scale`` also multiplies the
        forcing term, which scales the whole path, not just its end.
        """
        g = self.target(y0 if anchor is None else anchor, scale, goal)
        dmp = self.make_dmp(self.weights * scale)
        dmp.configure(start_y=np.array(y0, float), start_yd=np.array(yd0, float), goal_y=g)
        dmp.reset()
        y, yd = np.array(y0, float), np.array(yd0, float)
        out = np.empty((self.last - self.first + 1, 7))
        out[0] = y
        for i in range(1, len(out)):
            y, yd = dmp.step(y, yd)
            out[i] = y
        return out, yd

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "start_s": round(self.first / self.rate_hz, 6),
            "end_s": round(self.last / self.rate_hz, 6),
            "execution_time_s": round(self.duration_s, 6),
            "start": _pose_dict(self.start),
            "goal": _pose_dict(self.goal),
            "weights": {"position": self.weights[:3].tolist(), "orientation": self.weights[3:].tolist()},
            "parameters": {"n_weights_per_dim": self.n_weights, "alpha_y": self.params.alpha_y,
                           "beta_y": self.params.beta_y, "dt_s": 1.0 / self.rate_hz,
                           "regularization": self.params.regularization},
        }


def fit_primitive(label: str, y: np.ndarray, first: int, last: int, rate_hz: float,
                  params: DMPParams) -> Primitive:
    """Imitate the demonstration ``y[first:last+1]`` (rows ``px py pz qw qx qy qz``)."""
    from movement_primitives.dmp import CartesianDMP

    Y = y[first: last + 1]
    T = np.arange(len(Y)) / rate_hz
    dmp = CartesianDMP(execution_time=T[-1], dt=1.0 / rate_hz, n_weights_per_dim=params.n_weights(T[-1]),
                       int_dt=min(0.001, 1.0 / rate_hz), alpha_y=params.alpha_y, beta_y=params.beta_y)
    # the demonstration may end moving (the next primitive co-articulates): keep its final velocity
    dmp.imitate(T, Y, regularization_coefficient=params.regularization, allow_final_velocity=True)
    weights = dmp.get_weights().reshape(6, -1)
    return Primitive(label, first, last, rate_hz, Y[0].copy(), Y[-1].copy(), weights, params)


def anchored_goal(start: np.ndarray, goal: np.ndarray, y0: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """The demonstrated goal moved to start ``y0``, its displacement scaled by ``scale``.

    Position: ``y0 + s (g − start)``. Orientation: the rotation from start to goal, expressed in
    the fixed frame (``g start⁻¹``, the frame the angular velocity is in), its angle scaled, then
    applied to ``y0``. With ``s = 1`` this is an exact symmetry of the DMP: the primitive moves
    as demonstrated, only from another pose.
    """
    rel = to_rotvec(qmul(goal[3:], qconj(start[3:])))
    q = qmul(from_rotvec(scale * rel), y0[3:])
    return np.r_[y0[:3] + scale * (goal[:3] - start[:3]), q / np.linalg.norm(q)]


def start_velocity(y: np.ndarray, first: int, rate_hz: float) -> np.ndarray:
    """The demonstration's velocity (6,) at sample ``first`` (forward difference, fixed frame)."""
    nxt = min(first + 1, len(y) - 1)
    if nxt == first:
        return np.zeros(6)
    v = (y[nxt, :3] - y[first, :3]) * rate_hz
    w = to_rotvec(qmul(y[nxt, 3:], qconj(y[first, 3:]))) * rate_hz
    return np.r_[v, w]


def _pose_dict(y: np.ndarray) -> dict:
    return {"position": [round(float(v), 9) for v in y[:3]], "quaternion": [round(float(v), 9) for v in y[3:]]}

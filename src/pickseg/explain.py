"""The evidence behind a segmentation, segment by segment, so a user can judge an answer.

Table I names a primitive by which axes move: rotation about x, y or z (twist, tilt, swing), or
translation along x or in the y–z plane (pull, slide) with no significant rotation. For each
segment this module reports exactly those quantities, weighted by how much the arm moves at each
frame (rest has no say): how much of the motion is rotation, the axis shares of the rotation and
of the translation, the peak speeds, and Table I's own vote. ``pickseg segment --explain`` prints
it; with ``--format json`` it is the ``evidence`` list of the output.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .segmenters.features import FeatureConfig, frame_features
from .segmenters.rules import rules_posterior
from .types import LABELS, Motion, Segmentation

AXES = ("x", "y", "z")
_ROTATION_LABEL = {"x": "twist", "y": "tilt", "z": "swing"}


@dataclass
class SegmentEvidence:
    """What one segment's frames show (shares are 0–1, weighted by activity)."""

    label: str
    start: int
    end: int
    confidence: float | None
    moving: float  # share of the segment's frames that are not rest
    rotation: float  # ω·lever / (|v| + ω·lever): 1 pure rotation, 0 pure translation
    angular_axes: tuple[float, float, float]  # share of ω² about x, y, z
    linear_axes: tuple[float, float, float]  # share of v² along x, y, z
    peak_linear_m_s: float
    peak_angular_deg_s: float
    table1: dict[str, float]  # Table I's mean posterior per primitive
    reason: str

    def to_dict(self) -> dict:
        d = asdict(self)
        for k in ("moving", "rotation", "peak_linear_m_s", "peak_angular_deg_s"):
            d[k] = round(float(d[k]), 4)
        d["angular_axes"] = dict(zip(AXES, (round(float(v), 3) for v in self.angular_axes)))
        d["linear_axes"] = dict(zip(AXES, (round(float(v), 3) for v in self.linear_axes)))
        d["table1"] = {k: round(float(v), 3) for k, v in self.table1.items()}
        return d


def explain(motion: Motion, segmentation: Segmentation, lever_m: float = 0.1) -> list[SegmentEvidence]:
    """One :class:`SegmentEvidence` per segment of ``segmentation`` (a segmentation of ``motion``)."""
    f = frame_features(motion, FeatureConfig(lever_m=lever_m))
    post = rules_posterior(f)
    act = f.activity
    out = []
    for s in segmentation.segments:
        sl = slice(s.start, s.end + 1)
        a = act[sl]
        wsum = float(a.sum())
        weights = a / wsum if wsum > 0 else np.full(len(a), 1.0 / max(len(a), 1))
        rot = float(weights @ f.rot_ratio[sl])
        # axis shares weighted by how much each kind of motion there is, not just by activity
        wa = weights * f.speed_w[sl]
        wl = weights * f.speed_v[sl]
        ang = _shares(f.w_share[sl], wa)
        lin = _shares(f.v_share[sl], wl)
        vote = {lab: float(weights @ post[sl, i]) for i, lab in enumerate(LABELS)}
        ev = SegmentEvidence(
            label=s.label, start=s.start, end=s.end, confidence=s.confidence,
            moving=float(np.mean(a > 0)) if len(a) else 0.0, rotation=rot,
            angular_axes=ang, linear_axes=lin,
            peak_linear_m_s=float(f.speed_v[sl].max(initial=0.0)),
            peak_angular_deg_s=float(np.degrees(f.speed_w[sl].max(initial=0.0))),
            table1=vote, reason="")
        ev.reason = _reason(ev)
        out.append(ev)
    return out


def _shares(share: np.ndarray, w: np.ndarray) -> tuple[float, float, float]:
    total = float(w.sum())
    if total <= 0:
        return (0.0, 0.0, 0.0)
    return tuple(float(v) for v in (w @ share) / total)


def _reason(ev: SegmentEvidence) -> str:
    """Table I's reading of the evidence, and whether it agrees with the label given."""
    if ev.moving == 0:
        return "the arm rests throughout: no axis evidence (the label comes from the neighbours or the method)"
    if ev.rotation >= 0.5:
        axis = AXES[int(np.argmax(ev.angular_axes))]
        reading = (f"rotation dominates ({ev.rotation:.0%}), mostly about {axis} "
                   f"({max(ev.angular_axes):.0%}): Table I says {_ROTATION_LABEL[axis]}")
    else:
        x, yz = ev.linear_axes[0], ev.linear_axes[1] + ev.linear_axes[2]
        where, name = (f"along x ({x:.0%})", "pull") if x >= yz else (f"in the y–z plane ({yz:.0%})", "slide")
        reading = f"translation dominates ({1 - ev.rotation:.0%}), {where}: Table I says {name}"
    best = max(ev.table1, key=ev.table1.get)
    if ev.label == "none":
        return f"{reading}; the method found it to be none of the primitives it knows"
    if ev.label not in ev.table1:
        return f"{reading}; '{ev.label}' is not one of Table I's primitives (learned from examples)"
    if ev.label == best:
        return f"{reading}; agrees with the label"
    return (f"{reading}; the method chose {ev.label} (Table I's vote for it {ev.table1[ev.label]:.2f} against "
            f"{ev.table1[best]:.2f} for {best}): check this segment")


def explain_lines(evidence: list[dict], rate_hz: float) -> list[str]:
    """The evidence (as :meth:`SegmentEvidence.to_dict` gives it) as indented text, one block per segment."""
    lines = []
    for ev in evidence:
        conf = "" if ev.get("confidence") is None else f", confidence {ev['confidence']:.2f}"
        lines.append(f"  {ev['label']} (Index {ev['start']}–{ev['end']}), "
                     f"{ev['start'] / rate_hz:.2f}–{ev['end'] / rate_hz:.2f} s{conf}, "
                     f"moving {ev['moving']:.0%} of the time")
        lines.append(f"    rotation {ev['rotation']:.0%} of the motion, peak {ev['peak_angular_deg_s']:.0f} °/s, "
                     "about " + " · ".join(f"{a} {v:.0%}" for a, v in ev["angular_axes"].items()))
        lines.append(f"    translation peak {ev['peak_linear_m_s'] * 1000:.0f} mm/s, along "
                     + " · ".join(f"{a} {v:.0%}" for a, v in ev["linear_axes"].items()))
        top = sorted(ev["table1"].items(), key=lambda kv: -kv[1])[:3]
        lines.append("    Table I's vote: " + ", ".join(f"{k} {v:.2f}" for k, v in top))
        lines.append(f"    → {ev['reason']}")
    return lines

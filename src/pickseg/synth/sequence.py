"""Compose primitives into one logged demonstration with its ground truth.

The hand's command is the sum of the primitives' velocities (placed at their onsets, with
pauses or co-articulated overlaps between them) plus tremor; the robot follows it through a
first-order admittance lag; poses are integrated from that velocity at 500 Hz; the logger then
sees them in a slightly wrong fruit frame, with sensor noise, quaternion sign flips, lost
samples and a clock that does not start at 0.

Ground truth follows the labels sidecars of docs/formats.md: an internal boundary is the onset of the next primitive
(what the push-button marks), and the rests at either end belong to the first and last segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PicksegError
from ..preprocess.quaternion import qmul, to_matrix
from ..types import LABELS, Recording
from . import nuisance
from .kinematics import first_order_lag, integrate_pose
from .primitives import Primitive, sample_primitive
from .tiers import Tier, get_tier

SAMPLE_HZ = 500.0
SAME_LABEL_PAUSE_S = 0.25
"""Least stillness between two primitives of one kind, so two swings never read as one."""

Span = tuple[str, float, float]


@dataclass
class Demo:
    """A generated demonstration and everything known about how it was made."""

    recording: Recording        # as logged: offset clock, sign flips, dropped samples
    truth: list[Span]           # (label, start_s, end_s), seconds from the first sample
    primitives: list[Primitive]
    onsets: np.ndarray          # onset of each primitive, seconds from the first sample
    t: np.ndarray               # the full 500 Hz grid before drops, from 0
    v: np.ndarray               # robot velocity in the true {F}, (N, 3) m/s
    w: np.ndarray               # (N, 3) rad/s
    misalignment: np.ndarray    # quaternion from the true {F} to the logged frame
    lag_s: float
    sign_changes: int
    dropped: int


def random_sequence(rng: np.random.Generator) -> list[str]:
    """The paper's rule for a complex motion: one to three of swing/tilt/twist, then pull or slide."""
    head = rng.choice(["swing", "tilt", "twist"], size=int(rng.integers(1, 4)))
    return [str(x) for x in head] + [str(rng.choice(["pull", "slide"]))]


def _check(labels: list[str], noise: float) -> None:
    if isinstance(labels, str) or not labels:
        raise PicksegError(None, "a demonstration needs a non-empty list of primitive labels")
    bad = [x for x in labels if x not in LABELS]
    if bad:
        raise PicksegError(None, f"unknown primitive {bad[0]!r} (expected one of {', '.join(LABELS)})")
    if not np.isfinite(noise) or noise < 0:
        raise PicksegError(None, f"noise level must be a finite number ≥ 0, got {noise}")


def _onsets(prims: list[Primitive], rng: np.random.Generator, tier: Tier) -> tuple[np.ndarray, float]:
    """Onset of every primitive and the recording's length (rests, pauses, overlaps)."""
    onsets = [rng.uniform(*tier.rest_s)]
    for prev, nxt in zip(prims, prims[1:]):
        end = onsets[-1] + prev.duration
        if prev.label == nxt.label:
            lo, hi = tier.pause_s
            gap = rng.uniform(max(lo, SAME_LABEL_PAUSE_S), max(hi, SAME_LABEL_PAUSE_S + 0.1))
        elif rng.random() < tier.p_coarticulate:
            gap = -rng.uniform(0.0, min(tier.coarticulation_s, 0.3 * prev.duration, 0.3 * nxt.duration))
        else:
            gap = rng.uniform(*tier.pause_s)
        onsets.append(end + gap)
    onsets = np.asarray(onsets)
    last_end = max(o + p.duration for o, p in zip(onsets, prims))
    return onsets, float(last_end + rng.uniform(*tier.rest_s))


def simulate(labels: list[str], seed: int | np.random.Generator | None = 0, tier: str | Tier = "realistic",
             noise: float = 1.0) -> Demo:
    """Generate one demonstration of ``labels`` in order (see the module docstring)."""
    _check(labels, noise)
    tier = get_tier(tier)
    rng = np.random.default_rng(seed)
    scale = noise * tier.noise
    dt = 1.0 / SAMPLE_HZ

    prims = [sample_primitive(label, rng, tier) for label in labels]
    onsets, total = _onsets(prims, rng, tier)
    t = np.arange(int(round(total * SAMPLE_HZ)) + 1) * dt
    v_cmd, w_cmd = nuisance.tremor(t, rng, scale)
    for onset, prim in zip(onsets, prims):
        dv, dw = prim.velocity(t - onset)
        v_cmd += dv
        w_cmd += dw

    lag = rng.uniform(*tier.lag_s)
    v, w = first_order_lag(v_cmd, dt, lag), first_order_lag(w_cmd, dt, lag)
    q0 = rng.normal(size=4)
    p, q = integrate_pose(v, w, dt, rng.uniform(-0.02, 0.02, 3), q0 / np.linalg.norm(q0))

    mis = nuisance.random_rotation(rng, tier.misalign_deg)
    p = p @ to_matrix(mis).T
    q = qmul(np.broadcast_to(mis, q.shape), q)
    p, q = nuisance.sensor_noise(p, q, rng, scale)
    changes = 0
    if tier.sign_flips:
        q, changes = nuisance.sign_flips(q, rng)
    keep = nuisance.drop_mask(len(t), rng.uniform(*tier.drop_fraction), rng)
    offset = rng.uniform(*tier.time_offset_s)

    rec = Recording(t=offset + t[keep], p=p[keep], q=q[keep])
    starts = np.r_[0.0, onsets[1:]]
    ends = np.r_[onsets[1:], t[-1]]
    truth = [(lab, round(float(a), 6), round(float(b), 6)) for lab, a, b in zip(labels, starts, ends)]
    return Demo(rec, truth, prims, onsets, t, v, w, mis, float(lag), changes, int(np.count_nonzero(~keep)))


def generate(labels: list[str], seed: int | np.random.Generator | None = 0, tier: str | Tier = "realistic",
             noise: float = 1.0, *, rng: np.random.Generator | None = None) -> tuple[Recording, list[Span]]:
    """One synthetic recording of ``labels`` and its ground truth ``[(label, start_s, end_s)]``.

    ``seed`` may be an int or a ``numpy.random.Generator`` (``rng=`` is the same thing by name).
    The recording is what the lab's logger would write: time stamps from an arbitrary origin,
    raw quaternions with sign flips, samples missing; truth times count from its first sample.
    """
    demo = simulate(labels, rng if rng is not None else seed, tier, noise)
    return demo.recording, demo.truth


"""An independent held-out generator of fruit-picking demonstrations (Table I physics in {F}).

Written apart from ``pickseg.synth`` on purpose, with other modelling choices, so that scores on
it say how pickseg does on recordings it was never tuned on:

- velocity profiles are raised-cosine, trapezoidal or asymmetric-bell strokes (never minimum
  jerk); back-and-forth twists and swings are windowless sinusoids (``n`` half-waves, decaying or
  growing), so the velocity crosses zero with full slope at every reversal;
- amplitudes: pull 5–25 cm, slide 3–15 cm in any y–z direction (a quarter pure y, a quarter pure
  z), swing 1.5–12 cm of y with 8–45° of yaw drawn independently (translation- and rotation-
  dominant swings) and the translation trailing the yaw, tilt 5–30° with a few mm of z and x,
  twist 20–120°;
- the arm answers through a second-order admittance (3–8 Hz, ζ 0.5–1, so it may overshoot),
  the hand drifts slowly while "still", tremor is 6–12 Hz;
- the logger runs at 250, 500 or 1000 Hz with sample-time jitter, singly dropped samples and
  bursts of 5–20, quaternion sign flips (random switches, or a logger that keeps qw ≥ 0), a
  clock offset (sometimes UNIX epoch time), and a fruit frame misaligned by up to 15°.

Ground truth (docs/formats.md, Labels and sidecars): an internal boundary is the onset of the next primitive's hand
command, i.e. when the farmer presses the button, also when that primitive starts during the
previous one (co-articulation) or after a pause (the pause belongs to the earlier segment).
Rests at the ends belong to the first and last segment. Two primitives of one kind in a row are
separated by at least ``SAME_LABEL_GAP_S`` of stillness (as the button presses would show).
Times count from the first logged sample.

    .venv/bin/python benchmarks/heldout/generator.py OUT --tier realistic --seed 0 --random 40
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import scipy.io
from scipy.signal import bilinear, lfilter

from pickseg.io import atomic_write_bytes, atomic_write_text, labels_path
from pickseg.preprocess.quaternion import from_axis_angle, qmul, to_matrix
from pickseg.synth.table2 import TABLE_II
from pickseg.types import LABELS

SIM_HZ = 2000.0          # internal integration rate; loggers sample this trajectory
V_MAX = 0.7              # m/s, fastest hand stroke
W_MAX = 3.5              # rad/s
MIN_HALF_WAVE_S = 0.3    # shortest stroke of a back-and-forth motion
SAME_LABEL_GAP_S = 0.3   # least stillness between two primitives of one kind
LEVER_M = 0.1            # metres of translation that count as one radian (cross-domain leakage)
DEG = math.pi / 180.0
TRAIN_PER_LABEL = 5


@dataclass(frozen=True)
class TierSpec:
    """Ranges one tier draws from; tuples are uniform (lo, hi)."""

    name: str
    duration_s: tuple[float, float] = (0.4, 4.0)
    rest_s: tuple[float, float] = (0.0, 2.0)
    pause_s: tuple[float, float] = (0.0, 1.5)
    p_overlap: float = 0.0
    overlap_s: tuple[float, float] = (0.05, 0.3)
    p_oscillate: float = 0.0
    half_waves: tuple[int, int] = (2, 5)
    leak: tuple[float, float] = (0.0, 0.02)
    tilt_x_m: tuple[float, float] = (0.0, 0.005)
    swing_lag: tuple[float, float] = (0.0, 0.15)  # the swing's translation trails its yaw (× duration)
    misalign_deg: tuple[float, float] = (0.0, 0.0)
    drop_fraction: tuple[float, float] = (0.0, 0.0)
    jitter: float = 0.0                  # time-stamp jitter, 1 σ as a fraction of the sample step
    sign_flips: bool = False
    drift: bool = False
    drift_m_s: tuple[float, float] = (2e-4, 1e-3)        # slow hand drift, 1 σ linear (m/s) ...
    drift_rad_s: tuple[float, float] = (0.05 * DEG, 0.4 * DEG)  # ... and angular (rad/s)
    noise: float = 0.3
    damping: tuple[float, float] = (0.8, 1.0)
    rates_hz: tuple[float, ...] = (500.0,)
    rate_p: tuple[float, ...] = (1.0,)
    offsets: bool = False


TIERS: dict[str, TierSpec] = {
    "clean": TierSpec("clean", pause_s=(0.1, 1.5)),
    "realistic": TierSpec(
        "realistic", p_overlap=0.35, p_oscillate=0.5, leak=(0.03, 0.12), tilt_x_m=(0.0, 0.015),
        misalign_deg=(3.0, 15.0), drop_fraction=(0.005, 0.03), jitter=0.15, sign_flips=True,
        drift=True, noise=1.0, damping=(0.5, 1.0), rates_hz=(250.0, 500.0, 1000.0),
        rate_p=(0.2, 0.6, 0.2), offsets=True),
}


# ---------------------------------------------------------------------------------------------
# velocity profiles: f(u) on u ∈ [0, 1] with ∫ f = 1 per stroke (displacement 0 → 1)

def raised_cosine(u: np.ndarray) -> np.ndarray:
    return np.where((u >= 0) & (u <= 1), 1.0 - np.cos(2.0 * np.pi * np.clip(u, 0, 1)), 0.0)


def trapezoid(u: np.ndarray, ramp: float) -> np.ndarray:
    """Constant-speed cruise between linear ramps of ``ramp`` (fraction of the stroke) each."""
    height = 1.0 / (1.0 - ramp)
    up = np.clip(u / ramp, 0, 1)
    down = np.clip((1.0 - u) / ramp, 0, 1)
    return np.where((u >= 0) & (u <= 1), height * np.minimum(up, down), 0.0)


def bell(u: np.ndarray, a: float, b: float) -> np.ndarray:
    """Beta(a, b) density: an asymmetric bell (a < b peaks early, a > b late)."""
    uc = np.clip(u, 0, 1)
    norm = math.gamma(a) * math.gamma(b) / math.gamma(a + b)
    return np.where((u >= 0) & (u <= 1), uc ** (a - 1) * (1 - uc) ** (b - 1) / norm, 0.0)


def oscillation(u: np.ndarray, n: int, growth: float) -> np.ndarray:
    """``n`` sinusoidal half-waves of alternating sign, each displacing ±1 (× growth^k)."""
    amp = growth ** (n * np.clip(u, 0, 1))
    return np.where((u >= 0) & (u <= 1), 0.5 * n * np.pi * np.sin(n * np.pi * u) * amp, 0.0)


@dataclass(frozen=True)
class Profile:
    """A named velocity shape with its parameters; ``__call__`` evaluates f(u)."""

    kind: str
    params: tuple[float, ...] = ()

    def __call__(self, u: np.ndarray) -> np.ndarray:
        if self.kind == "raised_cosine":
            return raised_cosine(u)
        if self.kind == "trapezoid":
            return trapezoid(u, self.params[0])
        if self.kind == "bell":
            return bell(u, *self.params)
        return oscillation(u, int(self.params[0]), self.params[1])

    @property
    def peak(self) -> float:
        """max |f|: converts an amplitude and a duration to a peak speed."""
        return float(np.max(np.abs(self(np.linspace(0, 1, 2001)))))


def draw_stroke(rng: np.random.Generator) -> Profile:
    kind = rng.choice(["raised_cosine", "trapezoid", "bell"])
    if kind == "trapezoid":
        return Profile("trapezoid", (float(rng.uniform(0.15, 0.4)),))
    if kind == "bell":
        a, b = rng.uniform(1.6, 3.5, size=2)
        return Profile("bell", (float(a), float(b)))
    return Profile("raised_cosine")


# ---------------------------------------------------------------------------------------------
# primitives

@dataclass(frozen=True)
class PrimitiveSpec:
    """One primitive: per-unit displacement ``lin`` (m) / ``ang`` (rad) in {F} over ``profile``.

    ``lin_delay`` is the fraction of the duration the translation trails the rotation (a swing's
    fruit lags the hand's yaw); ``leak`` (6,) is off-axis motion on its own bell ``leak_profile``.
    """

    label: str
    duration: float
    profile: Profile
    lin: tuple[float, float, float]
    ang: tuple[float, float, float]
    lin_delay: float = 0.0
    leak: tuple[float, ...] = (0.0,) * 6
    leak_profile: Profile = Profile("bell", (2.0, 2.0))

    def velocity(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v, w) of shape (n, 3) at local times ``t`` (seconds from the onset)."""
        u = t / self.duration
        f = self.profile(u) / self.duration
        f_lin = self.profile(u - self.lin_delay) / self.duration if self.lin_delay else f
        g = self.leak_profile(u) / self.duration
        leak = np.asarray(self.leak)
        v = f_lin[:, None] * np.asarray(self.lin) + g[:, None] * leak[:3]
        w = f[:, None] * np.asarray(self.ang) + g[:, None] * leak[3:]
        return v, w

    @property
    def span(self) -> float:
        return self.duration * (1.0 + self.lin_delay)


def _axes(label: str, rng: np.random.Generator, tier: TierSpec, oscillating: bool
          ) -> tuple[np.ndarray, np.ndarray, float]:
    lin, ang, delay = np.zeros(3), np.zeros(3), 0.0
    sign = float(rng.choice([-1.0, 1.0]))
    if label == "pull":
        lin[0] = sign * rng.uniform(0.05, 0.25)
    elif label == "slide":
        mode = rng.random()
        phi = 0.0 if mode < 0.25 else (np.pi / 2 if mode < 0.5 else rng.uniform(0, 2 * np.pi))
        lin[1:] = float(rng.choice([-1.0, 1.0])) * rng.uniform(0.03, 0.15) * np.array([np.cos(phi), np.sin(phi)])
    elif label == "swing":
        hi = 30.0 if oscillating else 45.0
        ang[2] = sign * rng.uniform(8.0, hi) * DEG
        lin[1] = float(rng.choice([-1.0, 1.0])) * math.exp(rng.uniform(math.log(0.015), math.log(0.12)))
        delay = float(rng.uniform(*tier.swing_lag))
    elif label == "tilt":
        ang[1] = sign * rng.uniform(5.0, 30.0) * DEG
        lin[2] = float(rng.choice([-1.0, 1.0])) * rng.uniform(0.002, 0.015)
        lin[0] = float(rng.choice([-1.0, 1.0])) * rng.uniform(*tier.tilt_x_m)
    else:  # twist
        ang[0] = sign * rng.uniform(15.0, 60.0 if oscillating else 120.0) * DEG
    return lin, ang, delay


def draw_primitive(label: str, rng: np.random.Generator, tier: TierSpec) -> PrimitiveSpec:
    """One primitive of ``label`` with Table I's axes, this generator's ranges and profiles."""
    if label not in LABELS:
        raise ValueError(f"unknown primitive {label!r}")
    oscillating = label in ("twist", "swing") and rng.random() < tier.p_oscillate
    if oscillating:
        n = int(rng.integers(tier.half_waves[0], tier.half_waves[1]))
        profile = Profile("oscillation", (float(n), float(rng.uniform(0.75, 1.15))))
    else:
        n, profile = 1, draw_stroke(rng)
    lin, ang, delay = _axes(label, rng, tier, oscillating)

    peak = profile.peak
    lo, hi = tier.duration_s
    lo = max(lo, n * MIN_HALF_WAVE_S if oscillating else lo,
             peak * np.linalg.norm(lin) / V_MAX, peak * np.linalg.norm(ang) / W_MAX)
    duration = float(rng.uniform(lo, max(lo, hi if not oscillating else min(hi, n * 1.0))))

    main = np.r_[np.abs(lin) > 0.004, np.abs(ang) > 0]
    reach, turn = float(np.linalg.norm(lin)), float(np.linalg.norm(ang))
    scale = np.r_[np.full(3, reach if reach > 0.01 else turn * LEVER_M),
                  np.full(3, turn if turn > 0 else reach / LEVER_M * 0.5)]
    leak = rng.uniform(*tier.leak, size=6) * rng.choice([-1.0, 1.0], size=6) * scale
    leak[main] = 0.0
    a, b = rng.uniform(1.5, 4.0, size=2)
    return PrimitiveSpec(label, duration, profile, tuple(lin), tuple(ang), delay,
                         tuple(float(x) for x in leak), Profile("bell", (float(a), float(b))))


# ---------------------------------------------------------------------------------------------
# one demonstration

@dataclass
class HeldoutDemo:
    """A logged recording (``t``, ``p``, ``q`` as the logger wrote them) and how it was made."""

    t: np.ndarray
    p: np.ndarray
    q: np.ndarray
    truth: list[tuple[str, float, float]]
    primitives: list[PrimitiveSpec]
    meta: dict = field(default_factory=dict)


def _onsets(prims: list[PrimitiveSpec], rng: np.random.Generator, tier: TierSpec
            ) -> tuple[np.ndarray, float, list[float]]:
    onsets, gaps = [rng.uniform(*tier.rest_s)], []
    for prev, nxt in zip(prims, prims[1:]):
        if prev.label == nxt.label:
            gap = rng.uniform(max(SAME_LABEL_GAP_S, tier.pause_s[0]), max(SAME_LABEL_GAP_S + 0.2, tier.pause_s[1]))
        elif rng.random() < tier.p_overlap:
            gap = -min(rng.uniform(*tier.overlap_s), 0.3 * prev.duration, 0.3 * nxt.duration)
        else:
            gap = rng.uniform(*tier.pause_s)
        gaps.append(float(gap))
        onsets.append(onsets[-1] + prev.span + gap)
    onsets = np.asarray(onsets, float)
    end = max(o + p.span for o, p in zip(onsets, prims))
    return onsets, float(end + rng.uniform(*tier.rest_s)), gaps


def _admittance(x: np.ndarray, dt: float, f_hz: float, zeta: float) -> np.ndarray:
    """The arm's second-order response to the hand's velocity command (unit DC gain)."""
    wn = 2.0 * np.pi * f_hz
    b, a = bilinear([wn * wn], [1.0, 2.0 * zeta * wn, wn * wn], fs=1.0 / dt)
    return lfilter(b, a, x, axis=0)


def _smooth_noise(n: int, dt: float, rng: np.random.Generator, cutoff_hz: float, sd: np.ndarray) -> np.ndarray:
    """Low-pass white noise of standard deviation ``sd`` per column (slow hand drift)."""
    raw = rng.normal(size=(n, len(sd)))
    alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)
    out = lfilter([alpha], [1.0, alpha - 1.0], raw, axis=0)
    return out / max(float(np.std(out)), 1e-12) * sd


def _integrate_orientation(w: np.ndarray, dt: float, q0: np.ndarray) -> np.ndarray:
    """q_{k+1} = exp(½ ω_k dt) ⊗ q_k (spatial ω), stepped sample by sample."""
    half = 0.5 * dt * w
    ang = np.linalg.norm(half, axis=1)
    c = np.cos(ang)
    s = np.where(ang > 1e-15, np.sin(ang) / np.where(ang > 1e-15, ang, 1.0), 1.0)
    steps = np.column_stack([c, s[:, None] * half]).tolist()
    out = np.empty((len(w) + 1, 4))
    qw, qx, qy, qz = (float(x) for x in q0)
    out[0] = (qw, qx, qy, qz)
    for k, (aw, ax, ay, az) in enumerate(steps, start=1):
        qw, qx, qy, qz = (aw * qw - ax * qx - ay * qy - az * qz, aw * qx + ax * qw + ay * qz - az * qy,
                          aw * qy - ax * qz + ay * qw + az * qx, aw * qz + ax * qy - ay * qx + az * qw)
        out[k] = (qw, qx, qy, qz)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _drop_mask(n: int, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Keep-mask losing ``fraction`` of samples: two thirds as single samples, the rest in bursts of 5–20."""
    keep = np.ones(n, bool)
    target = int(round(fraction * n))
    lost = 0
    while lost < target and n > 4:
        length = 1 if rng.random() < 0.67 else int(rng.integers(5, 21))
        start = int(rng.integers(1, max(2, n - 1 - length)))
        keep[start:min(start + length, n - 1)] = False
        lost = int(np.count_nonzero(~keep))
    return keep


def _sign_flips(q: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """Either a logger that keeps qw ≥ 0 (flips wherever qw crosses 0) or random flips."""
    n = len(q)
    canonical = rng.random() < 0.5
    toggles = np.zeros(n, bool)
    toggles[rng.integers(1, n, size=int(rng.integers(1, 6)))] = True
    sign = np.where(np.cumsum(toggles) % 2 == 1, -1.0, 1.0)
    sign[rng.integers(1, n, size=int(rng.integers(1, 10)))] *= -1.0
    if canonical:
        return q * np.where(q[:, :1] < 0, -1.0, 1.0), "qw>=0"
    return q * sign[:, None], "random"


def simulate(labels: list[str], rng: np.random.Generator, tier: str | TierSpec = "realistic",
             rate_hz: float | None = None) -> HeldoutDemo:
    """One demonstration of ``labels`` in order, as a logger at ``rate_hz`` (tier's draw if None) wrote it."""
    tier = TIERS[tier] if isinstance(tier, str) else tier
    if not labels or any(lab not in LABELS for lab in labels):
        raise ValueError(f"labels must be a non-empty list of {', '.join(LABELS)}; got {labels!r}")
    prims = [draw_primitive(lab, rng, tier) for lab in labels]
    onsets, total, gaps = _onsets(prims, rng, tier)
    dt = 1.0 / SIM_HZ
    ts = np.arange(int(math.ceil(total * SIM_HZ)) + 1) * dt

    v_cmd, w_cmd = np.zeros((len(ts), 3)), np.zeros((len(ts), 3))
    for onset, prim in zip(onsets, prims):
        dv, dw = prim.velocity(ts - onset)
        v_cmd += dv
        w_cmd += dw
    # tremor (6–12 Hz, given as pose amplitude) and, in the realistic tier, slow drift
    f = rng.uniform(6.0, 12.0, 6)
    amp = tier.noise * np.r_[rng.uniform(2e-5, 1.5e-4, 3), rng.uniform(0.01, 0.04, 3) * DEG]
    env = 0.5 + 0.5 * np.abs(np.sin(2 * np.pi * rng.uniform(0.1, 0.5, 6) * ts[:, None] + rng.uniform(0, 6.3, 6)))
    trem = amp * env * 2 * np.pi * f * np.cos(2 * np.pi * f * ts[:, None] + rng.uniform(0, 6.3, 6))
    v_cmd, w_cmd = v_cmd + trem[:, :3], w_cmd + trem[:, 3:]
    # every nuisance is drawn whether or not the tier applies it, so switching one off (an
    # ablation) leaves all other draws of a seed unchanged
    sd = np.r_[np.full(3, rng.uniform(*tier.drift_m_s)), np.full(3, rng.uniform(*tier.drift_rad_s))]
    drift = float(tier.drift) * _smooth_noise(len(ts), dt, rng, rng.uniform(0.3, 1.0), sd)
    v_cmd, w_cmd = v_cmd + drift[:, :3], w_cmd + drift[:, 3:]

    f_arm, zeta = float(rng.uniform(3.0, 8.0)), float(rng.uniform(*tier.damping))
    v, w = _admittance(v_cmd, dt, f_arm, zeta), _admittance(w_cmd, dt, f_arm, zeta)
    p = rng.uniform(-0.03, 0.03, 3) + np.vstack([np.zeros(3), np.cumsum(0.5 * (v[1:] + v[:-1]) * dt, axis=0)])
    q0 = rng.normal(size=4)
    q = _integrate_orientation(0.5 * (w[1:] + w[:-1]), dt, q0 / np.linalg.norm(q0))

    # the logger: its own rate and jittered clock, sampling the arm's trajectory
    drawn_rate = float(rng.choice(tier.rates_hz, p=tier.rate_p))
    rate = float(rate_hz or drawn_rate)
    n_log = int(math.floor(ts[-1] * rate)) + 1
    stamps = np.arange(n_log) / rate
    stamps[1:-1] += np.clip(rng.normal(0.0, tier.jitter, n_log - 2), -0.4, 0.4) / rate
    idx = np.clip(stamps * SIM_HZ, 0, len(ts) - 1.000001)
    i0, frac = idx.astype(int), (idx - idx.astype(int))[:, None]
    p_log = p[i0] * (1 - frac) + p[i0 + 1] * frac
    q_log = q[i0] * (1 - frac) + q[i0 + 1] * frac
    q_log /= np.linalg.norm(q_log, axis=1, keepdims=True)

    axis = rng.normal(size=3)
    mis_deg = float(rng.uniform(*tier.misalign_deg))
    mis = from_axis_angle(axis, mis_deg * DEG)
    p_log = p_log @ to_matrix(mis).T
    q_log = qmul(np.broadcast_to(mis, q_log.shape), q_log)
    p_log = p_log + rng.normal(0.0, tier.noise * rng.uniform(1e-5, 5e-5), p_log.shape)
    rot_noise = rng.normal(0.0, tier.noise * rng.uniform(0.005, 0.02) * DEG, (n_log, 3))
    q_log = qmul(from_axis_angle(rot_noise + 1e-12, np.linalg.norm(rot_noise + 1e-12, axis=1)), q_log)
    flipped, flips = _sign_flips(q_log, rng)
    q_log, flips = (flipped, flips) if tier.sign_flips else (q_log, "none")
    mode = rng.random()
    offset = 0.0 if mode < 0.2 else (float(rng.uniform(1.0, 3000.0)) if mode < 0.7
                                      else float(rng.uniform(1.6e9, 1.8e9)))
    offset *= float(tier.offsets)
    keep = _drop_mask(n_log, float(rng.uniform(*tier.drop_fraction)), rng)  # last: a 0 % tier draws less

    bounds = np.r_[0.0, onsets[1:], stamps[-1]]
    truth = [(lab, round(float(a), 6), round(float(b), 6)) for lab, a, b in zip(labels, bounds[:-1], bounds[1:])]
    meta = {"labels": list(labels), "rate_hz": rate, "duration_s": round(float(stamps[-1]), 3),
            "onsets_s": [round(float(o), 3) for o in onsets], "gaps_s": [round(g, 3) for g in gaps],
            "ends_s": [round(float(o + pr.span), 3) for o, pr in zip(onsets, prims)],
            "arm_hz": round(f_arm, 2), "zeta": round(zeta, 2), "misalign_deg": round(mis_deg, 2),
            "dropped": int(np.count_nonzero(~keep)), "sign_flips": flips, "time_offset_s": offset,
            "primitives": [_describe(pr) for pr in prims]}
    return HeldoutDemo(offset + stamps[keep], p_log[keep], q_log[keep], truth, prims, meta)


def _describe(prim: PrimitiveSpec) -> dict:
    lin, ang = np.asarray(prim.lin), np.asarray(prim.ang)
    return {"label": prim.label, "duration_s": round(prim.duration, 3), "profile": prim.profile.kind,
            "profile_params": [round(x, 3) for x in prim.profile.params],
            "lin_cm": [round(x, 2) for x in 100 * lin], "ang_deg": [round(x, 1) for x in ang / DEG],
            "lin_delay": round(prim.lin_delay, 3),
            "leak_max": round(float(np.max(np.abs(prim.leak))), 4)}


# ---------------------------------------------------------------------------------------------
# a dataset on disk

def random_sequence(rng: np.random.Generator) -> list[str]:
    """The paper's rule: one to three of swing/tilt/twist, then pull or slide."""
    head = rng.choice(["swing", "tilt", "twist"], size=int(rng.integers(1, 4)))
    return [str(x) for x in head] + [str(rng.choice(["pull", "slide"]))]


def write_demo(path: Path, demo: HeldoutDemo) -> None:
    """``NAME.mat`` in the UR logger's layout (t N×1, x N×7) and its ``NAME.labels.json``."""
    import io

    buf = io.BytesIO()
    scipy.io.savemat(buf, {"t": demo.t.reshape(-1, 1), "x": np.hstack([demo.p, demo.q])}, format="5")
    atomic_write_bytes(path, buf.getvalue())
    segments = [{"label": lab, "start_s": a, "end_s": b} for lab, a, b in demo.truth]
    atomic_write_text(labels_path(path), json.dumps({"segments": segments}, indent=1) + "\n")


def plan(seed: int, tier: str, n_random: int) -> list[tuple[str, list[str], np.random.SeedSequence]]:
    """(relative stem, labels, seed) of every recording; each has its own seed, so N never moves the others.

    Seeds depend on the tier's name only, so a modified tier (an ablation) keeps its base's draws.
    """
    tier_id = list(TIERS).index(tier) if tier in TIERS else sum(map(ord, tier))
    items = [(f"train/{lab}_{k:02d}", [lab], np.random.SeedSequence([seed, tier_id, 0, li, k]))
             for li, lab in enumerate(LABELS) for k in range(1, TRAIN_PER_LABEL + 1)]
    items += [(f"test/seq_{i:02d}", list(seq), np.random.SeedSequence([seed, tier_id, 1, i]))
              for i, seq in enumerate(TABLE_II, start=1)]
    for j in range(1, n_random + 1):
        ss = np.random.SeedSequence([seed, tier_id, 2, j])
        items.append((f"test/rand_{j:03d}", random_sequence(np.random.default_rng(ss.spawn(1)[0])), ss))
    return items


def write_dataset(out_dir: str | Path, seed: int = 0, tier: str | TierSpec = "realistic", n_random: int = 40,
                  rate_hz: float | None = None) -> Path:
    """train/ (5 demos per primitive), test/ (Table II + ``n_random`` sequences), dataset.json."""
    if isinstance(tier, str):
        if tier not in TIERS:
            raise ValueError(f"unknown tier {tier!r} (expected one of {', '.join(TIERS)})")
        tier = TIERS[tier]
    out = Path(out_dir)
    (out / "train").mkdir(parents=True, exist_ok=True)
    (out / "test").mkdir(parents=True, exist_ok=True)
    manifest = {"generator": "benchmarks/heldout", "seed": seed, "tier": asdict(tier),
                "rate_hz": rate_hz, "recordings": {}}
    for stem, labels, ss in plan(seed, tier.name, n_random):
        demo = simulate(labels, np.random.default_rng(ss), tier, rate_hz)
        write_demo(out / f"{stem}.mat", demo)
        manifest["recordings"][stem] = demo.meta
    atomic_write_text(out / "dataset.json", json.dumps(manifest, indent=1) + "\n")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="example:\n  .venv/bin/python benchmarks/heldout/generator.py /tmp/ho "
                                       "--tier realistic --seed 3 --random 40 --rate 1000")
    p.add_argument("out", help="dataset folder to write (train/, test/, dataset.json)")
    p.add_argument("--tier", choices=list(TIERS), default="realistic")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--random", type=int, default=40, help="random paper-rule sequences besides Table II's 20")
    p.add_argument("--rate", type=float, default=None, help="logger rate in Hz (default: the tier's draw)")
    args = p.parse_args(argv)
    print(write_dataset(args.out, args.seed, args.tier, args.random, args.rate))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

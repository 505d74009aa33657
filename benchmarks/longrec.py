"""Long recordings for the scaling benchmark: synthetic demonstrations joined end to end.

Each demonstration continues from where the previous one stopped: time, position, and
orientation. The orientation of the next one is right-multiplied by a constant rotation,
``q'(t) = q(t) ⊗ R``, which leaves its spatial angular velocity (ω = 2 q̇ ⊗ q*) unchanged, so a
twist stays a twist in {F} while the pose stays continuous.
"""

from __future__ import annotations

import numpy as np

from pickseg.preprocess.quaternion import qconj, qmul
from pickseg.synth import SAMPLE_HZ, random_sequence, simulate
from pickseg.types import Recording

Span = tuple[str, float, float]


def concatenate(parts: list[tuple[Recording, list[Span]]]) -> tuple[Recording, list[Span]]:
    """One continuous recording (time from 0) and its truth spans, from ``(recording, spans)`` parts."""
    ts, ps, qs, spans = [], [], [], []
    t_end, p_end, q_end = -1.0 / SAMPLE_HZ, None, None
    for rec, truth in parts:
        t = rec.t - rec.t[0] + t_end + 1.0 / SAMPLE_HZ
        p, q = np.asarray(rec.p, float), np.asarray(rec.q, float)
        if p_end is not None:
            p = p - p[0] + p_end
            q = qmul(q, np.broadcast_to(qmul(qconj(q[0]), q_end), q.shape))
        spans += [(lab, round(a + t[0], 6), round(b + t[0], 6)) for lab, a, b in truth]
        ts.append(t)
        ps.append(p)
        qs.append(q)
        t_end, p_end, q_end = t[-1], p[-1], q[-1]
    return Recording(np.concatenate(ts), np.vstack(ps), np.vstack(qs)), spans


def long_recording(duration_s: float, seed: int = 0, tier: str = "realistic") -> tuple[Recording, list[Span]]:
    """A recording of at least ``duration_s`` seconds made of random paper-rule sequences, cut to length.

    Spans that start after the cut are dropped and the last one is clipped, so they still cover it.
    """
    parts, total, j = [], 0.0, 0
    while total < duration_s:
        ss = np.random.SeedSequence([seed, 99, j])
        labels = random_sequence(np.random.default_rng(ss.spawn(1)[0]))
        demo = simulate(labels, np.random.default_rng(ss), tier)
        parts.append((demo.recording, demo.truth))
        total += demo.recording.duration + 1.0 / SAMPLE_HZ
        j += 1
    rec, spans = concatenate(parts)
    keep = rec.t <= duration_s + 1e-9
    rec = Recording(rec.t[keep], rec.p[keep], rec.q[keep])
    end = float(rec.t[-1])
    spans = [(lab, a, min(b, end)) for lab, a, b in spans if a < end]
    return rec, spans

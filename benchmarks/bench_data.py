"""The data every benchmark reads: synthetic train/test/validation sets made in memory.

Each recording draws from its own ``SeedSequence([seed, group, index])`` (as ``pickseg synth``
does), so a benchmark is the same on every machine and adding recordings never changes others.
Test sets are the 20 Table II sequences plus random paper-rule sequences; validation sets (used
only to pick the peers' free parameters) come from another seed group and never overlap them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pickseg.preprocess import preprocess
from pickseg.segmenters import Example
from pickseg.synth import TABLE_II, random_sequence, simulate
from pickseg.types import LABELS, Motion, Segmentation

_TRAIN, _TEST, _VALID = 10, 11, 12


@dataclass
class Case:
    """A labelled test recording on the processed grid."""

    name: str
    motion: Motion
    truth: Segmentation


def _case(name: str, labels: list[str], ss: np.random.SeedSequence, tier: str, noise: float) -> Case:
    demo = simulate(labels, np.random.default_rng(ss), tier, noise)
    motion = preprocess(demo.recording)
    truth = Segmentation.from_times(demo.truth, len(motion), motion.rate_hz, recording=name)
    return Case(name, motion, truth)


def train_examples(per_label: int = 5, seed: int = 0, tier: str = "realistic", noise: float = 1.0,
                   offset: int = 0) -> list[Example]:
    """``per_label`` single-primitive demonstrations of each primitive (the paper's train/).

    ``offset`` shifts the draw indices, so disjoint subsets of one pool can be taken.
    """
    out = []
    for li, label in enumerate(LABELS):
        for k in range(offset, offset + per_label):
            c = _case(f"{label}_{k:02d}", [label], np.random.SeedSequence([seed, _TRAIN, li, k]), tier, noise)
            out.append(Example(c.motion, c.truth))
    return out


def test_cases(seed: int = 0, tier: str = "realistic", noise: float = 1.0, extra: int = 30) -> list[Case]:
    """The 20 Table II sequences and ``extra`` random sequences (one to three heads, then pull or slide)."""
    out = [_case(f"seq_{i:02d}", list(seq), np.random.SeedSequence([seed, _TEST, i]), tier, noise)
           for i, seq in enumerate(TABLE_II, start=1)]
    for j in range(1, extra + 1):
        ss = np.random.SeedSequence([seed, _TEST, 1000 + j])
        labels = random_sequence(np.random.default_rng(ss.spawn(1)[0]))
        out.append(_case(f"extra_{j:03d}", labels, ss, tier, noise))
    return out


def validation_cases(n: int = 12, seed: int = 0, tier: str = "realistic", noise: float = 1.0) -> list[Case]:
    """Random sequences disjoint from every test set: where peers' free parameters are chosen."""
    out = []
    for j in range(n):
        ss = np.random.SeedSequence([seed, _VALID, j])
        labels = random_sequence(np.random.default_rng(ss.spawn(1)[0]))
        out.append(_case(f"valid_{j:02d}", labels, ss, tier, noise))
    return out

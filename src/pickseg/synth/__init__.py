"""Synthetic fruit-picking demonstrations with ground truth: pickseg's embedded default data.

Primitives follow Table I of the paper in the fruit frame {F} with minimum-jerk velocity
profiles; a tier adds the imperfections of kinesthetic teaching on a UR arm (see README.md).

>>> from pickseg.synth import generate, make_dataset, TABLE_II
>>> rec, truth = generate(["twist", "pull"], seed=0)
"""

from .dataset import FORMATS, make_dataset
from .minjerk import minjerk, minjerk_rate
from .primitives import MAIN_AXES, Primitive, sample_primitive
from .sequence import SAMPLE_HZ, Demo, generate, random_sequence, simulate
from .table2 import TABLE_II, VALIDATION
from .tiers import TIERS, Tier, get_tier

__all__ = [
    "generate", "simulate", "Demo", "random_sequence", "make_dataset", "FORMATS",
    "TABLE_II", "VALIDATION", "TIERS", "Tier", "get_tier",
    "Primitive", "sample_primitive", "MAIN_AXES", "SAMPLE_HZ", "minjerk", "minjerk_rate",
]

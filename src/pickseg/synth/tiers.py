"""Parameter sets of the generator: how much of each nuisance a demonstration carries.

Ranges are ``(low, high)`` and drawn uniformly per recording (or per primitive / gap). The
physics of the primitives (amplitudes, Table I axes) is the same in every tier; a tier only
changes timing and the imperfections around it. See ``README.md`` next to this file.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import PicksegError

Range = tuple[float, float]


@dataclass(frozen=True)
class Tier:
    """One difficulty level. Times in seconds, angles in degrees, fractions in [0, 1]."""

    name: str
    duration_s: Range          # length of one primitive
    rest_s: Range              # stillness before the first and after the last primitive
    pause_s: Range             # stillness between two primitives
    coarticulation_s: float    # longest head start of the next primitive before the previous ends
    p_coarticulate: float      # chance that a transition overlaps instead of pausing
    p_back_and_forth: float    # chance that a twist or swing reverses
    reversals: tuple[int, int]  # reversals of a back-and-forth primitive (inclusive)
    leakage: Range             # cross-axis motion, fraction of the main motion per axis
    misalign_deg: Range        # rotation of the whole recording (imperfectly known {F})
    lag_s: Range               # admittance lag: time constant of the first-order response
    drop_fraction: Range       # samples the logger lost
    sign_flips: bool           # q → −q at random samples
    time_offset_s: Range       # first time stamp
    noise: float               # multiplier on sensor noise and tremor (times --noise)


TIERS: dict[str, Tier] = {
    "clean": Tier(
        name="clean", duration_s=(0.8, 2.5), rest_s=(0.3, 1.0), pause_s=(0.2, 0.8),
        coarticulation_s=0.0, p_coarticulate=0.0, p_back_and_forth=0.0, reversals=(0, 0),
        leakage=(0.0, 0.03), misalign_deg=(0.0, 0.0), lag_s=(0.02, 0.08),
        drop_fraction=(0.0, 0.0), sign_flips=False, time_offset_s=(0.0, 0.0), noise=0.3,
    ),
    "realistic": Tier(
        name="realistic", duration_s=(0.4, 3.0), rest_s=(0.2, 1.0), pause_s=(0.0, 0.8),
        coarticulation_s=0.15, p_coarticulate=0.4, p_back_and_forth=0.5, reversals=(1, 3),
        leakage=(0.05, 0.15), misalign_deg=(5.0, 15.0), lag_s=(0.02, 0.08),
        drop_fraction=(0.01, 0.03), sign_flips=True, time_offset_s=(1.0, 600.0), noise=1.0,
    ),
    "hard": Tier(
        name="hard", duration_s=(0.4, 2.0), rest_s=(0.2, 1.0), pause_s=(0.0, 1.6),
        coarticulation_s=0.3, p_coarticulate=0.6, p_back_and_forth=0.8, reversals=(1, 3),
        leakage=(0.10, 0.25), misalign_deg=(10.0, 20.0), lag_s=(0.04, 0.10),
        drop_fraction=(0.02, 0.05), sign_flips=True, time_offset_s=(1.0, 600.0), noise=2.0,
    ),
}


def get_tier(tier: str | Tier) -> Tier:
    """Look a tier up by name (a :class:`Tier` passes through, for custom settings)."""
    if isinstance(tier, Tier):
        return tier
    try:
        return TIERS[tier]
    except KeyError:
        raise PicksegError(None, f"unknown tier {tier!r} (expected one of {', '.join(TIERS)})") from None

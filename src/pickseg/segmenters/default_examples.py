"""The examples used when the user brings none: five synthetic demonstrations per primitive.

They come from pickseg's own generator (realistic tier, fixed seed), so ``pickseg segment`` works
out of the box and gives the same answer on every machine.
"""

from __future__ import annotations

from functools import lru_cache

from ..types import LABELS, Example, Segmentation

DEFAULT_SEED = 20250801
PER_PRIMITIVE = 5


@lru_cache(maxsize=4)
def _build(seed: int, per_primitive: int) -> tuple[Example, ...]:
    import numpy as np

    from ..preprocess import preprocess
    from ..synth import generate

    rng = np.random.default_rng(seed)
    out = []
    for label in LABELS:
        for _ in range(per_primitive):
            rec, spans = generate([label], rng, tier="realistic")
            motion = preprocess(rec)
            truth = Segmentation.from_times(spans, len(motion), motion.rate_hz, method="truth")
            out.append(Example(motion, truth))
    return tuple(out)


def default_examples(seed: int = DEFAULT_SEED, per_primitive: int = PER_PRIMITIVE) -> list[Example]:
    return list(_build(seed, per_primitive))

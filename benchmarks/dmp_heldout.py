"""DMPs on held-out demonstrations: reproduction error and what ``--scale`` does, over many seeds.

Each demonstration comes from the independent generator (benchmarks/heldout), a twist, a tilt
and a pull, cut at its true boundaries. Reported per seed: the largest RMS position (mm) and
orientation (degrees) error of its three primitives, and with the twist scaled 1.5x the ratio
of the twist's rotation (largest angle from its first pose) and of the pull's travel (first to
last position) to the learned reproduction's.

    .venv/bin/python benchmarks/dmp_heldout.py --seeds 20
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent / "heldout"))

import generator as ho  # noqa: E402

from pickseg.dmp import DMPSequence  # noqa: E402
from pickseg.dmp.trajectory import displacement  # noqa: E402
from pickseg.io.validate import build_recording  # noqa: E402
from pickseg.types import Segmentation  # noqa: E402

LABELS = ["twist", "tilt", "pull"]


def one(seed: int, tier: str) -> dict:
    demo = ho.simulate(LABELS, np.random.default_rng(seed), tier)
    rec = build_recording(None, demo.t, np.hstack([demo.p, demo.q]))
    seg = Segmentation.from_times(demo.truth, int(np.floor(rec.duration * 20 + 1e-9)) + 1, 20.0)
    t0 = time.perf_counter()
    seq = DMPSequence().fit(rec, seg)
    fit_s = time.perf_counter() - t0
    scaled = seq.reproduce({0: 1.5})
    twist, pull = seq.primitives_[0], seq.primitives_[2]
    turn = displacement(scaled, twist.first, twist.last)[0] / displacement(seq.reproduction_, twist.first, twist.last)[0]
    travel = displacement(scaled, pull.first, pull.last)[1] / displacement(seq.reproduction_, pull.first, pull.last)[1]
    return {"seed": seed, "rate": seq.demonstration_.rate_hz, "seconds": rec.duration, "fit_s": fit_s,
            "mm": max(e.rms_position_mm for e in seq.errors_), "deg": max(e.rms_orientation_deg for e in seq.errors_),
            "turn": turn, "travel": travel}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--tier", default="realistic")
    args = ap.parse_args(argv)
    rows = [one(s, args.tier) for s in range(args.seeds)]
    print(f"{'seed':>4} {'Hz':>5} {'s':>5} {'fit s':>6} {'max mm':>7} {'max °':>6} {'turn×':>6} {'travel×':>8}")
    for r in rows:
        print(f"{r['seed']:>4} {r['rate']:>5.0f} {r['seconds']:>5.1f} {r['fit_s']:>6.2f} {r['mm']:>7.2f} "
              f"{r['deg']:>6.2f} {r['turn']:>6.3f} {r['travel']:>8.3f}")
    mm, deg = [r["mm"] for r in rows], [r["deg"] for r in rows]
    turn, travel = [r["turn"] for r in rows], [r["travel"] for r in rows]
    print(f"{len(rows)} demonstrations ({args.tier}): RMS worst primitive median {np.median(mm):.2f} mm / "
          f"{np.median(deg):.2f}°, max {max(mm):.2f} mm / {max(deg):.2f}°; --scale twist=1.5: turn "
          f"{min(turn):.3f}–{max(turn):.3f}×, pull travel {min(travel):.3f}–{max(travel):.3f}×")
    return 0


if __name__ == "__main__":
    sys.exit(main())

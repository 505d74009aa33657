"""Stability on the real UR recordings (issue 5.4): do small perturbations change the answer?

For each of the 13 recordings with orientation in ``shared/data/csrl-hmu-ur`` the default
segmentation of the unperturbed file is compared with the segmentation after one perturbation:

- ``noise``: sensor-level noise, 30 µm and 0.017° (1 σ, white: the synthetic "realistic" level);
- ``drop``: 2 % of the samples removed at random (time stamps stay real);
- ``rate``: processed at 25 samples/s instead of 20 (boundaries compared in seconds).

A file is *stable* when the label sequence (adjacent repeats merged) is unchanged and no
boundary moved by more than 0.25 s. ``tests/test_stability.py`` asserts ≥ 80 % per perturbation.

    .venv/bin/python benchmarks/stability.py        # about 10 s
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pickseg.preprocess import preprocess
from pickseg.preprocess.quaternion import from_axis_angle, qmul
from pickseg.types import Recording, Segmentation

REAL_DIR = next((d for d in (Path(os.environ.get("PICKSEG_SHARED", "/nonexistent")) / "data" / "csrl-hmu-ur",
                              Path(__file__).resolve().parents[1].parent / "shared" / "data" / "csrl-hmu-ur",
                              Path("/work/shared/data/csrl-hmu-ur")) if d.is_dir()),
                Path(__file__).resolve().parents[1].parent / "shared" / "data" / "csrl-hmu-ur")
PERTURBATIONS = ("noise", "drop", "rate")
TOLERANCE_S = 0.25
NOISE_M, NOISE_DEG = 30e-6, 0.017
DROP_FRACTION = 0.02
OTHER_RATE_HZ = 25.0


def real_recordings(root: Path = REAL_DIR) -> list[Recording]:
    """The real recordings that carry orientation (the ``p-only_*`` files cannot be segmented)."""
    from pickseg.io import load_recording

    return [load_recording(p) for p in sorted(root.glob("*.mat")) if not p.name.startswith("p-only_")]


def perturb(rec: Recording, kind: str, rng: np.random.Generator) -> Recording:
    """A copy of ``rec`` with one perturbation applied (``rate`` leaves the poses alone)."""
    if kind == "noise":
        p = rec.p + rng.normal(0.0, NOISE_M, rec.p.shape)
        dq = from_axis_angle(rng.normal(size=(len(rec), 3)), np.deg2rad(rng.normal(0.0, NOISE_DEG, len(rec))))
        return Recording(rec.t.copy(), p, qmul(dq, rec.q), rec.path)
    if kind == "drop":
        n = len(rec)
        drop = rng.choice(np.arange(1, n - 1), size=int(round(DROP_FRACTION * n)), replace=False)
        keep = np.ones(n, dtype=bool)
        keep[drop] = False
        return Recording(rec.t[keep], rec.p[keep], rec.q[keep], rec.path)
    if kind == "rate":
        return rec
    raise ValueError(f"unknown perturbation {kind!r}")


def sequence_and_boundaries(seg: Segmentation) -> tuple[list[str], np.ndarray]:
    """Run-merged labels and the times (s) where the label changes."""
    labels, bounds = [seg.segments[0].label], []
    for s in seg.segments[1:]:
        if s.label != labels[-1]:
            labels.append(s.label)
            bounds.append(s.start / seg.rate_hz)
    return labels, np.asarray(bounds)


def compare(base: Segmentation, other: Segmentation) -> tuple[bool, float]:
    """(same sequence, largest boundary shift in s; inf when the sequences differ)."""
    la, ba = sequence_and_boundaries(base)
    lb, bb = sequence_and_boundaries(other)
    if la != lb:
        return False, float("inf")
    return True, float(np.max(np.abs(ba - bb))) if ba.size else 0.0


@dataclass
class Outcome:
    name: str
    kind: str
    same_sequence: bool
    max_shift_s: float

    @property
    def stable(self) -> bool:
        return self.same_sequence and self.max_shift_s <= TOLERANCE_S


def run(segmenter, recordings: list[Recording], seed: int = 0) -> list[Outcome]:
    """Every (recording, perturbation) outcome; the perturbation noise is seeded per file and kind."""
    out = []
    for i, rec in enumerate(recordings):
        base = segmenter.predict(preprocess(rec))
        for j, kind in enumerate(PERTURBATIONS):
            rng = np.random.default_rng([seed, i, j])
            motion = preprocess(perturb(rec, kind, rng), rate_hz=OTHER_RATE_HZ if kind == "rate" else 20.0)
            same, shift = compare(base, segmenter.predict(motion))
            out.append(Outcome(rec.name, kind, same, shift))
    return out


def stable_fraction(outcomes: list[Outcome], kind: str) -> float:
    sel = [o for o in outcomes if o.kind == kind]
    return sum(o.stable for o in sel) / len(sel)


def main(argv: list[str] | None = None) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from harness import markdown

    from pickseg.segmenters import get_segmenter

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--method", default="examples")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    recs = real_recordings()
    seg = get_segmenter(args.method).fit()
    outcomes = run(seg, recs, args.seed)
    rows = []
    for kind in PERTURBATIONS:
        sel = [o for o in outcomes if o.kind == kind]
        shifts = [o.max_shift_s for o in sel if o.same_sequence]
        rows.append([kind, f"{sum(o.same_sequence for o in sel)}/{len(sel)}", f"{sum(o.stable for o in sel)}/{len(sel)}",
                     f"{100 * stable_fraction(outcomes, kind):.0f}%", f"{np.median(shifts):.2f}" if shifts else "–",
                     ", ".join(o.name for o in sel if not o.stable) or "–"])
    print(f"### Stability of `{args.method}` on {len(recs)} real recordings (stable: same sequence, "
          f"no boundary moved > {TOLERANCE_S} s)\n")
    print(markdown(["perturbation", "same sequence", "stable", "stable %", "median max shift (s)", "unstable files"], rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``pickseg synth OUTDIR``: write a synthetic dataset in the dataset layout of docs/formats.md."""

from __future__ import annotations

import argparse

EPILOG = """\
layout written:
  OUTDIR/train/{pull,slide,swing,tilt,twist}_01..05.EXT   one primitive each (25)
  OUTDIR/test/seq_01..20.EXT                              Table II sequences (56 primitives)
  OUTDIR/test/extra_001.. .EXT                            with --extra N: random sequences
  every recording has NAME.labels.json; OUTDIR/dataset.json records seed, tier and counts.
  Validation sequences (Table II, starred): seq_01, 05, 10, 14, 16.

tiers:
  clean      exact fruit frame, no back-and-forth, little noise, no lost samples
  realistic  frame off by 5-15 deg, back-and-forth twists/swings, cross-axis leakage
             5-15 %, 1-3 % samples lost, quaternion sign flips, clock offset (default)
  hard       more of everything: frame off by up to 20 deg, 0.4 s primitives, long
             pauses, strong co-articulation, 10-25 % leakage

examples:
  pickseg synth data/                       the paper-shaped dataset, seed 0
  pickseg synth data/ --tier hard --seed 7 --extra 50 --format csv
  pickseg evaluate data/                    then score a segmenter on it
"""


def add_parser(sub, name: str, help_text: str) -> argparse.ArgumentParser:
    p = sub.add_parser(
        name, help=help_text, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Write synthetic fruit-picking demonstrations with ground truth: minimum-jerk\n"
            "primitives along the axes of the paper's Table I, composed with pauses and\n"
            "co-articulation, logged at 500 Hz with the nuisances of kinesthetic teaching.\n"
            "The same seed always gives the same files; a run takes about a second."),
    )
    p.add_argument("outdir", metavar="OUTDIR",
                   help="folder to write (new, empty, or an earlier synthetic dataset to replace)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--tier", choices=["clean", "realistic", "hard"], default="realistic",
                   help="how imperfect the demonstrations are (default realistic; see below)")
    p.add_argument("--noise", type=float, default=1.0, metavar="LEVEL",
                   help="multiplier on sensor noise and hand tremor (default 1.0; 0 turns them off)")
    p.add_argument("--extra", type=int, default=0, metavar="N",
                   help="also write N random sequences test/extra_NNN (one to three of "
                        "swing/tilt/twist, then pull or slide; default 0)")
    p.add_argument("--format", dest="fmt", choices=["mat", "csv", "npz"], default="mat",
                   help="recording file format (default mat, MATLAB v5 like the lab's logger)")
    return p


def run(args: argparse.Namespace) -> int:
    import json
    import time

    from ..synth import make_dataset
    from ..synth.dataset import MANIFEST

    t0 = time.perf_counter()
    out = make_dataset(args.outdir, seed=args.seed, tier=args.tier, noise=args.noise,
                       extra=args.extra, fmt=args.fmt)
    counts = json.loads((out / MANIFEST).read_text(encoding="utf-8"))["counts"]
    extra = f" + {counts['extra']} extra" if counts["extra"] else ""
    print(f"wrote {counts['train']} train + {counts['test']}{extra} test recordings "
          f"({counts['train_primitives']} + {counts['test_primitives']} primitives, tier {args.tier}, "
          f"seed {args.seed}, .{args.fmt}) to {out} in {time.perf_counter() - t0:.1f} s")
    return 0

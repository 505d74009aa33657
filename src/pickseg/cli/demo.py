"""``pickseg demo``: the whole pipeline offline on the paper-shaped synthetic dataset."""

from __future__ import annotations

import argparse
from pathlib import Path

EPILOG = """\
what it does (offline: no key, no network, well under two minutes):
  1. writes DIR/dataset: 25 single-primitive train recordings (5 per primitive) and the
     20 test sequences of the paper's Table II, 500 Hz poses with labels sidecars
  2. fits the default method and 'rules' on train/ and segments every test sequence
  3. scores them and writes DIR/eval/report.md, metrics.json, boxplot.png and plots/
  4. prints the Table II-style tally and the totals in the paper's form

A second run reuses DIR/eval/predictions (pass --force to recompute). The dataset is
rewritten each run; with the same --seed it is identical, so the cache stays valid.

examples:
  pickseg demo
  pickseg demo --out /tmp/pickseg-demo --seed 3
  pickseg evaluate pickseg-demo/dataset --method rules,examples   # the same, by hand
"""


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Make the synthetic dataset, segment it with the default method and\n"
                                   "with 'rules', evaluate both and print the Table II-style summary.")
    p.add_argument("-o", "--out", metavar="DIR", default="pickseg-demo",
                   help="folder for the dataset and the evaluation (default ./pickseg-demo)")
    p.add_argument("--seed", type=int, default=0, help="synthetic dataset seed (default 0)")
    p.add_argument("--tier", default="realistic",
                   help="synthetic realism tier (default realistic; see 'pickseg synth --help')")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="parallel processes (default 1)")
    p.add_argument("--force", action="store_true", help="recompute cached predictions")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return p


def run(args: argparse.Namespace) -> int:
    from ..errors import PicksegError
    from ..evaluate import MethodSpec, evaluate_dataset
    from ..segmenters import DEFAULT_METHOD
    from ..synth import make_dataset
    from .evaluate import print_result, report_failures

    if args.jobs < 1:
        raise PicksegError(None, f"--jobs must be at least 1, got {args.jobs}")
    out = Path(args.out)
    dataset = make_dataset(out / "dataset", seed=args.seed, tier=args.tier)
    names = list(dict.fromkeys([DEFAULT_METHOD, "rules"]))
    result = evaluate_dataset(dataset, [MethodSpec(n) for n in names], out / "eval", jobs=args.jobs,
                              force=args.force, progress=not (args.no_progress or args.quiet), plots=not args.no_plots)
    print(f"synthetic dataset (seed {args.seed}, tier {args.tier}): {dataset}")
    print_result(result)
    return report_failures(result)

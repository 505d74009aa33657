"""``pickseg evaluate DATASET``: segment every test recording, score it, write the report."""

from __future__ import annotations

import argparse
import sys

from .common import add_input_args, info, input_options, warn
from .methods import add_method_args, params_from_args, several_from_args

EPILOG = """\
scores (per method):
  segments         Table II: a true segment is recognised when the predicted segment
                   overlapping it most carries its label; totals as N / M (P%)
  exact sequences  recordings whose whole label sequence is right
  boundary error   seconds from each true transition to the nearest predicted one (median, p90)
  frame acc., edit, F1@{10,25,50}
                   the action-segmentation standards, computed as in MS-TCN's eval.py

writes (under -o/--out DIR, default DATASET/eval):
  metrics.json     per method: summary and per-recording details (marks, errors, prediction)
  report.md        Table II-style table with one mark per method, totals, summary, confusion
  boxplot.png      boundary error per method (the paper's Fig. 3)
  plots/NAME.png   normalised velocity channels with true and predicted segments
  predictions/METHOD/NAME.json
                   cached predictions: a re-run reuses them (resumable) unless --force

exit status: 0 all scored; 2 bad input (unreadable dataset, bad option) or some recordings
failed (unreadable or not predicted: the others are still scored and report.md written).

examples:
  pickseg evaluate data/ --method rules,examples
  pickseg evaluate data/ --method llm --approach A,B,C,feedback --llm openai:gpt-4o-mini
  pickseg evaluate data/ --method rules --jobs 2 --out results/ --no-plots
  pickseg evaluate my_runs/ --method examples   # no train/: leave-one-recording-out
"""


def _csv(text: str) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise argparse.ArgumentTypeError("expected a comma-separated list")
    return items


def add_methods_option(p: argparse.ArgumentParser) -> None:
    """--method (several allowed) and every method's options, ``--approach`` taking several."""
    from ..segmenters import DEFAULT_METHOD, METHODS

    p.add_argument("--method", type=_csv, action="append", metavar="M[,M...]",
                   help=f"methods to compare ({', '.join(METHODS)}); comma-separated or repeated. "
                        f"'llm' expands to one method per --approach. Default: {DEFAULT_METHOD}")
    add_method_args(p, "evaluate", several=True)


def specs_from_args(args: argparse.Namespace, default: list[str]):
    """The MethodSpecs the options name (PicksegError on a bad combination)."""
    from ..errors import PicksegError
    from ..evaluate import expand_methods

    names = [m for group in (args.method or [default]) for m in group]
    approaches, llm_params = None, {}
    if "llm" in names:
        approaches = several_from_args("llm", "approach", args)
        llm_params = params_from_args("llm", args)
        llm_params.pop("approach", None)
    try:
        specs = expand_methods(list(dict.fromkeys(names)), approaches, llm_params)
    except ValueError as exc:
        raise PicksegError(None, str(exc)) from None
    for spec in specs:
        if spec.name != "llm":
            spec.params.update(params_from_args(spec.name, args))
        if spec.name == "guided" and not spec.params.get("instruction"):
            raise PicksegError(None, "--method guided needs --instruction TEXT: the sentence that names "
                                     "the primitives of every test recording (e.g. 'twist it, then pull it')")
    return specs


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Segment every recording in DATASET/test (or DATASET itself),\n"
                                   "score each against its NAME.labels.json, and write metrics.json,\n"
                                   "report.md and plots. Learned methods are fitted on DATASET/train;\n"
                                   "with no train/, by leave-one-recording-out cross-validation\n"
                                   "(each recording predicted by a fit on the others).")
    p.add_argument("dataset", metavar="DATASET", help="dataset folder: train/ and test/, or recordings")
    add_methods_option(p)
    p.add_argument("-o", "--out", metavar="DIR", default=None, help="output folder (default DATASET/eval)")
    p.add_argument("--examples", metavar="DIR", default=None,
                   help="labelled recordings the learned methods fit on instead of DATASET/train "
                        "(without either, a labelled DATASET is cross-validated leave-one-out)")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="recordings segmented in parallel processes (default 1; the LLM uses "
                        "its own --llm-concurrency instead)")
    p.add_argument("--force", action="store_true", help="recompute cached predictions")
    p.add_argument("--no-plots", action="store_true", help="skip the figures (faster)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--validation", type=_csv, default=None, metavar="NAMES",
                   help="test recordings (names or 1-based numbers) the feedback approach learns "
                        "from and is not scored on (default: the paper's 1,5,10,14,16)")
    add_input_args(p)
    return p


def print_result(result, out=None) -> None:
    """The Table II-style tally, the totals, and where the files are."""
    from ..evaluate import tally_lines

    out = out or sys.stdout
    for line in tally_lines(result):
        print(line, file=out)
    print("", file=out)
    for key in ("report", "metrics", "boxplot", "plots"):
        if key in result.files:
            print(f"{key:>8}: {result.files[key]}", file=out)


def report_failures(result) -> int:
    """Warn per failure, then one summary line; 2 if any recording failed (docs/formats.md, Exit codes), else 0.

    The report is written and the other recordings scored either way.
    """
    for f in result.failures:
        warn(f"{f.recording}: {f.error}" + ("" if f.method == "*" else f" (method {f.method})"))
    if not result.failures:
        return 0
    failed = {f.recording for f in result.failures}
    total = len({c.name for c in result.cases} | {f.recording for f in result.failures if f.method == "*"})
    where = result.files.get("report", result.out_dir)
    print(f"pickseg: error: {len(failed)} of {total} recordings failed (see {where})", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from ..errors import PicksegError
    from ..evaluate import evaluate_dataset
    from ..segmenters import DEFAULT_METHOD

    if args.jobs < 1:
        raise PicksegError(None, f"--jobs must be at least 1, got {args.jobs}")
    specs = specs_from_args(args, [DEFAULT_METHOD])
    result = evaluate_dataset(
        args.dataset, specs, out_dir=args.out, jobs=args.jobs, force=args.force,
        progress=not (args.no_progress or args.quiet), plots=not args.no_plots, validation=args.validation,
        options=input_options(args), examples=args.examples)
    if result.protocol_line:
        info(result.protocol_line)
    for note in result.notes:
        warn(note)
    print_result(result)
    return report_failures(result)

"""pickseg fit: learn an examples model once, reuse it with --model."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_input_args, info, training_examples
from .methods import add_method_args, params_from_args

EPILOG = """\
examples:
  pickseg fit my_dataset/ -o model.json          # its train/ recordings with their sidecars
  pickseg fit my_dataset/ -o model.json --use-feedback
  pickseg segment new.mat --model model.json

The model is JSON (class statistics and parameters): loading it cannot run code.
"""


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, description=(
        "Fit the examples method on labelled recordings (NAME.mat with NAME.labels.json) and save the "
        "model. Five demonstrations per primitive are enough; labelled complex sequences and stored "
        "corrections help further."), epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("examples", metavar="EXAMPLES", help="folder or dataset of labelled recordings")
    p.add_argument("-o", "--out", "--output", dest="output", required=True, metavar="MODEL.json",
                   help="where to write the model")
    p.add_argument("--include-test", action="store_true",
                   help="a dataset's test/ too (by default only train/ is learned from, so that "
                        "'pickseg evaluate' on the same dataset scores recordings the model never saw)")
    p.add_argument("--use-feedback", nargs="?", const="", default=None, metavar="STORE",
                   help="also learn from the corrections in a feedback store (default store when no path)")
    add_method_args(p, "fit", methods=["examples"])
    add_input_args(p)
    return p


def run(args: argparse.Namespace) -> int:
    from ..errors import PicksegError
    from ..segmenters.examples import ExamplesSegmenter

    source, used = _sources(Path(args.examples), args.include_test)
    examples = training_examples(args, source)
    if not examples:  # fitting on nothing would silently fall back to the built-in demonstrations
        raise PicksegError(args.examples, "no labelled recordings (NAME.labels.json beside NAME.mat) to learn from")
    seg = ExamplesSegmenter(**params_from_args("examples", args)).fit(examples)
    seg.save(args.output)
    info(f"fitted on {seg.n_examples_} recording(s) of {used}, {seg.n_frames_} frames; wrote {args.output}")
    return 0


def _sources(root: Path, include_test: bool):
    """What ``fit`` learns from: a dataset's train/ (and test/ when asked), else the folder or file."""
    from ..io import find_recordings

    train, test = root / "train", root / "test"
    if root.is_dir() and train.is_dir():
        if include_test and test.is_dir():
            return find_recordings(train) + find_recordings(test), f"{train} and {test}"
        note = f" ({test} left out for evaluation; --include-test adds it)" if test.is_dir() else ""
        return train, f"{train}{note}"
    return root, str(root)

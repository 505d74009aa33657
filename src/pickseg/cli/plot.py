"""``pickseg plot RECORDING``: the normalised velocity channels, with segments when given."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_input_args

EPILOG = """\
segments shown:
  truth       --labels FILE, else the recording's NAME.labels.json when it exists
              (--no-labels hides it); a band strip above the channels
  prediction  --segments PRED.json (the output of 'pickseg segment --format json') and/or
              --method M (segments the recording first); one band strip each below
Channels are divided by their supremum (largest absolute value; linear and angular
separately), the paper's helper, so every recording shows on one scale.

examples:
  pickseg plot seq_01.mat -o seq_01.png
  pickseg plot seq_01.mat --method rules -o seq_01-rules.png
  pickseg plot seq_01.mat --segments out/seq_01.json --method examples --examples data/train
"""


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Plot the six normalised velocity channels of a recording (linear and\n"
                                   "angular panels) with true and predicted segments as labelled bands.")
    p.add_argument("recording", metavar="RECORDING",
                   help="pose recording (.mat/.csv/.npz, ROS bag or bag folder, UR RTDE log) or velocity table")
    p.add_argument("-o", "--out", "--output", dest="output", metavar="OUT.png", default=None,
                   help="image to write (.png, .svg or .pdf; default NAME.png in the current folder)")
    p.add_argument("--labels", metavar="FILE", default=None,
                   help="ground-truth labels file (default: the recording's NAME.labels.json)")
    p.add_argument("--no-labels", action="store_true", help="do not show the ground truth")
    p.add_argument("--segments", metavar="PRED.json", action="append", default=[],
                   help="a segmentation (docs/formats.md, Output JSON) to show; may be repeated")
    from ..segmenters import METHODS

    p.add_argument("--method", metavar="M", default=None,
                   help=f"also segment the recording with method M ({', '.join(METHODS)})")
    p.add_argument("--examples", metavar="DIR", default=None,
                   help="labelled recordings to fit --method on (e.g. a dataset's train/)")
    p.add_argument("--title", default=None, help="figure title (default: the file name)")
    add_input_args(p)
    return p


def read_segmentation(path: Path, n_samples: int, rate_hz: float):
    """A segmentation JSON (docs/formats.md, Output), checked against the motion it is drawn over."""
    from ..errors import PicksegError
    from ..jsonsafe import load_file
    from ..types import Segmentation

    doc = load_file(path, "segmentation JSON")
    try:
        seg = Segmentation.from_dict(doc)
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise PicksegError(path, f"not a segmentation JSON (docs/formats.md, Output): {exc}") from None
    if seg.n_samples != n_samples or abs(seg.rate_hz - rate_hz) > 1e-9:
        raise PicksegError(path, f"covers {seg.n_samples} samples at {seg.rate_hz:g} Hz but the recording "
                                 f"has {n_samples} at {rate_hz:g} Hz (use the same --rate)")
    return seg


def run(args: argparse.Namespace) -> int:
    from .. import io
    from ..errors import PicksegError
    from ..plots import plot_motion
    from ..segmenters import get_segmenter
    from .common import input_options, load_motion

    rec = Path(args.recording)
    out = Path(args.output) if args.output else Path(rec.stem + ".png")
    if out.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise PicksegError(out, "output must end in .png, .svg or .pdf")
    segmenter = None
    if args.method:
        try:
            segmenter = get_segmenter(args.method)
        except (ValueError, TypeError) as exc:
            raise PicksegError(None, str(exc)) from None
    opts = input_options(args)
    motion = load_motion(rec, opts)
    n, rate = len(motion), motion.rate_hz
    truth = None
    if not args.no_labels:
        source = Path(args.labels) if args.labels else io.labels_path(rec)
        if args.labels and not source.exists():
            raise PicksegError(source, "no such labels file")
        truth = io.read_labels(source, n, rate)
    preds = {}
    for p in args.segments:
        seg = read_segmentation(Path(p), n, rate)
        preds[seg.method or Path(p).stem] = seg
    if segmenter is not None:
        examples = io.load_examples(args.examples, opts) if args.examples else []
        from ..segmenters.builtin_cache import fit_segmenter

        preds[args.method] = fit_segmenter(segmenter, examples).predict(motion)
    plot_motion(motion, truth, preds, out, title=args.title if args.title is not None else rec.name)
    shown = ["truth"] * (truth is not None) + list(preds)
    print(f"wrote {out}" + (f" ({', '.join(shown)})" if shown else ""))
    return 0

"""``pickseg preprocess``: a recording → the velocity table the paper feeds its GPT."""

from __future__ import annotations

import argparse
import sys

from .common import add_input_args

DESCRIPTION = """\
Turn a pose recording into the paper's velocity table (docs/formats.md, Inputs):

  1. Nadaraya-Watson kernel regression of the poses onto a uniform grid (default 20 Hz):
       y(t) = sum_i K(t - t_i) y_i / sum_i K(t - t_i),  K(u) = exp(-u^2 / (2 sigma^2)),
     sigma = 0.1 s by default; the real time stamps are used, so dropped samples are fine.
     Quaternions are made sign-continuous first, then smoothed and renormalised.
  2. Linear velocity p_1..p_3 by centred differences of the smoothed positions.
  3. Angular velocity w_1..w_3 = 2 vec(Q_dot (x) Q*), Q_dot by centred differences: the
     angular velocity expressed in the frame the poses are in ({F}, or see --frame).

The output has the header t,p_1,p_2,p_3,w_1,w_2,w_3 (t in seconds from the first sample; m/s
and rad/s), one row per processed sample, numbers with 9 significant digits. Harmless defects
of the recording (quaternion sign flips, duplicate time stamps, a few NaNs) are repaired and
reported on stderr as one warning line; anything else is refused with exit status 2.
"""

EPILOG = """\
examples:
  pickseg preprocess seq_01.mat -o seq_01.velocity.csv
  pickseg preprocess seq_01.mat --rate 50 --sigma 0.05 | head
  pickseg preprocess base_frame_log.mat --frame initial -o v.csv   # first pose is {F}
"""


def add_parser(sub, name: str, help_text: str) -> argparse.ArgumentParser:
    p = sub.add_parser(name, help=help_text, description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recording", metavar="RECORDING",
                   help="pose recording (.mat v5 with t and x, .csv, .npz) or a velocity table")
    p.add_argument("-o", "--out", "--output", dest="output", metavar="OUT.csv", default=None,
                   help="where to write the table (atomically); '-' or omitted: standard output")
    add_input_args(p)
    return p


def run(args: argparse.Namespace) -> int:
    from ..io import velocity_csv_text, write_velocity_csv
    from .common import input_options, load_motion

    if args.output not in (None, "-"):
        from pathlib import Path

        from ..errors import PicksegError

        out_path = Path(args.output)
        if out_path.suffix.lower() != ".csv":
            raise PicksegError(out_path, "the velocity table is CSV: give -o a .csv path")
        if out_path.exists() and out_path.resolve() == Path(args.recording).resolve():
            raise PicksegError(out_path, "is the input recording; refusing to overwrite it")
    motion = load_motion(args.recording, input_options(args))
    if args.output in (None, "-"):
        sys.stdout.write(velocity_csv_text(motion))
        sys.stdout.flush()
    else:
        out = write_velocity_csv(args.output, motion)
        from .common import info

        info(f"wrote {out}: {len(motion)} samples at {motion.rate_hz:g} Hz")
    return 0

"""Options and helpers shared by several commands."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_input_args(p: argparse.ArgumentParser) -> None:
    """Options that say how a recording becomes a velocity series."""
    g = p.add_argument_group("input and preprocessing")
    g.add_argument("--input", choices=["auto", "pose", "velocity"], default="auto",
                   help="pose recording (.mat/.csv/.npz) or the paper's velocity table (CSV with "
                        "p_1..w_3); auto tells them apart by the CSV header (default)")
    g.add_argument("--rate", type=float, default=20.0, metavar="HZ",
                   help="processed sample rate (default 20, the paper's)")
    g.add_argument("--sigma", type=float, default=0.1, metavar="S",
                   help="Gaussian kernel width in seconds (default 0.1, the authors' notebook)")
    g.add_argument("--frame", default=None, metavar="SPEC",
                   help="re-express poses logged in the robot base frame in {F}: 'initial' (first "
                        "pose is {F}), 'px,py,pz,qw,qx,qy,qz', or a JSON file with origin and quat")
    g.add_argument("--topic", default=None, metavar="NAME",
                   help="ROS bag: the pose topic to read (PoseStamped, TransformStamped or tf); "
                        "may be left out when the bag has exactly one pose topic")
    g.add_argument("--frames", default=None, metavar="PARENT,CHILD",
                   help="ROS bag: the transform to read from a tf topic (e.g. base_link,tool0)")


QUIET = False  # set from --quiet: warnings and summaries are not printed, errors always are


def add_output_args(p: argparse.ArgumentParser) -> None:
    """--quiet and --no-progress, which every command takes (added by the command-line builder)."""
    g = p.add_argument_group("messages")
    if "--quiet" not in p._option_string_actions:
        g.add_argument("-q", "--quiet", action="store_true",
                       help="no warnings, summaries or progress bars on stderr (errors are still printed)")
    if "--no-progress" not in p._option_string_actions:
        g.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def show_progress(args: argparse.Namespace, n_items: int) -> bool:
    """A progress bar for a batch of ``n_items``: only on a terminal, and not when told otherwise."""
    return (n_items > 1 and sys.stderr.isatty() and not getattr(args, "no_progress", False)
            and not getattr(args, "quiet", False))


def warn(message: str) -> None:
    if not QUIET:
        print(f"pickseg: warning: {message}", file=sys.stderr)


def info(message: str) -> None:
    """A summary line on stderr (``pickseg: …``), silenced by --quiet."""
    if not QUIET:
        print(f"pickseg: {message}", file=sys.stderr)


class BatchNotes:
    """Per-recording notes, with the repairs and the frame advice of a batch gathered into one line
    each (a folder of logger files would otherwise print one "repaired …" line per file)."""

    def __init__(self, batch: bool) -> None:
        self.batch = batch
        self.repaired: dict[str, list[str]] = {}  # what was repaired → recordings
        self.advice: list[Path] = []

    def keep(self, path: Path, notes: list[str]) -> list[str]:
        """The notes to print now for ``path``; in a batch, repairs and frame advice wait for :meth:`summary`."""
        if not self.batch:
            return notes
        out = []
        for note in notes:
            if note.startswith("repaired "):
                for item in note[len("repaired "):].split("; "):
                    self.repaired.setdefault(_kind_of_repair(item), []).append(Path(path).name)
            elif "look logged in the robot's base frame" in note:
                self.advice.append(Path(path))
            else:
                out.append(note)
        return out

    def summary(self) -> list[str]:
        lines = []
        if self.repaired:
            files = {f for names in self.repaired.values() for f in names}
            kinds = ", ".join(f"{k} ({len(v)})" for k, v in sorted(self.repaired.items(), key=lambda kv: -len(kv[1])))
            lines.append(f"repaired {len(files)} recording(s): {kinds}; harmless logger defects "
                         "(segment one file alone to see its own)")
        if self.advice:
            lines.append(f"{len(self.advice)} recording(s) look logged in the robot's base frame, not the fruit "
                         f"frame {{F}} (e.g. {self.advice[0]}): pass --frame with {{F}}'s pose, or --frame initial "
                         "if the tool starts aligned with the fruit (README: Frames)")
        return lines


def _kind_of_repair(item: str) -> str:
    """'undid 11 quaternion sign flips' → 'undid quaternion sign flips': the repair without its counts."""
    import re

    words = re.sub(r"\s*\(.*?\)", "", item)
    words = re.sub(r"\b\d+(\.\d+)?\s+(?=[a-z])", "", words)
    return " ".join(words.split())


def load_motion(path: str | Path, args: argparse.Namespace):
    """Load and preprocess one input per the shared options, printing repairs as one line."""
    from ..io import load_motion as _load

    motion = _load(path, input=getattr(args, "input", "auto"), rate_hz=args.rate,
                   sigma_s=args.sigma, frame=getattr(args, "frame", None),
                   topic=getattr(args, "topic", None), frames=getattr(args, "frames", None))
    if motion.repairs:
        warn(f"{path}: repaired " + "; ".join(motion.repairs))
    for advice in motion.advice:
        warn(f"{path}: {advice}")
    return motion

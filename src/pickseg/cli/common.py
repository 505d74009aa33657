"""Options and helpers shared by several commands."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

# flags of parameters that are not a method's (the methods' come from the registry)
_OTHER_FLAGS = {"input": "--input", "rate_hz": "--rate", "sigma_s": "--sigma", "frame": "--frame",
                "topic": "--topic", "frames": "--frames", "examples": "--examples",
                "scale": "--scale", "goal": "--goal", "method": "--method", "out": "--out", "out_dir": "--out"}
_PARAM = re.compile(r"`([A-Za-z_]\w*)(?:=([^`]*))?`")


def add_input_args(p: argparse.ArgumentParser) -> None:
    """Options that say how a recording becomes a velocity series.

    Each ``dest`` is a field of :class:`~pickseg.io.InputOptions`, so :func:`input_options`
    builds it without naming them again (a new field needs only its flag here).
    """
    from ..preprocess import DEFAULT_RATE_HZ, DEFAULT_SIGMA_S

    g = p.add_argument_group("input and preprocessing")
    g.add_argument("--input", choices=["auto", "pose", "velocity"], default="auto",
                   help="pose recording (.mat/.csv/.npz) or the paper's velocity table (CSV with "
                        "p_1..w_3); auto tells them apart by the CSV header (default)")
    g.add_argument("--rate", dest="rate_hz", type=float, default=DEFAULT_RATE_HZ, metavar="HZ",
                   help=f"processed sample rate (default {DEFAULT_RATE_HZ:g}, the paper's)")
    g.add_argument("--sigma", dest="sigma_s", type=float, default=DEFAULT_SIGMA_S, metavar="S",
                   help=f"Gaussian kernel width in seconds (default {DEFAULT_SIGMA_S:g}, the authors' notebook)")
    g.add_argument("--frame", default=None, metavar="SPEC",
                   help="re-express poses logged in the robot base frame in {F}: 'initial' (first "
                        "pose is {F}), 'px,py,pz,qw,qx,qy,qz', or a JSON file with origin and quat")
    g.add_argument("--topic", default=None, metavar="NAME",
                   help="ROS bag: the pose topic to read (PoseStamped, TransformStamped or tf); "
                        "may be left out when the bag has exactly one pose topic")
    g.add_argument("--frames", default=None, metavar="PARENT,CHILD",
                   help="ROS bag: the transform to read from a tf topic (e.g. base_link,tool0)")


def input_options(args: argparse.Namespace):
    """The :class:`~pickseg.io.InputOptions` the parsed ``add_input_args`` flags describe."""
    from ..io import InputOptions

    return InputOptions.from_mapping(args)


def cli_text(message: str) -> str:
    """A library message with each parameter it names (```rate_hz=5```) shown as its flag (``--rate 5``)."""
    from .methods import flags

    known = {**flags(), **_OTHER_FLAGS}

    def flag(m: re.Match) -> str:
        name = known.get(m.group(1))
        if name is None:
            return m.group(0)
        return name if m.group(2) is None else f"{name} {m.group(2)}"
    return _PARAM.sub(flag, message)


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
        print(f"pickseg: warning: {cli_text(message)}", file=sys.stderr)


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


def error(message: str) -> None:
    """One ``pickseg: error:`` line on stderr (the command decides the exit status)."""
    print(f"pickseg: error: {cli_text(message)}", file=sys.stderr)


def load_motion(path: str | Path, options):
    """Load and preprocess one input with ``options`` (InputOptions), printing repairs as one line."""
    from ..io import load_motion as _load

    motion = _load(path, options)
    if motion.repairs:
        warn(f"{path}: repaired " + "; ".join(motion.repairs))
    for advice in motion.advice:
        warn(f"{path}: {advice}")
    return motion


def training_examples(args: argparse.Namespace, source=None, learns: bool = True) -> list:
    """The labelled recordings of ``source`` (default ``--examples``) and, for a learned method,
    ``--use-feedback``'s corrections: the store is read here, not in ``fit``."""
    from ..io import load_examples

    source = source if source is not None else getattr(args, "examples", None)
    examples = load_examples(source, input_options(args)) if source else []
    store = getattr(args, "use_feedback", None)
    if learns and store is not None:
        from ..feedback.store import FeedbackStore, default_store_path

        examples += FeedbackStore(store or default_store_path()).examples()
    return examples

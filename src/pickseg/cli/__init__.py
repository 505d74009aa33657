"""Command line: a thin layer over the library (one module per command).

Every command module has ``add_parser(subparsers)`` and ``run(args) -> int`` and imports its
heavy dependencies inside ``run`` so that ``pickseg --help`` stays instant.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import PicksegError
from .common import add_output_args

# (module, help) in the order --help lists them
COMMANDS = [
    ("demo", "offline end-to-end run on the paper-shaped synthetic dataset"),
    ("example", "write a small example recording to try the commands on"),
    ("synth", "write a synthetic dataset (train/ and test/ with labels)"),
    ("segment", "segment recordings into primitives"),
    ("evaluate", "segment a dataset's test recordings and score them"),
    ("preprocess", "write the velocity table the paper feeds its GPT"),
    ("plot", "plot the normalised velocity channels, with segments"),
    ("dmp", "learn one movement primitive (DMP) per segment and reproduce the motion"),
    ("fit", "learn an examples model from labelled recordings"),
    ("feedback", "store, list and remove corrections"),
    ("llm", "inspect the log of language-model calls"),
    ("serve", "start the review-and-correct web page"),
]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, as for bad input
        print(f"pickseg: error: {message} (see '{self.prog} --help')", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="pickseg",
        description=(
            "Classify and segment fruit-picking demonstrations (end-effector poses from a UR arm) "
            "into the primitive actions pull, slide, swing, tilt and twist."
        ),
        epilog="Run 'pickseg COMMAND --help' for each command. Start with 'pickseg example' and "
               "'pickseg segment demo.mat', or with 'pickseg demo' (the paper's whole experiment, offline).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"pickseg {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, help_text in COMMANDS:
        mod = importlib.import_module(f".{name}", __name__)
        p = mod.add_parser(sub, name, help_text)
        p.set_defaults(_run=mod.run)
        for leaf in _leaves(p):
            add_output_args(leaf)
    return parser


def _leaves(p: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """``p``, or the parsers of its actions (``feedback add``, ``llm log``…) when it has some."""
    subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
    return [q for a in subs for q in a.choices.values()] or [p]


def main(argv: list[str] | None = None) -> int:
    from . import common

    parser = build_parser()
    args = parser.parse_args(argv)
    common.QUIET = bool(getattr(args, "quiet", False))
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        status = int(args._run(args) or 0)
        sys.stdout.flush()  # inside the handlers: a full disk or /dev/full is reported, not ignored
        return status
    except PicksegError as exc:
        from .common import error

        error(str(exc))
        return 2
    except KeyboardInterrupt:
        print("pickseg: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _silence_stdout()
        return 0
    except OSError as exc:  # the system refused a write or a read: one line, never a traceback
        if exc.filename is None:
            _silence_stdout()
        where = exc.filename if exc.filename is not None else "<stdout>"
        print(f"pickseg: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 2


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail a second time."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""pickseg feedback: store, list and remove corrections for the feedback approach."""

from __future__ import annotations

import argparse
import json

from .common import add_input_args

EPILOG = """examples:
  pickseg feedback add seq_01.mat --correct "twist (Index 0–62), pull (Index 63–170)"
  pickseg feedback add seq_05.mat --labels seq_05.labels.json
  pickseg feedback list
  pickseg feedback remove 3
  pickseg segment seq_02.mat --method llm --approach feedback

A correction keeps the recording's velocity series, the correct segmentation and the model's
earlier answer (taken from the call log, or --answer); --approach feedback puts these past
mistakes and corrections into later prompts.
"""


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, description=help_text, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    acts = p.add_subparsers(dest="action", metavar="ACTION", parser_class=type(p))

    def store_arg(q):
        q.add_argument("--store", default=None, metavar="PATH",
                       help="the feedback store (default $PICKSEG_HOME/feedback.sqlite3)")

    add = acts.add_parser("add", help="store a correction of a recording's segmentation",
                          description="Store the correct segmentation of RECORDING with the model's "
                                      "earlier answer.",
                          epilog='example: pickseg feedback add seq_01.mat --correct '
                                 '"twist (Index 0–62), pull (Index 63–170)"')
    add.add_argument("recording", metavar="RECORDING", help="the recording (.mat/.csv/.npz or velocity CSV)")
    src = add.add_mutually_exclusive_group(required=True)
    src.add_argument("--correct", metavar="TEXT",
                     help="the correct segmentation in the paper's form (sample indices at --rate)")
    src.add_argument("--labels", metavar="FILE", help="a labels file (NAME.labels.json, times in seconds)")
    add.add_argument("--answer", default=None, metavar="TEXT",
                     help="the model's wrong answer (default: its latest answer for this recording "
                          "in the call log, if any)")
    add.add_argument("--approach", default=None, help="the approach that gave the answer (recorded only)")
    add.add_argument("--llm-log", default=None, metavar="PATH",
                     help="call log to look the answer up in (default $PICKSEG_HOME/llm-log.sqlite3)")
    store_arg(add)
    add_input_args(add)

    ls = acts.add_parser("list", help="list stored corrections",
                         description="List stored corrections, oldest first.",
                         epilog="example: pickseg feedback list --json")
    ls.add_argument("--json", action="store_true", help="one JSON object per line")
    store_arg(ls)

    rm = acts.add_parser("remove", help="remove a correction by id",
                         description="Remove the correction with the given id (see 'list').",
                         epilog="example: pickseg feedback remove 3")
    rm.add_argument("id", type=int, metavar="ID")
    store_arg(rm)
    return p


def run(args) -> int:
    from ..errors import PicksegError

    actions = {"add": _add, "list": _list, "remove": _remove}
    if args.action not in actions:
        raise PicksegError(None, "say what to do: pickseg feedback add|list|remove (see --help)")
    return actions[args.action](args)


def _known_labels(recording) -> tuple[str, ...]:
    """Labels a typed correction may use: Table I's five, those of the recording's own sidecar
    (a user's own primitives), and none."""
    from ..errors import PicksegError
    from ..io import read_label_spans
    from ..types import LABELS, NONE

    try:
        own = {label for label, _, _ in read_label_spans(recording) or ()}
    except PicksegError:
        own = set()  # a broken sidecar does not stop a correction typed by hand
    return (*LABELS, *sorted(own - set(LABELS) - {NONE}), NONE)


def _add(args) -> int:
    from ..errors import PicksegError
    from ..feedback import Correction, FeedbackStore
    from ..segmenters.llm.log import CallLog
    from ..segmenters.llm.parse import ReplyError, parse_reply
    from ..segmenters.llm.repair import repair
    from ..types import Segmentation
    from .common import input_options, load_motion, warn

    motion = load_motion(args.recording, input_options(args))
    n = len(motion)
    if args.correct is not None:
        labels = _known_labels(args.recording)
        try:
            segments, repairs = repair(parse_reply(args.correct, labels), n, labels, allow_drop=False)
        except ReplyError as exc:
            raise PicksegError(args.recording, f"--correct: {exc}") from None
        for r in repairs:
            warn(f"--correct: {r}")
        truth = Segmentation(segments, n, motion.rate_hz, "correction", motion.name)
    else:
        from ..io import read_labels

        truth = read_labels(args.labels, n, motion.rate_hz, as_given=True)  # the file named, whatever its name
        if truth is None:
            raise PicksegError(args.labels, "no labels in this file")
    answer, approach = args.answer, args.approach
    if answer is None:
        call = CallLog(args.llm_log).last_answer(motion.name)
        if call is not None:
            answer, approach = call.response, approach or call.approach
    c = Correction.from_motion(motion, truth, model_answer=answer, approach=approach)
    cid = FeedbackStore(args.store).add(c)
    print(f"stored correction {cid} for {motion.name}: {truth.to_text()}"
          + ("" if answer else " (no earlier model answer known)"))
    return 0


def _list(args) -> int:
    from ..feedback import FeedbackStore

    items = FeedbackStore(args.store).list()
    if args.json:
        for c in items:
            print(json.dumps({"id": c.id, "created": c.created, "recording": c.recording,
                              "n_samples": len(c.velocity), "rate_hz": c.rate_hz,
                              "correct": c.correct.to_text(), "model_answer": c.model_answer,
                              "approach": c.approach}, ensure_ascii=False))
        return 0
    if not items:
        print("no corrections stored")
        return 0
    for c in items:
        print(f"{c.id:>4}  {c.created}  {c.recording}  ({len(c.velocity)} samples at {c.rate_hz:g} Hz)")
        print(f"      correct: {c.correct.to_text()}")
        print(f"      model:   {(c.model_answer or '(unknown)').strip()[:200]}")
    return 0


def _remove(args) -> int:
    from ..feedback import FeedbackStore

    FeedbackStore(args.store).remove(args.id)
    print(f"removed correction {args.id}")
    return 0

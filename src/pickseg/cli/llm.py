"""pickseg llm: inspect the SQLite log of language-model calls, or copy the prompt templates."""

from __future__ import annotations

import argparse
import json

EPILOG = """examples:
  pickseg llm log                      the 20 most recent calls
  pickseg llm log --limit 5 --json     as JSON lines, with parameters
  pickseg llm templates my-prompts/    copy the prompt templates to edit, then
  pickseg segment rec.mat --method llm --prompt-dir my-prompts/

Every request and reply of --method llm is logged (prompt, model, parameters, reply, tokens,
latency, repairs); an identical request is answered from the log unless --no-cache.
"""


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, description=help_text, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    acts = p.add_subparsers(dest="action", metavar="ACTION", parser_class=type(p))
    log = acts.add_parser("log", help="show recent calls (newest first)",
                          description="Show recent language-model calls, newest first: time, "
                                      "backend/model, approach, recording, tokens, latency, whether "
                                      "it came from the cache, and what was repaired.",
                          epilog="example: pickseg llm log --limit 5")
    log.add_argument("--limit", type=int, default=20, metavar="N", help="how many calls (default 20)")
    log.add_argument("--json", action="store_true", help="one JSON object per line, with parameters")
    log.add_argument("--messages", action="store_true", help="with --json: include the prompts")
    log.add_argument("--llm-log", default=None, metavar="PATH",
                     help="the log file (default $PICKSEG_HOME/llm-log.sqlite3)")
    tpl = acts.add_parser("templates", help="copy the packaged prompt templates to a folder",
                          description="Write the prompt templates (*.md with {placeholders}) to DIR "
                                      "so you can edit them and pass --prompt-dir DIR.",
                          epilog="example: pickseg llm templates my-prompts/")
    tpl.add_argument("dir", metavar="DIR", help="folder to write (created if needed)")
    tpl.add_argument("--force", action="store_true", help="overwrite files that exist")
    return p


def run(args) -> int:
    from ..errors import PicksegError

    if args.action == "log":
        return _log(args)
    if args.action == "templates":
        return _templates(args)
    raise PicksegError(None, "say what to do: pickseg llm log | pickseg llm templates DIR")


def _log(args) -> int:
    from ..errors import PicksegError
    from ..segmenters.llm.log import CallLog

    if args.limit < 1:
        raise PicksegError(None, f"--limit must be at least 1, got {args.limit}")
    calls = CallLog(args.llm_log).recent(args.limit)
    if args.json:
        for c in calls:
            print(json.dumps(c.to_dict(with_messages=args.messages), ensure_ascii=False))
        return 0
    if not calls:
        print("no calls logged yet")
        return 0
    print(f"{'id':>5}  {'time (UTC)':19}  {'backend/model':34} {'appr':8} {'recording':18} "
          f"{'tokens':>11} {'latency':>8}  cache  repairs/error")
    for c in calls:
        tokens = f"{c.prompt_tokens or 0}+{c.completion_tokens or 0}"
        lat = f"{c.latency_s:.2f}s" if c.latency_s is not None else "-"
        extra = c.error or ("; ".join(c.repairs) if c.repairs else "")
        print(f"{c.id:>5}  {c.ts[:19].replace('T', ' '):19}  {(c.backend + '/' + c.model)[:34]:34} "
              f"{(c.approach or '-'):8} {(c.recording or '-')[:18]:18} {tokens:>11} {lat:>8}  "
              f"{'yes' if c.cached else 'no ':5}  {extra[:80]}")
    return 0


def _templates(args) -> int:
    from pathlib import Path

    from ..errors import PicksegError
    from ..segmenters.llm.templates import NAMES, Templates

    out = Path(args.dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PicksegError(out, f"cannot create the folder: {exc}") from None
    packaged = Templates()
    for name in NAMES:
        dest = out / f"{name}.md"
        if dest.exists() and not args.force:
            raise PicksegError(dest, "exists (use --force to overwrite)")
        dest.write_text(packaged.text(name) + "\n", encoding="utf-8")
    print(f"wrote {len(NAMES)} templates to {out}")
    return 0

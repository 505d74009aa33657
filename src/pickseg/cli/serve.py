"""'pickseg serve': the review-and-correct web page over one directory of recordings."""

from __future__ import annotations

import argparse
import ipaddress
import socket
from pathlib import Path

from ..errors import PicksegError

EPILOG = """\
The page lists the recordings under DIR (unsegmented, segmented by a method, corrected, with
ground truth). For one recording it plots the six normalised velocity channels with the segments
as coloured bands. Drag a boundary, relabel, split or merge segments, or type the paper's text
form, then save: the labels sidecar NAME.labels.json is written next to the recording and the
correction goes to the feedback store (DIR/.pickseg/feedback.sqlite3 unless --store), so the
examples and llm feedback methods learn from it. Re-run any method, compare two side by side,
and run the dataset's Table II-style evaluation with its box plot.

The llm method sends the server's OPENAI_API_KEY only to OPENAI_BASE_URL (or api.openai.com)
and to the --llm-base-url addresses given here; a base URL the page names is refused unless
it is one of them.

Only sidecars and the feedback store (and the llm method's call log in DIR/.pickseg) are
written; paths are confined to DIR. It listens on 127.0.0.1 only unless --host says otherwise.

examples:
  pickseg synth data && pickseg serve data
  pickseg serve ../shared/data/csrl-hmu-ur --frame initial --port 9000
"""


def add_parser(sub, name, help_text):
    from .common import add_input_args

    p = sub.add_parser(name, help=help_text, description=help_text.capitalize() + ".", epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", nargs="?", default=".", metavar="DIR",
                   help="directory of recordings (a dataset with train/ and test/, or recordings directly; default .)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8765, help="port (default 8765; 0 picks a free one)")
    p.add_argument("--llm-base-url", action="append", default=[], metavar="URL",
                   help="a chat server (OpenAI-compatible, e.g. http://127.0.0.1:8080/v1) the page may "
                        "send llm requests to, with this server's OPENAI_API_KEY; repeat for several. "
                        "The page can name no other address")
    p.add_argument("--store", type=Path, default=None, metavar="PATH",
                   help="feedback store the page adds corrections to (default DIR/.pickseg/feedback.sqlite3)")
    add_input_args(p)
    return p


def run(args) -> int:
    try:
        import uvicorn

        from ..web.app import create_app
    except ImportError as exc:
        raise PicksegError(None, f"the web page needs FastAPI and uvicorn ({exc.name} missing): "
                                 "pip install 'pickseg[web]'") from None
    if not 0 <= args.port <= 65535:
        raise PicksegError(None, f"--port must be 0..65535, got {args.port}")
    root = Path(args.dir)
    if not root.is_dir():
        raise PicksegError(root, "not a directory")
    from .common import input_options

    app = create_app(root, host=args.host, feedback_path=args.store, options=input_options(args),
                     llm_base_urls=_base_urls(args.llm_base_url))
    if not _is_loopback(args.host):
        from .common import warn

        warn(f"listening on {args.host}: anyone who can reach this address can read and label DIR")
    family = socket.AF_INET6 if ":" in args.host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((args.host, args.port))
    except OSError as exc:
        sock.close()
        raise PicksegError(None, f"cannot listen on {args.host}:{args.port}: {exc.strerror}") from None
    port = sock.getsockname()[1]
    shown = f"[{args.host}]" if ":" in args.host else args.host
    print(f"pickseg: serving {root} at http://{shown}:{port}/", flush=True)
    config = uvicorn.Config(app, host=args.host, port=port, log_level="warning", access_log=False)
    uvicorn.Server(config).run(sockets=[sock])
    return 0


def _base_urls(urls: list[str]) -> list[str]:
    for url in urls:
        if not url.startswith(("http://", "https://")):
            raise PicksegError(None, f"--llm-base-url {url!r} must be an http:// or https:// address")
    return urls


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False

"""Hard limits on one HTTP exchange with a chat server: a total deadline and a reply-size cap.

httpx's timeouts bound each socket operation, not the request: a server that sends its headers
and then one byte a second never trips a read timeout. Here the deadline covers connecting,
waiting and reading the whole reply. It is enforced twice: the transport checks the clock
and the byte count between chunks (so a trickle is cut within a chunk's wait), and
:func:`within` gives up on the calling side when the time is up, whatever the socket does.
"""

from __future__ import annotations

import threading
import time
from typing import Callable, TypeVar

import httpx

MAX_REPLY_BYTES = 2_000_000  # a segmentation answer is a few kB; 2 MB is far past any honest reply

T = TypeVar("T")


class ReplyTooLarge(httpx.TransportError):
    """The server sent more than the cap allows (the reply is cut, not parsed).

    A transport error, so HTTP clients treat it as a failed exchange, not a crash.
    """


class DeadlineExceeded(Exception):
    """The whole exchange took longer than its deadline."""


class _BoundedStream(httpx.SyncByteStream):
    def __init__(self, inner, deadline: float, max_bytes: int, total_s: float) -> None:
        self.inner, self.deadline, self.max_bytes, self.total_s = inner, deadline, max_bytes, total_s

    def __iter__(self):
        seen = 0
        for chunk in self.inner:
            seen += len(chunk)
            if seen > self.max_bytes:
                raise ReplyTooLarge(f"the reply is over {self.max_bytes} bytes")
            if time.monotonic() > self.deadline:
                raise httpx.ReadTimeout(f"the reply took longer than {self.total_s:g} s in all")
            yield chunk

    def close(self) -> None:
        self.inner.close()


class BoundedTransport(httpx.BaseTransport):
    """An httpx transport whose every request ends within ``total_s`` and reads ``max_bytes`` at most."""

    def __init__(self, total_s: float, max_bytes: int = MAX_REPLY_BYTES, inner: httpx.BaseTransport | None = None):
        self.total_s, self.max_bytes = float(total_s), int(max_bytes)
        self.inner = inner or httpx.HTTPTransport()

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        deadline = time.monotonic() + self.total_s
        # no single socket wait may outlast the whole deadline (the SDK's own may be longer)
        request.extensions["timeout"] = {k: self.total_s for k in ("connect", "read", "write", "pool")}
        response = self.inner.handle_request(request)
        response.stream = _BoundedStream(response.stream, deadline, self.max_bytes, self.total_s)
        return response

    def close(self) -> None:
        self.inner.close()


def within(total_s: float, fn: Callable[[], T]) -> T:
    """``fn()`` if it returns within ``total_s`` seconds, else :class:`DeadlineExceeded`.

    ``fn`` runs on a daemon thread: a call given up on finishes (cut by the transport's own
    limits) without holding up the caller or the interpreter's exit.
    """
    box: dict = {}
    done = threading.Event()

    def work() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the caller as is
            box["error"] = exc
        finally:
            done.set()

    threading.Thread(target=work, name="pickseg-llm-request", daemon=True).start()
    if not done.wait(total_s):
        raise DeadlineExceeded(f"no complete reply within {total_s:g} s")
    if "error" in box:
        raise box["error"]
    return box["value"]

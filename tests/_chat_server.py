"""A scripted OpenAI-compatible chat server on 127.0.0.1 (a test double, for tests only).

The server is http.server from the standard library: it answers /v1/chat/completions from a
script of replies and records every request it receives.
"""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


def completion(text: str) -> dict:
    return {"id": "x", "object": "chat.completion", "created": 0, "model": "test-model",
            "choices": [{"index": 0, "finish_reason": "stop",
                         "message": {"role": "assistant", "content": text}}],
            "usage": {"prompt_tokens": 100, "completion_tokens": 20, "total_tokens": 120}}


class FakeServer:
    """Scripted replies: each item is (status, body, headers, delay_s); the last one repeats."""

    def __init__(self):
        self.script: list[tuple] = []
        self.requests: list[dict] = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def do_POST(self):
                body = self.rfile.read(int(self.headers.get("Content-Length", 0)))
                server.requests.append({"path": self.path, "headers": {k.lower(): v for k, v in self.headers.items()},
                                        "json": json.loads(body)})
                status, payload, headers, delay = (server.script.pop(0) if len(server.script) > 1
                                                   else server.script[0])
                if delay:
                    time.sleep(delay)
                data = payload if isinstance(payload, bytes) else json.dumps(payload).encode()
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    for k, v in (headers or {}).items():
                        self.send_header(k, v)
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def reply(self, text, status=200, headers=None, delay=0.0, raw: bytes | None = None):
        self.script.append((status, raw if raw is not None else completion(text), headers, delay))
        return self

    def error(self, status, headers=None, message="busy"):
        self.script.append((status, {"error": {"message": message}}, headers, 0.0))
        return self

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()

"""A SQLite record of every model call, in the manner of Simon Willison's ``llm``.

Each request and its reply (prompt, model, parameters, reply, tokens, latency, repairs, error)
is one row of ``calls``. The row's ``request_hash`` makes the log a cache too: an identical
request is answered from it, so an evaluation re-runs offline and resumes after an interruption.
Cache hits are logged as rows of their own with ``cached = 1``.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
from contextlib import closing
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from ...io.sqlite import open_sqlite, pickseg_home

SCHEMA = """
CREATE TABLE IF NOT EXISTS calls (
    id INTEGER PRIMARY KEY,
    ts TEXT NOT NULL,
    backend TEXT NOT NULL,
    model TEXT NOT NULL,
    approach TEXT,
    encoding TEXT,
    recording TEXT,
    params TEXT NOT NULL,
    messages TEXT NOT NULL,
    request_hash TEXT NOT NULL,
    response TEXT,
    prompt_tokens INTEGER,
    completion_tokens INTEGER,
    latency_s REAL,
    cached INTEGER NOT NULL DEFAULT 0,
    repairs TEXT,
    error TEXT
);
CREATE INDEX IF NOT EXISTS calls_hash ON calls (request_hash);
CREATE INDEX IF NOT EXISTS calls_recording ON calls (recording);
"""


def default_log_path() -> Path:
    return pickseg_home() / "llm-log.sqlite3"


def request_hash(backend: str, model: str, messages: list[dict], params: dict) -> str:
    """Identity of a request: what it asks of which model, nothing about when."""
    blob = json.dumps({"backend": backend, "model": model, "messages": messages, "params": params},
                      sort_keys=True, ensure_ascii=False)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


@dataclass
class CallRecord:
    """One row of the log."""

    id: int
    ts: str
    backend: str
    model: str
    approach: str | None
    encoding: str | None
    recording: str | None
    params: dict
    messages: list[dict]
    request_hash: str
    response: str | None
    prompt_tokens: int | None
    completion_tokens: int | None
    latency_s: float | None
    cached: bool
    repairs: list[str]
    error: str | None

    def to_dict(self, with_messages: bool = False) -> dict:
        d = dict(vars(self))
        if not with_messages:
            d.pop("messages")
        return d


class CallLog:
    """The call log at ``path`` (created on first write). Safe to share between threads."""

    def __init__(self, path: str | Path | None = None) -> None:
        self.path = Path(path) if path else default_log_path()

    def _connect(self) -> sqlite3.Connection:
        return open_sqlite(self.path, SCHEMA, "call log")

    def lookup(self, req_hash: str) -> CallRecord | None:
        """The latest successful, non-cached answer to an identical request."""
        if not self.path.exists():
            return None
        with closing(self._connect()) as conn:
            row = conn.execute(
                "SELECT * FROM calls WHERE request_hash = ? AND cached = 0 AND error IS NULL "
                "AND response IS NOT NULL ORDER BY id DESC LIMIT 1", (req_hash,)).fetchone()
        return _record(row) if row else None

    def add(self, *, backend: str, model: str, params: dict, messages: list[dict], req_hash: str,
            response: str | None, prompt_tokens: int | None = None,
            completion_tokens: int | None = None, latency_s: float | None = None,
            cached: bool = False, error: str | None = None, approach: str | None = None,
            encoding: str | None = None, recording: str | None = None) -> int:
        ts = datetime.now(timezone.utc).isoformat(timespec="milliseconds")
        with closing(self._connect()) as conn, conn:
            cur = conn.execute(
                "INSERT INTO calls (ts, backend, model, approach, encoding, recording, params, "
                "messages, request_hash, response, prompt_tokens, completion_tokens, latency_s, "
                "cached, repairs, error) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                (ts, backend, model, approach, encoding, recording, json.dumps(params, sort_keys=True),
                 json.dumps(messages, ensure_ascii=False), req_hash, response, prompt_tokens,
                 completion_tokens, latency_s, int(cached), None, error))
            return int(cur.lastrowid)

    def set_repairs(self, call_id: int, repairs: list[str], error: str | None = None) -> None:
        """Attach what validation repaired (or why it failed) to a logged call."""
        with closing(self._connect()) as conn, conn:
            conn.execute("UPDATE calls SET repairs = ?, error = COALESCE(?, error) WHERE id = ?",
                         (json.dumps(repairs, ensure_ascii=False), error, call_id))

    def recent(self, limit: int = 20) -> list[CallRecord]:
        if not self.path.exists():
            return []
        with closing(self._connect()) as conn:
            rows = conn.execute("SELECT * FROM calls ORDER BY id DESC LIMIT ?", (int(limit),)).fetchall()
        return [_record(r) for r in rows]

    def last_answer(self, recording: str) -> CallRecord | None:
        """The latest answered call about a recording (matched by file name), for feedback."""
        if not self.path.exists():
            return None
        with closing(self._connect()) as conn:
            row = conn.execute(
                "SELECT * FROM calls WHERE recording = ? AND response IS NOT NULL "
                "ORDER BY id DESC LIMIT 1", (recording,)).fetchone()
        return _record(row) if row else None

    def count(self) -> int:
        if not self.path.exists():
            return 0
        with closing(self._connect()) as conn:
            return int(conn.execute("SELECT COUNT(*) FROM calls").fetchone()[0])


def _record(row) -> CallRecord:
    (id_, ts, backend, model, approach, encoding, recording, params, messages, h, response,
     pt, ct, lat, cached, repairs, error) = row
    return CallRecord(id_, ts, backend, model, approach, encoding, recording, json.loads(params),
                      json.loads(messages), h, response, pt, ct, lat, bool(cached),
                      json.loads(repairs) if repairs else [], error)


"""The SQLite files pickseg keeps between runs (the LLM call log, the feedback store)."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

from ..errors import PicksegError


def pickseg_home() -> Path:
    """``$PICKSEG_HOME`` or ``~/.pickseg``: where the call log and the feedback store live."""
    return Path(os.environ.get("PICKSEG_HOME") or Path.home() / ".pickseg")


def open_sqlite(path: Path, schema: str, what: str) -> sqlite3.Connection:
    """Open (creating folder and tables) the database at ``path``; ``what`` names it in errors."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        conn = sqlite3.connect(path, timeout=30)
        conn.executescript(schema)
    except (sqlite3.Error, OSError) as exc:
        raise PicksegError(path, f"cannot open the {what}: {exc}") from None
    return conn

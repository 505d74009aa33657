"""Corrections to a model's segmentations, kept in SQLite for later prompts and training.

A :class:`Correction` holds what the feedback approach needs to show a model its mistake: the
recording's velocity series, the model's earlier answer, and the correct segmentation. The
store is also training data: :meth:`FeedbackStore.examples` returns labelled examples.
"""

from __future__ import annotations

import io
import json
import sqlite3
from contextlib import closing
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from ..errors import PicksegError
from ..jsonsafe import loads
from ..io.sqlite import open_sqlite, pickseg_home
from ..types import Example, Motion, Segmentation

SCHEMA = """
CREATE TABLE IF NOT EXISTS corrections (
    id INTEGER PRIMARY KEY,
    created TEXT NOT NULL,
    recording TEXT NOT NULL,
    rate_hz REAL NOT NULL,
    velocity BLOB NOT NULL,
    correct TEXT NOT NULL,
    model_answer TEXT,
    approach TEXT
);
"""


def default_store_path() -> Path:
    return pickseg_home() / "feedback.sqlite3"


@dataclass
class Correction:
    """A recording's correct segmentation, with what the model answered before (when known)."""

    recording: str
    velocity: np.ndarray  # (M, 6): p_1 p_2 p_3 w_1 w_2 w_3 at rate_hz
    rate_hz: float
    correct: Segmentation
    model_answer: str | None = None
    approach: str | None = None
    created: str = ""
    id: int | None = None

    def __post_init__(self) -> None:
        self.velocity = np.asarray(self.velocity, dtype=float)
        if self.velocity.ndim != 2 or self.velocity.shape[1] != 6:
            raise PicksegError(self.recording, f"velocity must be M×6, got {self.velocity.shape}")
        if self.correct.n_samples != len(self.velocity):
            raise PicksegError(self.recording, f"the correction covers {self.correct.n_samples} samples "
                               f"but the recording has {len(self.velocity)}")
        if not self.created:
            self.created = datetime.now(timezone.utc).isoformat(timespec="seconds")

    @classmethod
    def from_motion(cls, motion: Motion, correct: Segmentation, model_answer: str | None = None,
                    approach: str | None = None, recording: str | None = None) -> "Correction":
        return cls(recording or motion.name, motion.velocity, motion.rate_hz, correct,
                   model_answer, approach)

    def motion(self) -> Motion:
        """The velocity series rebuilt as a :class:`Motion` (no poses)."""
        t = np.arange(len(self.velocity)) / self.rate_hz
        return Motion(t, self.velocity[:, :3].copy(), self.velocity[:, 3:].copy(), self.rate_hz,
                      path=Path(self.recording))

    def to_example(self) -> Example:
        return Example(self.motion(), self.correct)


class FeedbackStore:
    """The SQLite store at ``path`` (default ``$PICKSEG_HOME/feedback.sqlite3``)."""

    def __init__(self, path: str | Path | None = None) -> None:
        self.path = Path(path) if path else default_store_path()

    def _connect(self) -> sqlite3.Connection:
        return open_sqlite(self.path, SCHEMA, "feedback store")

    def add(self, c: Correction) -> int:
        buf = io.BytesIO()
        np.save(buf, c.velocity, allow_pickle=False)
        with closing(self._connect()) as conn, conn:
            cur = conn.execute(
                "INSERT INTO corrections (created, recording, rate_hz, velocity, correct, "
                "model_answer, approach) VALUES (?,?,?,?,?,?,?)",
                (c.created, c.recording, float(c.rate_hz), buf.getvalue(),
                 json.dumps(c.correct.to_dict()), c.model_answer, c.approach))
            c.id = int(cur.lastrowid)
        return c.id

    def list(self) -> list[Correction]:
        """All corrections, oldest first."""
        if not self.path.exists():
            return []
        with closing(self._connect()) as conn:
            rows = conn.execute("SELECT id, created, recording, rate_hz, velocity, correct, "
                                "model_answer, approach FROM corrections ORDER BY id").fetchall()
        return [_correction(r) for r in rows]

    def remove(self, id: int) -> None:
        with closing(self._connect()) as conn, conn:
            cur = conn.execute("DELETE FROM corrections WHERE id = ?", (int(id),))
        if cur.rowcount == 0:
            raise PicksegError(self.path, f"no correction with id {id}")

    def examples(self) -> list[Example]:
        """Every correction as a labelled example (extra training data for other methods)."""
        return [c.to_example() for c in self.list()]


def _correction(row) -> Correction:
    id_, created, recording, rate_hz, blob, correct, answer, approach = row
    velocity = np.load(io.BytesIO(blob), allow_pickle=False)
    d = loads(correct)
    seg = Segmentation.from_dict(d)
    return Correction(recording, velocity, rate_hz, seg, answer, approach, created, id_)

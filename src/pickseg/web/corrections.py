"""The page's corrections: the typed text form read, edited segments checked, and a save written
to the only two places the page writes, the labels sidecar and the feedback store.

The default store lives in ``DIR/.pickseg`` and is confined like every path the page names (a
symlinked or non-regular store file is refused before anything is written); an operator's
``--store`` is taken as given.
"""

from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

from ..errors import PicksegError
from ..types import Segment, Segmentation
from .paths import PathRefused

MAX_TEXT_CHARS = 4000


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


class Corrections:
    """The feedback store and the sidecars of the workspace ``ws``; ``generation`` counts saves,
    so learned methods refit with each new correction."""

    def __init__(self, ws, feedback_path: Path | None = None) -> None:
        self.ws = ws
        # the operator's --store is taken as given; the default one lives (confined) in DIR
        self._own_store = not feedback_path
        self.feedback_path = Path(feedback_path) if feedback_path else ws.state_dir / "feedback.sqlite3"
        self.generation = 0

    # -- the store -----------------------------------------------------------------------------
    def store_path(self, create: bool = True) -> Path:
        if not self._own_store:
            return self.feedback_path
        return self.ws.state_file(self.feedback_path.name, create)

    def store(self):
        from ..feedback.store import FeedbackStore

        return FeedbackStore(self.store_path(create=False) if self._own_store else self.feedback_path)

    def list(self) -> list:
        """The stored corrections (none while no store exists: reading creates nothing)."""
        return self.store().list() if self.store_path(create=False).is_file() else []

    def examples(self) -> list:
        """The corrections as labelled examples for the learned methods."""
        return self.store().examples() if self.store_path(create=False).is_file() else []

    def corrected_names(self) -> set[str]:
        try:
            if not self.store_path(create=False).is_file():
                return set()
        except PathRefused:  # a store that leads out is refused where it is used, not in the list
            return set()
        return {c.recording for c in self.store().list()}

    # -- text form, edits, save ----------------------------------------------------------------
    def parse_text(self, rel: str, text: str) -> dict:
        """The paper's text form (or the JSON answer form) → a segmentation of this recording.

        Unambiguous slips (a gap, an index past the end) are repaired as for a model's answer
        and listed in ``notes``; an unknown label or unreadable text is refused.
        """
        from ..segmenters.llm.parse import ReplyError, parse_reply
        from ..segmenters.llm.repair import repair

        if len(text) > MAX_TEXT_CHARS:
            raise PicksegError(rel, f"text longer than {MAX_TEXT_CHARS} characters")
        ws = self.ws
        rel = ws.canonical(rel)
        loaded = ws.load(rel)
        motion = loaded.motion
        truth = ws.truth(rel, motion)
        labels = ws.vocabulary(*([truth] if truth else []), *(r.segmentation for r in loaded.runs.values()))
        try:
            segments, repairs = repair(parse_reply(text, labels), len(motion), labels, allow_drop=False)
        except ReplyError as exc:
            raise PicksegError(rel, f"cannot read the text form: {exc}") from None
        seg = Segmentation(segments, len(motion), motion.rate_hz, "typed", rel, repairs)
        return seg.to_dict()

    def build(self, rel: str, segments: list[dict], n_samples: int) -> Segmentation:
        """The page's edited segments as a checked Segmentation (contiguous, covering)."""
        if not isinstance(segments, list) or not segments:
            raise PicksegError(rel, "no segments to save")
        try:
            segs = [Segment(str(s["label"]), int(s["start"]), int(s["end"])) for s in segments]
            return Segmentation(segs, n_samples, self.ws.load(rel).motion.rate_hz, "corrected", rel)
        except (KeyError, TypeError, ValueError) as exc:
            raise PicksegError(rel, f"invalid segments: {exc}") from None

    def save(self, rel: str, segments: list[dict], base: str | None) -> dict:
        """Write the labels sidecar and a feedback record (the model's answer it corrects)."""
        from ..feedback.store import Correction
        from ..io import labels_path, write_labels

        ws = self.ws
        rel = ws.canonical(rel)
        loaded = ws.load(rel)
        seg = self.build(rel, segments, len(loaded.motion))
        path = ws.recording_path(rel)
        sidecar = labels_path(path)
        if sidecar.is_symlink() or not sidecar.parent.resolve().is_relative_to(ws.root.path):
            raise PathRefused(rel, "the labels sidecar is a link or lies outside the served directory")
        self.store_path(create=False)  # a store that leads out is refused before anything is written
        base_run = loaded.runs.get(base) if base else None
        with ws.lock:
            write_labels(sidecar, seg)
            self.store_path()
            record_id = self.store().add(Correction(
                recording=rel,
                velocity=loaded.motion.velocity,
                rate_hz=loaded.motion.rate_hz,
                correct=seg,
                model_answer=base_run.segmentation.to_text() if base_run else None,
                approach=base_run.key if base_run else None,
                created=now(),
                id=None,
            ))
            self.generation += 1
        return {"sidecar": ws.root.relative(sidecar), "feedback_id": record_id,
                "text": seg.to_text(), "segmentation": seg.to_dict()}

"""What the page works on: the recordings of one directory, loaded, with their runs and sidecars.

This module browses and loads; the page's methods (form, checks, fitted segmenters) are in
:mod:`pickseg.web.methods` and its corrections (text form, edits, saves) in
:mod:`pickseg.web.corrections`. Everything the page may write goes only to two places: a
recording's labels sidecar (docs/formats.md, Labels and sidecars) and the feedback store
(``DIR/.pickseg/feedback.sqlite3`` by default). Method runs stay in memory for the life of the
server; the language-model call log, which the llm method always keeps, is pointed inside
``DIR/.pickseg`` too. Every path is confined to DIR, symlinks included.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Sequence

import numpy as np

from ..errors import PicksegError
from ..io.dataset import RECORDING_SUFFIXES
from ..io.options import InputOptions
from ..types import LABELS, NONE, Motion, Segmentation, vocabulary_of
from .corrections import Corrections
from .methods import Methods, Run
from .paths import PathRefused, Root

STATE_DIR = ".pickseg"


@dataclass
class _Loaded:
    motion: Motion
    mtime: float
    runs: dict[str, Run] = field(default_factory=dict)


def _mtime(path: Path) -> float:
    """When the recording last changed (a bag folder: its newest file)."""
    if path.is_dir():
        return max([path.stat().st_mtime] + [f.stat().st_mtime for f in path.iterdir() if f.is_file()])
    return path.stat().st_mtime


class Workspace:
    """The served directory with its loaded motions, runs and feedback store (thread-safe)."""

    def __init__(self, root: Root, *, feedback_path: Path | None = None,
                 options: InputOptions | None = None, llm_base_urls: Sequence[str] = ()) -> None:
        self.root = root
        self.state_dir = root.path / STATE_DIR
        self.options = options or InputOptions()
        self._loaded: dict[Path, _Loaded] = {}
        self.lock = threading.RLock()
        self.evaluation_lock = threading.Lock()  # one evaluation at a time: they are CPU-bound
        self.corrections = Corrections(self, feedback_path)
        self.methods = Methods(self, self.corrections, llm_base_urls)

    # -- listing -------------------------------------------------------------------------------
    def recordings(self) -> list[dict]:
        """Every recording in the root and its non-hidden subfolders (train/, test/) with status."""
        corrected = self.corrections.corrected_names()
        rows = []
        for path in self._recording_files():
            rel = self.root.relative(path)
            with self.lock:
                loaded = self._loaded.get(path)
                runs = sorted(loaded.runs) if loaded else []
            rows.append({
                "path": rel,
                "name": path.name,
                "truth": self._sidecar(path, rel, must_exist=False) is not None,
                "corrected": rel in corrected,
                "methods": runs,
            })
        return rows

    def _recording_files(self) -> list[Path]:
        from ..io import find_recordings

        from ..io.rosbag import is_bag

        folders = [self.root.path] + sorted(  # a ROS 2 bag folder is a recording, not a folder of them
            d for d in self.root.path.iterdir() if d.is_dir() and not d.name.startswith(".") and not is_bag(d))
        files = []
        for folder in folders:
            for path in find_recordings(folder):
                resolved = path.resolve()
                if resolved.is_relative_to(self.root.path):  # a symlink out of the root is not listed
                    files.append(resolved)
        return files

    # -- confinement of what the page itself reads and writes -----------------------------------
    def _inside(self, path: Path, shown: str) -> Path:
        """``path`` resolved (symlinks followed), refused unless it stays inside DIR."""
        resolved = path.resolve(strict=False)
        if not resolved.is_relative_to(self.root.path):
            raise PathRefused(shown, "leads outside the served directory (a symlink?); refused")
        return resolved

    def _state(self, create: bool = True) -> Path:
        """``DIR/.pickseg``: a real folder inside DIR, never a link to elsewhere."""
        if self.state_dir.is_symlink():
            raise PathRefused(STATE_DIR, "is a symlink; the page keeps its files only in a real "
                              "folder inside the served directory: remove the link")
        self._inside(self.state_dir, STATE_DIR)
        if create:
            try:
                self.state_dir.mkdir(exist_ok=True)
            except OSError as exc:
                raise PicksegError(STATE_DIR, f"cannot create ({exc.strerror or exc})") from None
        return self.state_dir

    def state_file(self, name: str, create: bool = True) -> Path:
        path = self._state(create) / name
        shown = f"{STATE_DIR}/{name}"
        if path.is_symlink():
            raise PathRefused(shown, "is a symlink; refused (the page writes only its own files)")
        if path.exists() and not path.is_file():
            raise PathRefused(shown, "is not a regular file; refused")
        return path

    def _sidecar(self, path: Path, rel: str, must_exist: bool = True) -> Path | None:
        """The labels sidecar of a (resolved) recording, confined; None when there is none."""
        from ..io import labels_path

        sidecar = labels_path(path)
        shown = str(PurePosixPath(rel).with_name(sidecar.name))
        if not sidecar.exists() and not sidecar.is_symlink():
            return None
        try:
            resolved = self._inside(sidecar, shown)
        except PathRefused:
            if must_exist:
                raise
            return None
        return resolved if resolved.is_file() or must_exist else None

    # -- one recording -------------------------------------------------------------------------
    def recording_path(self, rel: str) -> Path:
        from ..io.rosbag import is_bag

        path = self.root.resolve(rel, must_exist=False)
        if path.is_dir() and is_bag(path):  # a ROS 2 bag folder (confined like any path)
            return path
        path = self.root.resolve(rel)
        if path.suffix.lower() not in RECORDING_SUFFIXES:
            raise PathRefused(rel, f"not a recording (expected {', '.join(RECORDING_SUFFIXES)})", 400)
        return path

    def canonical(self, rel: str) -> str:
        """The one name of a recording (``test/./seq_09.mat`` and ``test//seq_09.mat`` → ``test/seq_09.mat``)."""
        return self.root.relative(self.recording_path(rel))

    def load(self, rel: str) -> _Loaded:
        """The recording ``rel`` preprocessed, read again when its file changed (dropping its runs)."""
        from ..io import load_motion

        path = self.recording_path(rel)
        mtime = _mtime(path)
        with self.lock:
            hit = self._loaded.get(path)
            if hit is not None and hit.mtime == mtime:
                return hit
        motion = load_motion(path, self.options)
        loaded = _Loaded(motion, mtime)  # a changed file drops its runs: they fit the old one
        with self.lock:
            self._loaded[path] = loaded
        return loaded

    def training_recordings(self) -> list[Path]:
        """The dataset's ``train/`` recordings that may be learnt from: inside DIR (a symlink out
        is neither listed nor learnt from), with a labels sidecar that is a file inside DIR too."""
        from ..io import load_dataset

        try:
            train = load_dataset(self.root.path).train
        except PicksegError:
            return []
        out = []
        for path in train:
            resolved = path.resolve()
            if resolved.is_relative_to(self.root.path) and \
                    self._sidecar(resolved, self.root.relative(resolved), must_exist=False) is not None:
                out.append(resolved)
        return out

    def truth(self, rel: str, motion: Motion) -> Segmentation | None:
        from ..io import read_labels

        sidecar = self._sidecar(self.recording_path(rel), rel)
        if sidecar is None:
            return None
        return read_labels(sidecar, len(motion), motion.rate_hz)

    def recording(self, rel: str) -> dict:
        """The motion as the page plots it (normalised channels) with truth and runs."""
        from ..preprocess import supremum

        rel = self.canonical(rel)
        loaded = self.load(rel)
        m = loaded.motion
        sv, sw = supremum(m.v, m.w)
        truth = self.truth(rel, m)
        return {
            "path": rel,
            "name": Path(rel).name,
            "rate_hz": m.rate_hz,
            "n_samples": len(m),
            "t": np.round(m.t, 4).tolist(),
            "channels": {
                "p_1": _rounded(m.v[:, 0] / sv), "p_2": _rounded(m.v[:, 1] / sv),
                "p_3": _rounded(m.v[:, 2] / sv), "w_1": _rounded(m.w[:, 0] / sw),
                "w_2": _rounded(m.w[:, 1] / sw), "w_3": _rounded(m.w[:, 2] / sw),
            },
            "supremum": {"linear": sv, "angular": sw},
            "repairs": list(m.repairs),
            "truth": None if truth is None else {**truth.to_dict(), "text": truth.to_text()},
            "runs": [r.to_dict() for r in loaded.runs.values()],
            "labels": self.vocabulary(*([truth] if truth else []), *(r.segmentation for r in loaded.runs.values())),
        }

    def vocabulary(self, *segmentations: Segmentation) -> list[str]:
        """The labels the page offers: the primitives the served folder's sidecars and the given
        segmentations name (Table I's five when they are all among those), then ``none``."""
        from ..io import labels_path, read_label_spans

        names = {lab for seg in segmentations for lab in seg.labels}
        for path in self._recording_files():
            sidecar = labels_path(path)
            if not sidecar.is_file() or not sidecar.resolve().is_relative_to(self.root.path):
                continue
            try:
                names.update(label for label, _, _ in read_label_spans(sidecar) or ())
            except PicksegError:
                continue  # a broken sidecar is reported when its recording is opened
        found = vocabulary_of(names)
        return [*(LABELS if set(found) <= set(LABELS) else found), NONE]

def _rounded(x: np.ndarray) -> list[float]:
    return np.round(x, 4).tolist()

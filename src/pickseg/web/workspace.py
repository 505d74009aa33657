"""What the page works on: the recordings of one directory, their runs, sidecars and feedback.

Everything the page may write goes through here, and only to two places: a recording's labels
sidecar (docs/formats.md, Labels and sidecars) and the feedback store (``DIR/.pickseg/feedback.sqlite3`` by default).
Method runs stay in memory for the life of the server; the language-model call log, which the
llm method always keeps, is pointed inside ``DIR/.pickseg`` too.
"""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path, PurePosixPath
from typing import Sequence

import numpy as np

from ..errors import PicksegError
from ..io.dataset import RECORDING_SUFFIXES
from ..io.options import InputOptions
from ..types import LABELS, NONE, Motion, Segment, Segmentation, vocabulary_of
from .paths import PathRefused, Root

STATE_DIR = ".pickseg"
MAX_TEXT_CHARS = 4000



def page_params() -> dict[str, dict[str, tuple[str, tuple[str, ...] | None, str]]]:
    """What the page offers per method, from the registry (each method's parameters marked
    ``page``): parameter name -> (kind, choices or None, default)."""
    from ..segmenters import REGISTRY

    return {name: {p.name: ("choice" if p.choices else "text", tuple(p.choices) if p.choices else None,
                            "" if p.default is None else str(p.default))
                   for p in m.params if p.page}
            for name, m in REGISTRY.items()}


@dataclass
class Run:
    """One method's answer for one recording, as the page shows it."""

    key: str  # e.g. "rules" or "llm:C:local"
    segmentation: Segmentation
    created: str
    provenance: dict | None = None

    def to_dict(self) -> dict:
        out = {"key": self.key, "created": self.created, "text": self.segmentation.to_text(),
               **self.segmentation.to_dict()}
        if self.provenance is not None:
            out["provenance"] = self.provenance
        return out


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


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _normal_url(url: str) -> str:
    return url.strip().rstrip("/")


def method_specs(base_urls: Sequence[str] = ()) -> dict:
    """:func:`page_params` with the llm base URL a choice among the server's own (or none)."""
    specs = page_params()
    specs["llm"]["base_url"] = ("choice", ("", *(_normal_url(u) for u in base_urls)), "")
    return specs


def clean_params(method: str, params: dict | None, base_urls: Sequence[str] = ()) -> dict:
    """Only the parameters the page offers for ``method``, checked; unknown ones are refused.

    A base URL must be one the server was started with (``--llm-base-url``): the server's
    key goes with every request, so an address from the page could collect it.
    """
    offered = page_params()
    if method not in offered:
        raise PicksegError(None, f"unknown method {method!r} (choose from {', '.join(offered)})")
    spec = offered[method]
    out = {}
    for name, value in (params or {}).items():
        if name not in spec:
            raise PicksegError(None, f"method {method} takes no parameter {name!r}")
        kind, choices, _ = spec[name]
        if not isinstance(value, str) or len(value) > MAX_TEXT_CHARS:
            raise PicksegError(None, f"parameter {name} must be text of at most {MAX_TEXT_CHARS} characters")
        value = value.strip()
        if choices is not None and value not in choices:
            raise PicksegError(None, f"parameter {name} must be one of {', '.join(choices)}")
        if value:
            out[name] = value
    backend = out.get("llm", "local")
    if method == "llm" and not (backend == "local" or backend.startswith("openai:")):
        # 'local:PATH.gguf' would name a file outside DIR: the page offers the embedded model only
        raise PicksegError(None, "llm must be 'local' (the embedded model) or 'openai:MODEL'")
    base_url = out.get("base_url", "")
    if base_url and not base_url.startswith(("http://", "https://")):
        raise PicksegError(None, "base_url must be an http:// or https:// address")
    if base_url:
        allowed = [_normal_url(u) for u in base_urls]
        if _normal_url(base_url) not in allowed:
            offer = ", ".join(allowed) if allowed else "none: start it with --llm-base-url URL"
            raise PathRefused(base_url[:80], "base_url must be one this server was started with "
                              f"(it sends its key there); allowed: {offer}")
        out["base_url"] = _normal_url(base_url)
    if method == "guided" and not out.get("instruction"):
        raise PicksegError(None, "the guided method needs a sentence, e.g. 'twist it, then pull it off'")
    return out


class Workspace:
    """The served directory with its loaded motions, runs and feedback store (thread-safe)."""

    def __init__(self, root: Root, *, feedback_path: Path | None = None,
                 options: InputOptions | None = None, llm_base_urls: Sequence[str] = ()) -> None:
        self.root = root
        self.state_dir = root.path / STATE_DIR
        # the operator's --store is taken as given; the default one lives (confined) in DIR
        self._own_store = not feedback_path
        self.feedback_path = Path(feedback_path) if feedback_path else self.state_dir / "feedback.sqlite3"
        self.llm_base_urls = tuple(llm_base_urls)
        self.options = options or InputOptions()
        self._loaded: dict[Path, _Loaded] = {}
        self._fitted: dict[str, object] = {}
        self._generation = 0  # bumps on every save, so learned methods refit with the new correction
        self._lock = threading.RLock()
        self.evaluation_lock = threading.Lock()  # one evaluation at a time: they are CPU-bound

    # -- listing -------------------------------------------------------------------------------
    def recordings(self) -> list[dict]:
        """Every recording in the root and its non-hidden subfolders (train/, test/) with status."""
        corrected = self._corrected_names()
        rows = []
        for path in self._recording_files():
            rel = self.root.relative(path)
            with self._lock:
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

    def _corrected_names(self) -> set[str]:
        try:
            if not self._store_path(create=False).is_file():
                return set()
        except PathRefused:  # a store that leads out is refused where it is used, not in the list
            return set()
        return {c.recording for c in self._store().list()}

    # -- confinement of what the page itself reads and writes -----------------------------------
    def method_specs(self) -> dict:
        return method_specs(self.llm_base_urls)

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

    def _state_file(self, name: str, create: bool = True) -> Path:
        path = self._state(create) / name
        shown = f"{STATE_DIR}/{name}"
        if path.is_symlink():
            raise PathRefused(shown, "is a symlink; refused (the page writes only its own files)")
        if path.exists() and not path.is_file():
            raise PathRefused(shown, "is not a regular file; refused")
        return path

    def _store_path(self, create: bool = True) -> Path:
        if not self._own_store:
            return self.feedback_path
        return self._state_file(self.feedback_path.name, create)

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
    def _recording_path(self, rel: str) -> Path:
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
        return self.root.relative(self._recording_path(rel))

    def _load(self, rel: str) -> _Loaded:
        path = self._recording_path(rel)
        mtime = _mtime(path)
        with self._lock:
            hit = self._loaded.get(path)
            if hit is not None and hit.mtime == mtime:
                return hit
        motion = self._read(path)
        loaded = _Loaded(motion, mtime)  # a changed file drops its runs: they fit the old one
        with self._lock:
            self._loaded[path] = loaded
        return loaded

    def _read(self, path: Path) -> Motion:
        from ..io import load_motion

        return load_motion(path, self.options)

    def truth(self, rel: str, motion: Motion) -> Segmentation | None:
        from ..io import read_labels

        sidecar = self._sidecar(self._recording_path(rel), rel)
        if sidecar is None:
            return None
        return read_labels(sidecar, len(motion), motion.rate_hz)

    def recording(self, rel: str) -> dict:
        """The motion as the page plots it (normalised channels) with truth and runs."""
        from ..preprocess import supremum

        rel = self.canonical(rel)
        loaded = self._load(rel)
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

    # -- methods -------------------------------------------------------------------------------
    def segment(self, rel: str, method: str, params: dict | None) -> dict:
        """Run one method on one recording; the answer joins the recording's runs."""
        from ..provenance import for_recording, sha256_file

        rel = self.canonical(rel)
        loaded = self._load(rel)
        segmenter, prov = self._segmenter(method, params)
        seg = segmenter.predict(loaded.motion)
        seg.recording = rel
        key = seg.method or method
        path = self._recording_path(rel)
        # named relative to DIR: the page never learns the server's own paths
        run = Run(key, seg, _now(), {**for_recording(prov, None, loaded.motion.repairs),
                                     "source": {"path": rel, "sha256": sha256_file(path)}})
        with self._lock:
            loaded.runs[key] = run
        return run.to_dict()

    def method_params(self, method: str, params: dict, corrections: bool = True) -> dict:
        """Checked parameters, with the llm method's log kept inside the root and (unless
        ``corrections`` is False: an evaluation makes its own) the page's corrections shown to
        the feedback approach: the store is read here, not in ``fit``."""
        params = clean_params(method, params, self.llm_base_urls)
        if method == "llm":
            params["log_path"] = self._state_file("llm-log.sqlite3")
            if corrections and params.get("approach") == "feedback":
                params["corrections"] = self._store().list() if self._store_path(create=False).is_file() else []
        return params

    def _segmenter(self, method: str, params: dict):
        from ..segmenters import get_segmenter

        from ..evaluate.data import training_digest
        from ..provenance import run_provenance

        params = self.method_params(method, params)
        key = json.dumps([method, {k: str(v) for k, v in params.items() if k != "corrections"},
                          self._generation])
        with self._lock:
            if key in self._fitted:
                return self._fitted[key]
            try:
                segmenter = get_segmenter(method, **params)
            except (TypeError, ValueError) as exc:
                raise PicksegError(None, f"cannot build method {method}: {exc}") from None
            examples = self._examples(method)
            segmenter.fit(examples)
            learned = None if method == "rules" else (
                {"kind": "train/ recordings and the page's corrections", "n_examples": len(examples),
                 "content_sha1": training_digest(examples)} if examples else
                {"kind": "built-in demonstrations"})
            prov = run_provenance(method, {k: v for k, v in segmenter.get_params().items()
                                           if k not in ("log_path", "corrections")},
                                  input=self.options.input, rate_hz=self.options.rate_hz,
                                  sigma_s=self.options.sigma_s, frame=self.options.frame,
                                  learned_from=learned)
            self._fitted[key] = (segmenter, prov)
            return segmenter, prov

    def _examples(self, method: str) -> list:
        """The dataset's labelled train/ recordings, plus the page's corrections for learners."""
        from ..io import load_dataset, read_labels
        from ..types import Example

        if method == "rules":
            return []
        examples = []
        try:
            train = load_dataset(self.root.path).train
        except PicksegError:
            train = []
        for path in train:
            resolved = path.resolve()
            if not resolved.is_relative_to(self.root.path):
                continue  # a symlink out of DIR is neither listed nor learnt from
            sidecar = self._sidecar(resolved, self.root.relative(resolved), must_exist=False)
            if sidecar is None:
                continue
            motion = self._read(resolved)
            truth = read_labels(sidecar, len(motion), motion.rate_hz)
            if truth is not None:
                examples.append(Example(motion, truth))
        if method in ("examples", "guided") and self._store_path(create=False).is_file():
            examples.extend(self._store().examples())
        return examples

    # -- corrections ---------------------------------------------------------------------------
    def parse_text(self, rel: str, text: str) -> dict:
        """The paper's text form (or the JSON answer form) → a segmentation of this recording.

        Unambiguous slips (a gap, an index past the end) are repaired as for a model's answer
        and listed in ``notes``; an unknown label or unreadable text is refused.
        """
        from ..segmenters.llm.parse import ReplyError, parse_reply
        from ..segmenters.llm.repair import repair

        if len(text) > MAX_TEXT_CHARS:
            raise PicksegError(rel, f"text longer than {MAX_TEXT_CHARS} characters")
        rel = self.canonical(rel)
        loaded = self._load(rel)
        motion = loaded.motion
        truth = self.truth(rel, motion)
        labels = self.vocabulary(*([truth] if truth else []), *(r.segmentation for r in loaded.runs.values()))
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
            return Segmentation(segs, n_samples, self._load(rel).motion.rate_hz, "corrected", rel)
        except (KeyError, TypeError, ValueError) as exc:
            raise PicksegError(rel, f"invalid segments: {exc}") from None

    def save(self, rel: str, segments: list[dict], base: str | None) -> dict:
        """Write the labels sidecar and a feedback record (the model's answer it corrects)."""
        from ..feedback.store import Correction
        from ..io import labels_path, write_labels

        rel = self.canonical(rel)
        loaded = self._load(rel)
        seg = self.build(rel, segments, len(loaded.motion))
        path = self._recording_path(rel)
        sidecar = labels_path(path)
        if sidecar.is_symlink() or not sidecar.parent.resolve().is_relative_to(self.root.path):
            raise PathRefused(rel, "the labels sidecar is a link or lies outside the served directory")
        self._store_path(create=False)  # a store that leads out is refused before anything is written
        base_run = loaded.runs.get(base) if base else None
        with self._lock:
            write_labels(sidecar, seg)
            self._store_path()
            record_id = self._store().add(Correction(
                recording=rel,
                velocity=loaded.motion.velocity,
                rate_hz=loaded.motion.rate_hz,
                correct=seg,
                model_answer=base_run.segmentation.to_text() if base_run else None,
                approach=base_run.key if base_run else None,
                created=_now(),
                id=None,
            ))
            self._generation += 1
        return {"sidecar": self.root.relative(sidecar), "feedback_id": record_id,
                "text": seg.to_text(), "segmentation": seg.to_dict()}

    def _store(self):
        from ..feedback.store import FeedbackStore

        return FeedbackStore(self._store_path(create=False) if self._own_store else self.feedback_path)


def _rounded(x: np.ndarray) -> list[float]:
    return np.round(x, 4).tolist()

"""The page's methods: the form it offers (built from the registry), the checks on what it
sends, and the segmenters it builds, fits and keeps for the life of the server.

The learned methods fit on the served dataset's labelled ``train/`` recordings (through the one
loader, :func:`pickseg.io.load_examples`, given only paths confined to DIR) plus the page's
corrections; the llm method's call log is kept inside ``DIR/.pickseg``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Sequence

from ..errors import PicksegError
from ..types import Segmentation
from .corrections import MAX_TEXT_CHARS, now
from .paths import PathRefused


def page_params() -> dict[str, dict[str, tuple[str, tuple[str, ...] | None, str]]]:
    """What the page offers per method, from the registry (each method's parameters marked
    ``page``): parameter name -> (kind, choices or None, default)."""
    from ..segmenters import REGISTRY

    return {name: {p.name: ("choice" if p.choices else "text", tuple(p.choices) if p.choices else None,
                            "" if p.default is None else str(p.default))
                   for p in m.params if p.page}
            for name, m in REGISTRY.items()}


def _normal_url(url: str) -> str:
    return url.strip().rstrip("/")


def method_specs(base_urls: Sequence[str] = ()) -> dict:
    """:func:`page_params` with the llm base URL a choice among the server's own (or none)."""
    specs = page_params()
    specs["llm"]["base_url"] = ("choice", ("", *(_normal_url(u) for u in base_urls)), "")
    return specs


def clean_params(method: str, params: dict | None, base_urls: Sequence[str] = ()) -> dict:
    """Only the parameters the page offers for ``method``, checked; unknown ones are refused.

    A base URL must be one the server was started with (``serve``'s ``llm_base_urls``): the
    server's key goes with every request, so an address from the page could collect it.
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
            offer = ", ".join(allowed) if allowed else "none: start it with pickseg serve --llm-base-url URL"
            raise PathRefused(base_url[:80], "base_url must be one this server was started with "
                              f"(it sends its key there); allowed: {offer}")
        out["base_url"] = _normal_url(base_url)
    if method == "guided" and not out.get("instruction"):
        raise PicksegError(None, "the guided method needs a sentence, e.g. 'twist it, then pull it off'")
    return out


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


class Methods:
    """Fitted segmenters of the workspace ``ws`` by method and parameters, refitted after a save."""

    def __init__(self, ws, corrections, llm_base_urls: Sequence[str] = ()) -> None:
        self.ws, self.corrections = ws, corrections
        self.llm_base_urls = tuple(llm_base_urls)
        self._fitted: dict[str, object] = {}

    def specs(self) -> dict:
        return method_specs(self.llm_base_urls)

    def params(self, method: str, params: dict, corrections: bool = True) -> dict:
        """Checked parameters, with the llm method's log kept inside the root and (unless
        ``corrections`` is False: an evaluation makes its own) the page's corrections shown to
        the feedback approach: the store is read here, not in ``fit``."""
        params = clean_params(method, params, self.llm_base_urls)
        if method == "llm":
            params["log_path"] = self.ws.state_file("llm-log.sqlite3")
            if corrections and params.get("approach") == "feedback":
                params["corrections"] = self.corrections.list()
        return params

    def segment(self, rel: str, method: str, params: dict | None) -> dict:
        """Run one method on one recording; the answer joins the recording's runs."""
        from ..provenance import for_recording, sha256_file

        ws = self.ws
        rel = ws.canonical(rel)
        loaded = ws.load(rel)
        segmenter, prov = self.fitted(method, params)
        seg = segmenter.predict(loaded.motion)
        seg.recording = rel
        key = seg.method or method
        path = ws.recording_path(rel)
        # named relative to DIR: the page never learns the server's own paths
        run = Run(key, seg, now(), {**for_recording(prov, None, loaded.motion.repairs),
                                    "source": {"path": rel, "sha256": sha256_file(path)}})
        with ws.lock:
            loaded.runs[key] = run
        return run.to_dict()

    def fitted(self, method: str, params: dict | None):
        """(segmenter, provenance) for ``method`` with ``params``, built and fitted once per save."""
        from ..evaluate.data import training_digest
        from ..provenance import run_provenance
        from ..segmenters import get_segmenter
        from ..segmenters.builtin_cache import fit_segmenter

        params = self.params(method, params)
        key = json.dumps([method, {k: str(v) for k, v in params.items() if k != "corrections"},
                          self.corrections.generation])
        options = self.ws.options
        with self.ws.lock:
            if key in self._fitted:
                return self._fitted[key]
            try:
                segmenter = get_segmenter(method, **params)
            except (TypeError, ValueError) as exc:
                raise PicksegError(None, f"cannot build method {method}: {exc}") from None
            examples = self.examples(method)
            fit_segmenter(segmenter, examples)  # none: the built-in model, from the cache
            learned = None if method == "rules" else (
                {"kind": "train/ recordings and the page's corrections", "n_examples": len(examples),
                 "content_sha1": training_digest(examples)} if examples else
                {"kind": "built-in demonstrations"})
            prov = run_provenance(method, {k: v for k, v in segmenter.get_params().items()
                                           if k not in ("log_path", "corrections")},
                                  input=options.input, rate_hz=options.rate_hz,
                                  sigma_s=options.sigma_s, frame=options.frame,
                                  learned_from=learned)
            self._fitted[key] = (segmenter, prov)
            return segmenter, prov

    def examples(self, method: str) -> list:
        """The dataset's labelled train/ recordings, plus the page's corrections for learners."""
        from ..io import load_examples

        if method == "rules":
            return []
        examples = load_examples(self.ws.training_recordings(), self.ws.options)
        if method in ("examples", "guided"):
            examples.extend(self.corrections.examples())
        return examples


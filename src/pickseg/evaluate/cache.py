"""Resumable predictions: ``OUT/predictions/<method-label>/<NAME>.json``.

Each file is the output object of docs/formats.md (Output) plus a ``cache`` key recording what produced it (method,
parameters, preprocessing). A file made with other settings, or for a grid of another length,
is not reused, so changing ``--rate`` or a parameter never mixes stale answers into a score.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..jsonsafe import loads
from ..types import Segmentation

_SECRET_HINTS = ("key", "secret", "password", "token")


def public_params(params: dict) -> dict:
    """Parameters fit to write to disk and compare: secrets (API keys) are left out."""
    return {k: v for k, v in sorted(params.items())
            if not any(h in k.lower() for h in _SECRET_HINTS)}


class PredictionCache:
    """One method's cached predictions; ``fingerprint`` says what produced them."""

    def __init__(self, folder: Path, fingerprint: dict, provenance: dict | None = None) -> None:
        self.folder = Path(folder)
        self.fingerprint = json.loads(json.dumps(fingerprint, sort_keys=True, default=str))
        self.provenance = provenance  # the run's part of each file's "provenance" key

    def path(self, name: str) -> Path:
        return self.folder / f"{name}.json"

    def get(self, name: str, n_samples: int, digest: str = "") -> tuple[Segmentation, dict] | None:
        """The cached prediction and its run info, or None when absent, stale or unreadable.

        Stale: made with another fingerprint, from other recording bytes (``digest``), or
        for a grid of another length.
        """
        try:
            d = loads(self.path(name).read_bytes())
            meta = d.get("cache", {})
            if meta.get("fingerprint") != self.fingerprint or meta.get("digest", "") != digest:
                return None
            seg = Segmentation.from_dict(d)
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return None
        if seg.n_samples != n_samples:
            return None
        return seg, {k: v for k, v in meta.items() if k not in ("fingerprint", "digest")}

    def put(self, name: str, seg: Segmentation, info: dict, digest: str = "",
            source: Path | None = None, repairs: tuple | list = ()) -> Path:
        from ..io import atomic_write_text
        from ..provenance import for_recording

        d = seg.to_dict()
        if self.provenance is not None:
            d["provenance"] = for_recording(self.provenance, source, repairs)
        d["cache"] = {"fingerprint": self.fingerprint, "digest": digest, **info}
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.path(name)
        atomic_write_text(path, json.dumps(d, indent=1, default=str) + "\n")
        return path

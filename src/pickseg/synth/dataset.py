"""Write a paper-shaped synthetic dataset to disk (the dataset layout of docs/formats.md).

``train/`` holds five single-primitive demonstrations per primitive (the paper's 25 examples),
``test/`` the 20 sequences of Table II (56 primitives) and optionally extra random sequences.
Every recording gets a ``NAME.labels.json`` sidecar and ``dataset.json`` records how the set was
made. Each recording draws from its own seed (dataset seed, group, index), so ``--extra`` never
changes the recordings that were already there.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import scipy.io

from .. import __version__
from ..errors import PicksegError
from ..io.atomic import atomic_write_bytes, atomic_write_text
from ..jsonsafe import loads
from ..io.labels import labels_path
from ..types import LABELS, Recording
from .sequence import Span, random_sequence, simulate
from .table2 import TABLE_II, VALIDATION
from .tiers import get_tier

FORMATS = ("mat", "csv", "npz")
TRAIN_PER_LABEL = 5
MANIFEST = "dataset.json"
_GROUP = {"train": 0, "test": 1, "extra": 2}


def recording_bytes(rec: Recording, fmt: str) -> bytes:
    """The file content of ``rec`` in the lab logger's layout: ``t`` N×1, ``p`` N×3, ``x`` N×7."""
    t = np.asarray(rec.t, float).reshape(-1, 1)
    x = np.hstack([rec.p, rec.q])
    if fmt == "csv":
        buf = io.StringIO()
        np.savetxt(buf, np.hstack([t, x]), delimiter=",", fmt="%.9f",
                   header="t,px,py,pz,qw,qx,qy,qz", comments="")
        return buf.getvalue().encode()
    buf = io.BytesIO()
    if fmt == "mat":
        scipy.io.savemat(buf, {"t": t, "p": np.asarray(rec.p, float), "x": x}, format="5")
    elif fmt == "npz":
        np.savez(buf, t=t, p=np.asarray(rec.p, float), x=x)
    else:
        raise PicksegError(None, f"unknown format {fmt!r} (expected one of {', '.join(FORMATS)})")
    return buf.getvalue()


def labels_text(truth: list[Span]) -> str:
    """The labels sidecar JSON (docs/formats.md) for (label, start_s, end_s) spans."""
    rows = [json.dumps({"label": lab, "start_s": a, "end_s": b}) for lab, a, b in truth]
    return '{"segments": [\n  ' + ",\n  ".join(rows) + "\n]}\n"


def write_demo(path: Path, rec: Recording, truth: list[Span], fmt: str) -> None:
    atomic_write_bytes(path, recording_bytes(rec, fmt))
    atomic_write_text(labels_path(path), labels_text(truth))


def plan(seed: int, extra: int) -> list[tuple[str, list[str], np.random.SeedSequence]]:
    """(relative path stem, labels, seed) of every recording, in writing order."""
    items = []
    for li, label in enumerate(LABELS):
        for k in range(1, TRAIN_PER_LABEL + 1):
            items.append((f"train/{label}_{k:02d}", [label],
                          np.random.SeedSequence([seed, _GROUP["train"], li, k])))
    for i, seq in enumerate(TABLE_II, start=1):
        items.append((f"test/seq_{i:02d}", list(seq), np.random.SeedSequence([seed, _GROUP["test"], i])))
    for j in range(1, extra + 1):
        ss = np.random.SeedSequence([seed, _GROUP["extra"], j])
        items.append((f"test/extra_{j:03d}", random_sequence(np.random.default_rng(ss.spawn(1)[0])), ss))
    return items


def make_dataset(out_dir: str | Path, seed: int = 0, tier: str = "realistic", noise: float = 1.0,
                 extra: int = 0, fmt: str = "mat") -> Path:
    """Write the dataset into ``out_dir`` and return it.

    ``out_dir`` must be missing, empty, or an earlier synthetic dataset (its recordings are
    replaced and any that the new set lacks are removed); anything else is refused.
    """
    out = Path(out_dir)
    tier_obj = get_tier(tier)
    if fmt not in FORMATS:
        raise PicksegError(None, f"unknown format {fmt!r} (expected one of {', '.join(FORMATS)})")
    if isinstance(extra, bool) or not isinstance(extra, (int, np.integer)) or extra < 0:
        raise PicksegError(None, f"extra must be a whole number ≥ 0, got {extra!r}")
    if not np.isfinite(noise) or noise < 0:
        raise PicksegError(None, f"noise level must be a finite number ≥ 0, got {noise}")
    previous = _previous_files(out)

    items = plan(int(seed), int(extra))
    sequences: dict[str, list[str]] = {}
    for stem, labels, ss in items:
        demo = simulate(labels, np.random.default_rng(ss), tier_obj, noise)
        name = f"{stem}.{fmt}"
        write_demo(out / name, demo.recording, demo.truth, fmt)
        sequences[name] = labels
    for stale in previous - set(sequences):
        for p in (out / stale, labels_path(out / stale)):
            p.unlink(missing_ok=True)

    n_train = TRAIN_PER_LABEL * len(LABELS)
    manifest = {
        "generator": f"pickseg {__version__} synth",
        "seed": int(seed), "tier": tier_obj.name, "noise": float(noise), "format": fmt,
        "counts": {
            "train": n_train, "test": len(TABLE_II), "extra": int(extra),
            "train_primitives": n_train,
            "test_primitives": sum(len(v) for k, v in sequences.items() if k.startswith("test/")),
        },
        "validation": [f"test/seq_{i:02d}.{fmt}" for i in VALIDATION],
        "sequences": sequences,
    }
    atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=1) + "\n")
    return out


def _previous_files(out: Path) -> set[str]:
    """Recordings of an earlier synthetic dataset in ``out``; refuse a folder that is not one."""
    if not out.exists():
        return set()
    if not out.is_dir():
        raise PicksegError(out, "exists and is not a directory")
    manifest = out / MANIFEST
    if manifest.is_file():
        try:
            return set(loads(manifest.read_bytes()).get("sequences", {}))
        except (OSError, ValueError, AttributeError):
            raise PicksegError(manifest, "is not a pickseg synth manifest; choose another folder") from None
    if any(out.iterdir()):
        raise PicksegError(out, "is not empty and holds no synthetic dataset (dataset.json); "
                                "choose a new or empty folder")
    return set()

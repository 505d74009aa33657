"""Labelled recordings on disk → :class:`Example` objects a segmenter can ``fit`` on."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

from ..errors import PicksegError
from .base import Example


def load_examples(
    source: str | Path | Iterable[str | Path],
    rate_hz: float = 20.0,
    sigma_s: float = 0.1,
    frame: str | None = None,
    input: str = "auto",
) -> list[Example]:
    """Every recording with a labels sidecar under ``source`` (a dataset, a folder, or files).

    A dataset's ``train/`` and ``test/`` are both used: single primitives and labelled complex
    sequences teach alike. Recordings without a sidecar are skipped; a folder with no labelled
    recording at all is an error, since fitting on nothing would silently fall back to defaults.
    """
    from ..io import find_recordings, labels_path, load_motion, read_labels

    if isinstance(source, (str, Path)):
        root = Path(source)
        if not root.exists():
            raise PicksegError(root, "no such file or directory")
        if root.is_dir():
            paths = []
            for sub in ("train", "test"):
                if (root / sub).is_dir():
                    paths += find_recordings(root / sub)
            if not paths:
                paths = find_recordings(root)
        else:
            paths = [root]
    else:
        root = None
        paths = [Path(p) for p in source]
    out = []
    for path in paths:
        if not labels_path(path).exists():
            continue
        motion = load_motion(path, input=input, rate_hz=rate_hz, sigma_s=sigma_s, frame=frame)
        truth = read_labels(labels_path(path), len(motion), motion.rate_hz)
        if truth is not None:
            out.append(Example(motion, truth))
    if not out:
        raise PicksegError(root if root is not None else None,
                           "no labelled recordings (NAME.labels.json beside NAME.mat) to learn from")
    return out

"""Labelled recordings on disk → :class:`~pickseg.types.Example` objects to ``fit`` on.

The one loader of training data (``segment --examples``, ``fit``, ``plot --examples``,
``evaluate``'s ``train/`` and the page all use it), with one rule:

- a recording with a ``NAME.labels.json`` sidecar is an example; one without is skipped (it is
  not training data, e.g. a test recording not yet labelled);
- a sidecar that cannot be read, or a recording that cannot be loaded, is an error naming it:
  training on a silently shortened set would be a wrong answer;
- a folder (or file) given with no labelled recording at all is an error, since fitting on
  nothing would silently fall back to the built-in demonstrations; a list of files (a dataset's
  ``train/``, possibly empty) gives what it holds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

from ..errors import PicksegError
from ..types import Example
from .dataset import find_recordings
from .labels import labels_path, read_labels
from .loaders import load_motion
from .options import InputOptions


def labelled_recordings(root: Path) -> list[Path]:
    """The recordings of a folder: a dataset's ``train/`` and ``test/`` (both teach), else its own."""
    paths: list[Path] = []
    for sub in ("train", "test"):
        if (root / sub).is_dir():
            paths += find_recordings(root / sub)
    return paths or find_recordings(root)


def load_example(path: str | Path, options: InputOptions | None = None) -> Example | None:
    """One recording and its sidecar labels on the processed grid; None when it has no sidecar."""
    path = Path(path)
    sidecar = labels_path(path)
    if not sidecar.exists():  # before the (costly) preprocessing
        return None
    motion = load_motion(path, options)
    truth = read_labels(sidecar, len(motion), motion.rate_hz)
    if truth is None:
        return None
    truth.recording = path.name
    return Example(motion, truth)


def load_examples(source: str | Path | Iterable[str | Path],
                  options: InputOptions | None = None) -> list[Example]:
    """Every labelled recording of ``source``: a dataset or folder, one file, or a list of files."""
    if isinstance(source, (str, Path)):
        root = Path(source)
        if not root.exists():
            raise PicksegError(root, "no such file or directory")
        paths = labelled_recordings(root) if root.is_dir() else [root]
    else:
        root, paths = None, [Path(p) for p in source]
    out = [ex for ex in (load_example(p, options) for p in paths) if ex is not None]
    if not out and root is not None:
        raise PicksegError(root, "no labelled recordings (NAME.labels.json beside NAME.mat) to learn from")
    return out

"""Reading and writing pickseg's files: recordings, velocity tables, label sidecars, datasets.

Every loader validates what it reads and either repairs harmless logger defects (listed in
``repairs``) or raises :class:`~pickseg.errors.PicksegError` naming the file; every writer is
atomic, so an interrupted run never leaves a truncated output behind.
"""

from __future__ import annotations

from .atomic import atomic_write_bytes, atomic_write_text, check_out_dir, ensure_dir
from .dataset import RECORDING_SUFFIXES, Dataset, find_recordings, load_dataset, natural_key
from .examples import load_example, load_examples
from .labels import labels_json, labels_path, read_label_spans, read_labels, write_labels
from .loaders import INPUT_KINDS, load_motion, load_recording
from .options import InputOptions
from .velocity import read_velocity_csv, velocity_csv_text, write_velocity_csv

__all__ = [
    "load_recording", "load_motion", "InputOptions", "load_examples", "load_example", "read_velocity_csv",
    "labels_path", "read_labels", "read_label_spans", "write_labels", "labels_json",
    "atomic_write_text", "atomic_write_bytes", "check_out_dir", "ensure_dir",
    "write_velocity_csv", "velocity_csv_text",
    "find_recordings", "load_dataset", "Dataset", "natural_key",
    "RECORDING_SUFFIXES", "INPUT_KINDS",
]

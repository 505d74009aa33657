"""Corrections of model answers (the paper's feedback approach), stored in SQLite."""

from .store import Correction, FeedbackStore, default_store_path

__all__ = ["Correction", "FeedbackStore", "default_store_path"]

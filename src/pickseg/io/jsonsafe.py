"""Moved to :mod:`pickseg.jsonsafe` (below every package, so that preprocess may use it too)."""

from ..jsonsafe import JSONLimitError, check_limits, load_file, loads, why

__all__ = ["JSONLimitError", "check_limits", "load_file", "loads", "why"]

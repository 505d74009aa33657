"""Figures: the normalised velocity channels with segments, and the boundary-error box plot.

Both render with the Agg backend into a file and import matplotlib only when first used, so
importing pickseg stays fast.
"""

from __future__ import annotations

__all__ = ["plot_motion", "boundary_boxplot", "LABEL_COLORS"]


def __getattr__(name: str):  # lazy: matplotlib loads on first use only
    if name == "plot_motion":
        from .velocity import plot_motion
        return plot_motion
    if name == "boundary_boxplot":
        from .boxplot import boundary_boxplot
        return boundary_boxplot
    if name == "LABEL_COLORS":
        from .style import LABEL_COLORS
        return LABEL_COLORS
    raise AttributeError(name)

"""Fig. 3 of the paper: the distribution of boundary errors, one box per method.

Every individual boundary is drawn as a point over its box (seeded jitter, so the figure is
reproducible): with a few dozen boundaries per method the points say more than the box.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from .style import new_figure, save


def boundary_boxplot(
    errors_by_method: Mapping[str, np.ndarray],
    path: str | Path = "boxplot.png",
    title: str = "Boundary error per method",
) -> Path:
    """Write the box plot of per-boundary errors (seconds) to ``path`` and return the path."""
    if not errors_by_method:
        raise ValueError("no methods to plot")
    names = list(errors_by_method)
    data = [np.asarray(errors_by_method[m], dtype=float).ravel() for m in names]
    fig = new_figure(figsize=(max(4.0, 1.4 * len(names) + 1.5), 4.0))
    ax = fig.subplots()
    present = [i for i, d in enumerate(data) if d.size]
    if present:
        ax.boxplot([data[i] for i in present], positions=[i + 1 for i in present], widths=0.5,
                   showfliers=False, medianprops={"color": "black"})
    rng = np.random.default_rng(0)
    for i, d in enumerate(data):
        ax.scatter(i + 1 + rng.uniform(-0.12, 0.12, d.size), d, s=10, alpha=0.6, zorder=3)
    ax.set_xticks(range(1, len(names) + 1),
                  [f"{m}\n(n={d.size})" for m, d in zip(names, data)], fontsize=8)
    ax.set_xlim(0.4, len(names) + 0.6)
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel("boundary error (s)")
    ax.set_title(title, fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return save(fig, path)

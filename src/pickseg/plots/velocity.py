"""The paper's inspection plot: six velocity channels on one scale, with segments.

Linear and angular channels are divided by their supremum (the paper's helper,
:func:`pickseg.preprocess.velocity.supremum`) so recordings of any magnitude look alike. The
truth is a labelled band strip above the channels, each prediction one below; boundaries are
drawn through the channel panels (truth solid, first prediction dashed) to show how far they
differ.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from ..preprocess.velocity import supremum
from ..types import CHANNELS, Motion, Segmentation
from .style import CHANNEL_COLORS, LABEL_COLORS, Figure, save


def _strip(ax, seg: Segmentation, title: str) -> None:
    for s in seg.segments:
        ax.axvspan(s.start - 0.5, s.end + 0.5, color=LABEL_COLORS[s.label], alpha=0.85, lw=0)
        ax.text((s.start + s.end) / 2, 0.5, s.label, ha="center", va="center", fontsize=8,
                color="white", fontweight="bold", transform=ax.get_xaxis_transform(), clip_on=True)
    ax.set_yticks([])
    ax.set_ylabel(title, rotation=0, ha="right", va="center", fontsize=8)


def _boundaries(ax, seg: Segmentation, style: str) -> None:
    for s in seg.segments[1:]:
        ax.axvline(s.start - 0.5, color="0.25", ls=style, lw=1.0)


def plot_motion(
    motion: Motion,
    truth: Segmentation | None = None,
    pred: Segmentation | Mapping[str, Segmentation] | None = None,
    path: str | Path = "motion.png",
    title: str | None = None,
) -> Path:
    """Write the normalised velocity plot of ``motion`` to ``path`` (PNG) and return the path.

    ``pred`` is one segmentation or ``{method: segmentation}`` to compare several, one strip
    each (in the mapping's order).
    """
    n = len(motion)
    if isinstance(pred, Segmentation):
        pred = {pred.method or "predicted": pred}
    preds = dict(pred or {})
    for name, seg in [("truth", truth), *preds.items()]:
        if seg is not None and seg.n_samples != n:
            raise ValueError(f"{name} covers {seg.n_samples} samples but the motion has {n}")
    sv, sw = supremum(motion.v, motion.w)
    idx = np.arange(n)

    rows = [("truth", 0.35)] * (truth is not None) + [("lin", 2.0), ("ang", 2.0)]
    rows += [(f"pred:{m}", 0.35) for m in preds]
    fig = Figure(figsize=(10, 1.2 + 1.3 * sum(h for _, h in rows) / 2))
    axes = fig.subplots(len(rows), 1, sharex=True,
                        gridspec_kw={"height_ratios": [h for _, h in rows], "hspace": 0.08})
    axes = dict(zip([r for r, _ in rows], np.atleast_1d(axes)))

    for key, data, scale, names in (("lin", motion.v, sv, CHANNELS[:3]),
                                    ("ang", motion.w, sw, CHANNELS[3:])):
        ax = axes[key]
        for j in range(3):
            ax.plot(idx, data[:, j] / scale, color=CHANNEL_COLORS[j], lw=1.1, label=names[j])
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.set_ylim(-1.1, 1.1)
        unit = "m/s" if key == "lin" else "rad/s"
        ax.set_ylabel(f"{'linear' if key == 'lin' else 'angular'}\n(÷ {scale:.3g} {unit})", fontsize=8)
        ax.legend(loc="upper right", fontsize=7, ncol=3, frameon=False)
        if truth is not None:
            _boundaries(ax, truth, "-")
        if preds:
            _boundaries(ax, next(iter(preds.values())), "--")
    if truth is not None:
        _strip(axes["truth"], truth, "truth")
    for m, seg in preds.items():
        _strip(axes[f"pred:{m}"], seg, m)
    bottom = list(axes.values())[-1]
    bottom.set_xlim(-0.5, n - 0.5)
    bottom.set_xlabel(f"sample index ({motion.rate_hz:g} Hz)")
    first = list(axes.values())[0]
    first.set_title(title if title is not None else motion.name, fontsize=10, loc="left")
    fig.subplots_adjust(left=0.08, right=0.985, top=0.93, bottom=0.09)
    return save(fig, path)

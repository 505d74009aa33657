"""The paper's inspection plot: six velocity channels on one scale, with segments.

Linear and angular channels are divided by their supremum (the paper's helper,
:func:`pickseg.preprocess.velocity.supremum`) so recordings of any magnitude look alike; each
panel's label gives the physical scale. Time runs in seconds along the bottom, the sample index
at the processed rate along the top. The truth is a labelled band strip above the channels, each
prediction one below; boundaries are drawn through the channel panels (truth solid, first
prediction dashed) to show how far they differ, and the legend names every mark.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from ..preprocess.velocity import supremum
from ..types import CHANNELS, Motion, Segmentation
from .style import CHANNEL_COLORS, label_colors, new_figure, save, text_color

BOUNDARY_COLOR = "0.2"


def _strip(ax, seg: Segmentation, title: str, colors: dict[str, str], dt: float) -> None:
    for s in seg.segments:
        c = colors[s.label]
        ax.axvspan((s.start - 0.5) * dt, (s.end + 0.5) * dt, color=c, alpha=0.9, lw=0)
        ax.text((s.start + s.end) / 2 * dt, 0.5, s.label, ha="center", va="center", fontsize=8,
                color=text_color(c), fontweight="bold", transform=ax.get_xaxis_transform(), clip_on=True)
    ax.set_yticks([])
    ax.set_ylabel(title, rotation=0, ha="right", va="center", fontsize=8)


def _boundaries(ax, seg: Segmentation, style: str, dt: float) -> None:
    for s in seg.segments[1:]:
        ax.axvline((s.start - 0.5) * dt, color=BOUNDARY_COLOR, ls=style, lw=1.0)


def plot_motion(
    motion: Motion,
    truth: Segmentation | None = None,
    pred: Segmentation | Mapping[str, Segmentation] | None = None,
    path: str | Path = "motion.png",
    title: str | None = None,
) -> Path:
    """Write the normalised velocity plot of ``motion`` to ``path`` (PNG/SVG/PDF, 200 dpi).

    ``pred`` is one segmentation or ``{method: segmentation}`` to compare several, one strip
    each (in the mapping's order).
    """
    from matplotlib.lines import Line2D

    n = len(motion)
    if isinstance(pred, Segmentation):
        pred = {pred.method or "predicted": pred}
    preds = dict(pred or {})
    for name, seg in [("truth", truth), *preds.items()]:
        if seg is not None and seg.n_samples != n:
            raise ValueError(f"{name} covers {seg.n_samples} samples but the motion has {n}")
    shown = [s for s in [truth, *preds.values()] if s is not None]
    colors = label_colors(x.label for s in shown for x in s.segments)
    sv, sw = supremum(motion.v, motion.w)
    rate = float(motion.rate_hz)
    dt = 1.0 / rate
    time = np.arange(n) * dt

    rows = [("truth", 0.35)] * (truth is not None) + [("lin", 2.0), ("ang", 2.0)]
    rows += [(f"pred:{m}", 0.35) for m in preds]
    fig = new_figure(figsize=(10, 1.6 + 1.3 * sum(h for _, h in rows) / 2))
    axes = fig.subplots(len(rows), 1, sharex=True,
                        gridspec_kw={"height_ratios": [h for _, h in rows], "hspace": 0.08})
    axes = dict(zip([r for r, _ in rows], np.atleast_1d(axes)))

    first_pred = next(iter(preds), None)
    for key, data, scale, names in (("lin", motion.v, sv, CHANNELS[:3]),
                                    ("ang", motion.w, sw, CHANNELS[3:])):
        ax = axes[key]
        for j in range(3):
            ax.plot(time, data[:, j] / scale, color=CHANNEL_COLORS[j], lw=1.1, label=names[j])
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.set_ylim(-1.1, 1.1)
        ax.tick_params(labelsize=8)
        unit = "m/s" if key == "lin" else "rad/s"
        ax.set_ylabel(f"{'linear' if key == 'lin' else 'angular'} velocity\n÷ {scale:.3g} {unit}", fontsize=8)
        handles = list(ax.get_lines()[:3])
        if truth is not None:
            _boundaries(ax, truth, "-", dt)
            handles.append(Line2D([], [], color=BOUNDARY_COLOR, ls="-", lw=1.0, label="true boundary"))
        if first_pred is not None:
            _boundaries(ax, preds[first_pred], "--", dt)
            handles.append(Line2D([], [], color=BOUNDARY_COLOR, ls="--", lw=1.0,
                                  label=f"{first_pred} boundary"))
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7,
                  frameon=False, borderaxespad=0.0)
    if truth is not None:
        _strip(axes["truth"], truth, "truth", colors, dt)
    for m, seg in preds.items():
        _strip(axes[f"pred:{m}"], seg, m, colors, dt)
    ordered = list(axes.values())
    bottom, top = ordered[-1], ordered[0]
    bottom.set_xlim(-0.5 * dt, (n - 0.5) * dt)
    bottom.set_xlabel("time (s)")
    bottom.tick_params(axis="x", labelsize=8)
    index_axis = top.secondary_xaxis("top", functions=(lambda s: s * rate, lambda i: i / rate))
    index_axis.set_xlabel(f"sample index at {rate:g} Hz", fontsize=8)
    index_axis.tick_params(labelsize=7)
    fig.suptitle(title if title is not None else motion.name, fontsize=10, x=0.01, ha="left")
    # fixed margins in inches (a tight bounding box would render the figure twice): room for the
    # two-line panel labels on the left, the legends on the right, title and index axis on top
    width, height = fig.get_size_inches()
    fig.subplots_adjust(left=0.95 / width, right=1 - 1.45 / width, top=1 - 0.85 / height,
                        bottom=0.55 / height)
    return save(fig, path)

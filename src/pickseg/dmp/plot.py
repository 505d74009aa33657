"""Demonstration against reproduction, one panel per pose channel, segments as bands."""

from __future__ import annotations

from pathlib import Path

from ..plots.style import label_colors, new_figure, save
from .primitive import Primitive
from .trajectory import Trajectory

_CHANNELS = (("px", "mm"), ("py", "mm"), ("pz", "mm"), ("qw", ""), ("qx", ""), ("qy", ""), ("qz", ""))


def plot_reproduction(demo: Trajectory, reproduction: Trajectory, primitives: list[Primitive], out: str | Path,
                      changed: Trajectory | None = None, title: str = "") -> Path:
    """Write the figure: demonstration (grey), reproduction, and the changed chain when given."""
    fig = new_figure(figsize=(10, 11), constrained_layout=True)
    axes = fig.subplots(len(_CHANNELS), 1, sharex=True)
    t = demo.t
    colours = label_colors([p.label for p in primitives])
    for k, (ax, (name, unit)) in enumerate(zip(axes, _CHANNELS)):
        scale = 1000.0 if unit == "mm" else 1.0
        col = k if k < 3 else k - 3
        pick = (lambda tr: tr.p[:, col]) if k < 3 else (lambda tr: tr.q[:, col])
        for prim in primitives:
            ax.axvspan(t[prim.first], t[prim.last], color=colours[prim.label], alpha=0.12, lw=0)
        ax.plot(t, pick(demo) * scale, color="0.55", lw=2.2, label="demonstration")
        ax.plot(t, pick(reproduction) * scale, color="#1f77b4", lw=1.0, label="reproduction")
        if changed is not None:
            ax.plot(t, pick(changed) * scale, color="#d62728", lw=1.0, ls="--", label="scaled / new goal")
        ax.set_ylabel(f"{name} ({unit})" if unit else name)
        ax.grid(alpha=0.3)
    for prim in primitives:
        mid = 0.5 * (t[prim.first] + t[prim.last])
        axes[0].text(mid, 1.02, prim.label, transform=axes[0].get_xaxis_transform(), ha="center", va="bottom",
                     fontsize=9, color=colours[prim.label])
    axes[0].legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1].set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    return save(fig, out)

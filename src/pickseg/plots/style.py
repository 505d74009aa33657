"""Shared look: one fixed colour per primitive so every figure reads the same way."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, never a window; must precede any pyplot import

from matplotlib.figure import Figure  # noqa: E402

LABEL_COLORS: dict[str, str] = {
    "pull": "#4C72B0",
    "slide": "#55A868",
    "swing": "#DD8452",
    "tilt": "#8172B3",
    "twist": "#C44E52",
}

CHANNEL_COLORS = ("#1f77b4", "#2ca02c", "#d62728")  # x, y, z


def save(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Render in memory, then write atomically: no half-written figure is ever left behind."""
    from ..io.atomic import atomic_write_bytes

    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format=path.suffix.lstrip(".").lower() or "png")
    return atomic_write_bytes(path, buf.getvalue())

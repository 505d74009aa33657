"""The 20 complex sequences of the paper's Table II (56 primitives), in the paper's order."""

from __future__ import annotations

TABLE_II: list[list[str]] = [
    ["tilt", "slide"],
    ["tilt", "pull"],
    ["swing", "slide"],
    ["swing", "pull"],
    ["twist", "pull"],
    ["twist", "slide"],
    ["twist", "tilt", "slide"],
    ["swing", "tilt", "slide"],
    ["swing", "tilt", "pull"],
    ["twist", "tilt", "pull"],
    ["tilt", "twist", "slide"],
    ["tilt", "twist", "pull"],
    ["swing", "swing", "slide"],
    ["swing", "twist", "pull"],
    ["tilt", "swing", "slide"],
    ["tilt", "swing", "pull"],
    ["twist", "swing", "slide"],
    ["twist", "swing", "pull"],
    ["twist", "tilt", "swing", "pull"],
    ["swing", "tilt", "twist", "slide"],
]

VALIDATION: tuple[int, ...] = (1, 5, 10, 14, 16)
"""1-based numbers of the sequences starred in Table II: the feedback experiment's validation set."""

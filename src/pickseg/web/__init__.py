"""The review-and-correct web page (``pickseg serve``): see, fix and save segmentations.

``create_app(DIR)`` builds the FastAPI application; the front end is plain HTML/JS/CSS in
``static/`` with Plotly.js served from the installed ``plotly`` package (no build step, no CDN).
"""

from __future__ import annotations

__all__ = ["create_app"]


def create_app(*args, **kwargs):
    """See :func:`pickseg.web.app.create_app` (imported lazily: FastAPI is an optional extra)."""
    from .app import create_app as _create

    return _create(*args, **kwargs)

"""The dataset's Table II-style evaluation, run for the page and shown there.

The evaluation runner writes its report, metrics and box plot into an output folder; the page
gives it a temporary one and reads the three back, so evaluating from the page leaves nothing
behind in the served directory (the promise: only sidecars and the feedback store are written).
"""

from __future__ import annotations

import base64
import json
import tempfile
from pathlib import Path

import numpy as np

from ..errors import PicksegError

MAX_METHODS = 8


def evaluate(ws, methods: list[tuple[str, dict]]) -> dict:
    """Evaluate the served directory (train/ + test/) with each (method, params) pair."""
    from ..evaluate import MethodSpec, evaluate_dataset

    if not methods or len(methods) > MAX_METHODS:
        raise PicksegError(None, f"choose 1 to {MAX_METHODS} methods to evaluate")
    specs, labels = [], set()
    for name, params in methods:
        full = ws.methods.params(name, params, corrections=False)
        label = name if name != "llm" else f"llm:{full.get('approach', 'C')}"
        if label in labels:
            raise PicksegError(None, f"{label} is listed twice")
        labels.add(label)
        specs.append(MethodSpec(name=name, params=full, label=label))
    with tempfile.TemporaryDirectory(prefix="pickseg-serve-eval-") as tmp:
        out = Path(tmp)
        with ws.evaluation_lock:
            result = evaluate_dataset(ws.root.path, specs, out, progress=False, plots=False,
                                      options=ws.options, within=ws.root.path)
            boxplot = _boxplot(result, out / "boxplot.png")
        return {
            "methods": [s.label for s in specs],
            "report_md": _read_text(out / "report.md").replace(str(ws.root.path), ws.root.path.name),
            "metrics": json.loads(_read_text(out / "metrics.json") or "{}"),
            "boxplot_png": _data_url(boxplot),
            "failures": [f"{f.method}: {f.recording}: {f.error}" for f in result.failures],
        }


def _boxplot(result, path: Path) -> Path:
    """Fig. 3 only: the per-recording velocity plots are skipped, the page draws those itself."""
    from ..plots import boundary_boxplot

    errors = {m.title: np.array([e for s in result.scores[m.label].values() for e in s["boundary_errors_s"]])
              for m in result.methods}
    return boundary_boxplot(errors, path)


def _read_text(path: Path) -> str:
    return path.read_text(encoding="utf-8") if path.is_file() else ""


def _data_url(path: Path) -> str | None:
    if not path.is_file():
        return None
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")

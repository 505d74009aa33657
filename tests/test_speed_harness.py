"""The whole-process measurement of benchmarks/speed.py reports the child's own time and memory."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from speed import run_process  # noqa: E402


def test_run_process_measures_the_child_not_the_parent():
    ballast = np.ones(40_000_000)  # 305 MiB in this process must not show in the child's peak
    small = run_process([sys.executable, "-c", "pass"])
    big = run_process([sys.executable, "-c", "import numpy as np; a = np.ones(25_000_000); a.sum()"])
    assert small["peak_mib"] < 150 < 190 < big["peak_mib"] < 400
    assert big["cpu_s"] > 0 and big["wall_s"] >= big["cpu_s"] * 0.2
    del ballast


def test_run_process_reports_failure():
    with pytest.raises(RuntimeError, match="failed"):
        run_process([sys.executable, "-c", "raise SystemExit(3)"])

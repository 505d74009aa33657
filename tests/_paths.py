"""Where the shared real recordings are: beside the repository (as CI lays them out), or as
PICKSEG_SHARED says."""

from __future__ import annotations

import os
from pathlib import Path

_candidates = [Path(os.environ["PICKSEG_SHARED"])] if os.environ.get("PICKSEG_SHARED") else []
_candidates += [Path(__file__).resolve().parents[2] / "shared", Path("/work/shared")]
SHARED = next((p for p in _candidates if (p / "data" / "csrl-hmu-ur").is_dir()), _candidates[0])
REAL_DATA = SHARED / "data" / "csrl-hmu-ur"
PNP_MOCAP = SHARED / "data" / "pnp-mocap"  # real mocap with the annotators' own labels and gaps

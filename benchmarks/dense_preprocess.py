"""The authors' notebook's preprocessing as one process: dense N×M Nadaraya–Watson, then velocities.

    .venv/bin/python benchmarks/dense_preprocess.py RECORDING.mat OUT.csv

The reference side of ``speed.py``'s whole-process comparison; it writes the same velocity table
as ``pickseg preprocess RECORDING -o OUT.csv``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv: list[str]) -> int:
    from speed import preprocess_dense

    from pickseg.io import load_recording
    from pickseg.io.velocity import velocity_csv_text
    from pickseg.types import Motion

    rec = load_recording(argv[0])
    p, q, v, w = preprocess_dense(rec)
    import numpy as np

    motion = Motion(t=np.arange(len(p)) / 20.0, v=v, w=w, rate_hz=20.0)
    Path(argv[1]).write_text(velocity_csv_text(motion))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

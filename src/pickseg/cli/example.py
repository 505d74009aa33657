"""``pickseg example [OUT]``: write the small recording the README's quickstart uses."""

from __future__ import annotations

import argparse
from pathlib import Path

EPILOG = """\
The recording is a 5.6 s synthetic demonstration at 500 Hz (twist, then tilt, then pull) from
pickseg's generator, in the lab logger's layout (t N×1, x N×7), with its labels sidecar
NAME.labels.json. It ships inside the package, so it is the same on every machine.

examples:
  pickseg example                      # writes demo.mat and demo.labels.json here
  pickseg segment demo.mat
  pickseg example demo.csv             # the same recording as CSV (t,px,py,pz,qw,qx,qy,qz)
  pickseg example base.mat --base-frame
  pickseg segment base.mat             # warns: the poses look logged in the robot's base frame
"""

# where the robot's base frame sees {F} in --base-frame: 0.5 m out, tool pointing down
BASE_ORIGIN = (0.45, -0.25, 0.30)
BASE_QUAT = (0.7071068, 0.0, 0.0, 0.7071068)  # 90° about z (normalised when read)


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Write pickseg's example recording (and its labels) to try the commands on.")
    p.add_argument("out", nargs="?", default="demo.mat", metavar="OUT",
                   help="file to write: .mat (default demo.mat), .csv or .npz; NAME.labels.json goes beside it")
    p.add_argument("--base-frame", action="store_true",
                   help=f"express the poses as a UR logger would, in the robot's base frame ({{F}} at "
                        f"{', '.join(map(str, BASE_ORIGIN))} m, turned 90° about z): try --frame on it")
    p.add_argument("--force", action="store_true", help="overwrite OUT and its labels if they exist")
    return p


def example_recording(base_frame: bool = False):
    """The packaged example as a (raw, unrepaired) Recording and its labels sidecar text."""
    import io
    from importlib import resources

    import numpy as np
    import scipy.io

    from ..types import Recording

    data = resources.files("pickseg.data")
    raw = scipy.io.loadmat(io.BytesIO((data / "demo.mat").read_bytes()))
    t, x = raw["t"].reshape(-1), np.asarray(raw["x"], float)
    p, q = x[:, :3], x[:, 3:]
    if base_frame:
        from ..preprocess.quaternion import qmul, to_matrix

        quat = np.array(BASE_QUAT) / np.linalg.norm(BASE_QUAT)
        p = p @ to_matrix(quat).T + np.array(BASE_ORIGIN)
        q = qmul(np.broadcast_to(quat, q.shape), q)
    return Recording(t, p, q), (data / "demo.labels.json").read_text(encoding="utf-8")


def run(args: argparse.Namespace) -> int:
    from ..errors import PicksegError
    from ..io import labels_path
    from ..io.atomic import atomic_write_bytes, atomic_write_text
    from ..synth.dataset import recording_bytes

    out = Path(args.out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in ("mat", "csv", "npz"):
        raise PicksegError(out, "the example is written as .mat, .csv or .npz: give OUT one of these endings")
    side = labels_path(out)
    rec, labels = example_recording(args.base_frame)
    for path, text in ((out, None), (side, labels)):
        if path.exists() and not args.force and not (text is not None and _same_text(path, text)):
            raise PicksegError(path, "exists; pass --force to overwrite it")
    atomic_write_bytes(out, recording_bytes(rec, fmt))
    atomic_write_text(side, labels)
    frame = " in the robot's base frame" if args.base_frame else ""
    print(f"wrote {out} ({rec.duration:.1f} s at 500 Hz{frame}: twist, tilt, pull) and {side}")
    print(f"next: pickseg segment {out}")
    return 0


def _same_text(path: Path, text: str) -> bool:
    try:
        return path.read_text(encoding="utf-8") == text
    except (OSError, UnicodeDecodeError):
        return False

"""Write the README's robot-log example: one demonstration as a ROS 1 bag and a UR RTDE log.

    python scripts/example_bag.py example/

writes ``example/pick.bag`` (geometry_msgs/PoseStamped on /tcp_pose, 500 Hz, beside an unrelated
/gripper/status topic) and ``example/pick_rtde.csv`` (ur_rtde's recorder layout), both holding a
synthetic twist, tilt, pull demonstration (pickseg.synth, seed 4), and ``example/truth.json``,
what it is made of (kept apart from the recordings, so that pickseg has to segment them itself).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from pickseg.io.rosbag_write import write_pose_bag
from pickseg.preprocess.quaternion import to_rotvec
from pickseg.synth import generate

LABELS = ["twist", "tilt", "pull"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path, help="folder to write into (created; existing files are kept)")
    ap.add_argument("--seed", type=int, default=4)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rec, truth = generate(LABELS, seed=args.seed)
    bag = args.out / "pick.bag"
    if bag.exists():
        print(f"{bag} exists; remove it to write it again", file=sys.stderr)
        return 1
    t = rec.t - rec.t[0]
    write_pose_bag(bag, t, rec.p, rec.q, storage="ros1", topic="/tcp_pose",
                   extra={"/gripper/status": ["open", "closing", "closed", "open"]})
    rtde = args.out / "pick_rtde.csv"
    rows = np.column_stack([1000.0 + t, rec.p, to_rotvec(rec.q)])  # the controller's clock
    header = "timestamp," + ",".join(f"actual_TCP_pose_{i}" for i in range(6))
    rtde.write_text(header + "\n" + "\n".join(",".join(f"{v:.9f}" for v in row) for row in rows) + "\n")
    (args.out / "truth.json").write_text(json.dumps(
        {"segments": [{"label": lab, "start_s": round(a, 3), "end_s": round(b, 3)} for lab, a, b in truth]},
        indent=1) + "\n")
    print(f"wrote {bag}, {rtde} and {args.out / 'truth.json'}: {' → '.join(LABELS)}, {t[-1]:.2f} s, {len(t)} poses")
    return 0


if __name__ == "__main__":
    sys.exit(main())

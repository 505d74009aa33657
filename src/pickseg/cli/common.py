"""Options and helpers shared by several commands."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_input_args(p: argparse.ArgumentParser) -> None:
    """Options that say how a recording becomes a velocity series."""
    g = p.add_argument_group("input and preprocessing")
    g.add_argument("--input", choices=["auto", "pose", "velocity"], default="auto",
                   help="pose recording (.mat/.csv/.npz) or the paper's velocity table (CSV with "
                        "p_1..w_3); auto tells them apart by the CSV header (default)")
    g.add_argument("--rate", type=float, default=20.0, metavar="HZ",
                   help="processed sample rate (default 20, the paper's)")
    g.add_argument("--sigma", type=float, default=0.1, metavar="S",
                   help="Gaussian kernel width in seconds (default 0.1, the authors' notebook)")
    g.add_argument("--frame", default=None, metavar="SPEC",
                   help="re-express poses logged in the robot base frame in {F}: 'initial' (first "
                        "pose is {F}), 'px,py,pz,qw,qx,qy,qz', or a JSON file with origin and quat")
    g.add_argument("--topic", default=None, metavar="NAME",
                   help="ROS bag: the pose topic to read (PoseStamped, TransformStamped or tf); "
                        "may be left out when the bag has exactly one pose topic")
    g.add_argument("--frames", default=None, metavar="PARENT,CHILD",
                   help="ROS bag: the transform to read from a tf topic (e.g. base_link,tool0)")


def warn(message: str) -> None:
    print(f"pickseg: warning: {message}", file=sys.stderr)


def load_motion(path: str | Path, args: argparse.Namespace):
    """Load and preprocess one input per the shared options, printing repairs as one line."""
    from ..io import load_motion as _load

    motion = _load(path, input=getattr(args, "input", "auto"), rate_hz=args.rate,
                   sigma_s=args.sigma, frame=getattr(args, "frame", None),
                   topic=getattr(args, "topic", None), frames=getattr(args, "frames", None))
    if motion.repairs:
        warn(f"{path}: repaired " + "; ".join(motion.repairs))
    for advice in motion.advice:
        warn(f"{path}: {advice}")
    return motion

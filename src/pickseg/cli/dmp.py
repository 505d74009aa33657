"""``pickseg dmp RECORDING --out DIR``: one Cartesian DMP per segment, and the motion reproduced."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_input_args, input_options, warn

DESCRIPTION = """\
Learn one Cartesian dynamic movement primitive (DMP; movement_primitives' CartesianDMP) per
segment of a demonstration, chain them, and reproduce the whole motion. Each primitive starts
from the pose and velocity the previous one ended with, so the chain is continuous at the joins.

The segmentation comes from, in this order: --segments FILE.json (the JSON 'pickseg segment'
writes), --method M (segments the recording now), the recording's NAME.labels.json, or the
default method. DMPs are learned from the recording's own poses at its own rate, in its own frame
(--frame only changes how it is segmented), so the reproduction can go back to the robot.

Writes to DIR:
  NAME.dmp.json           per primitive: label, times, start and goal poses, forcing-term
                          weights, DMP parameters, reproduction error, scale
  NAME.reproduction.csv   the reproduced trajectory, t,px,py,pz,qw,qx,qy,qz at the original rate
                          (a recording pickseg reads: plot it, segment it, send it to a robot);
                          with --scale/--goal, the changed motion
  NAME.dmp.png            demonstration against reproduction, per channel
and prints each primitive's reproduction error (RMS position in mm, orientation in degrees).
"""

EPILOG = """\
changing parts of the motion:
  --scale twist=1.5    every twist turns 1.5 times as far (a pull or slide travels that much
                       further); the other primitives move as demonstrated from where the
                       changed one ends (their start and goal shift and turn with it)
  --scale 2=0.5        the second segment (numbered from 1, as printed) at half its displacement
  --goal 3=0.42,0.05,0.31
                       the third primitive ends at that position (m, the recording's frame);
                       append ,qw,qx,qy,qz to set its final orientation too

examples:
  pickseg dmp demo.mat --out prims/                     # segments from demo.labels.json
  pickseg dmp run.bag --out prims/ --method examples    # a ROS bag, segmented now
  pickseg dmp run.bag --out prims/ --segments seg/run.json --scale twist=1.5
  pickseg dmp ur_log.csv --out prims/ --scale 1=0.8 --scale pull=1.2
"""


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recording", metavar="RECORDING",
                   help="pose recording (.mat, .csv, .npz, UR RTDE log, ROS bag or bag folder)")
    p.add_argument("-o", "--out", metavar="DIR", required=True, help="folder for the DMPs, reproduction and plot")
    src = p.add_argument_group("segmentation")
    src.add_argument("--segments", metavar="FILE.json", default=None,
                     help="a segmentation written by 'pickseg segment --format json'")
    src.add_argument("--method", metavar="M", default=None,
                     help="segment the recording with method M (rules, examples, guided, llm)")
    src.add_argument("--examples", metavar="DIR", default=None, help="labelled recordings to fit --method on")
    src.add_argument("--instruction", metavar="TEXT", default=None, help="--method guided: the sentence")
    edit = p.add_argument_group("changing parts of the motion")
    edit.add_argument("--scale", action="append", default=[], metavar="LABEL=FACTOR",
                      help="scale a primitive's displacement (LABEL: every segment so labelled; "
                           "a number: that segment, 1-based); repeatable")
    edit.add_argument("--goal", action="append", default=[], metavar="LABEL=PX,PY,PZ[,QW,QX,QY,QZ]",
                      help="move one primitive's goal (by label when unique, or segment number); repeatable")
    dmp = p.add_argument_group("primitives")
    dmp.add_argument("--weights-per-s", type=float, default=10.0, metavar="N",
                     help="forcing-term basis functions per second of a segment (default 10, at least 10)")
    dmp.add_argument("--smooth", type=float, default=0.02, metavar="S",
                     help="Gaussian kernel (s) taking sensor noise out of the poses before learning "
                          "(default 0.02; 0 learns the poses as logged); errors are always measured "
                          "against the poses as logged")
    dmp.add_argument("--no-plot", action="store_true", help="skip the figure")
    add_input_args(p)
    return p


def _segmentation(args, rec_path: Path, motion):
    """The segmentation to cut at and a description of where it came from."""
    from .. import io
    from ..errors import PicksegError
    from .plot import read_segmentation

    if args.segments:
        seg = read_segmentation(Path(args.segments), len(motion), motion.rate_hz)
        return seg, {"source": "file", "file": Path(args.segments).name, "method": seg.method}
    if not args.method:
        truth = io.read_labels(io.labels_path(rec_path), len(motion), motion.rate_hz)
        if truth is not None:
            return truth, {"source": "labels", "file": io.labels_path(rec_path).name, "method": "truth"}
    from ..segmenters import DEFAULT_METHOD, get_segmenter

    method = args.method or DEFAULT_METHOD
    params = {"instruction": args.instruction} if method == "guided" else {}
    try:
        segmenter = get_segmenter(method, **params)
    except (ValueError, TypeError) as exc:
        raise PicksegError(None, str(exc)) from None
    examples = io.load_examples(args.examples, input_options(args)) if args.examples else []
    from ..segmenters.builtin_cache import fit_segmenter

    seg = fit_segmenter(segmenter, examples).predict(motion)
    return seg, {"source": "method", "method": method}


def _check_poses(path: Path, args) -> None:
    from ..errors import PicksegError

    if args.input == "velocity":
        raise PicksegError(path, "a DMP is learned from poses; a velocity table has none")
    if path.suffix.lower() == ".csv" and path.is_file():
        from ..io.tables import read_table

        if read_table(path).kind() == "velocity":
            raise PicksegError(path, "is a velocity table (p_1…w_3): a DMP is learned from poses")


def run(args: argparse.Namespace) -> int:
    import json

    from .. import __version__
    from ..dmp import DMPSequence
    from ..dmp.edits import parse_goals, parse_scales
    from ..dmp.export import dmp_document, trajectory_csv_text
    from ..errors import PicksegError
    from ..io import atomic_write_text, load_recording
    from ..io.loaders import check_readable, recording_to_motion

    rec_path = check_readable(Path(args.recording))
    out_dir = Path(args.out)
    if out_dir.exists() and not out_dir.is_dir():
        raise PicksegError(out_dir, "--out must be a directory")
    if not args.weights_per_s > 0:
        raise PicksegError(None, f"--weights-per-s must be positive, got {args.weights_per_s:g}")
    if not 0 <= args.smooth <= 1:
        raise PicksegError(None, f"--smooth must be between 0 and 1 s, got {args.smooth:g}")
    _check_poses(rec_path, args)
    name = rec_path.stem if rec_path.is_file() else rec_path.name
    files = {"dmps": f"{name}.dmp.json", "reproduction": f"{name}.reproduction.csv"}
    if not args.no_plot:
        files["plot"] = f"{name}.dmp.png"
    for f in files.values():
        if (out_dir / f).resolve() == rec_path.resolve():
            raise PicksegError(out_dir / f, "is the input recording; refusing to overwrite it")

    opts = input_options(args)
    rec = load_recording(rec_path, topic=opts.topic, frames=opts.frames)
    if rec.repairs:
        warn(f"{rec_path}: repaired " + "; ".join(rec.repairs))
    motion = recording_to_motion(rec, rate_hz=opts.rate_hz, sigma_s=opts.sigma_s, frame=opts.frame)
    for advice in motion.advice:
        warn(f"{rec_path}: {advice}")
    seg, source = _segmentation(args, rec_path, motion)
    try:
        scales = parse_scales(args.scale, seg.labels)
        goals = parse_goals(args.goal, seg.labels)
    except PicksegError as exc:  # name the recording whose segments the option did not fit
        raise PicksegError(rec_path, exc.message) from None

    seq = DMPSequence(weights_per_s=args.weights_per_s, smooth_s=args.smooth).fit(rec, seg)
    changed = seq.reproduce(scales, goals) if (scales or goals) else None
    result = changed if changed is not None else seq.reproduction_

    provenance = {"pickseg": __version__, "command": "dmp", "segmentation": source, "params": seq.get_params(),
                  "input": opts.to_dict(), "repairs": list(rec.repairs)}
    doc = dmp_document(seq, rec_path.name, source, scales, goals, provenance, files, changed)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / files["reproduction"], trajectory_csv_text(result))
    atomic_write_text(out_dir / files["dmps"], json.dumps(doc, indent=1) + "\n")
    if not args.no_plot:
        from ..dmp.plot import plot_reproduction

        plot_reproduction(seq.demonstration_, seq.reproduction_, seq.primitives_, out_dir / files["plot"],
                          changed=changed, title=rec_path.name)

    where = {"labels": f"the labels file {source.get('file')}", "file": f"{source.get('file')}",
             "method": f"method {source.get('method')}"}[source["source"]]
    print(f"{rec_path.name}: {len(seq.primitives_)} primitives (segments from {where}), "
          f"{seq.demonstration_.rate_hz:g} Hz")
    for i, (prim, err) in enumerate(zip(seq.primitives_, seq.errors_)):
        change = f"  scale ×{scales[i]:g}" if i in scales else ""
        change += "  new goal" if i in goals else ""
        if changed is not None:
            (t0, t1), (d0, d1) = doc["primitives"][i]["changed"]["turn_deg"], doc["primitives"][i]["changed"]["travel_mm"]
            change += f"{':' if change else ' '} turn {t0:.1f}° → {t1:.1f}°, travel {d0:.1f} → {d1:.1f} mm"
        print(f"  {i + 1:>2} {prim.label:<10} {prim.first / prim.rate_hz:7.2f}–{prim.last / prim.rate_hz:.2f} s  "
              f"RMS {err.rms_position_mm:.2f} mm  {err.rms_orientation_deg:.2f}°{change}")
    print("wrote " + ", ".join(str(out_dir / f) for f in files.values()))
    return 0

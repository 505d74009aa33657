"""Leave-one-run-out on real, manually segmented human motion (``shared/data/pnp-mocap``).

Nine runs of one person moving an object from a table to a shelf, hand-segmented into the
annotators' own movement units. Each run in turn is segmented by pickseg trained on the other
eight, and scored against its manual segments:

- boundaries: change points (the start of every segment but the first; a gap between two
  labelled segments is a ``none`` segment, so it gives two change points, its start and its
  end), matched one to one within ±0.25 s and ±0.5 s: precision, recall, F1; and the median
  distance from a true change point to the nearest predicted one;
- labels: the Table II rule (a true segment is correct when the predicted segment overlapping
  it most carries its label), over all true segments (``none`` gaps included) and over the
  named ones only.

Beside it: a speed-minima rule (cut where the smoothed hand speed has a minimum; with pauses,
cut at both edges of every pause), pickseg with no labels (built-in Table I examples), the
ablation of each piece of motion evidence, and robustness of the learned model to a test run
time-scaled, rotated, offset or noisier than the training runs.

    .venv/bin/python benchmarks/real/pnp_mocap.py                  # everything, ~1-2 min
    .venv/bin/python benchmarks/real/pnp_mocap.py --only main      # the LORO table only
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))

from pickseg.io import read_label_spans  # noqa: E402
from pickseg.metrics.changepoints import change_points, match_counts, nearest_distances, prf  # noqa: E402
from pickseg.segmenters.motion import combined_speed  # noqa: E402
from pickseg.segmenters.segment_model import EVIDENCE, SegmentModel, Span  # noqa: E402
from pickseg.metrics import segment_marks  # noqa: E402
from pickseg.types import NONE, Segment, Segmentation  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "pnp-mocap"
TOLERANCES = (0.25, 0.5)


def load_run(path: Path, transform=None, tempo: float = 1.0):
    """(motion, spans) of one run; ``transform`` changes the Recording (frame, noise),
    ``tempo`` > 1 plays it slower (time stamps and labels stretched)."""
    from pickseg.io import load_recording
    from pickseg.preprocess import preprocess

    rec = load_recording(path)
    rec = replace(rec, t=rec.t * tempo)
    if transform is not None:
        rec = transform(rec)
    motion = preprocess(rec)
    spans = [(lab, a * tempo, b * tempo) for lab, a, b in read_label_spans(path)]
    truth = Segmentation.from_times(spans, len(motion), motion.rate_hz)  # gaps become none, as read_labels
    return motion, [Span(s.label, s.start, s.end) for s in truth.segments]


def score_run(truth: list[Span], pred: list[tuple[str, int, int]], rate: float) -> dict:
    tc = change_points([s.start / rate for s in truth])
    pc = change_points([a / rate for _, a, _ in pred])
    out = {f"cp{tol}": match_counts(tc, pc, tol) for tol in TOLERANCES}
    out["dist"] = nearest_distances(tc, pc).tolist()
    n = truth[-1].end + 1
    as_seg = lambda spans: Segmentation([Segment(lab, a, b) for lab, a, b in spans], n, rate)  # noqa: E731
    t_seg = as_seg([(s.label, s.start, s.end) for s in truth])
    marks = list(zip(t_seg.labels, segment_marks(t_seg, as_seg(pred))))  # the Table II rule
    out["marks"] = marks
    return out


def pool(scores: list[dict]) -> dict:
    res = {}
    for tol in TOLERANCES:
        tp, fp, fn = (sum(s[f"cp{tol}"][i] for s in scores) for i in range(3))
        res[f"cp{tol}"] = prf(tp, fp, fn)
    d = np.concatenate([s["dist"] for s in scores])
    res["median_s"] = float(np.median(d))
    marks = [m for s in scores for m in s["marks"]]
    named = [ok for lab, ok in marks if lab != NONE]
    res["labels_all"] = (sum(ok for _, ok in marks), len(marks))
    res["labels_named"] = (sum(named), len(named))
    units = [ok for lab, ok in marks if lab not in (NONE, "idle")]
    res["labels_units"] = (sum(units), len(units))
    return res


def minima_rule(motion, prominence: float = 0.1, pause_level: float | None = None,
                min_pause_s: float = 0.4) -> list[tuple[str, int, int]]:
    """The baseline: smooth the hand speed, cut at its minima; with ``pause_level``, a pause
    (speed below that share of the peak for ``min_pause_s``) is cut at both of its edges."""
    from scipy.ndimage import gaussian_filter1d
    from scipy.signal import find_peaks

    v = np.linalg.norm(motion.v, axis=1)
    s = gaussian_filter1d(v, 1.0) / max(np.percentile(v, 98), 1e-9)
    cuts = set(find_peaks(-s, prominence=prominence)[0].tolist())
    if pause_level is not None:
        quiet = np.r_[False, s < pause_level, False].astype(np.int8)
        edges = np.flatnonzero(np.diff(quiet))
        for a, b in zip(edges[::2], edges[1::2]):
            if (b - a) / motion.rate_hz >= min_pause_s and a > 0 and b < len(s):
                cuts = {c for c in cuts if not a <= c < b} | {int(a), int(b)}
    bounds = [0, *sorted(c for c in cuts if 0 < c < len(s)), len(s)]
    return [("move", a, b - 1) for a, b in zip(bounds[:-1], bounds[1:])]


def loro(runs, make=lambda: SegmentModel(), test_runs=None) -> tuple[dict, list]:
    """Leave-one-run-out: fit on all runs but one, decode that one (or its ``test_runs`` variant)."""
    scores, preds = [], []
    for i, (name, motion, spans) in enumerate(runs):
        model = make().fit([(m, s) for j, (_, m, s) in enumerate(runs) if j != i])
        tm, ts = (motion, spans) if test_runs is None else test_runs[i][1:]
        pred = model.decode(tm)
        scores.append(score_run(ts, pred, tm.rate_hz))
        preds.append((name, pred))
    return pool(scores), preds


def user_path_scores(paths) -> dict:
    """What a user runs: ``get_segmenter("examples").fit(load_examples(other runs))`` — the same
    as ``pickseg segment RUN --examples FOLDER`` — scored against ``read_labels``."""
    from pickseg.io import load_motion, read_labels
    from pickseg.segmenters import get_segmenter
    from pickseg.io import load_examples

    scores = []
    for test in paths:
        seg = get_segmenter("examples").fit(load_examples([p for p in paths if p != test]))
        motion = load_motion(test)
        truth = read_labels(test, len(motion), motion.rate_hz)
        pred = seg.predict(motion)
        scores.append(score_run([Span(s.label, s.start, s.end) for s in truth.segments],
                                [(s.label, s.start, s.end) for s in pred.segments], motion.rate_hz))
    return pool(scores)


def builtin_scores(runs) -> dict:
    """pickseg with no labels (the default method on its built-in Table I examples): boundaries only."""
    from pickseg.segmenters import get_segmenter

    seg = get_segmenter("examples").fit()
    scores = []
    for _, motion, spans in runs:
        pred = seg.predict(motion)
        scores.append(score_run(spans, [(s.label, s.start, s.end) for s in pred.segments], motion.rate_hz))
    return pool(scores)


def row(name: str, r: dict, labels: bool = True) -> str:
    a, b = r["cp0.25"], r["cp0.5"]
    la = "{}/{} ({:.0%})".format(*r["labels_all"], r["labels_all"][0] / r["labels_all"][1]) if labels else "—"
    ln = "{}/{} ({:.0%})".format(*r["labels_named"], r["labels_named"][0] / r["labels_named"][1]) if labels else "—"
    return (f"| {name} | {a['precision']:.2f} / {a['recall']:.2f} / **{a['f1']:.2f}** | "
            f"{b['precision']:.2f} / {b['recall']:.2f} / **{b['f1']:.2f}** | {r['median_s']:.2f} | {la} | {ln} |")


HEADER = ("| method | ±0.25 s P / R / F1 | ±0.5 s P / R / F1 | median dist (s) | labels, all | labels, named |\n"
          "|---|---|---|---|---|---|")


def rotation(deg: float, axis) -> "object":
    from pickseg.preprocess import Frame
    from pickseg.preprocess.quaternion import from_axis_angle

    q = from_axis_angle(np.asarray(axis, float)[None], np.deg2rad([deg]))[0]
    return Frame(np.array([0.5, -1.0, 0.3]), q).apply


def noisy(sd_m: float, sd_rad: float, seed: int = 0):
    from pickseg.preprocess.quaternion import from_axis_angle, qmul, qnormalize

    def f(rec):
        rng = np.random.default_rng(seed)
        p = rec.p + rng.normal(0, sd_m, rec.p.shape)
        dq = from_axis_angle(rng.normal(size=(len(rec.q), 3)), np.abs(rng.normal(0, sd_rad, len(rec.q))))
        return replace(rec, p=p, q=qnormalize(qmul(dq, rec.q)))
    return f


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--only", choices=["main", "ablation", "robustness"], default=None)
    ap.add_argument("--predictions", action="store_true", help="print each run's predicted segments")
    args = ap.parse_args(argv)
    paths = sorted(args.data.glob("*.csv"))
    t0 = time.perf_counter()
    runs = [(p.stem, *load_run(p)) for p in paths]
    if args.only in (None, "main"):
        print(f"## Leave-one-run-out, {len(runs)} runs of {args.data.name}\n")
        print(HEADER)
        res, preds = loro(runs)
        print(row("pickseg (examples: the other 8 runs)", res))
        print(row("… the same through load_examples + ExamplesSegmenter", user_path_scores(paths)))
        units = "{}/{}".format(*res["labels_units"])
        kept, _ = loro(runs, lambda: SegmentModel(name_pauses=None))
        print(row("pickseg, rests left none (name_pauses=None)", kept))
        for name, kw in (("speed minima", {}), ("speed minima + pauses", {"pause_level": 0.08})):
            sc = [score_run(s, minima_rule(m, **kw), m.rate_hz) for _, m, s in runs]
            print(row(f"{name} (baseline)", pool(sc), labels=False))
        print(row("pickseg with no labels (built-in examples)", builtin_scores(runs), labels=False))
        print(f"\npickseg's movement units (named segments other than idle) named right: {units}")
        if args.predictions:
            for name, pred in preds:
                print(f"- {name}: " + ", ".join(f"{lab} {a / 20:.2f}-{(b + 1) / 20:.2f}" for lab, a, b in pred))
    if args.only in (None, "ablation"):
        print("\n## Ablation: one piece of evidence left out (leave-one-run-out)\n")
        print(HEADER)
        for off in EVIDENCE:
            res, _ = loro(runs, lambda off=off: SegmentModel(disabled=(off,)))
            print(row(f"without {off}", res))
        res, _ = loro(runs, lambda: SegmentModel(transition_weight=0.0))
        print(row("without the learned order (transitions)", res))
        res, _ = loro(runs, lambda: SegmentModel(frame_search=(0.0,)))
        print(row("without the search for a turned lab frame", res))
    if args.only in (None, "robustness"):
        print("\n## Robustness: the test run changed, the model trained on the other 8 as they are\n")
        print(HEADER)
        variants = {
            "tempo 0.8× (faster)": dict(tempo=0.8), "tempo 1.25× (slower)": dict(tempo=1.25),
            "lab frame turned 20° about the vertical, offset": dict(transform=rotation(20, [0, 0, 1])),
            "lab frame turned 90° about the vertical, offset": dict(transform=rotation(90, [0, 0, 1])),
            "lab frame tilted 20° about x, offset": dict(transform=rotation(20, [1, 0, 0])),
            "noise 3 mm, 1°": dict(transform=noisy(0.003, np.deg2rad(1.0))),
        }
        for name, kw in variants.items():
            test = [(p.stem, *load_run(p, **kw)) for p in paths]
            res, _ = loro(runs, test_runs=test)
            print(row(name, res))
        from pickseg.segmenters.segment_model import _yawed

        mirrored = [(n, _yawed(m, 30.0, np.array([0.0, 0.0, 1.0]), mirrored=True), s) for n, m, s in runs]
        res, _ = loro(runs, test_runs=mirrored)
        print(row("mirrored (the other hand) and turned 30°", res))
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

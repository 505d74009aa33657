"""Speed and memory (issues 4.4 and 5.5): preprocessing against the dense form, scaling, throughput.

1. Preprocessing a 120 s, 500 Hz recording (whole process: kernel regression of p and q,
   renormalisation, velocities) with pickseg's truncated Nadaraya–Watson against the dense form
   of the authors' notebook (``nadaraya_watson_dense``: every grid point against every sample),
   and the largest relative difference of their outputs.
2. Scaling: 1, 10 and 60 minute recordings, each loaded, preprocessed and segmented by the
   default method in a fresh subprocess that reports its wall times and peak RSS
   (``resource.getrusage(RUSAGE_SELF).ru_maxrss``).
3. Throughput: recordings (the 20 Table II sequences, from raw poses) segmented per second per method.
4. Whole processes, as a user runs them (start-up, imports, reading the file, the built-in model from
   its cache, writing the answer): ``pickseg segment`` on one small recording with the default method
   against ``rules``; on an hour at 500 Hz from .mat and from CSV; on a 200 MB CSV of 1.6 M rows.
   Wall and CPU seconds and peak resident memory of the process itself (``os.wait4``'s rusage).

    .venv/bin/python benchmarks/speed.py            # about 3 minutes on 2 cores
    .venv/bin/python benchmarks/speed.py --minutes 1 10   # a shorter scaling table
    .venv/bin/python benchmarks/speed.py --only processes # section 4 alone
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import markdown  # noqa: E402

DENSE_BLOCK = 200  # grid rows per dense call: same arithmetic as one N×M matrix, without 3 GB of RAM


def _dense(t, y, grid, sigma):
    from pickseg.preprocess import nadaraya_watson_dense

    return np.vstack([nadaraya_watson_dense(t, y, grid[i : i + DENSE_BLOCK], sigma)
                      for i in range(0, len(grid), DENSE_BLOCK)])


def preprocess_dense(rec, rate_hz: float = 20.0, sigma_s: float = 0.1):
    """:func:`pickseg.preprocess.preprocess` with the dense kernel sums (the reference)."""
    from pickseg.preprocess import angular_velocity, linear_velocity
    from pickseg.preprocess.quaternion import make_continuous, qnormalize

    t = rec.t - rec.t[0]
    dt = 1.0 / rate_hz
    grid = np.arange(int(np.floor(t[-1] * rate_hz + 1e-9)) + 1) * dt
    p = _dense(t, rec.p, grid, sigma_s)
    q = qnormalize(_dense(t, make_continuous(rec.q)[0], grid, sigma_s))
    return p, q, linear_velocity(p, dt), angular_velocity(q, dt)


def _timed(fn, repeat: int):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_dense(seconds: float = 120.0) -> str:
    from longrec import long_recording

    from pickseg.preprocess import preprocess

    rec, _ = long_recording(seconds, seed=1)
    fast_s, m = _timed(lambda: preprocess(rec), 5)
    dense_s, (p, q, v, w) = _timed(lambda: preprocess_dense(rec), 1)
    rel = {name: float(np.max(np.abs(a - b)) / np.max(np.abs(b)))
           for name, a, b in (("p", m.p, p), ("q", m.q, q), ("v", m.v, v), ("w", m.w, w))}
    rows = [["pickseg (truncated at 6σ)", f"{fast_s:.3f}", "1.0"],
            ["dense N×M (authors' notebook)", f"{dense_s:.3f}", f"{dense_s / fast_s:.0f}× slower"]]
    return (f"### Preprocessing a {seconds:.0f} s recording ({len(rec)} samples at 500 Hz → {len(m)} at 20 Hz)\n\n"
            + markdown(["kernel sums", "seconds (best of runs)", "relative"], rows)
            + "\n\nlargest relative difference, max|fast − dense| / max|dense|: "
            + ", ".join(f"{k} {v:.1e}" for k, v in rel.items()) + "\n")


def bench_processes(seconds: float = 120.0) -> str:
    """The same 120 s preprocessing as whole processes: ``pickseg preprocess`` against the dense
    script, start-up, imports, loading and writing the CSV included."""
    from longrec import long_recording

    from pickseg.synth.dataset import recording_bytes

    rec, _ = long_recording(seconds, seed=1)
    here = Path(__file__).resolve().parent
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rec.mat"
        path.write_bytes(recording_bytes(rec, "mat"))
        runs = {"pickseg preprocess": [sys.executable, "-m", "pickseg", "preprocess", str(path), "-o", f"{tmp}/fast.csv"],
                "dense script (authors' notebook)": [sys.executable, str(here / "dense_preprocess.py"), str(path),
                                                     f"{tmp}/dense.csv"]}
        times = {}
        for name, cmd in runs.items():
            best = np.inf
            for _ in range(3 if name.startswith("pickseg") else 1):
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True)
                best = min(best, time.perf_counter() - t0)
            times[name] = best
        fast = np.loadtxt(f"{tmp}/fast.csv", delimiter=",", skiprows=1)
        dense = np.loadtxt(f"{tmp}/dense.csv", delimiter=",", skiprows=1)
    rel = float(np.max(np.abs(fast - dense)[:, 1:]) / np.max(np.abs(dense[:, 1:])))
    f = times["pickseg preprocess"]
    rows = [[k, f"{v:.2f}", "1.0" if v == f else f"{v / f:.1f}× slower"] for k, v in times.items()]
    return (f"### The same as whole processes ({seconds:.0f} s recording, .mat in → velocity CSV out)\n\n"
            + markdown(["process", "wall s (best of runs)", "relative"], rows)
            + f"\n\nlargest relative difference of the two CSVs (velocity columns): {rel:.1e}\n")


CHILD = r"""
import json, resource, sys, time
def hwm_kb():
    return next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM"))
t0 = time.perf_counter()
from pickseg.io import load_recording
from pickseg.preprocess import preprocess
from pickseg.segmenters import get_segmenter
t_import = time.perf_counter() - t0
path = sys.argv[1]
if path == "-":
    print(json.dumps({"import_s": t_import, "maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                      "hwm_kb": hwm_kb()}))
    raise SystemExit
from pickseg.segmenters.builtin_cache import builtin_segmenter
seg = builtin_segmenter(get_segmenter("examples"))  # as the command line: the cached built-in fit
t1 = time.perf_counter(); rec = load_recording(path)
t2 = time.perf_counter(); motion = preprocess(rec)
t3 = time.perf_counter(); out = seg.predict(motion)
t4 = time.perf_counter()
print(json.dumps({"samples": len(rec), "frames": len(motion), "segments": len(out.segments),
                  "load_s": t2 - t1, "preprocess_s": t3 - t2, "segment_s": t4 - t3,
                  "maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "hwm_kb": hwm_kb()}))
"""


def _child(path: str) -> dict:
    """Run CHILD in a fresh process two forks away from this one.

    Linux keeps ``ru_maxrss`` across ``exec`` and a forked child starts with its parent's resident
    set, so a direct child of this (large) process would report *our* peak. ``sh`` forks once more
    (the command is not its last word), and that grandchild starts from the shell's small image.
    """
    cmd = ["/bin/sh", "-c", '"$0" "$@"; exit $?', sys.executable, "-c", CHILD, path]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_scaling(minutes: list[float]) -> str:
    from longrec import long_recording

    from pickseg.synth.dataset import recording_bytes

    base = _child("-")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for mins in minutes:
            rec, _ = long_recording(60.0 * mins, seed=2)
            path = Path(tmp) / f"long_{mins:g}min.mat"
            path.write_bytes(recording_bytes(rec, "mat"))
            r = _child(str(path))
            work = r["preprocess_s"] + r["segment_s"]
            rows.append([f"{mins:g} min", f"{r['samples']:,}", f"{r['frames']:,}", f"{r['load_s']:.2f}",
                         f"{r['preprocess_s']:.2f}", f"{r['segment_s']:.2f}", f"{work:.2f}",
                         f"{1e6 * work / r['samples']:.2f}", f"{r['maxrss_kb'] / 1024:.0f}",
                         f"{r['hwm_kb'] / 1024:.0f}"])
            path.unlink()
    return ("### Scaling: load, preprocess and segment (default method) in a fresh process\n\n"
            + markdown(["recording", "samples (500 Hz)", "frames (20 Hz)", "load s", "preprocess s",
                        "segment s", "preprocess + segment s", "µs per sample", "peak RSS MB (ru_maxrss)",
                        "VmHWM MB"], rows)
            + f"\n\nan idle process that only imports pickseg: peak RSS {base['maxrss_kb'] / 1024:.0f} MB "
              f"(VmHWM {base['hwm_kb'] / 1024:.0f} MB), "
              f"imports {base['import_s']:.2f} s\n")


def bench_throughput(n: int = 20) -> str:
    from bench_data import train_examples
    from peer_methods import ChangePointPeer, DTWWindows

    from pickseg.preprocess import preprocess
    from pickseg.segmenters import get_segmenter
    from pickseg.synth import TABLE_II, simulate

    recs = [simulate(list(seq), np.random.default_rng(np.random.SeedSequence([0, 11, i])))
            for i, seq in enumerate(TABLE_II[:n], start=1)]
    train = train_examples(5, 0)
    methods = {
        "rules": get_segmenter("rules").fit(),
        "examples (default)": get_segmenter("examples").fit(train),
        "guided": get_segmenter("guided", sequence=["pull"]).fit(train),
        "ruptures-KernelCPD + NC": ChangePointPeer("kernel").fit(train),
        "ruptures-Pelt + NC": ChangePointPeer("pelt").fit(train),
        "ClaSP + NC": ChangePointPeer("clasp").fit(train),
        "DTW-1NN": DTWWindows(width_s=0.5).fit(train),
    }
    methods["ClaSP + NC"].breakpoints(preprocess(recs[0].recording), 2)  # numba warm-up, not timed
    rows = []
    for name, seg in methods.items():
        t0 = time.perf_counter()
        for demo in recs:
            motion = preprocess(demo.recording)
            if name == "guided":
                seg.predict(motion, sequence=[lab for lab, _, _ in demo.truth])
            elif getattr(seg, "needs_oracle", False):
                seg.predict(motion, len(demo.truth))
            else:
                seg.predict(motion)
        dt = time.perf_counter() - t0
        rows.append([name, f"{len(recs) / dt:.1f}", f"{1000 * dt / len(recs):.1f}"])
    return (f"### Throughput: {len(recs)} Table II recordings, raw poses → segments, one process, one core\n\n"
            + markdown(["method", "recordings / s", "ms / recording"], rows) + "\n")


WRAP = r"""
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
done = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL)
wall = time.perf_counter() - t0
u = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"rc": done.returncode, "wall_s": wall, "cpu_s": u.ru_utime + u.ru_stime,
                  "peak_mib": u.ru_maxrss / 1024}))
"""


def run_process(cmd: list[str], env: dict | None = None) -> dict:
    """Wall and CPU seconds and peak RSS (MiB) of one command, measured on that process alone.

    A small Python wrapper starts the command and reports its children's rusage: Linux keeps a
    process's peak across ``exec`` and a fork starts from its parent's resident set, so the
    command must be forked from something small, never from this (large) process.
    """
    out = subprocess.run([sys.executable, "-c", WRAP, *cmd], capture_output=True, text=True, env=env)
    lines = out.stdout.strip().splitlines()
    rep = json.loads(lines[-1]) if lines else {"rc": out.returncode}
    if out.returncode != 0 or rep.get("rc") != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({rep.get('rc')}): {out.stderr[-500:]}")
    return {k: rep[k] for k in ("wall_s", "cpu_s", "peak_mib")}


def _best(cmd: list[str], repeat: int, env: dict | None = None) -> dict:
    runs = [run_process(cmd, env) for _ in range(repeat)]
    return {k: min(r[k] for r in runs) for k in runs[0]}


def bench_whole_processes(minutes: float = 60.0, big_csv_rows: int = 1_600_000) -> str:
    """Section 4: what a user waits for, as whole processes."""
    import gc
    import os

    from longrec import long_recording

    from pickseg.synth.dataset import recording_bytes

    pickseg = [sys.executable, "-m", "pickseg", "segment", "--no-progress"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, PICKSEG_HOME=f"{tmp}/home", MPLBACKEND="Agg")
        demo = Path(tmp) / "demo.mat"
        subprocess.run([sys.executable, "-m", "pickseg", "example", str(demo)], check=True, capture_output=True)
        cold = run_process(pickseg + [str(demo)], env)  # the first run fits and caches the built-in model
        one = {m: _best(pickseg + [str(demo), "--method", m], 3, env) for m in ("examples", "rules")}
        ratio = one["examples"]["wall_s"] / one["rules"]["wall_s"]
        rows.append(["one 5.6 s recording (.mat), default method, first run (fits and caches the model)",
                     "", *_fmt(cold), ""])
        for m in ("examples", "rules"):
            rows.append([f"one 5.6 s recording (.mat), {m}" + (" (default)" if m == "examples" else ""),
                         "", *_fmt(one[m]), f"default/rules {ratio:.2f}× (≤ 1.5)" if m == "rules" else ""])
        rec, _ = long_recording(60.0 * minutes, seed=2)
        n = len(rec)
        (Path(tmp) / "hour.mat").write_bytes(recording_bytes(rec, "mat"))
        (Path(tmp) / "hour.csv").write_bytes(recording_bytes(rec, "csv"))
        del rec
        gc.collect()
        for fmt, goal in (("mat", "≤ 3 s, ≤ 440 MiB"), ("csv", "≤ 8 s, ≤ 880 MiB")):
            path = Path(tmp) / f"hour.{fmt}"
            r = _best(pickseg + [str(path)], 2, env)
            rows.append([f"{minutes:g} min at 500 Hz ({n:,} poses) from .{fmt}, default method",
                         f"{path.stat().st_size / 1e6:.0f} MB", *_fmt(r), goal])
            path.unlink()
        # the 200 MB CSV: the same motion logged with 12 decimals
        rec, _ = long_recording(big_csv_rows / 500.0 / 0.98, seed=3)
        rec.t, rec.p, rec.q = rec.t[:big_csv_rows], rec.p[:big_csv_rows], rec.q[:big_csv_rows]
        big = Path(tmp) / "big.csv"
        data = np.column_stack([rec.t, rec.p, rec.q])
        with open(big, "w") as f:
            f.write("t,px,py,pz,qw,qx,qy,qz\n")
            np.savetxt(f, data, delimiter=",", fmt="%.12f")
        del rec, data
        gc.collect()
        r = _best(pickseg + [str(big)], 1, env)
        rows.append([f"a CSV of {big_csv_rows / 1e6:.1f} M rows, default method", f"{big.stat().st_size / 1e6:.0f} MB",
                     *_fmt(r), "< 1 GB"])
    return ("### Whole processes: `pickseg segment FILE` as a user runs it\n\n"
            + markdown(["input", "file", "wall s", "CPU s", "peak RSS MiB", "goal"], rows)
            + "\n\nwall and CPU time and peak RSS of the pickseg process itself (rusage of a small wrapper's child); best of 3 (one file), "
              "2 (an hour) or 1 (200 MB) runs\n")


def _fmt(r: dict) -> list[str]:
    return [f"{r['wall_s']:.2f}", f"{r['cpu_s']:.2f}", f"{r['peak_mib']:.0f}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, nargs="+", default=[1, 10, 60], help="scaling lengths (default 1 10 60)")
    ap.add_argument("--skip", nargs="*", default=[], choices=["dense", "scaling", "throughput", "processes"])
    ap.add_argument("--only", choices=["dense", "scaling", "throughput", "processes"], default=None,
                    help="run one section")
    args = ap.parse_args(argv)
    if args.only:
        args.skip = [s for s in ("dense", "scaling", "throughput", "processes") if s != args.only]
    if "dense" not in args.skip:
        print(bench_dense(), flush=True)
        print(bench_processes(), flush=True)
    if "scaling" not in args.skip:
        print(bench_scaling(args.minutes), flush=True)
    if "throughput" not in args.skip:
        print(bench_throughput(), flush=True)
    if "processes" not in args.skip:
        print(bench_whole_processes(), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

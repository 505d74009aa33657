"""pickseg side by side with ruptures, ClaSP and DTW on the synthetic benchmark (issue 4.4).

For every setting (tier × noise scale) the train set is 5 single-primitive demonstrations per
primitive, the test set the 20 Table II sequences plus 30 random sequences (50 recordings), and
12 disjoint validation sequences pick each peer's free parameter. Every method is trained on the
same examples; change-point peers label their segments with the same nearest-centroid classifier.

    .venv/bin/python benchmarks/peers.py            # the README tables (~7 min on 2 cores, 4 of them the LLM)
    .venv/bin/python benchmarks/peers.py --quick    # 10 test recordings per setting, no llm (~1 min)
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_data import test_cases, train_examples, validation_cases  # noqa: E402
from harness import COLUMNS, evaluate, markdown, row, select  # noqa: E402
from peer_methods import ChangePointPeer, DTWWindows  # noqa: E402

from pickseg.segmenters import get_segmenter  # noqa: E402

SETTINGS = (("realistic", 1.0), ("realistic", 4.0), ("realistic", 16.0), ("hard", 1.0))

GRIDS = {
    "pelt": {"pen": [1.0, 2.0, 5.0, 10.0, 20.0]},
    "clasp": {"window_size": [5, 8, 10], "excl_radius": [3, 5], "k_neighbours": [2]},
    "dtw": {"width_s": [0.5, 1.0, 1.5]},
}


def _warm_clasp() -> float:
    """claspy compiles its kernels with numba on first use (~40 s): pay that outside the timings."""
    import numpy as np

    from pickseg.types import Motion

    rng = np.random.default_rng(0)
    motion = Motion(t=np.arange(200) / 20.0, v=rng.normal(size=(200, 3)), w=rng.normal(size=(200, 3)), rate_hz=20.0)
    t0 = time.perf_counter()
    ChangePointPeer("clasp").breakpoints(motion, 2)
    return time.perf_counter() - t0


def run_setting(tier: str, noise: float, seed: int, n_test: int, llm_n: int) -> tuple[str, list, dict]:
    train = train_examples(5, seed, tier, noise)
    valid = validation_cases(12, seed, tier, noise)
    cases = test_cases(seed, tier, noise, max(0, n_test - 20))[:n_test]
    results, chosen = [], {}

    for name in ("rules", "examples"):
        results.append(evaluate(get_segmenter(name).fit(train), cases))
    guided = get_segmenter("guided", sequence=["pull"]).fit(train)
    results.append(evaluate(guided, cases, note="given the true sequence"))
    if llm_n:
        with tempfile.TemporaryDirectory() as tmp:
            llm = get_segmenter("llm", approach="C", llm="local", no_cache=True,
                                log_path=Path(tmp) / "calls.jsonl").fit(train)
            results.append(evaluate(llm, cases[:llm_n], label="llm C (local SmolLM2)",
                                    note=f"first {llm_n} recordings only"))

    results.append(evaluate(ChangePointPeer("kernel").fit(train), cases, note="given n_bkps"))
    chosen["Pelt"], pelt = select(lambda **p: ChangePointPeer("pelt", **p), GRIDS["pelt"], train, valid)
    results.append(evaluate(pelt, cases, note=f"pen={pelt.pen:g}"))
    chosen["ClaSP"], clasp = select(lambda **p: ChangePointPeer("clasp", **p), GRIDS["clasp"], train, valid)
    results.append(evaluate(clasp, cases, note=f"given n_segments, window={clasp.window_size}"))
    chosen["DTW"], dtw = select(DTWWindows, GRIDS["dtw"], train, valid)
    results.append(evaluate(dtw, cases, note=f"window {dtw.width_s:g} s"))
    title = f"tier {tier}, noise ×{noise:g}: {len(cases)} test recordings, {sum(len(c.truth.segments) for c in cases)} segments"
    return title, results, chosen


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="10 test recordings per setting, no llm")
    ap.add_argument("--llm", type=int, default=5, metavar="N",
                    help="recordings given to the local LLM in the first setting (0: skip; default 5)")
    args = ap.parse_args(argv)
    n_test, llm_n = (10, 0) if args.quick else (50, args.llm)
    if llm_n:
        try:
            import llama_cpp  # noqa: F401
        except ImportError:
            print("(llama_cpp is not installed: the llm row is skipped)")
            llm_n = 0
    print(f"claspy/numba warm-up (excluded from timings): {_warm_clasp():.1f} s\n")
    for i, (tier, noise) in enumerate(SETTINGS):
        title, results, chosen = run_setting(tier, noise, args.seed, n_test, llm_n if i == 0 else 0)
        print(f"### {title}\n")
        print(markdown(COLUMNS, [row(r) for r in results]))
        print(f"\nparameters chosen on 12 validation sequences: {chosen}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

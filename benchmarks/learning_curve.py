"""Learning curve: accuracy with 1, 2, 3 and 5 training examples per primitive (issue 4.4).

Each point averages three disjoint draws of examples (draw d uses the pool indices
d·5 … d·5+k−1, so no draw reuses another's recordings), all tested on the same 50 realistic
recordings (20 Table II sequences + 30 random). Peers keep the parameters the validation set
chose in ``peers.py`` at this setting (Pelt pen 5, DTW window 0.5 s); rules learn nothing and
are the reference line.

    .venv/bin/python benchmarks/learning_curve.py          # about 1 minute on 2 cores
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_data import test_cases, train_examples  # noqa: E402
from harness import evaluate, markdown  # noqa: E402
from peer_methods import ChangePointPeer, DTWWindows  # noqa: E402

from pickseg.segmenters import get_segmenter  # noqa: E402

SIZES = (1, 2, 3, 5)
DRAWS = 3
METHODS = {
    "examples (pickseg default)": lambda: get_segmenter("examples"),
    "guided (true sequence)": lambda: get_segmenter("guided", sequence=["pull"]),
    "ruptures-KernelCPD + NC (n_bkps given)": lambda: ChangePointPeer("kernel"),
    "ruptures-Pelt + NC (pen 5)": lambda: ChangePointPeer("pelt", pen=5.0),
    "DTW-1NN (0.5 s)": lambda: DTWWindows(width_s=0.5),
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tests", type=int, default=50, help="test recordings (default 50)")
    args = ap.parse_args(argv)
    cases = test_cases(args.seed, "realistic", 1.0, max(0, args.tests - 20))[: args.tests]
    pools = {d: train_examples(max(SIZES), args.seed, "realistic", 1.0, offset=d * max(SIZES)) for d in range(DRAWS)}
    n_seg = sum(len(c.truth.segments) for c in cases)
    rules = evaluate(get_segmenter("rules").fit(), cases).summary
    acc_rows, exact_rows = [], []
    for name, make in METHODS.items():
        accs, exacts = [], []
        for k in SIZES:
            a, e = [], []
            for d in range(DRAWS):
                train = [ex for i, ex in enumerate(pools[d]) if i % max(SIZES) < k]
                s = evaluate(make().fit(train), cases).summary
                a.append(s["segment_accuracy"])
                e.append(s["exact_sequences"])
            accs.append(f"{np.mean(a):.1f} ({min(a):.1f}–{max(a):.1f})")
            exacts.append(f"{np.mean(e):.1f}")
        acc_rows.append([name, *accs])
        exact_rows.append([name, *exacts])
    acc_rows.append(["rules (no examples)", *[f"{rules['segment_accuracy']:.1f}"] * len(SIZES)])
    exact_rows.append(["rules (no examples)", *[str(rules["exact_sequences"])] * len(SIZES)])
    header = ["method", *[f"{k} per primitive" for k in SIZES]]
    print(f"### Segment accuracy (%), mean (min–max) of {DRAWS} draws; {len(cases)} recordings, {n_seg} segments\n")
    print(markdown(header, acc_rows))
    print(f"\n### Exact sequences (of {len(cases)}), mean of {DRAWS} draws\n")
    print(markdown(header, exact_rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

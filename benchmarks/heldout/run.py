"""Score pickseg on the independent held-out generator, through the CLI users run.

Per tier and seed it writes a dataset (``generator.write_dataset``), runs

    pickseg evaluate DIR --method examples,rules      (examples fitted on the held-out train/)
    pickseg segment DIR/test --format json --out …    (the default: built-in examples)

and pools every recording's score (``pickseg.metrics``): segment accuracy (Table II rule),
exact sequences, median / p90 boundary error. Then it lists each failed recording with what
the generator drew for it, so a failure can be reproduced from (tier, seed, name).

    .venv/bin/python benchmarks/heldout/run.py                 # 2 tiers × 2 seeds × 30 tests, ~1 min
    .venv/bin/python benchmarks/heldout/run.py --seeds 0 1 2 --random 20 --rate 1000
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from generator import TIERS, TierSpec, write_dataset  # noqa: E402

from pickseg.io import read_labels  # noqa: E402
from pickseg.metrics import score, summarize  # noqa: E402
from pickseg.types import Segmentation  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
METHODS = ("examples", "rules")
BUILTIN = "segment (built-in examples)"
LATE_S = 0.3  # a boundary further than this from every predicted one is listed as a failure


def pickseg(*args: str) -> subprocess.CompletedProcess:
    """Run the pickseg CLI of this checkout; a non-zero exit is a finding, so it is returned."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "pickseg", *args], env=env, capture_output=True, text=True)


def evaluate_scores(data: Path) -> dict[str, dict[str, dict]]:
    """method → recording → score dict, from ``pickseg evaluate``'s metrics.json."""
    proc = pickseg("evaluate", str(data), "--method", ",".join(METHODS), "--no-plots",
                   "--no-progress", "--out", str(data / "eval"))
    if proc.returncode not in (0, 1):
        raise SystemExit(f"pickseg evaluate {data} failed ({proc.returncode}):\n{proc.stderr}")
    doc = json.loads((data / "eval" / "metrics.json").read_text())
    return {m: doc["results"][m]["recordings"] for m in METHODS}


def segment_scores(data: Path) -> dict[str, dict]:
    """recording → score dict of ``pickseg segment`` with no options (the default method)."""
    out = data / "seg"
    proc = pickseg("segment", str(data / "test"), "--format", "json", "--out", str(out))
    if proc.returncode != 0:
        print(f"warning: pickseg segment {data}/test exited {proc.returncode}: {proc.stderr.strip()}",
              file=sys.stderr)
    scores = {}
    for rec in sorted((data / "test").glob("*.mat")):
        pred_path = out / f"{rec.stem}.json"
        if not pred_path.exists():
            continue
        pred = Segmentation.from_dict(json.loads(pred_path.read_text()))
        truth = read_labels(rec, pred.n_samples, pred.rate_hz)
        scores[rec.stem] = score(truth, pred) | {"prediction": pred.to_dict()["segments"]}
    return scores


def failures(tier: str, seed: int, method: str, scores: dict[str, dict], manifest: dict) -> list[dict]:
    """Recordings with a missed segment, a wrong sequence or a boundary further than LATE_S."""
    out = []
    for name, s in scores.items():
        late = [round(e, 2) for e in s["boundary_errors_s"] if e > LATE_S]
        if all(s["marks"]) and s["exact_sequence"] and not late:
            continue
        meta = manifest["recordings"][f"test/{name}"]
        out.append({"tier": tier, "seed": seed, "method": method, "name": name,
                    "truth": s["truth_labels"], "predicted": s["predicted_sequence"],
                    "marks": s["marks"], "late_s": late,
                    "prediction": [(p["label"], p["start_s"], p["end_s"]) for p in s["prediction"]],
                    "onsets_s": meta["onsets_s"], "gaps_s": meta["gaps_s"], "rate_hz": meta["rate_hz"],
                    "misalign_deg": meta["misalign_deg"],
                    "primitives": [{k: p[k] for k in ("label", "duration_s", "profile", "lin_cm", "ang_deg")}
                                   for p in meta["primitives"]]})
    return out


def override(tier: TierSpec, items: list[str]) -> TierSpec:
    """``tier`` with KEY=VALUE changes (VALUE as JSON: 0, false, [0, 0]); the seeds stay the tier's."""
    fields = {f.name for f in dataclasses.fields(TierSpec)} - {"name"}
    changes = {}
    for item in items:
        key, _, value = item.partition("=")
        if key not in fields:
            raise SystemExit(f"--override: unknown key {key!r} (one of {', '.join(sorted(fields))})")
        parsed = json.loads(value)
        changes[key] = tuple(parsed) if isinstance(parsed, list) else parsed
    return dataclasses.replace(tier, **changes)


def row(name: str, summary: dict) -> str:
    b = summary["boundary_error_s"]
    return (f"| {name} | {summary['correct']}/{summary['segments']} ({summary['segment_accuracy']:.1f}%) | "
            f"{summary['exact_sequences']}/{summary['recordings']} ({summary['exact_sequence_rate']:.0f}%) | "
            f"{b['median']:.2f} | {b['p90']:.2f} |")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tiers", nargs="+", default=list(TIERS), choices=list(TIERS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    p.add_argument("--random", type=int, default=10, help="random sequences per seed besides Table II's 20")
    p.add_argument("--rate", type=float, default=None, help="logger rate for every recording (default: tier's draw)")
    p.add_argument("--override", nargs="+", default=[], metavar="KEY=VALUE",
                   help="change tier fields for an ablation, e.g. drift=false jitter=0 'misalign_deg=[0,0]'")
    p.add_argument("--work", type=Path, default=None, help="keep the datasets here (default: a temporary folder)")
    p.add_argument("--failures", type=Path, default=None, help="also write the failure list as JSON here")
    args = p.parse_args(argv)

    tmp = None if args.work else tempfile.TemporaryDirectory(prefix="pickseg-heldout-")
    work = args.work or Path(tmp.name)
    table, found = [], []
    for tier in args.tiers:
        pooled: dict[str, list[dict]] = {m: [] for m in (*METHODS, BUILTIN)}
        for seed in args.seeds:
            spec = override(TIERS[tier], args.override)
            data = write_dataset(work / f"{tier}_s{seed}", seed, spec, args.random, args.rate)
            manifest = json.loads((data / "dataset.json").read_text())
            per_method = evaluate_scores(data) | {BUILTIN: segment_scores(data)}
            for method, scores in per_method.items():
                pooled[method] += scores.values()
                found += failures(tier, seed, method, scores, manifest)
        rate = f"{args.rate:g} Hz" if args.rate else "tier's rates"
        changed = f", overrides {' '.join(args.override)}" if args.override else ""
        table.append(f"\n### tier {tier}: seeds {', '.join(map(str, args.seeds))}, {rate}{changed}\n")
        table.append("| method | segments correct | exact seq. | boundary median (s) | p90 (s) |")
        table.append("|---|---|---|---|---|")
        table += [row(m, summarize(s)) for m, s in pooled.items()]
    print("\n".join(table))
    print(f"\n### failures ({len(found)}: missed segment, wrong sequence or a boundary > {LATE_S} s off)\n")
    for f in found:
        print(f"- {f['tier']} seed {f['seed']} {f['name']} [{f['method']}]: truth {'-'.join(f['truth'])}, "
              f"predicted {'-'.join(f['predicted'])}, late {f['late_s']}, onsets {f['onsets_s']}, "
              f"gaps {f['gaps_s']}")
    if args.failures:
        args.failures.write_text(json.dumps(found, indent=1) + "\n")
    if tmp:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

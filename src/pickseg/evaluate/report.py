"""What an evaluation writes: ``metrics.json``, ``report.md`` (Table II style) and the plots.

The Table II cell of a true segment lists its label and one mark per method that recognised it
(``tilt ●A ●C``), or ``✗`` when none did; the totals follow in the paper's form
(``Approach A: 11 / 56 (19%)``). Gaps in the labels (true ``none`` segments) are no primitive:
they get no cell, and their count of those called ``none`` follows the totals.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from ..metrics import fraction_text
from ..types import NONE as NO_LABEL
from .methods import marks_for

if TYPE_CHECKING:
    from .data import Case
    from .result import EvaluationResult

MARK, NONE, STAR = "\u25cf", "\u2717", "\u2605"  # ● ✗ ★


def ordinal(i: int) -> str:
    suffix = "th" if 10 <= i % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(i % 10, "th")
    return f"{i}{suffix}"


def _named(case: "Case") -> int:
    return sum(seg.label != NO_LABEL for seg in case.truth.segments)


def _cells(result: "EvaluationResult", case: "Case") -> list[str]:
    """One ``label ●A ●C`` string per named true segment of a case (gaps are not scored)."""
    marks = marks_for(result.methods)
    cells = []
    for i, seg in enumerate(case.truth.segments):
        if seg.label == NO_LABEL:
            continue
        hits = [f"{MARK}{marks[m.label]}" for m in result.methods
                if (s := result.scores[m.label].get(case.name)) is not None and s["marks"][i]]
        cells.append(f"{seg.label} " + (" ".join(hits) if hits else NONE))
    return cells


def missing_note(result: "EvaluationResult", case_name: str) -> str:
    """Which methods have no prediction for a case (failed), so ✗ is not misread as wrong."""
    missing = [m.label for m in result.methods if case_name not in result.scores[m.label]
               and not (m.is_feedback and case_name in result.validation)]
    return f"(no prediction: {', '.join(missing)})" if missing else ""


def totals_lines(result: "EvaluationResult") -> list[str]:
    """``rules: 54 / 56 (96%)`` per method, in the paper's form."""
    lines = [f"{m.title}: {fraction_text(result.summaries[m.label]['correct'], result.summaries[m.label]['segments'])}"
             for m in result.methods]
    for m in result.methods:
        gaps = result.summaries[m.label].get("none_segments", 0)
        if gaps:
            lines.append(f"{m.title}: gaps in the labels called {NO_LABEL}: "
                         f"{fraction_text(result.summaries[m.label]['none_correct'], gaps)}")
    return lines


def tally_lines(result: "EvaluationResult") -> list[str]:
    """The console form of Table II: one line per sequence, then the totals and a legend."""
    width = max(len(c.name) for c in result.cases)
    lines = []
    for i, case in enumerate(result.cases, 1):
        star = STAR if case.name in result.validation else " "
        note = missing_note(result, case.name)
        lines.append(f"{i:>3}{star} {case.name:<{width}}  " + " | ".join(_cells(result, case))
                     + (f"  {note}" if note else ""))
    lines.append("")
    lines += totals_lines(result)
    lines.append(legend(result))
    return lines


def legend(result: "EvaluationResult") -> str:
    marks = marks_for(result.methods)
    parts = [f"{MARK}{marks[m.label]} {m.title}" for m in result.methods] + [f"{NONE} none"]
    if result.validation:
        parts.append(f"{STAR} validation sequence (feedback given; not scored for feedback)")
    return "legend: " + ", ".join(parts)


def _num(x, fmt: str = ".1f") -> str:
    return "–" if x is None else format(x, fmt)


def summary_rows(result: "EvaluationResult") -> list[list[str]]:
    rows = []
    for m in result.methods:
        s = result.summaries[m.label]
        usage = s.get("usage") or {}
        tokens = usage.get("total_tokens", sum(v for k, v in usage.items() if k.endswith("tokens")))
        b = s["boundary_error_s"]
        rows.append([
            m.title, s["segments_text"], f"{s['exact_sequences']} / {s['recordings']}",
            _num(b["median"], ".2f"), _num(b["p90"], ".2f"), _num(s["frame_accuracy"]),
            _num(s["edit"]), *(_num(s["f1"][k]) for k in ("10", "25", "50")),
            str(int(usage["calls"])) if "calls" in usage else "–",
            str(int(tokens)) if usage and tokens else "–",
        ])
    return rows


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def report_markdown(result: "EvaluationResult", plot_files: dict[str, Path]) -> str:
    n_cols = max(_named(c) for c in result.cases)
    lines = [f"# pickseg evaluation: {result.dataset}", ""]
    lines += [f"{len(result.cases)} test recordings, "
              f"{sum(_named(c) for c in result.cases)} true segments; methods: "
              + ", ".join(f"{m.title} (`{m.label}`)" for m in result.methods) + ".", ""]
    if result.protocol_line:
        lines += [result.protocol_line[0].upper() + result.protocol_line[1:] + ".", ""]
    lines += ["## Classification per segment (Table II)", "",
              "A segment counts as recognised when the predicted segment overlapping it most "
              "carries its label (a tie between labels does not count).", ""]
    rows = []
    for i, case in enumerate(result.cases, 1):
        star = f" {STAR}" if case.name in result.validation else ""
        cells = _cells(result, case)
        rows.append([f"{i}{star}", f"`{case.name}` {missing_note(result, case.name)}".rstrip(),
                     *cells, *["–"] * (n_cols - len(cells))])
    lines += _table(["Seq. No", "Recording", *(f"{ordinal(k)} Segment" for k in range(1, n_cols + 1))], rows)
    lines += ["", legend(result), "", "```", *totals_lines(result), "```", ""]
    lines += ["## Summary", ""]
    lines += _table(["method", "segments", "exact sequences", "boundary median (s)", "boundary p90 (s)",
                     "frame acc. (%)", "edit", "F1@10", "F1@25", "F1@50", "LLM calls", "tokens"],
                    summary_rows(result))
    lines += ["", "Frame accuracy, edit score and F1@{10,25,50} are computed as in MS-TCN's eval.py "
              "(F1 from tp/fp/fn summed over recordings; edit averaged per recording). Boundary error: "
              "for each true transition, the distance to the nearest predicted one.", ""]
    lines += ["## Confusion (true label → label of the max-overlap predicted segment)", ""]
    for m in result.methods:
        conf = result.summaries[m.label]["confusion"]
        labels = conf["labels"]
        lines += [f"**{m.title}**", ""]
        lines += _table(["true \\ predicted", *labels],
                        [[lab, *(str(v) for v in row)] for lab, row in zip(labels, conf["matrix"])])
        lines.append("")
    if result.notes:
        lines += ["## Notes", ""] + [f"- {note}" for note in result.notes] + [""]
    if result.failures:
        lines += ["## Failures", ""]
        lines += [f"- `{f.recording}` ({f.method}): {f.error}" for f in result.failures]
        lines.append("")
    if plot_files:
        lines += ["## Plots", ""]
        if "boxplot" in plot_files:
            lines += ["![boundary error per method](boxplot.png)", ""]
        if "boxplot_feedback" in plot_files:
            lines += ["![boundary error with and without feedback](boxplot_feedback.png)", ""]
        lines += [f"- [{name}]({p.relative_to(result.out_dir).as_posix()})"
                  for name, p in plot_files.items() if not name.startswith("boxplot")]
        lines.append("")
    return "\n".join(lines)


def metrics_dict(result: "EvaluationResult") -> dict:
    from .cache import public_params

    return {
        "dataset": str(result.dataset),
        "input": result.options.to_dict(),
        "recordings": [c.name for c in result.cases],
        "validation": result.validation,
        "protocol": result.protocol,
        "methods": [{"label": m.label, "name": m.name, "title": m.title,
                     "params": public_params(m.params)} for m in result.methods],
        "results": {
            m.label: {
                "summary": result.summaries[m.label],
                "computed": result.runs[m.label].computed,
                "recordings": {
                    name: {**sc, "prediction": result.runs[m.label].predictions[name].to_dict()["segments"],
                           **result.runs[m.label].info.get(name, {})}
                    for name, sc in result.scores[m.label].items()
                },
            }
            for m in result.methods
        },
        "failures": [vars(f) for f in result.failures],
    }


def _feedback_pair(result: "EvaluationResult"):
    """(approach C or the last other llm approach, feedback), when both were evaluated."""
    fb = [m for m in result.methods if m.is_feedback]
    others = [m for m in result.methods if m.name == "llm" and not m.is_feedback]
    if not fb or not others:
        return None
    c = [m for m in others if m.params.get("approach") == "C"]
    return (c or others)[-1], fb[0]


def write_plots(result: "EvaluationResult") -> dict[str, Path]:
    """boxplot.png and one velocity plot per test recording under ``OUT/plots/``."""
    import numpy as np

    from ..plots import boundary_boxplot, plot_motion

    files: dict[str, Path] = {}
    errors = {m.title: np.array([e for s in result.scores[m.label].values() for e in s["boundary_errors_s"]])
              for m in result.methods}
    files["boxplot"] = boundary_boxplot(errors, result.out_dir / "boxplot.png")
    pair = _feedback_pair(result)
    if pair is not None:  # Fig. 3b: the same recordings with and without feedback
        without, with_ = pair
        names = list(result.scores[with_.label])
        errs = {f"{m.title}\n(without feedback)" if m is without else m.title:
                np.array([e for n in names if n in result.scores[m.label]
                          for e in result.scores[m.label][n]["boundary_errors_s"]])
                for m in (without, with_)}
        files["boxplot_feedback"] = boundary_boxplot(errs, result.out_dir / "boxplot_feedback.png",
                                                     title="With and without feedback (same recordings)")
    for case in result.cases:
        preds = {m.label: p for m in result.methods
                 if (p := result.runs[m.label].predictions.get(case.name)) is not None}
        files[case.name] = plot_motion(case.motion, case.truth, preds,
                                       result.out_dir / "plots" / f"{case.name}.png", title=case.path.name)
    return files


def write_outputs(result: "EvaluationResult", plots: bool = True) -> dict[str, Path]:
    """Write metrics.json, report.md and (unless ``plots`` is False) the figures."""
    from ..io import atomic_write_text

    plot_files = write_plots(result) if plots else {}
    out = result.out_dir
    result.files["metrics"] = atomic_write_text(
        out / "metrics.json", json.dumps(metrics_dict(result), indent=1, default=str) + "\n")
    result.files["report"] = atomic_write_text(out / "report.md", report_markdown(result, plot_files))
    if plot_files:
        result.files["boxplot"] = plot_files["boxplot"]
        result.files["plots"] = out / "plots"
    return result.files

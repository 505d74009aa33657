"""evaluate end to end on a tiny dataset written in tmp_path, with tiny test segmenters."""

from __future__ import annotations

import json
import re
import sys
import types

import numpy as np
import pytest

import pickseg.segmenters as segmenters
from pickseg.errors import PicksegError
from pickseg.evaluate import MethodSpec, evaluate_dataset, expand_methods
from pickseg.io import InputOptions
from pickseg.segmenters.base import Segmenter
from pickseg.types import LABEL_INDEX, Segmentation

RATE = 500.0


def write_recording(path, labels_spans, duration=4.0):
    """A smooth pose series (.npz, t and x) and its labels sidecar."""
    t = np.arange(int(duration * RATE)) / RATE + 12.0  # time stamps need not start at 0
    p = np.c_[0.05 * np.sin(t), 0.02 * t, np.zeros_like(t)]
    ang = 0.2 * np.sin(0.5 * t)
    q = np.c_[np.cos(ang / 2), np.sin(ang / 2), np.zeros_like(t), np.zeros_like(t)]
    np.savez(path, t=t[:, None], x=np.hstack([p, q]))
    spans = [{"label": lab, "start_s": a, "end_s": b} for lab, a, b in labels_spans]
    path.with_name(path.stem + ".labels.json").write_text(json.dumps({"segments": spans}))


@pytest.fixture
def dataset(tmp_path):
    root = tmp_path / "ds"
    (root / "train").mkdir(parents=True)
    (root / "test").mkdir()
    write_recording(root / "train" / "pull_1.npz", [("pull", 0.0, 4.0)])
    write_recording(root / "train" / "twist_1.npz", [("twist", 0.0, 4.0)])
    write_recording(root / "test" / "seq_01.npz", [("twist", 0.0, 2.0), ("pull", 2.0, 4.0)])
    write_recording(root / "test" / "seq_02.npz", [("tilt", 0.0, 1.0), ("slide", 1.0, 4.0)])
    write_recording(root / "test" / "seq_03.npz", [("twist", 0.0, 1.5), ("tilt", 1.5, 2.5), ("pull", 2.5, 4.0)])
    return root


class HalfSegmenter(Segmenter):
    """Splits at a fraction of the motion: first half one label, second half another."""

    name = "half"
    calls = 0  # class-level: counts predict calls in this process
    fitted_on = 0

    def __init__(self, first="twist", second="pull", split=0.5, fail_on=""):
        self.first, self.second, self.split, self.fail_on = first, second, split, fail_on

    def fit(self, examples=()):
        type(self).fitted_on = len(examples)
        return self

    def predict(self, motion):
        type(self).calls += 1
        if self.fail_on and motion.name.startswith(self.fail_on):
            raise RuntimeError("boom")
        n = len(motion)
        frames = np.full(n, LABEL_INDEX[self.first])
        frames[int(n * self.split):] = LABEL_INDEX[self.second]
        return Segmentation.from_labels(frames, motion.rate_hz, method="half")


@pytest.fixture(autouse=True)
def registry(monkeypatch):
    real = segmenters.get_segmenter

    def fake(name, **params):
        return HalfSegmenter(**params) if name == "half" else real(name, **params)

    monkeypatch.setattr(segmenters, "get_segmenter", fake)
    monkeypatch.setattr(segmenters, "METHODS", (*segmenters.METHODS, "half"))
    HalfSegmenter.calls = 0


def test_end_to_end_scores_report_and_plots(dataset, tmp_path):
    out = tmp_path / "out"
    res = evaluate_dataset(dataset, [MethodSpec("half")], out, progress=False)
    assert res.ok and HalfSegmenter.fitted_on == 2
    s = res.summaries["half"]
    # seq_01 twist|pull exactly right; seq_02 both wrong; seq_03 twist ok, tilt/pull: tilt
    # [30,50) overlaps twist [0,40) 10 and pull 10 -> tie -> wrong; pull right
    assert (s["correct"], s["segments"]) == (4, 7)
    assert s["exact_sequences"] == 1
    assert res.scores["half"]["seq_02"]["boundary_errors_s"] == [pytest.approx(1.0)]
    report = (out / "report.md").read_text()
    rows = [ln for ln in report.splitlines() if re.match(r"\| \d+", ln)]
    assert len(rows) == 3 and "`seq_02`" in rows[1] and "tilt \u2717" in rows[1]
    assert "twist \u25cfH" in rows[0]
    assert "half: 4 / 7 (57%)" in report
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["results"]["half"]["summary"]["correct"] == 4
    assert set(metrics["results"]["half"]["recordings"]) == {"seq_01", "seq_02", "seq_03"}
    for png in [out / "boxplot.png", *(out / "plots" / f"seq_0{i}.png" for i in (1, 2, 3))]:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(list((out / "predictions" / "half").glob("*.json"))) == 3


def test_default_out_dir_and_no_plots(dataset):
    res = evaluate_dataset(dataset, [MethodSpec("half")], progress=False, plots=False)
    assert res.out_dir == dataset / "eval"
    assert (dataset / "eval" / "report.md").exists()
    assert not (dataset / "eval" / "plots").exists()


def test_resumes_from_cache_and_force_recomputes(dataset, tmp_path):
    out = tmp_path / "out"
    evaluate_dataset(dataset, [MethodSpec("half")], out, progress=False, plots=False)
    assert HalfSegmenter.calls == 3
    HalfSegmenter.calls = 0
    again = evaluate_dataset(dataset, [MethodSpec("half")], out, progress=False, plots=False)
    assert HalfSegmenter.calls == 0 and again.runs["half"].computed == 0
    assert again.summaries["half"]["correct"] == 4
    evaluate_dataset(dataset, [MethodSpec("half")], out, force=True, progress=False, plots=False)
    assert HalfSegmenter.calls == 3


def test_changed_params_or_preprocessing_invalidate_the_cache(dataset, tmp_path):
    out = tmp_path / "out"
    evaluate_dataset(dataset, [MethodSpec("half")], out, progress=False, plots=False)
    HalfSegmenter.calls = 0
    res = evaluate_dataset(dataset, [MethodSpec("half", {"split": 0.25}, "half")], out,
                           progress=False, plots=False)
    assert HalfSegmenter.calls == 3
    assert res.runs["half"].predictions["seq_01"].segments[1].start == 20
    HalfSegmenter.calls = 0
    evaluate_dataset(dataset, [MethodSpec("half", {"split": 0.25}, "half")], out, progress=False,
                     plots=False, options=InputOptions(rate_hz=10.0))
    assert HalfSegmenter.calls == 3


def test_a_failing_recording_is_reported_and_the_rest_scored(dataset, tmp_path, capsys):
    out = tmp_path / "out"
    res = evaluate_dataset(dataset, [MethodSpec("half", {"fail_on": "seq_02"}, "half")], out,
                           progress=False, plots=False)
    assert [(f.recording, f.method) for f in res.failures] == [("seq_02", "half")]
    assert "boom" in res.failures[0].error
    assert set(res.scores["half"]) == {"seq_01", "seq_03"}
    assert res.summaries["half"]["segments"] == 5
    assert "seq_02" in (out / "report.md").read_text().split("## Failures")[1]
    assert not (out / "predictions" / "half" / "seq_02.json").exists()


def test_parallel_jobs_match_serial(dataset, tmp_path):
    a = evaluate_dataset(dataset, [MethodSpec("half", {"split": 0.3}, "half")], tmp_path / "a",
                         progress=False, plots=False)
    b = evaluate_dataset(dataset, [MethodSpec("half", {"split": 0.3}, "half")], tmp_path / "b",
                         jobs=2, progress=False, plots=False)
    assert {k: v.to_dict() for k, v in a.runs["half"].predictions.items()} == \
           {k: v.to_dict() for k, v in b.runs["half"].predictions.items()}


def test_unlabelled_test_recording_is_a_load_failure(dataset, tmp_path):
    (dataset / "test" / "seq_03.labels.json").unlink()
    res = evaluate_dataset(dataset, [MethodSpec("half")], tmp_path / "o", progress=False, plots=False)
    assert [(f.recording, f.method) for f in res.failures] == [("seq_03", "*")]
    assert "no ground truth" in res.failures[0].error
    assert res.summaries["half"]["recordings"] == 2


def test_feedback_is_scored_without_its_validation_recordings(dataset, tmp_path, monkeypatch):
    seen = {}

    def fake_protocol(make_segmenter, train, tests, validation=()):
        seen["validation"] = validation
        learner = make_segmenter(first="twist", second="pull")
        return {name: learner.predict(m) for name, m, _ in tests if name not in validation}

    from pickseg.segmenters.llm import protocol

    monkeypatch.setitem(sys.modules, "pickseg.segmenters.llm.protocol",
                        types.SimpleNamespace(feedback_protocol=fake_protocol,
                                              in_validation=protocol.in_validation,
                                              recording_stem=protocol.recording_stem))
    spec = MethodSpec("half", {"approach": "feedback"}, "fb")
    spec.name = "llm"  # a feedback spec, but built by the fake registry below
    monkeypatch.setattr(segmenters, "get_segmenter",
                        lambda name, approach=None, **kw: HalfSegmenter(**kw))
    res = evaluate_dataset(dataset, [MethodSpec("half"), spec], tmp_path / "o", progress=False,
                           validation=["seq_01"], plots=False)
    assert seen["validation"] == ("seq_01",)
    assert set(res.scores["fb"]) == {"seq_02", "seq_03"}
    assert res.summaries["fb"]["segments"] == 5 and res.summaries["half"]["segments"] == 7
    report = (tmp_path / "o" / "report.md").read_text()
    assert "Feedback Approach: 2 / 5 (40%)" in report
    assert "| 1 \u2605 |" in report


def test_expand_methods_makes_one_spec_per_approach():
    specs = expand_methods(["rules", "llm"], ["A", "C", "feedback"], {"llm": "local"})
    assert [s.label for s in specs] == ["rules", "llm-A", "llm-C", "llm-feedback"]
    assert [s.title for s in specs] == ["rules", "Approach A", "Approach C", "Feedback Approach"]
    assert specs[1].params == {"llm": "local", "approach": "A"} and specs[3].is_feedback
    with pytest.raises(ValueError, match="approach"):
        expand_methods(["llm"], ["D"])


def cli_main(monkeypatch, argv):
    """pickseg's real main(), with only this command registered (isolates it from the rest)."""
    import pickseg.cli as cli

    monkeypatch.setattr(cli, "COMMANDS", [("evaluate", "score a dataset")])
    return cli.main(argv)


def test_cli_prints_tally_and_totals(dataset, tmp_path, capsys, monkeypatch):
    rc = cli_main(monkeypatch, ["evaluate", str(dataset), "--method", "half", "--out", str(tmp_path / "o"),
               "--no-progress", "--no-plots"])
    out = capsys.readouterr().out
    assert rc == 0
    assert re.search(r"^\s+1\s+seq_01\s+twist \u25cfH \| pull \u25cfH$", out, re.M)
    assert "half: 4 / 7 (57%)" in out and "report.md" in out


def test_cli_bad_dataset_exits_2(tmp_path, capsys, monkeypatch):
    rc = cli_main(monkeypatch, ["evaluate", str(tmp_path / "missing"), "--method", "half", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "missing" in err and "Traceback" not in err


def test_cli_failing_prediction_exits_2_and_still_reports(dataset, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(segmenters, "get_segmenter", lambda name, **kw: HalfSegmenter(fail_on="seq_01"))
    rc = cli_main(monkeypatch, ["evaluate", str(dataset), "--method", "half", "--out", str(tmp_path / "o"),
                                "--no-progress", "--no-plots"])
    captured = capsys.readouterr()
    assert rc == 2 and "seq_01: RuntimeError: boom (method half)" in captured.err
    assert re.search(r"seq_01 .*no prediction: half", captured.out)
    errors = [ln for ln in captured.err.splitlines() if ln.startswith("pickseg: error:")]
    assert errors == [f"pickseg: error: 1 of 3 recordings failed (see {tmp_path / 'o' / 'report.md'})"]
    assert (tmp_path / "o" / "report.md").is_file() and "Traceback" not in captured.err


def test_cli_unknown_method_is_one_clean_line(dataset, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)  # a bar would be drawn
    rc = cli_main(monkeypatch, ["evaluate", str(dataset), "--method", "nope", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("pickseg: error: unknown method 'nope' (choose from ")
    assert not (tmp_path / "o").exists()  # refused before anything ran


def test_expand_methods_refuses_unknown_names_first():
    with pytest.raises(ValueError, match=r"unknown method 'nope', 'nah' \(choose from rules, "):
        expand_methods(["rules", "nope", "nah"])


def test_progress_bar_is_off_when_stderr_is_not_a_terminal(monkeypatch):
    from pickseg.evaluate.predict import progress_bar

    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    with progress_bar(5, "m", True) as bar:
        assert bar.disable


def test_dotted_recording_names_stay_apart(tmp_path):
    from pickseg.evaluate.runner import resolve_validation
    from pickseg.segmenters.llm.protocol import in_validation, recording_stem

    assert recording_stem("data/run.1.MAT") == "run.1" and recording_stem("run.1") == "run.1"
    assert recording_stem("a.b.npz") == "a.b" and recording_stem("x.Csv") == "x"
    assert in_validation("run.1", ["run.1.mat"]) and not in_validation("run.2", ["run.1"])
    cases = [types.SimpleNamespace(name=n) for n in ("run.1", "run.2", "run.3")]
    assert resolve_validation(cases, ["run.2", "run.3.mat"]) == ["run.2", "run.3"]


def test_feedback_keeps_dotted_names_apart(tmp_path, monkeypatch):
    root = tmp_path / "ds"
    (root / "train").mkdir(parents=True)
    (root / "test").mkdir()
    write_recording(root / "train" / "pull.1.npz", [("pull", 0.0, 4.0)])
    for i in (1, 2, 3):
        write_recording(root / "test" / f"run.{i}.npz", [("twist", 0.0, 2.0), ("pull", 2.0, 4.0)])
    seen = {}

    def fake_protocol(make_segmenter, train, tests, validation=()):
        seen["validation"] = validation
        learner = make_segmenter()
        return {name + ".npz": learner.predict(m) for name, m, _ in tests if name not in validation}

    from pickseg.segmenters.llm import protocol

    monkeypatch.setitem(sys.modules, "pickseg.segmenters.llm.protocol",
                        types.SimpleNamespace(feedback_protocol=fake_protocol,
                                              in_validation=protocol.in_validation,
                                              recording_stem=protocol.recording_stem))
    spec = MethodSpec("half", {"approach": "feedback"}, "fb")
    spec.name = "llm"
    monkeypatch.setattr(segmenters, "get_segmenter", lambda name, approach=None, **kw: HalfSegmenter(**kw))
    res = evaluate_dataset(root, [spec], tmp_path / "o", progress=False, validation=["run.1"], plots=False)
    assert seen["validation"] == ("run.1",) and not res.failures
    assert set(res.scores["fb"]) == {"run.2", "run.3"}


def test_unknown_method_is_a_clear_error(dataset, tmp_path):
    with pytest.raises(PicksegError, match="unknown method"):
        evaluate_dataset(dataset, [MethodSpec("nope")], tmp_path / "o", progress=False)


def test_validation_defaults_to_the_papers_starred_sequences():
    from pickseg.evaluate.runner import resolve_validation

    cases = [types.SimpleNamespace(name=f"seq_{i:02d}") for i in range(1, 21)]
    assert resolve_validation(cases, None) == ["seq_01", "seq_05", "seq_10", "seq_14", "seq_16"]
    assert resolve_validation(cases[:6], None) == ["seq_01", "seq_05"]
    other = [types.SimpleNamespace(name=n) for n in ("a", "b", "c")]
    assert resolve_validation(other, None) == ["a"]  # by position where names differ
    assert resolve_validation(other[:1], None) == []  # never all of them: one must be scored
    assert resolve_validation(cases, ["2", "seq_03.mat"]) == ["seq_02", "seq_03"]
    with pytest.raises(PicksegError, match="not among"):
        resolve_validation(cases, ["nope"])
    with pytest.raises(PicksegError, match="out of range"):
        resolve_validation(cases, ["21"])

"""Figures write real, non-empty images; `pickseg plot` and `pickseg demo` from the command line."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from pickseg.plots import boundary_boxplot, plot_motion
from pickseg.types import Motion, Segment, Segmentation

PNG = b"\x89PNG\r\n\x1a\n"


def motion(n=120, rate=20.0):
    t = np.arange(n) / rate
    return Motion(t, np.c_[np.sin(t), 0.1 * np.cos(t), 0 * t], np.c_[3 * np.sin(2 * t), 0 * t, 0 * t], rate)


def seg(spans, n, method=""):
    return Segmentation([Segment(*s) for s in spans], n, 20.0, method)


def image_size(path):
    from matplotlib.image import imread

    return imread(path).shape


def test_plot_motion_with_truth_and_several_predictions(tmp_path):
    m = motion()
    truth = seg([("twist", 0, 59), ("pull", 60, 119)], 120)
    preds = {"rules": seg([("twist", 0, 64), ("pull", 65, 119)], 120),
             "A": seg([("tilt", 0, 119)], 120)}
    path = plot_motion(m, truth, preds, tmp_path / "sub" / "m.png")
    assert path.read_bytes()[:8] == PNG
    h_many = image_size(path)[0]
    bare = plot_motion(m, path=tmp_path / "bare.png")
    assert bare.read_bytes()[:8] == PNG
    assert h_many > image_size(bare)[0]  # the three strips add height
    assert image_size(path)[1] >= 1800  # 10 inches at 200 dpi (legends outside, nothing clipped)


def test_plot_motion_runs_in_seconds_with_the_index_on_top(tmp_path):
    m = motion()
    truth = seg([("twist", 0, 59), ("pull", 60, 119)], 120)
    import matplotlib.figure

    made = []
    orig = matplotlib.figure.Figure.savefig
    matplotlib.figure.Figure.savefig = lambda self, *a, **k: (made.append(self), orig(self, *a, **k))[1]
    try:
        plot_motion(m, truth, {"rules": truth}, tmp_path / "m.png")
    finally:
        matplotlib.figure.Figure.savefig = orig
    fig = made[0]
    labels = [ax.get_xlabel() for ax in fig.axes] + [c.get_xlabel() for ax in fig.axes for c in ax.child_axes]
    assert "time (s)" in labels and any("sample index at 20 Hz" in x for x in labels)
    legend_texts = {t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()}
    assert {"p_1", "w_3", "true boundary", "rules boundary"} <= legend_texts
    lin = next(ax for ax in fig.axes if ax.get_ylabel().startswith("linear"))
    assert "m/s" in lin.get_ylabel() and lin.get_xlim()[1] == pytest.approx((120 - 0.5) / 20.0)


def test_plot_motion_refuses_a_segmentation_of_another_length(tmp_path):
    with pytest.raises(ValueError, match="samples"):
        plot_motion(motion(), seg([("pull", 0, 99)], 100), path=tmp_path / "x.png")


def test_boundary_boxplot_handles_methods_without_boundaries(tmp_path):
    path = boundary_boxplot({"rules": np.array([0.05, 0.1, 0.4]), "A": np.array([]),
                             "B": np.array([1.0, 2.5])}, tmp_path / "box.png")
    assert path.read_bytes()[:8] == PNG and path.stat().st_size > 5000
    with pytest.raises(ValueError):
        boundary_boxplot({}, tmp_path / "none.png")


def test_plots_are_deterministic(tmp_path):
    errs = {"rules": np.array([0.05, 0.1, 0.4])}
    a = boundary_boxplot(errs, tmp_path / "a.png").read_bytes()
    b = boundary_boxplot(errs, tmp_path / "b.png").read_bytes()
    assert a == b


# --- command line ---------------------------------------------------------------------------

def cli_main(monkeypatch, argv):
    import pickseg.cli as cli

    monkeypatch.setattr(cli, "COMMANDS", [(c, h) for c, h in cli.COMMANDS if c in ("plot", "demo")])
    return cli.main(argv)


@pytest.fixture
def recording(tmp_path):
    """A 3 s recording at 500 Hz (.npz) with a two-segment sidecar."""
    t = np.arange(1500) / 500.0
    ang = 0.3 * np.sin(t)
    x = np.c_[0.05 * t, np.zeros((1500, 2)), np.cos(ang / 2), np.sin(ang / 2), np.zeros((1500, 2))]
    path = tmp_path / "rec.npz"
    np.savez(path, t=t[:, None], x=x)
    (tmp_path / "rec.labels.json").write_text(json.dumps(
        {"segments": [{"label": "twist", "start_s": 0, "end_s": 1.5},
                      {"label": "pull", "start_s": 1.5, "end_s": 3.0}]}))
    return path


def test_cli_plot_with_sidecar_and_segments(recording, tmp_path, monkeypatch, capsys):
    n = 60  # 3 s at 20 Hz: samples 0..59 (the last stamp is 2.998 s)
    pred = seg([("twist", 0, 29), ("tilt", 30, n - 1)], n, "mine")
    pred_path = tmp_path / "pred.json"
    pred_path.write_text(json.dumps(pred.to_dict()))
    out = tmp_path / "o.png"
    rc = cli_main(monkeypatch, ["plot", str(recording), "--segments", str(pred_path), "-o", str(out)])
    assert rc == 0 and out.read_bytes()[:8] == PNG
    assert "(truth, mine)" in capsys.readouterr().out


def test_cli_plot_rejects_bad_segments_file(recording, tmp_path, monkeypatch, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"segments": [{"label": "pull"}]}')
    rc = cli_main(monkeypatch, ["plot", str(recording), "--segments", str(bad), "-o", str(tmp_path / "o.png")])
    err = capsys.readouterr().err
    assert rc == 2 and "bad.json" in err and "Traceback" not in err
    rc = cli_main(monkeypatch, ["plot", str(recording), "-o", str(tmp_path / "o.txt")])
    assert rc == 2 and "o.txt" in capsys.readouterr().err


def test_cli_demo_runs_offline_and_prints_totals(tmp_path, monkeypatch, capsys):
    out = tmp_path / "demo"
    rc = cli_main(monkeypatch, ["demo", "--out", str(out), "--no-plots", "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 0
    assert len(re.findall(r"^\s+\d+\s+seq_\d\d\s", text, re.M)) == 20
    assert re.search(r"^rules: \d+ / 56 \(\d+%\)$", text, re.M)
    assert (out / "eval" / "report.md").exists() and (out / "eval" / "metrics.json").exists()
    metrics = json.loads((out / "eval" / "metrics.json").read_text())
    assert metrics["results"]["rules"]["summary"]["segments"] == 56

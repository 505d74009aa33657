"""One colour table for the PNGs and the page: fixed for Table I, stable and distinct for any label."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from pickseg.plots.style import (CHANNEL_COLORS, LABEL_COLORS, MIN_DISTANCE, colour_distance, label_color,
                                 label_colors, style_js)

USER_LABELS = ["approach_forward", "idle", "grasp", "release", "retreat", "Pflücken", "x", "y", "z",
               "approach_backward", "lift", "place", "rotate_cw", "rotate_ccw", "push", "wait"]


def test_table_one_and_none_keep_fixed_colours():
    assert label_color("twist") == LABEL_COLORS["twist"] == "#C44E52"
    assert label_color("none") == "#A0A0A0"  # neutral grey
    assert set(LABEL_COLORS) == {"pull", "slide", "swing", "tilt", "twist", "none"}


def test_any_label_gets_a_deterministic_colour_away_from_the_fixed_ones():
    for name in USER_LABELS:
        c = label_color(name)
        assert c == label_color(name) and len(c) == 7 and c.startswith("#")
        assert all(colour_distance(c, f) >= MIN_DISTANCE for f in LABEL_COLORS.values()), name
    assert len({label_color(n) for n in USER_LABELS}) > len(USER_LABELS) - 3  # names spread out


def test_labels_shown_together_are_kept_apart_whatever_their_order():
    names = USER_LABELS + ["pull", "twist", "none"]
    a = label_colors(names)
    assert a == label_colors(list(reversed(names)))
    assert a["pull"] == LABEL_COLORS["pull"]
    cols = list(a.values())
    assert len(set(cols)) == len(cols)
    close = [(x, y) for i, x in enumerate(cols) for y in cols[i + 1:] if colour_distance(x, y) < MIN_DISTANCE]
    assert close == []


@pytest.mark.skipif(shutil.which("node") is None, reason="needs node to run the page's script")
def test_the_page_script_computes_the_same_colours(tmp_path):
    names = USER_LABELS + ["pull", "none"]
    script = tmp_path / "check.js"
    script.write_text(style_js() + f"\nconsole.log(JSON.stringify({{one: {json.dumps(names)}.map(PICKSEG_STYLE.labelColor),"
                      f" all: PICKSEG_STYLE.labelColors({json.dumps(names)}), ch: PICKSEG_STYLE.CHANNELS}}));\n",
                      encoding="utf-8")
    out = json.loads(subprocess.run(["node", str(script)], capture_output=True, text=True, timeout=30,
                                    check=True).stdout)
    assert out["one"] == [label_color(n) for n in names]
    assert out["all"] == label_colors(names)
    assert out["ch"] == list(CHANNEL_COLORS)


def test_the_page_loads_the_generated_table(tmp_path):
    pytest.importorskip("fastapi")
    pytest.importorskip("httpx")
    from fastapi.testclient import TestClient

    from pickseg.web.app import create_app

    client = TestClient(create_app(tmp_path), base_url="http://127.0.0.1")
    page = client.get("/").text
    assert page.index("/static/style.js") < page.index("/static/app.js")
    js = client.get("/static/style.js")
    assert js.status_code == 200 and "javascript" in js.headers["content-type"]
    assert js.text == style_js() and LABEL_COLORS["twist"] in js.text
    assert "LABEL_COLORS" not in client.get("/static/app.js").text  # no second table in the page


def test_a_plot_of_user_labels_uses_the_table(tmp_path):
    import matplotlib.figure
    import numpy as np

    from pickseg.plots import plot_motion
    from pickseg.types import Motion, Segment, Segmentation

    t = np.arange(120) / 20.0
    m = Motion(t, np.c_[np.sin(t), 0 * t, 0 * t], np.c_[0 * t, np.cos(t), 0 * t], 20.0)
    seg = Segmentation([Segment("approach_forward", 0, 39), Segment("none", 40, 79), Segment("grasp", 80, 119)],
                       120, 20.0, "mine")
    made = []
    orig = matplotlib.figure.Figure.savefig
    matplotlib.figure.Figure.savefig = lambda self, *a, **k: (made.append(self), orig(self, *a, **k))[1]
    try:
        plot_motion(m, seg, {"mine": seg}, tmp_path / "u.png")
    finally:
        matplotlib.figure.Figure.savefig = orig
    want = label_colors(["approach_forward", "none", "grasp"])
    from matplotlib.colors import to_hex

    spans = [to_hex(p.get_facecolor()).upper() for ax in made[0].axes for p in ax.patches]
    assert {want["approach_forward"], want["none"], want["grasp"]} <= set(spans)
    assert want["none"] == LABEL_COLORS["none"]

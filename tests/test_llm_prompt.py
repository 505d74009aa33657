"""The prompt builder per approach, the encodings and the context-window fitting."""

from __future__ import annotations

import re

import numpy as np
import pytest
from _examples import single_primitive_examples

from pickseg.errors import PicksegError
from pickseg.feedback import Correction
from pickseg.segmenters.llm.backends import Backend
from pickseg.segmenters.llm.encoding import encode
from pickseg.segmenters.llm.prompt import PromptBuilder
from pickseg.segmenters.llm.templates import Templates
from pickseg.types import LABELS, Motion, Segment, Segmentation

TABLE_I = "Rotation around x-axis"


class CountingBackend(Backend):
    """A backend that only counts (the estimate), with a chosen window."""

    name = "count"

    def __init__(self, window):
        self.context_window = window


def motion_of(label, n, rng):
    v = rng.normal(0, 0.002, (n, 3))
    w = rng.normal(0, 0.01, (n, 3))
    s = np.sin(np.linspace(0, np.pi, n))
    if label in ("pull",):
        v[:, 0] += 0.15 * s
    if label in ("slide", "swing"):
        v[:, 1] += 0.1 * s
    if label == "swing":
        w[:, 2] += 0.8 * s
    if label == "tilt":
        w[:, 1] += 0.8 * s
    if label == "twist":
        w[:, 0] += 1.2 * s
    return Motion(np.arange(n) / 20.0, v, w, 20.0)


@pytest.fixture(scope="module")
def train():
    rng = np.random.default_rng(0)
    return single_primitive_examples(motion_of, rng, (120, 200))  # 6–10 s, as in the paper


@pytest.fixture(scope="module")
def target():
    return motion_of("twist", 171, np.random.default_rng(3))


def system_of(approach, train, encoding="summary", corrections=()):
    b = PromptBuilder(approach, encoding, examples=train, corrections=corrections)
    return b.build(motion_of("pull", 100, np.random.default_rng(9)))[0]["content"]


def test_approach_a_explains_and_shows_no_examples(train):
    system = system_of("A", train)
    assert "Translation along x-axis, without significant rotation" in system
    assert "twist: No translation, but rotation around x-axis" in system
    assert "Example" not in system and "earliest significant change" in system


def test_approach_b_shows_25_labelled_examples_and_no_explanation(train):
    system = system_of("B", train)
    assert "without significant rotation" not in system and "around x-axis" not in system
    assert len(re.findall(r"^Example \d+: ", system, flags=re.M)) == 25
    for i, label in enumerate(LABELS):
        assert f"Example {5 * i + 1}: {label}" in system


def test_approach_c_has_both_and_feedback_adds_corrections(train):
    c = system_of("C", train)
    assert "without significant rotation" in c and "Example 25: twist" in c
    m = motion_of("pull", 90, np.random.default_rng(4))
    truth = Segmentation([Segment("twist", 0, 40), Segment("pull", 41, 89)], 90, 20.0)
    corr = Correction.from_motion(m, truth, model_answer="pull (Index 0–89)", recording="seq_01.mat")
    fb = system_of("feedback", train, corrections=[corr])
    assert fb.startswith(c.split("Answer only")[0][:200])
    assert "Your answer: pull (Index 0–89)" in fb
    assert "Correct answer: twist (Index 0–40), pull (Index 41–89)" in fb
    assert "Your past mistakes" not in c


def test_b_without_examples_is_refused():
    with pytest.raises(PicksegError, match="labelled examples"):
        PromptBuilder("B", "raw", examples=())


def test_raw_encoding_is_the_supremum_normalised_table(target):
    text = encode(target, "raw")
    lines = text.splitlines()
    assert lines[0] == "index p_1 p_2 p_3 w_1 w_2 w_3" and len(lines) == 172
    values = np.array([[float(x) for x in ln.split()[1:]] for ln in lines[1:]])
    assert np.isclose(np.abs(values[:, :3]).max(), 1.0) and np.isclose(np.abs(values[:, 3:]).max(), 1.0)
    assert [int(ln.split()[0]) for ln in encode(target, "raw", step=4).splitlines()[1:]][-2:] == [168, 170]


def test_summary_names_the_dominant_axes_in_far_fewer_tokens(target, train):
    text = encode(target, "summary")
    assert "no translation; rotation about x (w_1) " in text and "translation along" not in text
    pull = encode(train[0].motion, "summary")
    assert "translation along x (p_1) " in pull and "; no rotation" in pull and "rotation about" not in pull
    assert len(text) * 10 < len(encode(target, "raw"))
    # the runs tile the series: first starts at 0, last ends at the final index
    runs = [ln.split(":")[0] for ln in text.splitlines()[1:]]
    assert runs[0].startswith("0-") and runs[-1].endswith(f"-{len(target) - 1}")
    bounds = [tuple(map(int, r.split("-"))) for r in runs]
    assert all(b[0] == a[1] + 1 for a, b in zip(bounds, bounds[1:]))


def _joined(*parts):
    return Motion(np.arange(sum(len(p) for p in parts)) / 20.0, np.vstack([p.v for p in parts]),
                  np.vstack([p.w for p in parts]), 20.0)


def test_summary_keeps_a_slow_slide_after_a_fast_swing_visible():
    rng = np.random.default_rng(6)
    swing, slide = motion_of("swing", 40, rng), motion_of("slide", 80, rng)
    slide.v[:] *= 0.15  # a slide at 15 % of the swing's speed, far above the noise floor
    lines = encode(_joined(swing, slide), "summary").splitlines()[1:]
    moving = [ln for ln in lines if "translation along y (p_2)" in ln and "no rotation" in ln]
    assert moving and int(moving[0].split("-")[0]) >= 40  # the slide's own run, after the swing


def test_summary_joins_a_lone_noisy_window_into_its_run():
    rng = np.random.default_rng(7)
    tilt = motion_of("tilt", 100, rng)
    tilt.w[50:55, 2] = 2.0 * tilt.w[50:55, 1]  # one window where z briefly dominates
    lines = encode(tilt, "summary").splitlines()[1:]
    assert sum("rotation about y (w_2)" in ln for ln in lines) == 1, lines
    assert not any(ln.split(": ")[1].startswith("no translation; rotation about z") for ln in lines)


def test_output_form_gives_no_indices_a_model_could_copy():
    from pickseg.segmenters.llm.templates import Templates

    out = Templates().text("output")
    assert "LABEL (Index START–END)" in out and '"start": START' in out
    assert not re.search(r"\b(62|63|112|113|170)\b", out)  # the paper's seq_01 indices are gone
    series = PromptBuilder("A", "summary").build(motion_of("pull", 90, np.random.default_rng(1)))[1]["content"]
    assert "90 samples:" in series and "89" not in series.splitlines()[-1]  # no index to copy


def test_local_schema_bounds_indices_to_the_series():
    from pickseg.segmenters.llm.parse import segmentation_schema

    bounded = segmentation_schema(6, 5)["properties"]["segments"]
    assert bounded["maxItems"] == 6 and bounded["items"]["properties"]["end"]["enum"] == [0, 1, 2, 3, 4]
    open_ = segmentation_schema()["properties"]["segments"]
    assert "maxItems" not in open_ and open_["items"]["properties"]["start"] == {"type": "integer"}


def test_c_with_25_raw_examples_fits_8k_with_a_note(train, target):
    backend = CountingBackend(8192)
    b = PromptBuilder("C", "raw", examples=train)
    full = backend.count_messages(b.build(target))
    assert full > 8192  # the paper's prompt does not fit a small model
    p = b.fit(target, backend, max_tokens=400)
    assert p.tokens <= 8192 - 400
    assert len(p.notes) == 1 and "8192-token context window" in p.notes[0]
    assert "examples" in p.notes[0]
    assert "index p_1 p_2 p_3" in p.messages[1]["content"]  # the series itself stays raw
    assert p.plan.series_step == 1  # reduced last, so not needed here


def test_large_window_keeps_everything_without_notes(train, target):
    p = PromptBuilder("C", "raw", examples=train).fit(target, CountingBackend(200_000), 400)
    assert p.notes == [] and "Example 25: twist" in p.messages[0]["content"]


def test_series_is_reduced_last_and_failure_is_clear(target):
    p = PromptBuilder("A", "raw").fit(target, CountingBackend(2500), 400)
    assert p.plan.series_step > 1 and "series decimated" in p.notes[0]
    with pytest.raises(PicksegError, match="does not fit the context window"):
        PromptBuilder("A", "raw").fit(target, CountingBackend(800), 400)


def test_prompt_dir_overrides_a_template(tmp_path, target):
    (tmp_path / "role.md").write_text("You are a careful orchard robot. {unknown} stays.\n")
    b = PromptBuilder("A", "summary", templates=Templates(tmp_path))
    system = b.build(target)[0]["content"]
    assert system.startswith("You are a careful orchard robot. {unknown} stays.")
    assert "Rules:" in system  # the other templates come from the package
    with pytest.raises(PicksegError, match="not a directory"):
        Templates(tmp_path / "missing")


def test_context_window_advice_depends_on_the_encoding(target):
    with pytest.raises(PicksegError, match="does not fit") as raw:
        PromptBuilder("A", "raw").fit(target, CountingBackend(600), 400)
    assert "`encoding=summary`" in raw.value.message  # a parameter; the command line shows its flag
    with pytest.raises(PicksegError, match="does not fit") as summary:
        PromptBuilder("A", "summary").fit(target, CountingBackend(500), 400)
    assert "`encoding=summary`" not in summary.value.message
    assert "larger context window" in summary.value.message and "`context_window`" in summary.value.message
    from pickseg.cli.common import cli_text

    assert "--llm-context" in cli_text(summary.value.message) and "`" not in cli_text(summary.value.message)


def test_reductions_shrink_examples_per_label_in_order(train):
    b = PromptBuilder("B", "raw", examples=train)
    plans = list(b._reductions(b.base_plan()))
    steps = [(p.example_encoding, p.example_step, p.per_label) for p in plans]
    per = b.base_plan().per_label
    fewer = [k for k in (3, 2, 1) if k < per]
    assert steps == ([("raw", 1, per)] + [("raw", s, per) for s in (2, 4, 8)]
                     + [("raw", 8, k) for k in fewer] + [("summary", 1, per)]
                     + [("summary", 1, k) for k in fewer] + steps[len(steps) - 5:])
    assert [p.series_step for p in plans[-5:]] == [2, 3, 4, 6, 8]

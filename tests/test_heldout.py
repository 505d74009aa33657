"""The independent held-out generator (benchmarks/heldout): Table I physics, truth, nuisances, layout."""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks" / "heldout"))

import generator as ho  # noqa: E402
import run as ho_run  # noqa: E402

from pickseg.io import load_recording, read_label_spans  # noqa: E402
from pickseg.preprocess import preprocess  # noqa: E402
from pickseg.synth.table2 import TABLE_II  # noqa: E402
from pickseg.types import LABELS, Recording  # noqa: E402

LEVER = 0.1  # m per rad: compares rotation with translation as Table I's "significant"


def _motion(demo: ho.HeldoutDemo):
    return preprocess(Recording(t=demo.t, p=demo.p, q=demo.q))


def _travel(demo):
    """Integrated |v| per axis (m) and |ω| per axis (rad) at 20 Hz."""
    m = _motion(demo)
    return np.abs(m.v).sum(0) / m.rate_hz, np.abs(m.w).sum(0) / m.rate_hz


@pytest.mark.parametrize("label", LABELS)
def test_single_primitives_move_the_axes_table_one_names(label):
    for k in range(3):
        lin, ang = _travel(ho.simulate([label], np.random.default_rng(k), "clean"))
        trans, rot = lin.sum(), ang.sum() * LEVER
        if label == "pull":
            assert lin[0] > 0.9 * trans and rot < 0.2 * trans
        elif label == "slide":
            assert lin[1] + lin[2] > 0.9 * trans and rot < 0.2 * trans
        elif label == "swing":
            assert ang[2] > 0.9 * ang.sum() and lin[1] > 0.8 * trans
        elif label == "tilt":
            assert ang[1] > 0.9 * ang.sum() and lin[1] < 0.2 * trans + 1e-3
        else:
            assert ang[0] > 0.9 * ang.sum() and trans < 0.2 * rot


def test_truth_is_contiguous_and_marks_each_onset():
    rng = np.random.default_rng(4)
    for _ in range(20):
        labels = ho.random_sequence(rng)
        demo = ho.simulate(labels, rng, "realistic")
        starts = [a for _, a, _ in demo.truth]
        ends = [b for _, _, b in demo.truth]
        assert [lab for lab, _, _ in demo.truth] == labels
        assert starts[0] == 0.0 and starts[1:] == ends[:-1]
        assert ends[-1] == pytest.approx(demo.t[-1] - demo.t[0], abs=1e-6)
        assert np.allclose(starts[1:], demo.meta["onsets_s"][1:], atol=1e-3)
        for gap, (a, b) in zip(demo.meta["gaps_s"], zip(labels, labels[1:])):
            if a == b:  # two of one kind are always separated by stillness
                assert gap >= ho.SAME_LABEL_GAP_S


def test_overlapping_primitives_put_the_boundary_before_the_previous_end():
    tier = dataclasses.replace(ho.TIERS["clean"], p_overlap=1.0)
    demo = ho.simulate(["twist", "pull"], np.random.default_rng(1), tier)
    assert demo.meta["gaps_s"][0] < 0
    assert demo.truth[1][1] < demo.meta["ends_s"][0]


def test_same_seed_same_recording_and_ablations_keep_the_truth():
    a = ho.simulate(["tilt", "swing", "pull"], np.random.default_rng(9), "realistic")
    b = ho.simulate(["tilt", "swing", "pull"], np.random.default_rng(9), "realistic")
    assert np.array_equal(a.t, b.t) and np.array_equal(a.q, b.q)
    calm = dataclasses.replace(ho.TIERS["realistic"], drift=False, sign_flips=False)
    c = ho.simulate(["tilt", "swing", "pull"], np.random.default_rng(9), calm)
    assert c.truth == a.truth and c.meta["primitives"] == a.meta["primitives"]
    assert not np.array_equal(c.p, a.p)


def test_realistic_logger_defects_are_present():
    rng = np.random.default_rng(2)
    rates, flips, bursts = set(), 0, 0
    for _ in range(12):
        demo = ho.simulate(["twist", "pull"], rng, "realistic")
        rate = demo.meta["rate_hz"]
        rates.add(rate)
        steps = np.diff(demo.t) * rate
        assert np.all(steps > 0.1)                      # jittered but monotonic
        bursts += int(np.any(steps > 5.5))              # a burst of ≥ 5 lost samples
        if demo.meta["sign_flips"] == "random":
            flips += 1
            assert np.any(np.einsum("ij,ij->i", demo.q[1:], demo.q[:-1]) < 0)
        else:  # a logger that keeps qw ≥ 0 flips wherever qw would cross zero
            assert demo.meta["sign_flips"] == "qw>=0" and np.all(demo.q[:, 0] >= 0)
        assert 3.0 <= demo.meta["misalign_deg"] <= 15.0
    assert rates <= {250.0, 500.0, 1000.0} and len(rates) >= 2
    assert 2 <= flips <= 10 and bursts >= 6


def test_clean_tier_is_a_tidy_500_hz_logger():
    demo = ho.simulate(["swing", "slide"], np.random.default_rng(3), "clean")
    assert np.allclose(np.diff(demo.t), 1 / 500) and demo.t[0] == 0.0
    assert demo.meta["misalign_deg"] == 0.0 and demo.meta["dropped"] == 0


def test_profiles_each_displace_one_unit():
    u = np.linspace(0, 1, 20001)
    for prof in (ho.Profile("raised_cosine"), ho.Profile("trapezoid", (0.3,)), ho.Profile("bell", (1.8, 3.2))):
        assert np.trapezoid(prof(u), u) == pytest.approx(1.0, rel=1e-3)
    osc = ho.Profile("oscillation", (3.0, 1.0))(u)
    assert np.trapezoid(np.abs(osc), u) == pytest.approx(3.0, rel=1e-3)
    assert np.trapezoid(osc, u) == pytest.approx(1.0, rel=1e-3)  # +1 −1 +1


def test_dataset_layout_is_readable_by_pickseg(tmp_path):
    out = ho.write_dataset(tmp_path / "ho", seed=0, tier="realistic", n_random=2)
    train, test = sorted((out / "train").glob("*.mat")), sorted((out / "test").glob("*.mat"))
    assert len(train) == 5 * len(LABELS) and len(test) == len(TABLE_II) + 2
    spans = read_label_spans(out / "test" / "seq_07.mat")
    assert [s[0] for s in spans] == TABLE_II[6]
    rec = load_recording(test[0])
    assert rec.t[-1] - rec.t[0] == pytest.approx(read_label_spans(test[0])[-1][2], abs=1e-6)
    manifest = json.loads((out / "dataset.json").read_text())
    assert set(manifest["recordings"]) == {f"{p.parent.name}/{p.stem}" for p in train + test}


def test_override_changes_fields_and_rejects_unknown_keys():
    tier = ho_run.override(ho.TIERS["realistic"], ["drift=false", "misalign_deg=[0, 0]"])
    assert tier.drift is False and tier.misalign_deg == (0, 0) and tier.name == "realistic"
    with pytest.raises(SystemExit, match="unknown key"):
        ho_run.override(tier, ["wobble=1"])


def test_run_scores_table_two_through_the_cli(tmp_path, capsys):
    ho_run.main(["--tiers", "clean", "--seeds", "0", "--random", "0", "--work", str(tmp_path)])
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| ") and "/56 " in line]
    assert [r.split(" | ")[0] for r in rows] == ["| examples", "| rules", f"| {ho_run.BUILTIN}"]

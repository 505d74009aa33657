"""``make_dataset`` and ``pickseg synth``: the dataset layout of docs/formats.md on disk."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io

from pickseg.cli import main
from pickseg.errors import PicksegError
from pickseg.io.labels import read_label_spans
from pickseg.synth import TABLE_II, make_dataset
from pickseg.types import LABELS


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("synth") / "ds", seed=3, extra=2)


def test_train_holds_five_single_primitive_demos_per_label(dataset):
    files = sorted((dataset / "train").glob("*.mat"))
    assert len(files) == 25
    for label in LABELS:
        mine = [f for f in files if f.stem.startswith(label + "_")]
        assert [f.stem for f in mine] == [f"{label}_{k:02d}" for k in range(1, 6)]
        for f in mine:
            spans = read_label_spans(f)
            t = scipy.io.loadmat(f)["t"].ravel()
            assert len(spans) == 1 and spans[0][0] == label
            assert spans[0][1] == 0.0 and spans[0][2] == pytest.approx(t[-1] - t[0], abs=1e-6)


def test_test_holds_table_ii_with_56_primitives_and_the_extras(dataset):
    seqs = sorted((dataset / "test").glob("seq_*.mat"))
    assert [f.stem for f in seqs] == [f"seq_{i:02d}" for i in range(1, 21)]
    labels = [[s[0] for s in read_label_spans(f)] for f in seqs]
    assert labels == TABLE_II and sum(map(len, labels)) == 56
    extras = sorted((dataset / "test").glob("extra_*.mat"))
    assert [f.stem for f in extras] == ["extra_001", "extra_002"]
    for f in extras:
        spans = read_label_spans(f)
        assert spans[-1][0] in ("pull", "slide") and 2 <= len(spans) <= 4


def test_mat_files_have_the_lab_logger_layout(dataset):
    d = scipy.io.loadmat(dataset / "test" / "seq_07.mat")
    n = d["t"].shape[0]
    assert d["t"].shape == (n, 1) and d["p"].shape == (n, 3) and d["x"].shape == (n, 7)
    assert np.array_equal(d["x"][:, :3], d["p"])
    assert np.allclose(np.linalg.norm(d["x"][:, 3:], axis=1), 1.0, atol=1e-9)
    assert 2000 < n < 10000  # a few seconds at 500 Hz


def test_manifest_records_how_the_set_was_made(dataset):
    man = json.loads((dataset / "dataset.json").read_text())
    assert (man["seed"], man["tier"], man["noise"], man["format"]) == (3, "realistic", 1.0, "mat")
    assert man["counts"] == {"train": 25, "test": 20, "extra": 2, "train_primitives": 25,
                             "test_primitives": 56 + sum(len(man["sequences"][f"test/extra_00{j}.mat"])
                                                         for j in (1, 2))}
    assert man["validation"] == [f"test/seq_{i:02d}.mat" for i in (1, 5, 10, 14, 16)]


def test_extra_recordings_leave_the_others_unchanged_and_rewrites_drop_stale_files(dataset, tmp_path):
    out = make_dataset(tmp_path / "again", seed=3, extra=0)
    for name in ("train/tilt_04.mat", "test/seq_13.mat"):
        a, b = scipy.io.loadmat(dataset / name), scipy.io.loadmat(out / name)
        assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["t"], b["t"])
    make_dataset(out, seed=4, extra=1)
    make_dataset(out, seed=4, extra=0)  # replacing an earlier set removes what it no longer has
    assert not list((out / "test").glob("extra_*"))
    other = scipy.io.loadmat(out / "test" / "seq_13.mat")
    assert not np.array_equal(other["t"], scipy.io.loadmat(dataset / "test" / "seq_13.mat")["t"])


def test_a_foreign_folder_is_never_overwritten(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(PicksegError, match="not empty"):
        make_dataset(tmp_path)
    with pytest.raises(PicksegError, match="not a directory"):
        make_dataset(tmp_path / "notes.txt")
    with pytest.raises(PicksegError, match="format"):
        make_dataset(tmp_path / "new", fmt="xlsx")
    with pytest.raises(PicksegError, match="extra"):
        make_dataset(tmp_path / "new", extra=-1)
    assert (tmp_path / "notes.txt").read_text() == "mine" and not (tmp_path / "new").exists()


def test_cli_writes_the_layout_and_prints_one_line(tmp_path, capsys):
    rc = main(["synth", str(tmp_path / "d"), "--seed", "1", "--tier", "hard", "--noise", "0.5",
               "--extra", "1", "--format", "csv"])
    out = capsys.readouterr().out.strip().splitlines()
    assert rc == 0 and len(out) == 1 and "25 train" in out[0] and "tier hard" in out[0]
    assert len(list((tmp_path / "d" / "train").glob("*.csv"))) == 25
    assert len(list((tmp_path / "d" / "test").glob("*.labels.json"))) == 21
    head = (tmp_path / "d" / "test" / "seq_01.csv").read_text().splitlines()[0]
    assert head == "t,px,py,pz,qw,qx,qy,qz"
    rc = main(["synth", str(tmp_path / "n"), "--format", "npz"])
    assert rc == 0 and set(np.load(tmp_path / "n" / "test" / "seq_20.npz")) == {"t", "p", "x"}


def test_cli_refuses_bad_input_with_one_line(tmp_path, capsys):
    (tmp_path / "x.txt").write_text("")
    assert main(["synth", str(tmp_path), "--noise", "-2"]) == 2
    assert main(["synth", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("pickseg: error:") for e in err)
    assert str(tmp_path) in err[1]


def test_cli_help_teaches(capsys):
    with pytest.raises(SystemExit):
        main(["synth", "--help"])
    text = capsys.readouterr().out
    for needle in ("--tier", "--extra", "--format", "examples:", "pickseg synth data/", "hard"):
        assert needle in text

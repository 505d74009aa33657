"""The fast readers for long recordings agree with the exact ones and fall back to them."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest

from pickseg.errors import PicksegError
from pickseg.io import load_recording
from pickseg.io import tables
from pickseg.io.mat5_guard import check_mat5, read_mat5

HEADER = "t,px,py,pz,qw,qx,qy,qz"


def _rows(n=50, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 500.0 + 3.25
    p = rng.normal(scale=0.1, size=(n, 3))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.column_stack([t, p, q])


def _both(path):
    table = tables.read_table(path)
    idx = [table.header.index(c) for c in tables.POSE_HEADER]
    fast = tables._fast_columns(table, idx)
    exact, lines = tables._exact_columns(table, idx, tables.POSE_HEADER)
    return fast, exact, lines


@pytest.mark.parametrize("variant", ["plain", "comments", "spaces", "quotes", "semicolon", "tab",
                                     "reordered", "extra-column", "trailing-delimiter", "nan-cells", "bom"])
def test_fast_csv_reader_gives_the_exact_readers_numbers(tmp_path, variant):
    data = _rows()
    cols = HEADER.split(",")
    sep = {"semicolon": ";", "tab": "\t"}.get(variant, ",")
    order = list(range(8))[::-1] if variant == "reordered" else list(range(8))
    head = [cols[i] for i in order] + (["note"] if variant == "extra-column" else [])
    out = io.StringIO()
    out.write(("\ufeff" if variant == "bom" else "") + ("# logger v2\n\n" if variant == "comments" else "")
              + sep.join(head) + "\n")
    for r, row in enumerate(data):
        cells = [repr(float(row[i])) for i in order]
        if variant == "spaces":
            cells = [f"  {c} " for c in cells]
        if variant == "quotes":
            cells = [f'"{c}"' for c in cells]
        if variant == "nan-cells" and r in (7, 20):
            cells[3] = "" if r == 7 else "NaN"
        if variant == "extra-column":
            cells.append("7")
        line = sep.join(cells) + (sep if variant == "trailing-delimiter" else "")
        if variant == "comments" and r == 10:
            out.write("# a pause\n")
        out.write(line + (" # ok" if variant == "comments" and r == 3 else "") + "\n")
    path = tmp_path / "rec.csv"
    path.write_text(out.getvalue(), encoding="utf-8")
    fast, exact, lines = _both(path)
    assert fast is not None, "the fast reader should vouch for this file"
    # pandas before 3.0 may round the 17th significant digit its own way: far below any sensor
    np.testing.assert_allclose(fast, exact, rtol=1e-13, atol=1e-18)  # NaN == NaN here
    assert len(lines) == len(data)
    if variant != "nan-cells":
        np.testing.assert_array_equal(exact, data)


@pytest.mark.parametrize("bad, message", [
    ("short", "line 8: 7 fields, the header has 8 (truncated row?)"),
    ("extra", "line 8: 9 fields, the header has 8 (an extra value"),
    ("text", "line 8: column py holds 'abc', not a number"),
    ("na", "line 8: column py holds 'NA', not a number"),
])
def test_what_the_fast_reader_cannot_vouch_for_is_judged_line_by_line(tmp_path, bad, message):
    lines = [HEADER] + [",".join(repr(float(v)) for v in row) for row in _rows(20)]
    cells = lines[7].split(",")
    if bad == "short":
        cells = cells[:-1]
    elif bad == "extra":
        cells.append("0.5")
    else:
        cells[2] = "abc" if bad == "text" else "NA"
    lines[7] = ",".join(cells)
    path = tmp_path / "rec.csv"
    path.write_text("\n".join(lines) + "\n")
    table = tables.read_table(path)
    assert tables._fast_columns(table, [table.header.index(c) for c in tables.POSE_HEADER]) is None
    with pytest.raises(PicksegError, match=re.escape(message)):
        load_recording(path)


def test_a_normal_csv_never_takes_the_slow_path(tmp_path, monkeypatch):
    from pickseg.synth.dataset import recording_bytes
    from pickseg.types import Recording

    data = _rows(3000)
    path = tmp_path / "rec.csv"
    path.write_bytes(recording_bytes(Recording(data[:, 0], data[:, 1:4], data[:, 4:]), "csv"))

    def refuse(*a, **k):
        raise AssertionError("exact reader used")

    monkeypatch.setattr(tables, "_exact_columns", refuse)
    rec = load_recording(path)
    assert len(rec) == 3000 and rec.t[0] == 0.0


def _mat_bytes(n, **extra):
    import scipy.io

    data = _rows(n)
    buf = io.BytesIO()
    scipy.io.savemat(buf, {"t": data[:, :1], "x": data[:, 1:], **extra}, format="5")
    return buf.getvalue()


def test_streamed_mat_equals_the_in_memory_walk(tmp_path):
    raw = _mat_bytes(5000, note=np.arange(3.0))  # 5000×7 doubles: streamed, not read whole
    path = tmp_path / "rec.mat"
    path.write_bytes(raw)
    with open(path, "rb") as f:
        streamed = read_mat5(f, len(raw), ("t", "x", "p"))
    walked = check_mat5(raw, ("t", "x", "p"))
    assert set(streamed) == set(walked) == {"t", "x"}
    for k in walked:
        np.testing.assert_array_equal(streamed[k], walked[k])
    rec = load_recording(path)
    np.testing.assert_allclose(rec.p, _rows(5000)[:, 1:4])


def test_a_truncated_long_mat_is_refused_in_one_line(tmp_path):
    raw = _mat_bytes(5000)
    path = tmp_path / "cut.mat"
    path.write_bytes(raw[: len(raw) - 1000])
    with pytest.raises(PicksegError, match="not a readable MATLAB v5 file"):
        load_recording(path)

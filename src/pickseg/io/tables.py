"""CSV tables with a header row: pose recordings and the paper's velocity table.

Parsed line by line (not ``np.loadtxt``) so that every refusal names the line and column at
fault. Columns may come in any order, with whitespace around cells; extra columns are ignored;
an empty cell reads as a missing value (NaN), which the pose checks may interpolate.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import PicksegError
from ..types import CHANNELS, Recording
from .rtde import is_rtde_header, rtde_recording
from .validate import POSE_COLUMNS, build_recording

POSE_HEADER = ("t",) + POSE_COLUMNS
VELOCITY_HEADER = CHANNELS


@dataclass
class Table:
    """Header names and the text rows of a CSV file, with their 1-based line numbers."""

    path: Path
    header: list[str]
    rows: list[list[str]]
    lines: list[int]
    delimiter: str

    def kind(self) -> str:
        """``velocity`` when the header names p_1…w_3 (and not the full pose), else ``pose``."""
        names = set(self.header)
        return "velocity" if set(VELOCITY_HEADER) <= names and not set(POSE_HEADER) <= names else "pose"

    def columns(self, names: tuple[str, ...], what: str) -> np.ndarray:
        """The named columns as an (N, len(names)) float array, or a refusal at the bad cell."""
        missing = [n for n in names if n not in self.header]
        if missing:
            raise PicksegError(self.path, f"missing column{'s' if len(missing) > 1 else ''} "
                                          f"{', '.join(missing)} (a {what} table needs {','.join(names)})")
        idx = [self.header.index(n) for n in names]
        out = np.empty((len(self.rows), len(names)))
        for r, (cells, line) in enumerate(zip(self.rows, self.lines)):
            for c, (k, name) in enumerate(zip(idx, names)):
                cell = cells[k]
                if cell == "":
                    out[r, c] = np.nan
                    continue
                try:
                    out[r, c] = float(cell)
                except ValueError:
                    raise PicksegError(self.path, f"line {line}: column {name} holds {_show(cell)}, "
                                                  f"not a number") from None
        return out


def read_table(path: Path) -> Table:
    """Split a CSV file into header and rows (comma, or ';' / tab when the header uses them)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise PicksegError(path, f"cannot read ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise PicksegError(path, f"not a UTF-8 text CSV file (undecodable byte at offset {exc.start})") from None
    if "\x00" in text:
        raise PicksegError(path, "not a text CSV file (it holds binary data)")
    numbered = [(i + 1, ln.strip()) for i, ln in enumerate(text.splitlines())]
    numbered = [(i, ln) for i, ln in numbered if ln and not ln.startswith("#")]
    if not numbered:
        raise PicksegError(path, "is empty (no header row and no data)")
    head_line, head = numbered[0]
    # comma, ';' or tab; whitespace when the header has none of them (UR's RTDE record.py)
    delim = next((d for d in (",", ";", "\t") if d in head), " " if " " in head else ",")
    header = [h.strip().strip("\"").strip().lower() for h in _split(head, delim)]
    if _is_number(header[0]):
        raise PicksegError(path, f"line {head_line}: no header row; the first line must name the "
                                 f"columns, e.g. {','.join(POSE_HEADER)}")
    dupes = sorted({h for h in header if header.count(h) > 1 and h})
    if dupes:
        raise PicksegError(path, f"line {head_line}: column {', '.join(dupes)} appears more than once")
    rows, lines = [], []
    for line, ln in numbered[1:]:
        cells = [c.strip().strip('"').strip() for c in _split(ln, delim)]
        if len(cells) < len(header):
            raise PicksegError(path, f"line {line}: {len(cells)} fields, the header has {len(header)} "
                                     f"(truncated row?)")
        rows.append(cells)
        lines.append(line)
    if not rows:
        raise PicksegError(path, "has a header but no data rows")
    return Table(path, header, rows, lines, delim)


def load_pose_csv(path: Path, table: Table | None = None) -> Recording:
    """A CSV with columns t,px,py,pz,qw,qx,qy,qz (any order), or a UR RTDE log → Recording."""
    table = table or read_table(path)
    if is_rtde_header(table.header):
        return rtde_recording(path, table)
    if table.kind() == "velocity" and not set(POSE_COLUMNS) <= set(table.header):
        raise PicksegError(path, "is a velocity table (p_1…w_3), not poses; use --input velocity")
    data = table.columns(POSE_HEADER, "pose")
    return build_recording(path, data[:, 0], data[:, 1:])


def _split(line: str, delim: str) -> list[str]:
    return line.split() if delim == " " else line.split(delim)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _show(cell: str) -> str:
    return repr(cell if len(cell) <= 20 else cell[:20] + "…")

"""CSV tables with a header row: pose recordings and the paper's velocity table.

Columns may come in any order, with whitespace around cells; extra columns are ignored; lines
(and everything after a ``#``) are comments; an empty cell reads as a missing value (NaN), which the pose
checks may interpolate. A row with fewer fields than the header, or with an extra non-empty one,
is refused.

An hour at 500 Hz is 1.8 M rows, so the numbers are read by pandas' C parser straight into
float64 columns (no Python object per cell). Whenever that fast reader cannot vouch for the
file — a cell that is not a number, a short or long row, an encoding problem — the file is read
again line by line by the exact reader, whose refusal names the line and column at fault. Both
readers give the same numbers for every file the fast one accepts (pandas before 3.0 may round
the 17th significant digit differently: 1e-14 relative at most, far below any sensor).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import PicksegError, param
from ..types import CHANNELS, Recording
from .rtde import is_rtde_header, rtde_recording
from .validate import POSE_COLUMNS, build_recording

POSE_HEADER = ("t",) + POSE_COLUMNS
VELOCITY_HEADER = CHANNELS
NAN_TEXTS = ("", "nan", "NaN", "NAN", "-nan", "+nan")  # what float() reads as NaN among logger output
_HEAD_CHUNK = 1 << 16


@dataclass
class Table:
    """A CSV file's header and delimiter; its numbers are read on demand by :meth:`columns`."""

    path: Path
    header: list[str]
    delimiter: str
    head_line: int  # 1-based line number of the header row
    _lines: np.ndarray | None = field(default=None, repr=False)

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
        out = _fast_columns(self, idx)
        if out is None:
            out, self._lines = _exact_columns(self, idx, names)
        if len(out) == 0:
            raise PicksegError(self.path, "has a header but no data rows")
        return out

    @property
    def lines(self) -> np.ndarray:
        """1-based file line number of each data row (read again only when a message needs it)."""
        if self._lines is None:
            self._lines = _data_lines(self)
        return self._lines


def read_table(path: Path) -> Table:
    """The header of a CSV file (comma, or ';' / tab when the header uses them), checked."""
    try:
        with open(path, "rb") as f:
            head = f.read(_HEAD_CHUNK)
    except OSError as exc:
        raise PicksegError(path, f"cannot read ({exc.strerror or exc})") from None
    text = _decode(path, head, partial=len(head) >= _HEAD_CHUNK)
    if "\x00" in text:
        raise PicksegError(path, "not a text CSV file (it holds binary data)")
    lines = text.split("\n")
    if len(head) >= _HEAD_CHUNK:
        lines = lines[:-1]  # the last may be cut by the chunk's end
    for i, ln in enumerate(lines):
        ln = _uncomment(ln)
        if ln:
            return _header(path, ln, i + 1)
    if len(head) >= _HEAD_CHUNK:  # only comments in the first chunk: let the exact reader decide
        return _header_exact(path)
    raise PicksegError(path, "is empty (no header row and no data)")


def load_pose_csv(path: Path, table: Table | None = None) -> Recording:
    """A CSV with columns t,px,py,pz,qw,qx,qy,qz (any order), or a UR RTDE log → Recording."""
    table = table or read_table(path)
    if is_rtde_header(table.header):
        return rtde_recording(path, table)
    if table.kind() == "velocity" and not set(POSE_COLUMNS) <= set(table.header):
        raise PicksegError(path, f"is a velocity table (p_1…w_3), not poses; use {param('input', 'velocity')}")
    data = table.columns(POSE_HEADER, "pose")
    return build_recording(path, data[:, 0], data[:, 1:])


# ---------------------------------------------------------------------------- header
def _uncomment(line: str) -> str:
    """The line without its comment (``#`` to the end) and surrounding whitespace."""
    cut = line.find("#")
    return (line if cut < 0 else line[:cut]).strip()


def _header(path: Path, head: str, head_line: int) -> Table:
    # comma, ';' or tab; whitespace when the header has none of them (UR's RTDE record.py)
    delim = next((d for d in (",", ";", "\t") if d in head), " " if " " in head else ",")
    header = [h.strip().strip("\"").strip().lower() for h in _split(head, delim)]
    if _is_number(header[0]):
        raise PicksegError(path, f"line {head_line}: no header row; the first line must name the "
                                 f"columns, e.g. {','.join(POSE_HEADER)}")
    dupes = sorted({h for h in header if header.count(h) > 1 and h})
    if dupes:
        raise PicksegError(path, f"line {head_line}: column {', '.join(dupes)} appears more than once")
    return Table(path, header, delim, head_line)


def _header_exact(path: Path) -> Table:
    for line, ln in _numbered(path):
        return _header(path, ln, line)
    raise PicksegError(path, "is empty (no header row and no data)")


def _decode(path: Path, raw: bytes, partial: bool = False) -> str:
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        if partial and exc.start >= len(raw) - 3:  # a character cut by the chunk's end
            return raw[: exc.start].decode("utf-8-sig")
        raise PicksegError(path, f"not a UTF-8 text CSV file (undecodable byte at offset {exc.start})") from None


# ---------------------------------------------------------------------------- fast reader
def _fast_columns(table: Table, idx: list[int]) -> np.ndarray | None:
    """pandas' C parser into float64, or None when only the exact reader can judge the file.

    One column more than the header is asked for, so a row with an extra field shows there (a
    row with two or more extra fields is a parser error); a short row leaves the header's last
    column empty. Either sends the file to the exact reader.
    """
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - a core dependency; the exact reader still works
        return None
    ncol = len(table.header)
    wanted = sorted(set(idx) | {ncol - 1, ncol})
    try:
        df = pd.read_csv(
            table.path, sep=r"\s+" if table.delimiter == " " else table.delimiter,
            header=None, skiprows=table.head_line,
            names=list(range(ncol + 1)), dtype={i: np.float64 for i in wanted}, engine="c",
            skipinitialspace=True, keep_default_na=False, na_values=list(NAN_TEXTS), comment="#",
            skip_blank_lines=True, encoding="utf-8", quotechar='"', on_bad_lines="error",
            encoding_errors="strict")
    except (ValueError, UnicodeError, OSError, MemoryError, pd.errors.ParserError):
        return None
    except Exception:  # noqa: BLE001 - anything else pandas raises: the exact reader decides
        return None
    extra = df[ncol].to_numpy()
    if len(df) and (np.isnan(df[ncol - 1].to_numpy()).any() or not np.isnan(extra).all()):
        return None
    out = np.empty((len(df), len(idx)))
    for j, k in enumerate(idx):
        out[:, j] = df[k].to_numpy()
    return out


# ---------------------------------------------------------------------------- exact reader
def _numbered(path: Path):
    """(1-based line number, stripped text) of every line that is neither blank nor a comment."""
    try:
        f = open(path, "rb")
    except OSError as exc:
        raise PicksegError(path, f"cannot read ({exc.strerror or exc})") from None
    offset = 0
    with f:
        for i, raw in enumerate(f):
            if i == 0 and raw.startswith(b"\xef\xbb\xbf"):
                raw, offset = raw[3:], 3
            if b"\x00" in raw:
                raise PicksegError(path, "not a text CSV file (it holds binary data)")
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise PicksegError(path, "not a UTF-8 text CSV file "
                                         f"(undecodable byte at offset {offset + exc.start})") from None
            offset += len(raw)
            ln = _uncomment(text)
            if ln:
                yield i + 1, ln


def _data_lines(table: Table) -> np.ndarray:
    rows = (line for line, _ in _numbered(table.path) if line > table.head_line)
    return np.fromiter(rows, dtype=np.int64)


def _exact_columns(table: Table, idx: list[int], names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Line by line: every refusal names its line (and column); O(rows) memory only."""
    path, ncol = table.path, len(table.header)
    cols: list[list[float]] = [[] for _ in idx]
    lines: list[int] = []
    for line, ln in _numbered(path):
        if line <= table.head_line:
            continue
        cells = [c.strip().strip('"').strip() for c in _split(ln, table.delimiter)]
        check_row_width(path, line, cells, ncol)
        for c, (k, name) in enumerate(zip(idx, names)):
            cell = cells[k]
            if cell == "":
                cols[c].append(np.nan)
                continue
            try:
                cols[c].append(float(cell))
            except ValueError:
                raise PicksegError(path, f"line {line}: column {name} holds {_show(cell)}, "
                                         f"not a number") from None
        lines.append(line)
    out = np.array(cols, dtype=np.float64).T.reshape(len(lines), len(idx))
    return np.ascontiguousarray(out), np.asarray(lines, dtype=np.int64)


def check_row_width(path: Path, line: int, cells: list[str], n_header: int) -> None:
    """A row must have the header's fields: fewer is a truncated row, more a shifted or merged one.

    An empty field after the last column (a trailing delimiter) is tolerated; a value there
    is refused, since no column says what it is and the row's other cells may be shifted too.
    """
    n = len(cells)
    if n < n_header:
        raise PicksegError(path, f"line {line}: {n} fields, the header has {n_header} (truncated row?)")
    if n > n_header and any(c != "" for c in cells[n_header:]):
        raise PicksegError(path, f"line {line}: {n} fields, the header has {n_header} "
                                 "(an extra value: a missing header name or a stray delimiter?)")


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

"""A pure-Python walk of a MATLAB v5 file's element tree, run before ``scipy.io.loadmat``.

scipy's compiled reader trusts the file: a damaged array header (for instance a complex flag
with no imaginary part) makes it read past its buffer and crash the interpreter with SIGSEGV,
which no ``except`` can catch (found by the fuzz tests). This walk checks that every element
fits inside its parent and that the variables we read are plain numeric matrices whose data
size matches their dimensions, so scipy only ever sees well-formed data for them.

Having checked them, the walk also hands back those plain real matrices, so the common file (a
logger's ``t`` and ``x``) is read without importing scipy.io at all — a third of the start-up
time of a one-file command. :func:`read_mat5` does the same walk on an open file, reading the
numbers of a large variable straight into its float64 array, so an hour-long recording is
never held twice (as file bytes and as numbers).
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

MI_INT8, MI_INT32, MI_UINT32, MI_MATRIX, MI_COMPRESSED = 1, 5, 6, 14, 15
# element data types that may hold numbers, with their item sizes
_ITEMSIZE = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 9: 8, 12: 8, 13: 8}
_NUMERIC_CLASSES = range(6, 16)  # mxDOUBLE … mxUINT64
MAX_DECOMPRESSED = 1 << 30  # a recording is a few MB; refuse zip bombs


class MatStructureError(ValueError):
    """The file's element tree is damaged; the message says where."""


class LogicalData(MatStructureError):
    """A wanted variable holds MATLAB logicals (true/false), not numbers."""

    def __init__(self, name: str) -> None:
        super().__init__(f"{name} holds logical values")
        self.name = name


# storage type of a numeric element → NumPy type (MATLAB may store doubles as smaller integers)
_NUMPY = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 9: "f8", 12: "i8", 13: "u8"}
_LOGICAL_FLAG = 1 << 9


def check_mat5(raw: bytes, wanted: tuple[str, ...]) -> dict | None:
    """Raise :class:`MatStructureError` unless the v5 file in ``raw`` is safe for loadmat.

    Returns the wanted variables as float arrays when every one found is a plain real numeric
    matrix (what loadmat would give, as float64), or None when loadmat should read the file
    (text, cells, complex or logical data: its conversions and our refusals of them apply).
    """
    found: dict = {}
    plain = True
    if len(raw) < 128:
        raise MatStructureError("file shorter than the 128-byte MAT header")
    endian = {b"IM": "<", b"MI": ">"}.get(raw[126:128])
    if endian is None:
        raise MatStructureError("no MAT v5 endian marker at byte 126")
    pos = 128
    while pos < len(raw):
        if len(raw) - pos < 8:
            raise MatStructureError(f"truncated element tag at byte {pos}")
        mdtype, nbytes = struct.unpack_from(endian + "II", raw, pos)
        body = raw[pos + 8: pos + 8 + nbytes]
        if len(body) < nbytes:
            raise MatStructureError(f"element at byte {pos} claims {nbytes} bytes, file ends first")
        compressed = mdtype == MI_COMPRESSED
        if compressed:
            body, mdtype = _inflate(body, endian, pos)
        if mdtype != MI_MATRIX:
            raise MatStructureError(f"top-level element at byte {pos} has type {mdtype}, not a matrix")
        got = _check_matrix(body, endian, wanted)
        if got is not None:
            name, array = got
            if array is None or name in found:
                plain = False
            found[name] = array
        pos += 8 + nbytes + (0 if compressed else -nbytes % 8)
    return found if plain else None


STREAM_MIN_BYTES = 1 << 16  # smaller matrices are read whole and walked by _check_matrix


def read_mat5(f, size: int, wanted: tuple[str, ...]) -> dict | None:
    """:func:`check_mat5` on the open binary file ``f`` of ``size`` bytes, without reading it whole.

    Same checks and same result for uncompressed files; a large wanted variable's data go
    straight from the file into its array. Returns None when the file needs the in-memory walk
    (a compressed element, or a wanted variable that is not a plain real numeric matrix), and
    the caller then reads it whole and calls :func:`check_mat5`.
    """
    f.seek(0)
    header = f.read(128)
    if len(header) < 128:
        raise MatStructureError("file shorter than the 128-byte MAT header")
    endian = {b"IM": "<", b"MI": ">"}.get(header[126:128])
    if endian is None:
        raise MatStructureError("no MAT v5 endian marker at byte 126")
    found: dict = {}
    pos = 128
    while pos < size:
        if size - pos < 8:
            raise MatStructureError(f"truncated element tag at byte {pos}")
        f.seek(pos)
        mdtype, nbytes = struct.unpack(endian + "II", f.read(8))
        if pos + 8 + nbytes > size:
            raise MatStructureError(f"element at byte {pos} claims {nbytes} bytes, file ends first")
        if mdtype == MI_COMPRESSED:
            return None
        if mdtype != MI_MATRIX:
            raise MatStructureError(f"top-level element at byte {pos} has type {mdtype}, not a matrix")
        if nbytes < STREAM_MIN_BYTES:
            got = _check_matrix(f.read(nbytes), endian, wanted)
        else:
            got = _stream_matrix(f, pos + 8, nbytes, endian, wanted)
        if got is not None:
            name, array = got
            if array is None or name in found:
                return None
            found[name] = array
        pos += 8 + nbytes + (-nbytes % 8)
    return found


def _stream_matrix(f, start: int, nbytes: int, endian: str, wanted: tuple[str, ...]):
    """:func:`_check_matrix` for a large matrix element whose body starts at byte ``start``."""
    head = f.read(min(nbytes, 4096))
    subs, pos = [], 0
    while len(subs) < 3:  # array flags, dimensions, name: all in the first few hundred bytes
        if len(head) - pos < 8:
            raise MatStructureError("matrix header is not array flags, dimensions, name")
        word, n = struct.unpack_from(endian + "II", head, pos)
        if word >> 16:
            if (word >> 16) > 4:
                raise MatStructureError("small data element larger than 4 bytes")
            subs.append((word & 0xFFFF, head[pos + 4: pos + 4 + (word >> 16)]))
            pos += 8
            continue
        if pos + 8 + n > len(head):
            raise MatStructureError("matrix header is not array flags, dimensions, name")
        subs.append((word, head[pos + 8: pos + 8 + n]))
        pos += 8 + n + (-n % 8)
    if subs[0][0] != MI_UINT32 or len(subs[0][1]) != 8 or subs[1][0] != MI_INT32:
        raise MatStructureError("matrix header is not array flags, dimensions, name")
    f.seek(start + pos)
    rest_tag = f.read(8) if nbytes - pos >= 8 else b""
    name = subs[2][1].decode("latin-1") if subs[2][0] in (MI_INT8, 2) else None
    flags = struct.unpack_from(endian + "I", subs[0][1], 0)[0]
    dims_raw = subs[1][1]
    simple = (name in wanted and len(dims_raw) == 8 and len(rest_tag) == 8
              and flags & 0xFF in _NUMERIC_CLASSES and not flags >> 11 & 1 and not flags & _LOGICAL_FLAG)
    if simple:
        mdtype, n = struct.unpack(endian + "II", rest_tag)
        dims = np.frombuffer(dims_raw, dtype=endian + "i4")
        count = int(np.prod(dims.astype(np.int64)))
        size = _ITEMSIZE.get(mdtype)
        # one data part, the body's last sub-element (a complex flag would promise a second)
        simple = (not mdtype >> 16 and size is not None and bool(np.all(dims >= 0)) and n == count * size
                  and nbytes - (pos + 8 + n) in (0, -n % 8))
    if not simple:  # anything else: the whole-body walk judges it (and refuses as it does)
        f.seek(start)
        return _check_matrix(f.read(nbytes), endian, wanted)
    values = np.empty(count, dtype=endian + _NUMPY[mdtype])
    if f.readinto(memoryview(values).cast("B")) != n:
        raise MatStructureError(f"variable {name}: data does not match its dimensions")
    if values.dtype != np.float64:
        values = values.astype(np.float64)
    return name, values.reshape(tuple(int(d) for d in dims), order="F")


def _inflate(body: bytes, endian: str, pos: int) -> tuple[bytes, int]:
    d = zlib.decompressobj()
    try:
        out = d.decompress(body, MAX_DECOMPRESSED)
    except zlib.error as exc:
        raise MatStructureError(f"compressed element at byte {pos}: {exc}") from None
    if d.unconsumed_tail:
        raise MatStructureError(f"compressed element at byte {pos} expands beyond {MAX_DECOMPRESSED} bytes")
    if len(out) < 8:
        raise MatStructureError(f"compressed element at byte {pos} holds no matrix")
    mdtype, nbytes = struct.unpack_from(endian + "II", out, 0)
    if 8 + nbytes > len(out):
        raise MatStructureError(f"compressed element at byte {pos} is truncated")
    return out[8: 8 + nbytes], mdtype


def _sub_elements(body: bytes, endian: str) -> list[tuple[int, bytes]]:
    """Split a matrix body into (type, data) sub-elements, small-data-element form included."""
    out, pos = [], 0
    while pos < len(body):
        if len(body) - pos < 8:
            raise MatStructureError("truncated sub-element tag inside a matrix")
        word, nbytes = struct.unpack_from(endian + "II", body, pos)
        if word >> 16:  # small data element: size in the upper half, data in the next 4 bytes
            mdtype, size = word & 0xFFFF, word >> 16
            if size > 4:
                raise MatStructureError("small data element larger than 4 bytes")
            out.append((mdtype, body[pos + 4: pos + 4 + size]))
            pos += 8
            continue
        if pos + 8 + nbytes > len(body):
            raise MatStructureError("sub-element runs past the end of its matrix")
        out.append((word, body[pos + 8: pos + 8 + nbytes]))
        pos += 8 + nbytes + (-nbytes % 8)
    return out


def _check_matrix(body: bytes, endian: str, wanted: tuple[str, ...]):
    """None for a variable we do not read; else (name, float array, or None if not plain)."""
    if not body:
        return None  # an empty matrix element: scipy reads it as an empty array
    subs = _sub_elements(body, endian)
    if len(subs) < 3 or subs[0][0] != MI_UINT32 or len(subs[0][1]) != 8 or subs[1][0] != MI_INT32:
        raise MatStructureError("matrix header is not array flags, dimensions, name")
    flags = struct.unpack_from(endian + "I", subs[0][1], 0)[0]
    dims_raw = subs[1][1]
    if len(dims_raw) % 4 or len(dims_raw) < 8:
        raise MatStructureError("matrix dimensions are malformed")
    dims = np.frombuffer(dims_raw, dtype=endian + "i4")
    if np.any(dims < 0):
        raise MatStructureError("matrix has a negative dimension")
    if subs[2][0] not in (MI_INT8, 2):
        raise MatStructureError("matrix name is not text")
    name = subs[2][1].decode("latin-1")
    if name not in wanted:
        return None
    mclass, complex_ = flags & 0xFF, bool(flags >> 11 & 1)
    if mclass not in _NUMERIC_CLASSES:
        return name, None  # not numeric: the loader refuses it by class without reading its data
    data = subs[3:]
    if len(data) != 1 + complex_:
        raise MatStructureError(f"variable {name} has {len(data)} data parts, its flags promise {1 + complex_}")
    count = int(np.prod(dims.astype(np.int64)))
    for mdtype, part in data:
        size = _ITEMSIZE.get(mdtype)
        if size is None or len(part) != count * size:
            raise MatStructureError(f"variable {name}: data does not match its dimensions "
                                    f"{'×'.join(map(str, dims))}")
    if flags & _LOGICAL_FLAG:  # loadmat hands logicals back as uint8: 0/1 would pass for poses
        raise LogicalData(name)
    if complex_ or len(dims) != 2:
        return name, None
    mdtype, part = data[0]
    values = np.frombuffer(part, dtype=endian + _NUMPY[mdtype]).astype(np.float64)
    return name, values.reshape(tuple(int(d) for d in dims), order="F")

"""Structural check of MATLAB MAT files, so that scipy's reader only ever sees well-formed ones.

``scipy.io.loadmat`` (1.17) looks up the data type code of an element in a fixed table without
checking it: a crafted file with a reserved code (8, 10, 11), a code >= 19, or miMATRIX /
miCOMPRESSED where numbers or text belong, crashes the process (segfault). `check_mat` walks the
element structure first, the way scipy's reader will, and refuses whatever the MAT-file format
(MathWorks, "MAT-File Format", level 5 and level 4) does not allow.

Level 5, as walked here:

- 128-byte header: 116 bytes of text, 8 bytes subsystem offset, uint16 version 0x0100 (0x0200
  is v7.3, HDF5: refused), endian indicator ``IM`` (little-endian) or ``MI`` (big-endian).
- Top-level elements, each an 8-byte tag (uint32 type, uint32 nbytes) and nbytes of data:
  miMATRIX (14), or miCOMPRESSED (15), a zlib stream holding one miMATRIX element.
- Inside a miMATRIX, sub-elements padded to 8 bytes; one whose data fits in 4 bytes may use the
  small form (nbytes in the upper 16 bits of the first word, the type in the lower 16, the data
  in the second word). In order: array flags (miUINT32, 8 bytes: class, complex/logical/global
  bits, nzmax); dimensions (miINT32, 2 to 32 sizes); name (miINT8); then by class: numeric -
  real [and imaginary] part of prod(dims) numbers; char - the characters; sparse - row
  indices, column starts, real [and imaginary] values; cell - prod(dims) miMATRIX; struct -
  field name length (miINT32), field names (miINT8), prod(dims) x fields miMATRIX; object -
  class name (miINT8), then as struct; function handle - one miMATRIX; opaque (MATLAB classes
  such as ``string``) - no dimensions, three miINT8 texts and one miMATRIX. A nested miMATRIX
  of 0 bytes is an empty array. The sub-elements must fill their miMATRIX exactly.

Level 4 (no text header; a zero byte in the first four): per variable five int32 (type code
MOPT, rows, columns, imaginary flag, name length), the name ending in a NUL byte, then
rows x columns numbers (twice for complex); a sparse matrix is stored as its (i, j, value) rows.

A valid level-5 file is returned with every compressed element inflated, so scipy reads exactly
the bytes that were checked and inflates nothing itself.
"""

from __future__ import annotations

import math
import struct
import zlib

import numpy as np

from .errors import SpectrumFormatError

__all__ = ["MAX_DEPTH", "check_mat"]

#: Deepest nesting of arrays (cells, structs, objects) accepted; the variable itself is level 1.
MAX_DEPTH = 16

#: numpy type of each numeric MAT data type code
_DTYPES = {
    1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 9: "f8", 12: "i8", 13: "u8",
}  # fmt: skip
_TYPE_NAMES = {
    1: "miINT8", 2: "miUINT8", 3: "miINT16", 4: "miUINT16", 5: "miINT32", 6: "miUINT32",
    7: "miSINGLE", 9: "miDOUBLE", 12: "miINT64", 13: "miUINT64", 14: "miMATRIX",
    15: "miCOMPRESSED", 16: "miUTF8", 17: "miUTF16", 18: "miUTF32",
}  # fmt: skip
_INT8, _INT32, _UINT32, _MATRIX, _COMPRESSED, _UTF8 = 1, 5, 6, 14, 15, 16
_INTEGERS = {1, 2, 3, 4, 5, 6, 12, 13}
_TEXT = {1, 2, 4, 16, 17, 18}  # the types scipy decodes as characters
_NUMERIC_EXPECTED = "a numeric data type (miINT8 to miUINT64, miSINGLE, miDOUBLE)"
_CELL, _STRUCT, _OBJECT, _CHAR, _SPARSE, _FUNCTION, _OPAQUE = 1, 2, 3, 4, 5, 16, 17
_NUMERIC_CLASSES = range(6, 16)
_V4_ITEMSIZE = (8, 4, 4, 2, 2, 1)  # by the precision digit P of MOPT


def check_mat(data: bytes, label: str, max_bytes: int) -> bytes:
    """Return MAT file bytes that are safe for ``scipy.io.loadmat``, or refuse the file.

    Parameters
    ----------
    data : bytes
        The file content.
    label : str
        File name for messages.
    max_bytes : int
        Limit on the total size of the compressed elements once inflated [bytes].

    Returns
    -------
    bytes
        Level 5: the header and every variable as a plain miMATRIX element (compressed ones
        inflated). Level 4: `data` unchanged.

    Raises
    ------
    SpectrumFormatError
        What is wrong, at which byte, and what was expected.
    """
    if len(data) >= 4 and 0 in data[:4]:
        _check_v4(data, label)
        return data
    if len(data) < 128:
        _fail(label, "", len(data), f"header cut short ({len(data)} bytes)", "a 128-byte header")
    order = {b"IM": "<", b"MI": ">"}.get(data[126:128])
    if order is None:
        _fail(label, "", 126, f"endian indicator {data[126:128]!r}", "'IM' or 'MI'")
    (version,) = struct.unpack_from(order + "H", data, 124)
    if version == 0x0200:
        raise SpectrumFormatError(
            "MATLAB v7.3 (HDF5) files are not supported: expected a file saved with "
            "save(..., '-v7')",
            label,
        )
    if version != 0x0100:
        _fail(label, "", 124, f"version 0x{version:04x}", "0x0100 (MAT-file level 5)")
    walker = _Walker(data, order, label, "")
    parts, pos, inflated = [data[:128]], 128, 0
    while pos < len(data):
        mtype, nbytes, start, _ = walker.tag(pos, len(data), "variable", pad=False)
        if mtype == _COMPRESSED:
            where = f" of the data inflated from the miCOMPRESSED element at byte {pos}"
            raw = _inflate(data[start : start + nbytes], max_bytes - inflated, label, pos)
            inflated += len(raw)
            inner = _Walker(raw, order, label, where)
            end = inner.matrix(0, len(raw), 1)
            if end != len(raw):
                inner.fail(end, f"{len(raw) - end} bytes after the array", "one miMATRIX element")
            parts.append(raw)
            pos = start + nbytes
        elif mtype == _MATRIX:
            end = walker.matrix(pos, len(data), 1)
            parts.append(memoryview(data)[pos:end])
            pos = end
        else:
            walker.fail(pos, f"a top-level {_type_name(mtype)} element", "miMATRIX or miCOMPRESSED")
    return b"".join(parts) if inflated else data  # without compression, parts make up data


def _fail(label: str, where: str, offset: int, problem: str, expected: str):
    raise SpectrumFormatError(
        f"not a readable MATLAB .mat file: {problem} at byte {offset}{where}: expected {expected}",
        label,
    )


def _type_name(code: int) -> str:
    if code in _TYPE_NAMES:
        return _TYPE_NAMES[code]
    return f"data type {code} ({'reserved' if code in (8, 10, 11) else 'unknown'})"


def _inflate(chunk: bytes, budget: int, label: str, pos: int) -> bytes:
    """Inflate one miCOMPRESSED element, refusing more than `budget` bytes of output."""
    inflater = zlib.decompressobj()
    try:
        raw = inflater.decompress(chunk, max(budget, 0) + 1)
    except zlib.error as exc:
        _fail(label, "", pos, f"miCOMPRESSED element with corrupt zlib data ({exc})", "zlib data")
    if len(raw) > budget:
        _fail(
            label,
            "",
            pos,
            "miCOMPRESSED element that inflates past the limit",
            f"at most {budget} bytes once inflated",
        )
    if not inflater.eof:
        _fail(label, "", pos, "miCOMPRESSED element whose zlib data is cut short", "zlib data")
    if inflater.unused_data.strip(b"\0"):
        _fail(label, "", pos, "bytes after the zlib data of a miCOMPRESSED element", "none")
    return raw


class _Walker:
    """Walks the elements of one level-5 byte buffer (the file, or one inflated element)."""

    def __init__(self, buf: bytes, order: str, label: str, where: str):
        self.buf, self.order, self.label, self.where = buf, order, label, where
        self.variable: str | None = None

    def fail(self, offset: int, problem: str, expected: str):
        name = f" (variable {self.variable!r})" if self.variable is not None else ""
        _fail(self.label, self.where + name, offset, problem, expected)

    def tag(self, pos: int, end: int, role: str, small: bool = False, pad: bool = True):
        """Return ``(type, nbytes, data start, next element)`` of the element at `pos`."""
        if end - pos < 8:
            self.fail(pos, f"{role} tag cut short ({end - pos} bytes left)", "an 8-byte tag")
        word, nbytes = struct.unpack_from(self.order + "II", self.buf, pos)
        if small and word >> 16:
            if word >> 16 > 4:
                self.fail(pos, f"small {role} element of {word >> 16} bytes", "at most 4 bytes")
            return word & 0xFFFF, word >> 16, pos + 4, pos + 8
        start = pos + 8
        stop = start + nbytes + (-nbytes % 8 if pad else 0)
        if stop > end:
            self.fail(
                pos,
                f"{role} of {nbytes} bytes running past the end ({end - start} bytes left)",
                "an element that fits",
            )
        return word, nbytes, start, stop

    def element(self, pos: int, end: int, role: str, allowed, expected: str):
        """`tag` of a sub-element (small form allowed) whose type must be in `allowed`."""
        mtype, nbytes, start, stop = self.tag(pos, end, role, small=True)
        if mtype not in allowed:
            self.fail(pos, f"{role} of {_type_name(mtype)}", expected)
        return mtype, nbytes, start, stop

    def values(self, pos, end, role, allowed=_DTYPES, count=None, expected=_NUMERIC_EXPECTED):
        """Check a numeric sub-element; return ``(next element, its values as an array)``."""
        mtype, nbytes, start, stop = self.element(pos, end, role, allowed, expected)
        dtype = np.dtype(self.order + _DTYPES[mtype])
        if nbytes % dtype.itemsize:
            self.fail(pos, f"{role} of {nbytes} bytes", f"a multiple of {dtype.itemsize} bytes")
        n = nbytes // dtype.itemsize
        if count is not None and n != count:
            self.fail(pos, f"{role} of {n} values", f"{count} values")
        return stop, np.frombuffer(self.buf, dtype, n, start)

    def text(self, pos: int, end: int, role: str) -> tuple[int, str]:
        mtype, nbytes, start, stop = self.element(pos, end, role, {_INT8, _UTF8}, "miINT8 text")
        raw = self.buf[start : start + nbytes]
        if mtype == _UTF8 and not raw.isascii():
            self.fail(pos, f"{role} with non-ASCII bytes", "ASCII text")
        return stop, raw.decode("latin-1")

    def matrix(self, pos: int, end: int, depth: int) -> int:
        """Check the miMATRIX element at `pos` (inside ``[pos, end)``); return what follows."""
        mtype, nbytes, start, stop = self.tag(pos, end, "array")
        if mtype != _MATRIX:
            self.fail(pos, f"{_type_name(mtype)} element", "a miMATRIX element (an array)")
        if depth == 1:
            self.variable = None
            if nbytes == 0:
                self.fail(pos, "an empty top-level miMATRIX", "a variable")
        elif nbytes == 0:
            return stop  # an empty array (in a cell or a struct field)
        if depth > MAX_DEPTH:
            self.fail(pos, f"arrays nested {depth} deep", f"at most {MAX_DEPTH} levels")
        end = start + nbytes
        flags_type, flags_bytes, at, p = self.tag(start, end, "array flags")
        if (flags_type, flags_bytes) != (_UINT32, 8):
            self.fail(start, "array flags that are not 8 bytes of miUINT32", "miUINT32, 8 bytes")
        (flags,) = struct.unpack_from(self.order + "I", self.buf, at)
        mclass, is_complex, is_logical = flags & 0xFF, flags >> 11 & 1, flags >> 9 & 1
        if mclass == _OPAQUE:
            for role in ("object name", "type system name", "class name"):
                p, name = self.text(p, end, role)
                if depth == 1 and self.variable is None:
                    self.variable = name
            p = self.matrix(p, end, depth + 1)
        elif mclass in _NUMERIC_CLASSES or 1 <= mclass <= 5 or mclass == _FUNCTION:
            at = p
            p, dims = self.values(p, end, "dimensions", {_INT32, _UINT32}, expected="miINT32")
            if not 2 <= dims.size <= 32 or dims.min() < 0 or dims.max() >= 2**31:
                self.fail(at, f"dimensions {dims.tolist()}", "2 to 32 sizes, each >= 0")
            p, name = self.text(p, end, "array name")
            if depth == 1:
                self.variable = name
            count = math.prod(int(d) for d in dims)
            p = self._contents(p, end, depth, mclass, dims, count, is_complex, is_logical)
        else:
            self.fail(at, f"array class {mclass}", "a MATLAB array class (1 to 17)")
        if p != end:
            self.fail(p, f"{end - p} bytes left over in the array", "sub-elements filling it")
        return stop

    def _contents(self, p, end, depth, mclass, dims, count, is_complex, is_logical) -> int:
        if mclass in _NUMERIC_CLASSES:
            for part in ("real part", "imaginary part")[: 1 + is_complex]:
                p, _ = self.values(p, end, part, count=count)
        elif mclass == _CHAR:
            p = self._chars(p, end, count)
        elif mclass == _SPARSE:
            p = self._sparse(p, end, dims, is_complex, is_logical)
        elif mclass in (_CELL, _FUNCTION):
            p = self._matrices(p, end, depth, 1 if mclass == _FUNCTION else count)
        else:  # struct or object
            if mclass == _OBJECT:
                p, _ = self.text(p, end, "class name")
            p = self._fields(p, end, depth, count)
        return p

    def _chars(self, p: int, end: int, count: int) -> int:
        mtype, nbytes, start, stop = self.element(
            p, end, "character data", _TEXT, "miUINT16, miUINT8, miINT8 or miUTF8/16/32 text"
        )
        if mtype in _DTYPES:
            n, left = divmod(nbytes, np.dtype(_DTYPES[mtype]).itemsize)
        else:
            endian = "" if mtype == _UTF8 else {"<": "-le", ">": "-be"}[self.order]
            codec = {16: "utf-8", 17: "utf-16", 18: "utf-32"}[mtype] + endian
            n, left = len(self.buf[start : start + nbytes].decode(codec, "replace")), 0
        if nbytes == 0 and count <= len(self.buf):
            return stop  # blanks, as scipy reads an empty element (MATLAB writes some)
        if left or n != count:
            self.fail(p, f"{n} characters", f"{count} (the product of the dimensions)")
        return stop

    def _sparse(self, p: int, end: int, dims, is_complex: int, is_logical: int) -> int:
        if dims.size != 2:
            self.fail(p, f"a sparse array of {dims.size} dimensions", "2 dimensions")
        rows, cols = int(dims[0]), int(dims[1])
        at = p
        integers = "an integer data type (miINT32)"
        p, ir = self.values(p, end, "row indices", _INTEGERS, expected=integers)
        p, jc = self.values(p, end, "column starts", _INTEGERS, cols + 1, integers)
        nnz = int(jc[-1])
        if jc[0] != 0 or np.any(np.diff(jc.astype(np.int64)) < 0) or nnz > ir.size:
            self.fail(at, "column starts out of order", f"0 rising to at most {ir.size}")
        if nnz and (ir[:nnz].min() < 0 or ir[:nnz].max() >= rows):
            self.fail(at, "row indices out of range", f"indices from 0 to {rows - 1}")
        if is_logical:  # MATLAB stores logical values as nnz bytes, whatever the declared type
            _, nbytes, _, stop = self.element(p, end, "values", _DTYPES, _NUMERIC_EXPECTED)
            if nbytes == nnz:
                return stop
        p, real = self.values(p, end, "real part")
        if is_complex:
            p, _ = self.values(p, end, "imaginary part", count=real.size)
        return p

    def _matrices(self, p: int, end: int, depth: int, count: int) -> int:
        if count * 8 > end - p:
            self.fail(p, f"room for fewer than {count} arrays", f"{count} miMATRIX elements")
        for _ in range(count):
            p = self.matrix(p, end, depth + 1)
        return p

    def _fields(self, p: int, end: int, depth: int, count: int) -> int:
        at = p
        p, length = self.values(p, end, "field name length", {_INT32, _UINT32}, 1, "miINT32")
        width = int(length[0])
        if not 1 <= width < 2**31:
            self.fail(at, f"field name length {width}", "a positive length")
        at = p
        p, names = self.text(p, end, "field names")
        if len(names) % width:
            self.fail(at, f"{len(names)} bytes of field names", f"a multiple of {width}")
        for i in range(0, len(names), width):
            name = names[i : i + width].split("\0")[0]
            if len(name) == width or not name or not name.isascii():
                self.fail(at, f"field name {names[i : i + width]!r}", "ASCII ending in a NUL byte")
        return self._matrices(p, end, depth, count * (len(names) // width))


def _check_v4(data: bytes, label: str) -> None:
    """Check the variables of a level-4 MAT file (the byte order is told by the first MOPT)."""
    (mopt,) = struct.unpack_from("<i", data)
    order = "<" if 0 <= mopt <= 5000 else ">"
    pos = 0
    while pos < len(data):
        if len(data) - pos < 20:
            _fail(label, "", pos, "MAT v4 variable header cut short", "20 bytes")
        mopt, rows, cols, imagf, namlen = struct.unpack_from(order + "5i", data, pos)
        m, o, p, t = mopt // 1000, mopt // 100 % 10, mopt // 10 % 10, mopt % 10
        if not 0 <= mopt <= 5000 or m != (order == ">") or o or p > 5 or t > 2:
            _fail(label, "", pos, f"MAT v4 type code {mopt}", f"{int(order == '>')}0PT, P <= 5")
        if imagf not in (0, 1) or rows < 0 or cols < 0 or namlen < 1:
            _fail(
                label,
                "",
                pos,
                f"MAT v4 header (rows {rows}, columns {cols}, imagf {imagf}, name {namlen} bytes)",
                "sizes >= 0, imagf 0 or 1 and a name",
            )
        start = pos + 20 + namlen
        stop = start + rows * cols * _V4_ITEMSIZE[p] * (1 + imagf)
        if stop > len(data):
            _fail(label, "", pos, "MAT v4 variable running past the end", "a variable that fits")
        if data[start - 1] != 0:
            _fail(label, "", pos + 20, "MAT v4 name without a final NUL byte", "a NUL byte")
        pos = stop

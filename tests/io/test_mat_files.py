"""MAT files: whatever scipy.io.savemat writes loads; malformed files are refused, never crash."""

from __future__ import annotations

import io
import json
import os
import signal
import struct
import subprocess
import sys
import time
import warnings
import zlib
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.sparse
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.io import SpectrumFormatError, read_spectrum, read_time_history
from app.io._matfile import MAX_DEPTH, check_mat

REPO = Path(__file__).resolve().parents[2]
LABEL = "probe.mat"
F = np.array([2.0, 4.0, 8.0, 16.0, 32.0, 63.0, 125.0])
H = np.linspace(1.0, 2.0, 7) * np.exp(-1j * np.linspace(0.1, 1.4, 7))


def _savemat(variables: dict, **options) -> bytes:
    buffer = io.BytesIO()
    scipy.io.savemat(buffer, variables, **options)
    return buffer.getvalue()


# -- hand-built level-5 elements (order "<" writes 'IM' files, ">" writes 'MI' files) ----------


def _el(code: int, payload: bytes, order: str = "<") -> bytes:
    return struct.pack(order + "II", code, len(payload)) + payload + b"\0" * (-len(payload) % 8)


def _small(code: int, payload: bytes, order: str = "<") -> bytes:
    return struct.pack(order + "I", len(payload) << 16 | code) + payload.ljust(4, b"\0")


def _header(order: str = "<", version: int = 0x0100) -> bytes:
    text = b"MATLAB 5.0 MAT-file, hand-built for tests".ljust(116, b" ")
    return text + b"\0" * 8 + struct.pack(order + "H", version) + (b"IM" if order == "<" else b"MI")


def _array(name: str, mclass: int, body: bytes, dims=(1, 1), order="<", flags=0) -> bytes:
    head = _el(6, struct.pack(order + "II", mclass | flags, 0), order)
    head += _el(5, struct.pack(f"{order}{len(dims)}i", *dims), order)
    return _el(14, head + _el(1, name.encode(), order) + body, order)


def _doubles(name: str, values, order="<", code=9) -> bytes:
    data = struct.pack(f"{order}{len(values)}d", *values)
    return _array(name, 6, _el(code, data, order), (1, len(values)), order)


def _compressed(element: bytes, order="<") -> bytes:
    packed = zlib.compress(element)
    return struct.pack(order + "II", 15, len(packed)) + packed


#: byte offset of the first data element after the header of an array named "x" at byte 128
DATA_AT = 128 + 8 + 16 + 16 + 16


def _refused(data: bytes, *, max_bytes: int = 10_000_000) -> SpectrumFormatError:
    with pytest.raises(SpectrumFormatError) as info:
        read_spectrum(data, "apparent_mass", name=LABEL, max_bytes=max_bytes)
    assert info.value.file == LABEL and LABEL in str(info.value)
    assert "expected" in info.value.reason
    return info.value


# -- what savemat writes -----------------------------------------------------------------------


def _same(a, b) -> None:
    """Assert two loadmat results are equal, recursing into cells, structs and sparse arrays."""
    assert type(a) is type(b)
    if scipy.sparse.issparse(a):
        np.testing.assert_array_equal(a.toarray(), b.toarray())
    elif isinstance(a, np.ndarray) and a.dtype.names:
        assert a.dtype.names == b.dtype.names and a.shape == b.shape
        for name in a.dtype.names:
            for x, y in zip(a[name].flat, b[name].flat, strict=True):
                _same(x, y)
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert a.shape == b.shape
        for x, y in zip(a.flat, b.flat, strict=True):
            _same(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


EVERYTHING = {
    "frequency_hz": F,
    "values": H,
    "i8": np.arange(-3, 4, dtype=np.int8),
    "u16": np.arange(7, dtype=np.uint16),
    "i64": np.arange(7, dtype=np.int64),
    "u64": np.arange(7, dtype=np.uint64),
    "f32": F.astype(np.float32),
    "c64": H.astype(np.complex64),
    "scalar": 3.5,
    "matrix": np.arange(12.0).reshape(3, 4),
    "cube": np.arange(24.0).reshape(2, 3, 4),
    "empty": np.zeros((0, 3)),
    "flags": np.array([True, False, True]),
    "text": "hello",
    "unicode": "h\u00e9llo \u2212 \u03c9",
    "no_text": "",
    "words": np.array(["ab", "cd"]),
    "record": {"a": 1.0, "b": np.arange(3), "inner": {"x": "y", "z": np.ones((2, 2))}},
    "empty_struct": {},
    "records": np.array([("a", 1.0), ("b", 2.0)], dtype=[("n", object), ("v", object)]),
    "cell": np.array([1.0, "two", np.arange(2), {"k": 1}], dtype=object),
    "empty_cell": np.empty((0,), dtype=object),
    "sparse": scipy.sparse.csc_array(np.eye(4)),
    "sparse_complex": scipy.sparse.csc_array(np.eye(3) * (1 + 2j)),
    "sparse_bool": scipy.sparse.csc_array(np.eye(3, dtype=bool)),
    "sparse_empty": scipy.sparse.csc_array((3, 5)),
    "obj": scipy.io.matlab.MatlabObject(np.zeros((1, 1), dtype=[("p", object)]), "myclass"),
}


@pytest.mark.parametrize("long_field_names", [False, True])
@pytest.mark.parametrize("oned_as", ["row", "column"])
@pytest.mark.parametrize("do_compression", [False, True])
def test_every_kind_of_variable_savemat_writes_passes_the_check_unchanged(
    do_compression, oned_as, long_field_names
):
    data = _savemat(
        EVERYTHING,
        do_compression=do_compression,
        oned_as=oned_as,
        long_field_names=long_field_names,
    )
    checked = check_mat(data, LABEL, 10_000_000)
    assert checked[:128] == data[:128]
    if not do_compression:
        assert checked == data  # nothing to inflate: the file itself goes to scipy
    original = scipy.io.loadmat(io.BytesIO(data))
    loaded = scipy.io.loadmat(io.BytesIO(checked))
    assert sorted(original) == sorted(loaded)
    for key in EVERYTHING:
        _same(original[key], loaded[key])
    spectrum = read_spectrum(data, "apparent_mass", name=LABEL)
    np.testing.assert_array_equal(spectrum.freq_hz, F)
    np.testing.assert_array_equal(spectrum.values, H)


@pytest.mark.parametrize("do_compression", [False, True])
@pytest.mark.parametrize(
    "variables",
    [
        {"freq": F.astype(np.int32), "real": H.real, "imag": H.imag},
        {"f": F.astype(np.float32), "mag": np.abs(H), "phase_deg": np.angle(H, deg=True)},
        {"frequency_hz": F.reshape(-1, 1), "values": H.reshape(-1, 1), "note": "run 3"},
    ],
    ids=["int-freq", "float32-mag-phase", "column-with-text"],
)
def test_spectrum_variants_read_from_mat(variables, do_compression):
    data = _savemat(variables, do_compression=do_compression)
    got = read_spectrum(data, "apparent_mass", name=LABEL)
    np.testing.assert_array_equal(got.freq_hz, F)
    tol = 1e-6 if "mag" in variables else 0  # float32 frequencies, degrees round trip
    np.testing.assert_allclose(got.values, H, rtol=tol, atol=tol)


def test_a_compressed_recording_reads():
    t = np.arange(512) / 1024.0
    force = np.sin(2 * np.pi * 50 * t)
    data = _savemat({"time_s": t, "force": force, "accel": 2 * force}, do_compression=True)
    got = read_time_history(data, name=LABEL)
    assert got.fs_hz == 1024.0
    np.testing.assert_array_equal(got.channels["force"], force)


def test_a_big_endian_file_with_small_elements_loads():
    order = ">"
    name = _small(1, b"freq", order)  # a 4-byte name in the small form
    dims = _el(5, struct.pack(">2i", 1, 7), order)
    flags = _el(6, struct.pack(">II", 6, 0), order)
    freq = _el(14, flags + dims + name + _el(9, struct.pack(">7d", *F), order), order)
    h = _array("h", 6, _el(9, H.real.byteswap().tobytes(), order), (1, 7), order, flags=1 << 11)
    refused = _refused(_header(order) + freq + h)
    assert "imaginary part" in refused.reason
    imag = _el(9, struct.pack(">7d", *H.imag), order)
    body = _el(9, struct.pack(">7d", *H.real), order) + imag
    h = _array("h", 6, body, (1, 7), order, flags=1 << 11)
    data = _header(order) + freq + _compressed(h, order)
    loaded = scipy.io.loadmat(io.BytesIO(check_mat(data, LABEL, 10**6)), squeeze_me=True)
    np.testing.assert_array_equal(loaded["freq"], F)
    got = read_spectrum(data, "apparent_mass", name=LABEL)
    np.testing.assert_array_equal(got.values, H)


# -- refusals ----------------------------------------------------------------------------------

BAD_CODES = [0, 8, 10, 11, 14, 15, 19, 20, 255, 65535]


@pytest.mark.parametrize("code", BAD_CODES)
def test_a_bad_data_type_for_numbers_is_refused_at_its_byte(code):
    data = _header() + _doubles("x", F, code=code) + _doubles("y", F)
    refused = _refused(data)
    assert f"at byte {DATA_AT} (variable 'x')" in refused.reason
    assert "real part" in refused.reason and "numeric data type" in refused.reason


@pytest.mark.parametrize("code", BAD_CODES)
def test_a_bad_data_type_inside_a_compressed_element_is_refused(code):
    first = _compressed(_doubles("frequency_hz", F))
    data = _header() + first + _compressed(_doubles("x", F, code=code))
    refused = _refused(data)
    inner_at = 8 + 16 + 16 + 16  # the array tag is at byte 0 of the inflated data
    assert (
        f"at byte {inner_at} of the data inflated from the miCOMPRESSED element at byte "
        f"{128 + len(first)}" in refused.reason
    )


@pytest.mark.parametrize("code", [8, 11, 14, 19, 99])
def test_a_bad_data_type_deep_in_a_cell_or_as_text_is_refused(code):
    inner = _doubles("", F, code=code)
    cell = _array("c", 1, _doubles("", F) + inner, (1, 2))
    refused = _refused(_header() + cell)
    assert "real part" in refused.reason and "(variable 'c')" in refused.reason
    text = _array("s", 4, _el(code, b"abcd"), (1, 4))
    assert "character data" in _refused(_header() + text).reason


def _nested_cells(levels: int) -> bytes:
    element = _doubles("", F)
    for i in range(levels - 1):
        element = _array("x" if i == levels - 2 else "", 1, element)
    return element


def test_nesting_is_limited():
    check_mat(_header() + _nested_cells(MAX_DEPTH), LABEL, 10**6)
    assert "nested" in _refused(_header() + _nested_cells(MAX_DEPTH + 1)).reason


def _with_word(data: bytes, offset: int, value: int) -> bytes:
    return data[:offset] + struct.pack("<I", value) + data[offset + 4 :]


GOOD = _header() + _doubles("x", F)
STRUCT = _array("s", 2, _small(5, struct.pack("<i", 4)) + _el(1, b"abcd") + _doubles("", F))
SPARSE = _array(
    "p",
    5,
    _el(5, struct.pack("<2i", 0, 5)) + _el(5, struct.pack("<3i", 0, 1, 2)) + _el(9, b"\0" * 16),
    (5, 2),
)
NO_FIELD_LENGTH = STRUCT.replace(_small(5, b"\4\0\0\0"), _small(5, b"\0" * 4))
ZLIB = zlib.compress(GOOD[128:])
REFUSALS = {
    "header-cut": (GOOD[:100], "header cut short (100 bytes) at byte 100"),
    "endian": (GOOD[:126] + b"XX" + GOOD[128:], "endian indicator b'XX' at byte 126"),
    "version": (_header(version=0x0300) + GOOD[128:], "version 0x0300 at byte 124"),
    "top-level-int8": (_header() + _el(1, b"abc"), "top-level miINT8 element at byte 128"),
    "length-past-end": (_with_word(GOOD, DATA_AT + 4, 560), f"(56 bytes left) at byte {DATA_AT}"),
    "array-past-end": (_with_word(GOOD, 132, 2**32 - 8), "end (112 bytes left) at byte 128"),
    "leftover": (_header() + _array("x", 6, _el(9, F.tobytes()) + _el(9, b""), (1, 7)), "over"),
    "count": (_with_word(GOOD, DATA_AT + 4, 8 * 6), "real part of 6 values at byte"),
    "negative-dim": (_header() + _array("x", 6, _el(9, b""), (-1, 0)), "dimensions [-1, 0]"),
    "one-dim": (_header() + _array("x", 6, _el(9, F.tobytes()), (7,)), "dimensions [7]"),
    "small-too-big": (_with_word(GOOD, DATA_AT, 9 << 16 | 9), "small real part element of 9 bytes"),
    "class": (_header() + _array("x", 99, b""), "array class 99"),
    "partial-tag": (GOOD + b"\0\0\0", "variable tag cut short (3 bytes left) at byte"),
    "empty-top": (_header() + _el(14, b""), "empty top-level miMATRIX"),
    "flags": (_with_word(GOOD, 140, 4), "array flags that are not 8 bytes"),
    "char-bomb": (_header() + _array("s", 4, _el(2, b""), (2**30, 2**30)), "0 characters"),
    "field-name-nul": (_header() + STRUCT, "field name 'abcd'"),
    "field-length": (_header() + NO_FIELD_LENGTH, "field name length 0"),
    "sparse-rows": (_header() + SPARSE, "row indices out of range"),
    "opaque-short": (_header() + _array("o", 17, b""), "at byte"),
    "zlib-corrupt": (_header() + struct.pack("<II", 15, 8) + b"\x78\x9c" + b"\xff" * 6, "corrupt"),
    "zlib-cut": (_header() + _compressed(_doubles("x", F))[:-10], "running past the end"),
    "zlib-short": (_header() + struct.pack("<II", 15, 10) + ZLIB[:10], "cut short"),
    "zlib-trailing": (_header() + struct.pack("<II", 15, len(ZLIB) + 1) + ZLIB + b"X", "after"),
    "two-in-one": (_header() + _compressed(GOOD[128:] * 2), "bytes after the array"),
}  # fmt: skip


@pytest.mark.parametrize("case", REFUSALS, ids=list(REFUSALS))
def test_malformed_structure_is_refused_naming_byte_and_expectation(case):
    data, expected = REFUSALS[case]
    assert expected in _refused(data).reason


def test_v73_is_refused_with_advice():
    refused = _refused(_header(version=0x0200) + b"\0" * 512)
    assert "v7.3 (HDF5)" in refused.reason and "-v7" in refused.reason


def test_a_compressed_element_may_not_inflate_past_the_size_limit():
    data = _savemat(
        {"frequency_hz": F, "values": H, "zeros": np.zeros(20_000)}, do_compression=True
    )
    assert len(data) < 2000
    read_spectrum(data, "apparent_mass", name=LABEL, max_bytes=200_000)
    refused = _refused(data, max_bytes=100_000)
    assert "inflates past the limit" in refused.reason and "at most" in refused.reason


def test_mat_v4_files_still_load_and_broken_ones_are_refused(tmp_path):
    path = tmp_path / "v4.mat"
    path.write_bytes(_savemat({"frequency_hz": F, "real": H.real, "imag": H.imag}, format="4"))
    np.testing.assert_array_equal(read_spectrum(path, "apparent_mass").values, H)
    sparse = scipy.sparse.csc_array(np.eye(2) * 1j)
    path.write_bytes(_savemat({"frequency_hz": F, "values": H, "sp": sparse}, format="4"))
    np.testing.assert_array_equal(read_spectrum(path, "apparent_mass").values, H)
    v4 = _savemat({"frequency_hz": F}, format="4")
    with pytest.raises(SpectrumFormatError, match="running past the end at byte 0"):
        read_spectrum(v4[:-8], "apparent_mass", name=LABEL)
    with pytest.raises(SpectrumFormatError, match="type code 9 at byte 0"):
        read_spectrum(_with_word(v4, 0, 9), "apparent_mass", name=LABEL)
    with pytest.raises(SpectrumFormatError, match="name without a final NUL byte at byte 20"):
        read_spectrum(v4[:32] + b"X" + v4[33:], "apparent_mass", name=LABEL)


SCIPY_MAT_FILES = sorted((Path(scipy.io.matlab.__file__).parent / "tests" / "data").glob("*.mat"))


def _loadmat(data: bytes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # some of these files are odd on purpose
        return scipy.io.loadmat(io.BytesIO(data))


@pytest.mark.skipif(not SCIPY_MAT_FILES, reason="scipy is installed without its test data")
def test_matlab_written_files_of_scipys_test_suite_pass_the_check_unchanged():
    """About 100 files written by MATLAB (v4, v5, v6, v7; both byte orders) and Octave."""
    outcome = Counter()
    for path in SCIPY_MAT_FILES:
        data = path.read_bytes()
        try:
            reference = _loadmat(data)
        except Exception:
            reference = None
        try:
            checked = check_mat(data, path.name, 10**8)
        except SpectrumFormatError:
            assert reference is None, f"{path.name}: scipy reads it, the check refuses it"
            outcome["refused by both"] += 1
            continue
        assert reference is not None, f"{path.name}: scipy refuses it, the check passes it"
        got = _loadmat(checked)
        with np.printoptions(threshold=sys.maxsize):
            assert {k: repr(v) for k, v in got.items() if k != "__header__"} == {
                k: repr(v) for k, v in reference.items() if k != "__header__"
            }, path.name
        outcome["read alike"] += 1
    print(f"\nscipy's MAT test files: {dict(outcome)}")
    assert outcome["read alike"] >= 50


# -- fuzz: mutated tags of valid files, in a child process (a segfault fails, not kills) -------

WORDS = [
    *range(21),
    255,
    0xFFFF,
    2**31 - 1,
    2**32 - 1,
    *(n << 16 | t for n in (1, 4, 5, 8) for t in (1, 5, 9, 14)),
]


@st.composite
def _mutated_mat(draw) -> bytes:
    """A valid spectrum MAT file (sometimes with a struct and a cell), with 1-4 words mutated.

    Each variable is mutated as a plain miMATRIX element, then possibly compressed, so that the
    mutations reach inside miCOMPRESSED elements as well; the compressed tag may be mutated too.
    """
    n = draw(st.integers(5, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    variables = {"frequency_hz": np.cumsum(rng.uniform(1, 5, n)), "values": rng.normal(size=n) + 1j}
    if draw(st.booleans()):
        variables["meta"] = {"rig": "A", "runs": np.arange(3, dtype=np.int16)}
    if draw(st.booleans()):
        variables["notes"] = np.array(["x", np.ones(2)], dtype=object)
    oned = draw(st.sampled_from(["row", "column"]))
    elements = [_savemat({k: v}, oned_as=oned)[128:] for k, v in variables.items()]
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(elements) - 1))
        element = bytearray(elements[i])
        at = 4 * draw(st.integers(0, len(element) // 4 - 1))
        (old,) = struct.unpack_from("<I", element, at)
        new = draw(
            st.one_of(
                st.sampled_from(WORDS),
                st.integers(-16, 16).map(lambda d, old=old: (old + d) % 2**32),
                st.integers(0, 2**32 - 1),
            )
        )
        struct.pack_into("<I", element, at, new)
        elements[i] = bytes(element)
    out = bytearray(_header())
    for element in elements:
        if draw(st.booleans()):
            compressed = bytearray(_compressed(element))
            if draw(st.integers(0, 5)) == 0:
                struct.pack_into("<I", compressed, 4, draw(st.sampled_from(WORDS)))
            element = bytes(compressed)
        out += element
    return bytes(out)


def fuzz_child(last_input: str, examples: int) -> None:
    """Run the fuzz (in a child process); print the outcome counts as JSON."""
    warnings.simplefilter("error")  # as pytest does
    outcome = Counter()

    @settings(
        max_examples=examples,
        derandomize=True,
        deadline=None,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(data=_mutated_mat())
    def fuzz(data):
        Path(last_input).write_bytes(data)
        try:
            read_spectrum(data, "apparent_mass", name=LABEL)
        except SpectrumFormatError as exc:
            assert LABEL in str(exc), exc
            walker = (
                exc.reason.startswith("not a readable MATLAB .mat file:")
                and "at byte" in exc.reason
            )
            outcome["refused by the structure check" if walker else "refused later"] += 1
        except ValueError as exc:
            assert str(exc)
            outcome["refused (ValueError)"] += 1
        else:
            outcome["accepted"] += 1

    fuzz()
    print(json.dumps(outcome))


@pytest.mark.slow
def test_mutated_tags_of_valid_files_raise_only_documented_errors(tmp_path):
    last_input = tmp_path / "last-input.mat"
    examples = int(os.environ.get("GLOVELAB_MAT_FUZZ_EXAMPLES", "1000"))
    code = (
        "from tests.io.test_mat_files import fuzz_child; "
        f"fuzz_child({str(last_input)!r}, {examples})"
    )
    started = time.perf_counter()
    child = subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=120,
    )
    seconds = time.perf_counter() - started
    assert child.returncode >= 0, (
        f"a mutated MAT file crashed the reader ({signal.Signals(-child.returncode).name}); "
        f"the input is kept at {last_input}"
    )
    assert child.returncode == 0, child.stderr[-4000:]
    outcome = Counter(json.loads(child.stdout.splitlines()[-1]))
    print(f"\nMAT tag fuzz: {examples} inputs in {seconds:.1f} s: {dict(outcome)} crashes=0")
    assert sum(outcome.values()) >= examples
    assert outcome["refused by the structure check"] > examples // 4

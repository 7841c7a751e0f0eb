"""Spectrum files: every refusal names the right line and column; dialects and round trips agree."""

import io
import json

import numpy as np
import pytest
import scipy.io

from app.io import (
    SpectrumFormatError,
    read_spectrum,
    spectrum_from_json,
    spectrum_to_csv,
    spectrum_to_json,
    write_spectrum_csv,
)
from app.physics import Spectrum, apparent_mass, paper_model

HEADER = "frequency_hz,real,imag\n"
ROWS = "10,0.1,-0.2\n20,0.05,-0.1\n30,0.04,-0.05\n40,0.03,-0.02\n50,0.02,-0.01\n"
GOOD = HEADER + ROWS


def _rows(n=5, first=10):
    return "".join(f"{first + 10 * i},0.1,-0.1\n" for i in range(n))


# (id, content, line, column, fragment of the message); lines and columns are 1-based
MALFORMED = [
    ("empty", b"", 1, 1, "empty file"),
    ("only-comments", b"# a comment\n# another\n", 3, 1, "empty file"),
    ("only-blank-lines", b"  \n\n", 3, 1, "empty file"),
    ("no-header", ROWS.encode(), 1, 1, "missing header"),
    ("numeric-header-cell", ("frequency_hz,0.5,imag\n" + ROWS).encode(), 1, 2, "missing header"),
    ("single-column", b"frequency_hz\n10\n20\n", 1, 1, "single column"),
    ("unknown-column", ("frequency_hz,real,imag,weight\n" + ROWS).encode(), 1, 4, "unknown"),
    ("empty-column-name", ("frequency_hz,real,,imag\n" + ROWS).encode(), 1, 3, "empty column"),
    ("repeated-column", b"freq,real,imag,Frequency (Hz)\n", 1, 4, "repeats column 1"),
    ("no-frequency", b"real,imag\n0.1,0.2\n", 1, 3, "missing column frequency_hz"),
    ("no-imag", b"frequency_hz,real\n10,0.1\n", 1, 3, "missing column imag"),
    ("no-magnitude", b"f,phase\n10,0.1\n", 1, 3, "missing column magnitude"),
    ("both-forms", b"f,real,imag,mag\n10,1,1,1\n", 1, 4, "both real/imag and magnitude"),
    ("bad-frequency-unit", b"Frequency (MHz),real,imag\n", 1, 1, "unit 'MHz'"),
    ("hz-column-other-unit", b"frequency_hz (kHz),real,imag\n", 1, 1, "names Hz"),
    ("wrong-value-unit", b"f,real (N/m),imag (N/m)\n", 1, 2, "unit 'N/m'"),
    ("phase-unit-conflict", b"f,mag,phase_deg (rad)\n", 1, 3, "names deg"),
    ("phase-unit-unknown", b"f;mag;phase [grad]\n", 1, 3, "unit 'grad'"),
    ("coherence-unit", b"f,re,im,coherence (kg)\n", 1, 4, "without a unit"),
    ("not-a-number", (HEADER + "10,0.1,-0.2\n20,abc,-0.1\n").encode(), 3, 2, "'abc' is not"),
    ("empty-cell", (HEADER + "10,0.1,-0.2\n20,,-0.1\n").encode(), 3, 2, "empty cell"),
    ("underscore-number", (HEADER + "1_0,0.1,-0.2\n").encode(), 2, 1, "not a number"),
    ("decimal-comma-with-commas", b"f,re,im\n10,0,1,0\n", 2, 4, "4 cells"),
    ("nan", (HEADER + "10,0.1,-0.2\n20,0.1,-0.2\n30,0.1,NaN\n").encode(), 4, 3, "NaN"),
    ("overflow", (HEADER + "10,0.1,-0.2\n20,1e999,-0.2\n").encode(), 3, 2, "overflows"),
    ("infinite-frequency", (HEADER + "inf,0.1,-0.2\n").encode(), 2, 1, "finite number"),
    ("too-few-cells", (HEADER + "10,0.1,-0.2\n20,0.1\n").encode(), 3, 3, "2 cells"),
    ("too-many-cells", (HEADER + "10,0.1,-0.2,7\n").encode(), 2, 4, "4 cells"),
    ("zero-frequency", (HEADER + _rows(4) + "0,0.1,0.1\n").encode(), 6, 1, "positive"),
    ("negative-frequency", (HEADER + "-5,1,1\n" + _rows(4)).encode(), 2, 1, "positive"),
    ("duplicate-frequency", (HEADER + _rows(5) + "# x\n30,1,1\n").encode(), 8, 1, "line 4"),
    ("fewer-than-5-rows", (HEADER + _rows(3)).encode(), 5, 1, "only 3 data rows"),
    ("header-only", HEADER.encode(), 2, 1, "only 0 data rows"),
    ("nul-byte", (HEADER + "10,0.1\0,-0.2\n").encode(), 2, 7, "binary"),
    ("binary-garbage", bytes(range(256)) * 4, 1, 1, "binary"),
    ("not-utf8", (HEADER + "10,\xe90.1,-0.2\n").encode("latin-1"), 2, 4, "not UTF-8"),
    ("control-character", (HEADER + "10,0.1\x07,-0.2\n").encode(), 2, 7, "control character"),
    ("negative-std", b"f,re,im,std\n" + _rows(2).replace("\n", ",-1\n").encode(), 2, 4, "std"),
    ("coherence-above-1", b"f,re,im,coh\n10,1,1,0.5\n20,1,1,1.5\n", 3, 4, "from 0 to 1"),
    ("negative-magnitude", b"f;mag;phase\n10;1;0\n20;-1;0\n", 3, 2, "magnitude -1"),
    ("quantity-mismatch", ("# quantity: dynamic_stiffness\n" + GOOD).encode(), 1, 13, "declares"),
]


@pytest.mark.parametrize(
    ("content", "line", "column", "fragment"),
    [case[1:] for case in MALFORMED],
    ids=[case[0] for case in MALFORMED],
)
def test_malformed_file_is_refused_naming_line_and_column(content, line, column, fragment):
    with pytest.raises(SpectrumFormatError) as info:
        read_spectrum(content, "apparent_mass", name="bad.csv")
    err = info.value
    assert (err.file, err.line, err.column) == ("bad.csv", line, column), str(err)
    assert str(err).startswith(f"bad.csv, line {line}, column {column}: ")
    assert fragment in str(err)
    assert "expected" in str(err)


def test_there_are_at_least_25_malformed_fixtures():
    assert len(MALFORMED) >= 25
    assert len({case[0] for case in MALFORMED}) == len(MALFORMED)


def test_size_limit_names_the_position_where_it_was_crossed(tmp_path):
    path = tmp_path / "big.csv"
    path.write_text(GOOD, encoding="utf-8")
    limit = len(HEADER) + 4  # inside "10,0.1,-0.2" on line 2, at its 5th character
    with pytest.raises(SpectrumFormatError) as info:
        read_spectrum(path, "apparent_mass", max_bytes=limit)
    assert (info.value.line, info.value.column) == (2, 5)
    assert f"limit of {limit} bytes" in str(info.value) and str(path) in str(info.value)
    assert len(read_spectrum(path, "apparent_mass", max_bytes=len(GOOD))) == 5


def _reference() -> Spectrum:
    f = np.array([2.0, 3.5, 10.0, 12.25, 40.0, 100.0, 333.3])
    model = paper_model()
    values = apparent_mass(model, f)
    std = 0.03 * np.abs(values)
    return Spectrum(f, values, "apparent_mass", std=std, coherence=np.linspace(0.5, 1, f.size))


def test_canonical_round_trip_is_lossless(tmp_path):
    s = _reference()
    path = tmp_path / "am.csv"
    write_spectrum_csv(s, path)
    back = read_spectrum(path, "apparent_mass")
    for name in ("freq_hz", "values", "std", "coherence"):
        np.testing.assert_allclose(getattr(back, name), getattr(s, name), rtol=1e-9, atol=0)
    again = io.StringIO()
    write_spectrum_csv(back, again)
    assert again.getvalue() == path.read_text(encoding="utf-8")  # CSV -> Spectrum -> CSV
    assert back.meta["warnings"] == []


def test_json_round_trip_and_refusals():
    s = _reference()
    obj = json.loads(json.dumps(spectrum_to_json(s)))
    assert set(obj) == {"quantity", "unit", "name", "frequency_hz", "real", "imag", "magnitude",
                        "phase_deg", "std", "coherence", "phase_known"}  # fmt: skip
    assert obj["phase_known"] is True
    np.testing.assert_allclose(obj["magnitude"], np.abs(s.values), rtol=1e-15)
    back = spectrum_from_json(obj, "apparent_mass")  # real/imag and magnitude/phase agree
    np.testing.assert_array_equal(back.values, s.values)
    polar = {k: v for k, v in obj.items() if k not in ("real", "imag")}
    np.testing.assert_allclose(spectrum_from_json(polar).values, s.values, rtol=1e-12)
    bad = dict(obj, real=obj["real"][:2] + ["x"] + obj["real"][3:])
    with pytest.raises(SpectrumFormatError) as info:
        spectrum_from_json(bad, "apparent_mass", name="up.json")
    assert (info.value.line, info.value.column) == (3, "real")
    with pytest.raises(SpectrumFormatError, match="expected 'dynamic_stiffness'"):
        spectrum_from_json(obj, "dynamic_stiffness")
    with pytest.raises(SpectrumFormatError, match="missing field 'imag'"):
        spectrum_from_json({k: v for k, v in obj.items() if k != "imag"})
    with pytest.raises(SpectrumFormatError, match="unknown field 'coherance'"):
        spectrum_from_json({**obj, "coherance": obj["coherence"]})
    with pytest.raises(SpectrumFormatError) as info:
        read_spectrum(b'{"quantity": "apparent_mass",\n "real": [1,]}', "apparent_mass")
    assert info.value.line == 2


def _csv(header, rows, delimiter=",", decimal=".", bom=False, newline="\n"):
    def cell(x):
        text = repr(float(x))
        return text.replace(".", decimal) if decimal != "." else text

    lines = ["# written by a spreadsheet", delimiter.join(header)]
    lines += [delimiter.join(cell(x) for x in row) for row in rows]
    text = newline.join(lines) + newline
    return ("\ufeff" if bom else "") + text


def _dialects(s: Spectrum) -> dict[str, bytes]:
    f, v = s.freq_hz, s.values
    cart = np.column_stack([f, v.real, v.imag, s.std])
    polar_deg = np.column_stack([f, np.abs(v), np.angle(v, deg=True), s.std])
    polar_rad = np.column_stack([f, np.abs(v), np.angle(v), s.std])
    shuffled = cart[[3, 0, 6, 1, 5, 2, 4]]
    out = {
        "canonical": spectrum_to_csv(s.with_values(v, coherence=None)),
        "semicolon-decimal-comma": _csv(["Frequency (Hz)", "Real", "Imag", "Std"], cart, ";", ","),
        "tab": _csv(["freq", "re", "im", "sd"], cart, "\t"),
        "tab-decimal-comma": _csv(["f", "real", "imag", "std"], cart, "\t", ","),
        "bom-crlf": _csv(["FREQUENCY_HZ", "REAL", "IMAG", "STD"], cart, bom=True, newline="\r\n"),
        "magnitude-phase-deg": _csv(["frequency", "magnitude", "phase_deg", "std"], polar_deg),
        "abs-phase-rad": _csv(["Hz", "abs", "phase_rad", "std"], polar_rad, ";", ","),
        "phase-unit-in-brackets": _csv(["f [Hz]", "mag", "Phase [rad]", "std"], polar_rad),
        "units-kHz-grams": _csv(
            ["Frequency (kHz)", "Real (g)", "Imag (g)", "std (g)"],
            cart * np.array([1e-3, 1e3, 1e3, 1e3]),
        ),
        "unsorted": _csv(["frequency_hz", "real", "imag", "std"], shuffled),
        "json": json.dumps(spectrum_to_json(s.with_values(v, coherence=None))),
    }
    encoded = {k: t.encode("utf-8") for k, t in out.items()}
    for form, variables in {
        "mat-complex": {"freq": f, "values": v, "std": s.std},
        "mat-real-imag": {"frequency_hz": f, "real": v.real, "imag": v.imag, "std": s.std},
        "mat-mag-phase": {"f": f, "mag": np.abs(v), "phase_deg": polar_deg[:, 2], "std": s.std},
    }.items():
        buffer = io.BytesIO()
        scipy.io.savemat(buffer, variables)
        encoded[form] = buffer.getvalue()
    return encoded


DIALECTS = list(_dialects(_reference()))


@pytest.mark.parametrize("dialect", DIALECTS)
def test_every_dialect_reads_to_the_same_arrays(dialect):
    s = _reference()
    content = _dialects(s)[dialect]
    got = read_spectrum(content, "apparent_mass", name=f"{dialect}.dat")
    np.testing.assert_allclose(got.freq_hz, s.freq_hz, rtol=1e-15)
    np.testing.assert_allclose(got.values, s.values, rtol=1e-13, atol=0)
    np.testing.assert_allclose(got.std, s.std, rtol=1e-13)
    if dialect in ("canonical", "tab", "bom-crlf", "semicolon-decimal-comma", "json"):
        np.testing.assert_array_equal(got.values, s.values)  # no arithmetic: bit-identical
    if dialect == "unsorted":
        assert "sorted" in got.meta["warnings"][0] and "line 4" in got.meta["warnings"][0]
    else:
        assert got.meta["warnings"] == []


def test_mat_detected_by_content_and_refusals_name_the_variable(tmp_path):
    s = _reference()
    buffer = io.BytesIO()
    scipy.io.savemat(buffer, {"freq": s.freq_hz, "mag": s.magnitude})
    with pytest.raises(SpectrumFormatError, match="no complex vector") as info:
        read_spectrum(buffer.getvalue(), "apparent_mass", name="upload")
    assert info.value.column == "values"
    bad_f = s.freq_hz.copy()
    bad_f[3] = bad_f[2]
    buffer = io.BytesIO()
    scipy.io.savemat(buffer, {"freq": bad_f, "values": s.values})
    with pytest.raises(SpectrumFormatError, match="duplicate frequency") as info:
        read_spectrum(buffer.getvalue(), "apparent_mass", name="x.mat")
    assert (info.value.line, info.value.column) == (4, "freq")
    buffer = io.BytesIO()
    scipy.io.savemat(buffer, {"freq": s.freq_hz, "values": s.values[:4]})
    with pytest.raises(SpectrumFormatError, match="has 4 elements: expected 7"):
        read_spectrum(buffer.getvalue(), "apparent_mass")
    path = tmp_path / "broken.mat"
    path.write_bytes(b"MATLAB 5.0 MAT-file" + b"\0" * 200)
    with pytest.raises(SpectrumFormatError, match="not a readable MATLAB"):
        read_spectrum(path, "apparent_mass")


def test_unknown_quantity_is_a_plain_value_error():
    with pytest.raises(ValueError, match="quantity 'mass'"):
        read_spectrum(GOOD.encode(), "mass")

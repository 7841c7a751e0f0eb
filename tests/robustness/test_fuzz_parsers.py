"""Fuzz the file parsers: random bytes and mutated valid files raise only the documented errors.

``app.io.read_spectrum`` and ``app.io.read_time_history`` may accept an input or refuse it with
`SpectrumFormatError` (naming the file) or `ValueError`; any other exception is a crash. Bounded
example counts keep the whole module well under a minute.
"""

from __future__ import annotations

import io
import json
from collections import Counter

import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app import io as glove_io
from app.io import SpectrumFormatError, read_spectrum

pytestmark = pytest.mark.slow

LABEL = "fuzzed-input.csv"
QUANTITIES = ("apparent_mass", "dynamic_stiffness", "transmissibility")
FUZZ = settings(
    max_examples=250,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
TOKENS = [
    "", "0", "1", "-", "+", ".", ",", ";", "\t", "\n", "\r\n", "\r", "#", " ", '"', "'", "e",
    "E+999", "1e-400", "nan", "NaN", "inf", "-inf", "(Hz)", "[deg]", "(rad)", "(mm)", "0,5",
    "frequency_hz", "freq", "real", "imag", "magnitude", "phase_deg", "phase_rad", "std",
    "coherence", "time_s", "time (ms)", "9" * 400, "\ufeff", "\u00e9", "\u2212", "\x00", "\x07",
    "{", "}", "[", "]", "null", "true", "MATLAB 5.0 MAT-file",
]  # fmt: skip


def _parse(outcome: Counter, call) -> None:
    """Run one parser call; fail on anything but acceptance or a documented refusal."""
    try:
        call()
    except SpectrumFormatError as exc:
        assert LABEL in str(exc), f"refusal does not name the file: {exc}"
        outcome["refused (SpectrumFormatError)"] += 1
    except ValueError as exc:
        assert str(exc), "ValueError without a message"
        outcome["refused (ValueError)"] += 1
    else:
        outcome["accepted"] += 1


def _report(name: str, outcome: Counter) -> None:
    print(f"\nfuzz {name}: inputs={sum(outcome.values())} {dict(outcome)} crashes=0")


def _spectrum_csv(seed: int, style: int, n: int) -> str:
    rng = np.random.default_rng(seed)
    freq_hz = np.round(np.cumsum(rng.uniform(0.5, 20.0, n)), 3)
    a, b = rng.normal(0.0, 3.0, n), rng.normal(0.0, 3.0, n)
    delimiter = (",", ";", "\t")[style % 3]
    header = [
        ("frequency_hz", "real", "imag"),
        ("Frequency (Hz)", "Magnitude", "Phase [deg]"),
        ("freq", "mag", "phase (rad)"),
    ][style % 3]
    if style % 3:
        a = np.abs(a)
    rows = [delimiter.join(f"{x:.6g}" for x in row) for row in zip(freq_hz, a, b, strict=True)]
    if delimiter == ";":
        rows = [r.replace(".", ",") for r in rows]
    return "# fuzz base\n" + "\n".join([delimiter.join(header), *rows]) + "\n"


def _time_history_csv(seed: int, n: int) -> str:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1024.0
    rows = [
        f"{ti:.9g},{x:.6g},{y:.6g}" for ti, x, y in zip(t, *rng.normal(size=(2, n)), strict=True)
    ]
    return "time_s,force_n,accel_ms2\n" + "\n".join(rows) + "\n"


def _mat(seed: int, n: int, kind: str) -> bytes:
    rng = np.random.default_rng(seed)
    if kind == "spectrum":
        variables = {
            "frequency_hz": np.cumsum(rng.uniform(0.5, 20.0, n)),
            "real": rng.normal(size=n),
            "imag": rng.normal(size=n),
        }
    else:
        variables = {"time_s": np.arange(n) / 1024.0, "force": rng.normal(size=n)}
    buf = io.BytesIO()
    scipy.io.savemat(buf, variables)
    return buf.getvalue()


@st.composite
def _mutated_text(draw, base: str) -> bytes:
    text = base
    for _ in range(draw(st.integers(1, 8))):
        op = draw(st.sampled_from(["insert", "delete", "replace", "dup_line", "drop_line", "cut"]))
        at = draw(st.integers(0, len(text)))
        if op == "insert":
            text = text[:at] + draw(st.sampled_from(TOKENS)) + text[at:]
        elif op == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 12)) :]
        elif op == "replace":
            text = text[:at] + draw(st.text(max_size=6)) + text[at + 1 :]
        elif op in ("dup_line", "drop_line"):
            lines = text.split("\n")
            i = draw(st.integers(0, len(lines) - 1))
            lines[i : i + 1] = [lines[i]] * 2 if op == "dup_line" else []
            text = "\n".join(lines)
        else:
            text = text[:at]
    return text.encode("utf-8", errors="surrogatepass")


@st.composite
def _mutated_bytes(draw, base: bytes) -> bytes:
    data = bytearray(base)
    for _ in range(draw(st.integers(1, 6))):
        at = draw(st.integers(0, max(0, len(data) - 1)))
        op = draw(st.sampled_from(["flip", "insert", "delete", "cut"]))
        if op == "flip" and data:
            data[at] = draw(st.integers(0, 255))
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del data[at : at + draw(st.integers(1, 64))]
        else:
            del data[at:]
    return bytes(data)


def _spectrum_json(seed: int, n: int) -> str:
    rng = np.random.default_rng(seed)
    body = {
        "quantity": "apparent_mass",
        "unit": "kg",
        "frequency_hz": np.cumsum(rng.uniform(0.5, 20.0, n)).tolist(),
        "real": rng.normal(size=n).tolist(),
        "imag": rng.normal(size=n).tolist(),
    }
    return json.dumps(body)


def _spectrum_inputs() -> st.SearchStrategy[bytes]:
    seeds, sizes = st.integers(0, 2**32), st.integers(5, 40)
    csv = st.builds(_spectrum_csv, seeds, st.integers(0, 2), sizes)
    return st.one_of(
        st.binary(max_size=2000),
        csv.flatmap(_mutated_text),
        st.builds(_spectrum_json, seeds, sizes).flatmap(_mutated_text),
        st.builds(_mat, seeds, sizes, st.just("spectrum")).flatmap(_mutated_bytes),
    )


def _read_time_history():
    reader = getattr(glove_io, "read_time_history", None)
    if reader is None:
        pytest.skip("app.io.read_time_history is missing (data branch)")
    return reader


def test_the_unmutated_inputs_are_valid():
    """The fuzz bases parse, so mutations probe the parsers' edges, not their first check."""
    for style in range(3):
        text = _spectrum_csv(7, style, 20)
        assert read_spectrum(text.encode(), "apparent_mass", LABEL).freq_hz.size == 20, text
    assert read_spectrum(_spectrum_json(7, 20).encode(), "apparent_mass", LABEL).freq_hz.size == 20
    assert read_spectrum(_mat(7, 20, "spectrum"), "apparent_mass", LABEL).freq_hz.size == 20
    read_time_history = _read_time_history()
    assert read_time_history(_time_history_csv(7, 100).encode(), LABEL).n_samples == 100
    assert read_time_history(_mat(7, 100, "time_history"), LABEL).n_samples == 100


def test_read_spectrum_raises_only_documented_errors():
    outcome = Counter()

    @FUZZ
    @given(data=_spectrum_inputs(), quantity=st.sampled_from(QUANTITIES))
    def fuzz(data, quantity):
        _parse(outcome, lambda: read_spectrum(data, quantity, name=LABEL))

    fuzz()
    _report("read_spectrum", outcome)


def _time_history_inputs() -> st.SearchStrategy[bytes]:
    seeds, sizes = st.integers(0, 2**32), st.integers(64, 200)
    return st.one_of(
        st.binary(max_size=2000),
        st.builds(_time_history_csv, seeds, sizes).flatmap(_mutated_text),
        st.builds(_mat, seeds, sizes, st.just("time_history")).flatmap(_mutated_bytes),
    )


def test_read_time_history_raises_only_documented_errors():
    read_time_history = _read_time_history()
    outcome = Counter()

    @FUZZ
    @given(data=_time_history_inputs())
    def fuzz(data):
        _parse(outcome, lambda: read_time_history(data, name=LABEL))

    fuzz()
    _report("read_time_history", outcome)

"""Inputs for fuzzing the file parsers: valid spectra and recordings, and their mutations."""

from __future__ import annotations

import io
import json
import os
import struct

import numpy as np
import scipy.io
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

__all__ = [
    "FUZZ",
    "LABEL",
    "mat",
    "mat_inputs",
    "mat_with_data_type",
    "mutated_bytes",
    "mutated_text",
    "spectrum_csv",
    "spectrum_inputs",
    "spectrum_json",
    "time_history_csv",
    "time_history_inputs",
]

LABEL = "fuzzed-input.csv"
FUZZ = settings(  # derandomized: CI replays the same inputs, so a known bug cannot flake it
    max_examples=int(os.environ.get("GLOVELAB_FUZZ_EXAMPLES", "250")),
    derandomize=True,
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


def spectrum_csv(seed: int, style: int, n: int) -> str:
    """A valid spectrum CSV; `style` 0: real/imag, 1: magnitude/deg with ``;``, 2: rad, tab."""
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


def time_history_csv(seed: int, n: int) -> str:
    """A valid recording CSV: ``time_s`` at 1024 Hz and two channels, `n` samples."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1024.0
    rows = [
        f"{ti:.9g},{x:.6g},{y:.6g}" for ti, x, y in zip(t, *rng.normal(size=(2, n)), strict=True)
    ]
    return "time_s,force_n,accel_ms2\n" + "\n".join(rows) + "\n"


def mat(seed: int, n: int, kind: str) -> bytes:
    """A valid MAT file (v5) of a spectrum or (`kind` ``time_history``) a recording."""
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
def mutated_text(draw, base: str) -> bytes:
    """`base` after 1-8 edits: inserted tokens, deletions, replacements, line edits, cuts."""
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
def mutated_bytes(draw, base: bytes) -> bytes:
    """`base` after 1-6 byte edits: flips, insertions, deletions, truncation."""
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


def spectrum_json(seed: int, n: int) -> str:
    """A valid spectrum in the JSON form of ``app.io``."""
    rng = np.random.default_rng(seed)
    body = {
        "quantity": "apparent_mass",
        "unit": "kg",
        "frequency_hz": np.cumsum(rng.uniform(0.5, 20.0, n)).tolist(),
        "real": rng.normal(size=n).tolist(),
        "imag": rng.normal(size=n).tolist(),
    }
    return json.dumps(body)


def spectrum_inputs() -> st.SearchStrategy[bytes]:
    """Random bytes, and mutated spectrum CSV and JSON files."""
    seeds, sizes = st.integers(0, 2**32), st.integers(5, 40)
    csv = st.builds(spectrum_csv, seeds, st.integers(0, 2), sizes)
    return st.one_of(
        st.binary(max_size=2000),
        csv.flatmap(mutated_text),
        st.builds(spectrum_json, seeds, sizes).flatmap(mutated_text),
    )


def mat_inputs(kind: str) -> st.SearchStrategy[bytes]:
    """Mutated MAT files of a spectrum or (`kind` ``time_history``) a recording."""
    sizes = st.integers(5, 40) if kind == "spectrum" else st.integers(64, 200)
    return st.builds(mat, st.integers(0, 2**32), sizes, st.just(kind)).flatmap(mutated_bytes)


def time_history_inputs() -> st.SearchStrategy[bytes]:
    """Random bytes, and mutated recording CSV files."""
    seeds, sizes = st.integers(0, 2**32), st.integers(64, 200)
    csv = st.builds(time_history_csv, seeds, sizes)
    return st.one_of(st.binary(max_size=2000), csv.flatmap(mutated_text))


def mat_with_data_type(code: int) -> bytes:
    """A valid spectrum MAT file whose first numeric data tag claims MAT data type `code`."""
    data = mat(7, 20, "spectrum")
    tag = struct.pack("<II", 9, 8 * 20)  # miDOUBLE, 20 values
    assert tag in data
    return data.replace(tag, struct.pack("<II", code, 8 * 20), 1)

"""Fuzz the file parsers: random bytes and mutated valid files raise only the documented errors.

``app.io.read_spectrum`` and ``app.io.read_time_history`` may accept an input or refuse it with
`SpectrumFormatError` (naming the file) or `ValueError`; any other exception is a crash. Bounded
example counts keep the whole module well under a minute; ``GLOVELAB_FUZZ_EXAMPLES=20000`` runs
a longer campaign.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import warnings
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from app import io as glove_io
from app.io import SpectrumFormatError, read_spectrum
from tests.deploy.live_server import REPO
from tests.robustness.fuzz_inputs import (
    FUZZ,
    LABEL,
    mat,
    mat_inputs,
    mat_with_data_type,
    spectrum_csv,
    spectrum_inputs,
    spectrum_json,
    time_history_csv,
    time_history_inputs,
)

pytestmark = pytest.mark.slow

QUANTITIES = ("apparent_mass", "dynamic_stiffness", "transmissibility")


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


def _read_time_history():
    reader = getattr(glove_io, "read_time_history", None)
    if reader is None:
        pytest.skip("app.io.read_time_history is missing (data branch)")
    return reader


def _reader(kind: str):
    if kind == "spectrum":
        return lambda data: read_spectrum(data, "apparent_mass", name=LABEL)
    read_time_history = _read_time_history()
    return lambda data: read_time_history(data, name=LABEL)


def test_the_unmutated_inputs_are_valid():
    """The fuzz bases parse, so mutations probe the parsers' edges, not their first check."""
    for style in range(3):
        text = spectrum_csv(7, style, 20)
        assert read_spectrum(text.encode(), "apparent_mass", LABEL).freq_hz.size == 20, text
    assert read_spectrum(spectrum_json(7, 20).encode(), "apparent_mass", LABEL).freq_hz.size == 20
    assert read_spectrum(mat(7, 20, "spectrum"), "apparent_mass", LABEL).freq_hz.size == 20
    read_time_history = _read_time_history()
    assert read_time_history(time_history_csv(7, 100).encode(), LABEL).n_samples == 100
    assert read_time_history(mat(7, 100, "time_history"), LABEL).n_samples == 100


def test_read_spectrum_raises_only_documented_errors():
    outcome = Counter()

    @FUZZ
    @given(data=spectrum_inputs(), quantity=st.sampled_from(QUANTITIES))
    def fuzz(data, quantity):
        _parse(outcome, lambda: read_spectrum(data, quantity, name=LABEL))

    fuzz()
    _report("read_spectrum (CSV, JSON, random bytes)", outcome)


def test_read_time_history_raises_only_documented_errors():
    read = _reader("time_history")
    outcome = Counter()

    @FUZZ
    @given(data=time_history_inputs())
    def fuzz(data):
        _parse(outcome, lambda: read(data))

    fuzz()
    _report("read_time_history (CSV, random bytes)", outcome)


def mat_fuzz(kind: str, last_input: str) -> None:
    """Fuzz the MAT reader of `kind`; run in a child process (scipy's reader can segfault).

    Every input is written to `last_input` before it is parsed, so a crash leaves it behind;
    prints the outcome counts as JSON.
    """
    warnings.simplefilter("error")  # as pytest does
    read = _reader(kind)
    outcome = Counter()

    @FUZZ
    @given(data=mat_inputs(kind))
    def fuzz(data):
        Path(last_input).write_bytes(data)
        _parse(outcome, lambda: read(data))

    fuzz()
    print(json.dumps(outcome))


@pytest.mark.parametrize("kind", ["spectrum", "time_history"])
def test_mat_readers_raise_only_documented_errors(kind, tmp_path):
    _reader(kind)  # skips when the reader is missing
    last_input = tmp_path / "last-input.mat"
    code = (
        "from tests.robustness.test_fuzz_parsers import mat_fuzz; "
        f"mat_fuzz({kind!r}, {str(last_input)!r})"
    )
    child = subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert child.returncode >= 0, (
        f"the MAT reader crashed the process ({signal.Signals(-child.returncode).name}); "
        f"the input is kept at {last_input}"
    )
    assert child.returncode == 0, child.stderr[-4000:]
    _report(f"read_{kind} (mutated MAT)", Counter(json.loads(child.stdout.splitlines()[-1])))


@pytest.mark.xfail(
    strict=True,
    reason="scipy.io.loadmat (1.17) segfaults on an element whose data type code is reserved "
    "(8) or out of range (>= 20): app.io must refuse such MAT files before scipy reads them "
    "(found by this fuzz; see scipy PR #25349)",
)
@pytest.mark.parametrize("code", [8, 88])
def test_a_mat_file_with_a_bad_data_type_is_refused_not_a_crash(code, tmp_path):
    crafted = tmp_path / "crafted.mat"
    crafted.write_bytes(mat_with_data_type(code))
    probe = (
        "import sys; from app.io import read_spectrum, SpectrumFormatError\n"
        "try:\n    read_spectrum(sys.argv[1], 'apparent_mass')\n"
        "except SpectrumFormatError as exc:\n    print('refused:', exc)"
    )
    child = subprocess.run(
        [sys.executable, "-c", probe, str(crafted)],
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert child.returncode == 0, f"exit {child.returncode}: {child.stderr[-2000:]}"
    assert child.stdout.startswith("refused:") and "crafted.mat" in child.stdout


@pytest.mark.parametrize(
    "text",
    [
        "freq,mag,phase (rad)\n1,1,1E+999\n2,1,1\n3,1,1\n4,1,1\n5,1,1\n",
        "frequency_hz,real,imag\n1,1E+999,1\n2,1,1\n3,1,1\n4,1,1\n5,1,1\n",
    ],
    ids=["phase", "real"],
)
def test_an_overflowing_number_is_refused_naming_file_line_and_column(text):
    """Regression (found by the fuzz): '1E+999' overflowed to inf and slipped through."""
    with pytest.raises(SpectrumFormatError) as refused:
        read_spectrum(text.encode(), "apparent_mass", name=LABEL)
    assert (refused.value.file, refused.value.line) == (LABEL, 2)

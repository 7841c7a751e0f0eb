"""Magnitude-only spectra (an ISO 10819 transmissibility, a modulus read off a curve): read,
written, stored and interpolated without a phase, and never given one."""

import json

import numpy as np
import pytest

from app.io import (
    SpectrumFormatError,
    read_spectrum,
    spectrum_from_json,
    spectrum_to_csv,
    spectrum_to_json,
)
from app.physics import Spectrum, impedance_transmissibility, interpolate
from app.store.db import data_sha256

F = np.array([10.0, 20.0, 40.0, 80.0, 160.0, 315.0])
TR = np.array([1.02, 1.10, 1.35, 0.93, 0.61, 0.40])


def _csv(header: str) -> bytes:
    rows = "\n".join(f"{float(f)!r},{float(m)!r}" for f, m in zip(F, TR, strict=True))
    return f"{header}\n{rows}\n".encode()


@pytest.mark.parametrize("header", ["frequency_hz,magnitude", "Frequency (Hz);|TR|", "f,mag"])
def test_a_magnitude_column_alone_reads_as_a_magnitude_only_spectrum(header):
    text = _csv(header.replace("|TR|", "abs")).replace(b",", b";" if ";" in header else b",")
    s = read_spectrum(text, "transmissibility", name="iso.csv")
    assert not s.phase_known and s.parts == ("magnitude",)
    np.testing.assert_array_equal(s.magnitude, TR)
    np.testing.assert_array_equal(s.phase_deg, 0.0)


def test_phase_without_magnitude_is_still_refused_by_line_and_column():
    with pytest.raises(SpectrumFormatError, match="missing column magnitude") as info:
        read_spectrum(b"f,phase\n10,1\n20,2\n40,3\n80,4\n160,5\n", "transmissibility", name="p.csv")
    assert (info.value.line, info.value.column) == (1, 3)


def test_a_magnitude_only_spectrum_round_trips_through_csv_and_json():
    s = read_spectrum(_csv("frequency_hz,magnitude"), "transmissibility", name="iso.csv")
    text = spectrum_to_csv(s)
    assert "frequency_hz,magnitude" in text and "real" not in text
    back = read_spectrum(text.encode(), "transmissibility")
    assert not back.phase_known
    np.testing.assert_array_equal(back.magnitude, TR)
    obj = json.loads(json.dumps(spectrum_to_json(s)))
    assert obj["phase_known"] is False
    assert obj["real"] is obj["imag"] is obj["phase_deg"] is None
    again = spectrum_from_json(obj)
    assert not again.phase_known
    np.testing.assert_array_equal(again.magnitude, TR)
    # a complex spectrum sent with phase_known false keeps only its moduli
    complex_obj = spectrum_to_json(Spectrum(F, TR * np.exp(0.3j), "transmissibility"))
    flagged = spectrum_from_json({**complex_obj, "phase_known": False})
    assert not flagged.phase_known
    np.testing.assert_allclose(flagged.values, TR, rtol=1e-12)
    with pytest.raises(SpectrumFormatError, match="phase_known"):
        spectrum_from_json({**complex_obj, "phase_known": "no"})


def test_magnitudes_and_zero_phase_complex_values_are_different_data():
    mag = Spectrum(F, TR, "transmissibility", phase_known=False)
    zero_phase = Spectrum(F, TR, "transmissibility")
    assert data_sha256(mag) != data_sha256(zero_phase)
    assert data_sha256(zero_phase) == data_sha256(Spectrum(F, TR + 0j, "transmissibility"))


def test_a_magnitude_only_spectrum_stores_its_moduli_and_interpolates_without_phase():
    s = Spectrum(
        F, TR * np.exp(1j * np.linspace(0, 2, F.size)), "transmissibility", phase_known=False
    )
    np.testing.assert_allclose(s.values, TR, rtol=1e-15)  # the moduli, real and positive
    np.testing.assert_array_equal(s.as_measured(np.array([1j, -2.0])), [1.0, 2.0])
    on = interpolate(s, np.array([15.0, 300.0]))
    assert not on.phase_known
    # log-modulus interpolation in log frequency, as for a complex spectrum's modulus
    expected = np.exp(np.interp(np.log(15.0), np.log(F[:2]), np.log(TR[:2])))
    assert on.magnitude[0] == pytest.approx(expected, rel=1e-12)


def test_the_impedance_form_refuses_a_part_without_phase():
    am = Spectrum(F, np.full(F.size, 0.02), "apparent_mass", phase_known=False, name="am.csv")
    ks = Spectrum(F, np.full(F.size, 2e4 + 500j), "dynamic_stiffness")
    with pytest.raises(ValueError, match="am.csv is magnitude only"):
        impedance_transmissibility(am, ks)


def test_passivity_is_not_claimed_for_a_phase_never_measured():
    from app.measure.sanity import check

    am = Spectrum(F, np.full(F.size, 0.05), "apparent_mass", phase_known=False)
    assert [f.check for f in check("apparent_mass", am)] == []
    complex_am = Spectrum(F, np.full(F.size, 0.05 - 0.01j), "apparent_mass")
    assert [f.check for f in check("apparent_mass", complex_am)] == ["passive_phase"]

"""ISO 5349-1 Wh weighting and ISO 10819 ratings against the standards' values."""

import numpy as np
import pytest

from app.physics import Spectrum, iso10819_rating, third_octave_centres_hz, wh_weighting
from app.physics.iso import band_transmissibility


@pytest.mark.parametrize(
    ("f", "expected"),
    [
        (16.0, 0.892),
        (80.0, 0.201),
        (500.0, 0.0315),
        (10**1.2, 0.896),
        (10**1.9, 0.202),
        (10**2.7, 0.0314),
    ],
)
def test_wh_matches_tabulated_values_to_3_significant_figures(f, expected):
    assert float(f"{abs(wh_weighting([f])[0]):.3g}") == expected


def test_wh_limits():
    # velocity-proportional above the transition: |Wh| * f ~ const mid-band
    f = np.array([100.0, 200.0])
    w = np.abs(wh_weighting(f))
    assert w[0] * 100 == pytest.approx(w[1] * 200, rel=0.05)
    assert abs(wh_weighting([1e-2])[0]) < 1e-4
    assert abs(wh_weighting([1e5])[0]) < 1e-6


def test_third_octave_bands_25_to_1250():
    c = third_octave_centres_hz(25, 1250)
    assert c.size == 18
    assert c[0] == pytest.approx(10**1.4)
    assert c[-1] == pytest.approx(10**3.1)


def test_unit_transmissibility_rates_one_and_fails():
    f = np.arange(10, 2000, 1.0)
    r = iso10819_rating(Spectrum(f, np.ones(f.size), "transmissibility"))
    assert r.tr_m == pytest.approx(1.0, abs=1e-12)
    assert r.tr_h == pytest.approx(1.0, abs=1e-12)
    assert not r.anti_vibration
    r2 = iso10819_rating(Spectrum(f, np.ones(f.size), "transmissibility"), rule="wh_weighted")
    assert r2.tr_m == pytest.approx(1.0) and r2.tr_h == pytest.approx(1.0)


def test_bare_adapter_correction_divides_band_values():
    f = np.arange(10, 2000, 0.5)
    tr = Spectrum(f, 0.5 * np.ones(f.size), "transmissibility")
    bare = Spectrum(f, 0.8 * np.ones(f.size), "transmissibility")
    r = iso10819_rating(tr, bare)
    assert r.tr_m == pytest.approx(0.625) and r.tr_h == pytest.approx(0.625)
    assert r.anti_vibration is False


def test_band_value_is_rms_of_power_law():
    f = np.geomspace(10, 3000, 20000)
    tr = Spectrum(f, 100.0 / f, "transmissibility")
    c = np.array([100.0])
    lo, hi = c * 10 ** (-1 / 20), c * 10 ** (1 / 20)
    exact = np.sqrt(1e4 * (1 / lo - 1 / hi) / (hi - lo))
    assert band_transmissibility(tr, c)[0] == pytest.approx(exact[0], rel=1e-5)


def test_short_spectrum_is_refused():
    f = np.arange(20, 300, 1.0)
    with pytest.raises(ValueError, match="bands need"):
        iso10819_rating(Spectrum(f, np.ones(f.size), "transmissibility"))
    with pytest.raises(ValueError, match="averaging rule"):
        iso10819_rating(Spectrum(f, np.ones(f.size), "transmissibility"), rule="x")

"""Calibration to magnitude-only spectra: the model's moduli against the measured ones, one
observation per frequency."""

from dataclasses import replace

import numpy as np
import pytest

from app.calibrate import Objective, calibrate_glove, calibrate_hand, prepare
from app.physics import dynamic_stiffness, paper_model
from app.synthetic import synthetic_spectrum

F = np.arange(2.0, 300.0 + 1, 2.0)


@pytest.fixture(scope="module")
def model():
    return paper_model()


def _moduli(spectrum):
    return replace(spectrum, values=np.abs(spectrum.values) + 0j, phase_known=False)


@pytest.mark.parametrize("name", ["noise", "default", "paper"])
def test_a_magnitude_only_residual_is_the_modulus_part_of_the_complex_one(model, name):
    ks = synthetic_spectrum(model, "dynamic_stiffness", F, {"k4": 1500.0}, 0.03, 2.0, seed=3)
    noise = {"dynamic_stiffness": (0.03, np.deg2rad(2.0))} if name == "noise" else None
    objective = Objective(name, noise=noise)
    full = prepare(model, {"dynamic_stiffness": ks}, ("k4", "c4"), objective=objective)
    mag = prepare(model, {"dynamic_stiffness": _moduli(ks)}, ("k4", "c4"), objective=objective)
    f = full.blocks[0].freq_hz  # the default band
    n = f.size
    assert (full.n_observations, mag.n_observations) == (2 * n, n)
    p = {"k4": 1200.0, "c4": 1.5}
    r_full, r_mag = full.residuals_at(p), mag.residuals_at(p)
    np.testing.assert_array_equal(r_mag[n:], 0.0)  # no phase is compared
    if name == "noise":  # ln|model / measured| / sigma: the same real part either way
        np.testing.assert_allclose(r_mag[:n], r_full[:n], rtol=1e-12, atol=1e-12)
    else:  # |model| - |measured|, relative (default) or absolute (paper eq. 8 on moduli)
        m = np.abs(dynamic_stiffness(model, f, p))
        d = np.abs(ks.values[full.blocks[0].index])
        expected = (m - d) / d if name == "default" else m - d
        np.testing.assert_allclose(r_mag[:n], expected, rtol=1e-9, atol=1e-9 * np.max(d))


def test_the_glove_is_recovered_from_moduli_alone(model):
    truth = {"k4": 1800.0, "c4": 2.2}
    ks = synthetic_spectrum(model, "dynamic_stiffness", F, truth, 0.0, 0.0)
    result = calibrate_glove(model, _moduli(ks), profile="none")
    for name, value in truth.items():
        assert result.values[name] == pytest.approx(value, rel=1e-5), name
    assert result.rms_relative_error["dynamic_stiffness"] < 1e-6


def test_the_hand_is_recovered_from_moduli_alone_with_intervals_from_one_part(model):
    truth = {"k1": 3100.0, "c1": 12.0, "m_ts": 0.009}
    clean = synthetic_spectrum(model, "apparent_mass", F, truth, 0.0, 0.0)
    exact = calibrate_hand(model, _moduli(clean), free=tuple(truth), profile="none")
    for name, value in truth.items():
        assert exact.values[name] == pytest.approx(value, rel=1e-4), name
    noisy = synthetic_spectrum(model, "apparent_mass", F, truth, 0.03, 2.0, seed=5)
    with_phase = calibrate_hand(model, noisy, free=tuple(truth), profile="none")
    moduli = calibrate_hand(model, _moduli(noisy), free=tuple(truth), profile="none")
    for name in truth:
        # half the observations, none of the phase's: wider intervals, the truth inside
        lo, hi = moduli.ci95[name]
        assert lo <= truth[name] <= hi, name
        assert hi - lo >= 0.9 * (with_phase.ci95[name][1] - with_phase.ci95[name][0]), name


def test_chi_square_of_moduli_counts_one_observation_per_frequency(model):
    truth = {"k4": 1800.0, "c4": 2.2}
    rng = np.random.default_rng(11)
    clean = synthetic_spectrum(model, "dynamic_stiffness", F, truth, 0.0, 0.0)
    sd = 0.03 * clean.magnitude  # the modulus's own standard deviation
    noisy = replace(
        _moduli(clean), values=clean.magnitude + sd * rng.standard_normal(F.size), std=sd
    )
    result = calibrate_glove(model, noisy, profile="none")
    # about 90 moduli in the band, 2 parameters: chi2 / nu near 1 (within 4 sd of its 1)
    nu = result.n_points - 2
    assert abs(result.chi2_reduced - 1) < 4 * np.sqrt(2 / nu), result.chi2_reduced


def test_the_rms_relative_error_of_moduli_ignores_the_model_phase():
    from app.calibrate import rms_relative_error
    from app.physics import Spectrum

    f = np.array([10.0, 20.0, 40.0, 80.0, 160.0])
    measured = Spectrum(f, [1.0, 2.0, 2.0, 1.0, 0.5], "transmissibility", phase_known=False)
    model = np.array([1j, -2.0, 2.0 * np.exp(0.7j), -1j, 0.55j])  # moduli right but the last
    assert rms_relative_error(measured, model) == pytest.approx(0.1 / np.sqrt(5), rel=1e-12)
    with_phase = Spectrum(f, [1.0, 2.0, 2.0, 1.0, 0.5], "transmissibility")
    assert rms_relative_error(with_phase, model) > 0.5

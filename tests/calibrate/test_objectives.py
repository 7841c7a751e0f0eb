"""Objectives: the paper's eq. 7 and eq. 8 exactly, the relative complex default, noise."""

import numpy as np
import pytest

from app.calibrate import (
    NOISE_FLOOR_MAGNITUDE,
    NOISE_FLOOR_PHASE_RAD,
    Objective,
    calibrate,
    log_residuals,
    rms_relative_error,
)
from app.physics import Spectrum, apparent_mass, dynamic_stiffness, paper_model
from app.synthetic import synthetic_spectrum

F = np.arange(20.0, 200.0 + 1, 2.0)


def test_log_residual_is_the_log_ratio_per_noise_and_fifty_where_it_is_not_finite():
    # ln(model / measured) by hand: 2x the measured modulus, 90 degrees ahead; half of it,
    # 180 degrees apart (on the branch cut); a zero, a NaN and an infinite model
    measured = np.array([1.0 + 1.0j, -2.0 + 0.0j, 3.0j, 1.0, 1.0])
    model = np.array([2j * (1.0 + 1.0j), 1.0 + 0.0j, 0.0, np.nan, np.inf])
    sm, sp = np.array([0.1, 0.2, 0.1, 0.1, 0.1]), np.array([0.05, 0.5, 0.05, 0.05, 0.05])
    r = log_residuals(model, measured, sm, sp)
    assert r[0] == pytest.approx(np.log(2.0) / 0.1 + 1j * (np.pi / 2) / 0.05, rel=1e-14)
    assert r[1].real == pytest.approx(np.log(0.5) / 0.2, rel=1e-14)
    assert abs(r[1].imag) == pytest.approx(np.pi / 0.5, rel=1e-14)  # either side of the cut
    np.testing.assert_array_equal(r[2:], 50.0 / 0.1 + 0j)
    # batched over leading axes, each row against the same measured spectrum
    rows = log_residuals(np.stack([model[:2], 2 * model[:2]]), measured[:2], sm[:2], sp[:2])
    assert rows[1, 0] - rows[0, 0] == pytest.approx(np.log(2.0) / 0.1, rel=1e-14)


def test_paper_eq7_sum_of_squares_is_the_papers_error():
    model = paper_model()
    measured = synthetic_spectrum(model, "apparent_mass", F, seed=1).values
    fitted = apparent_mass(model, F, {"k1": 2600.0})
    r = Objective("paper").residuals("apparent_mass", fitted, measured, None)
    e = np.sum((np.abs(fitted) - np.abs(measured)) ** 2) + 0.25 * np.sum(
        (np.angle(fitted) - np.angle(measured)) ** 2
    )
    assert np.sum(r**2) == pytest.approx(e, rel=1e-12)


def test_paper_eq8_sum_of_squares_is_the_papers_error():
    model = paper_model()
    measured = synthetic_spectrum(model, "dynamic_stiffness", F, seed=2).values
    fitted = dynamic_stiffness(model, F, {"k4": 1500.0, "c4": 3.0})
    r = Objective("paper").residuals("dynamic_stiffness", fitted, measured, None)
    e = np.sum((fitted.real - measured.real) ** 2) + np.sum((fitted.imag - measured.imag) ** 2)
    assert np.sum(r**2) == pytest.approx(e, rel=1e-12)


def test_default_is_relative_complex_and_std_weighted():
    measured = np.array([2.0 + 0j, 0.0 + 10.0j])
    fitted = np.array([2.2 + 0j, 0.0 + 9.0j])
    default, at = Objective(), np.arange(2)
    scale = default.scale("apparent_mass", _spectrum([1, 2], measured), at)
    r = default.residuals("apparent_mass", fitted, measured, scale)
    assert np.sum(r**2) == pytest.approx(0.1**2 + 0.1**2)
    std = np.array([0.2, 2.0])
    scale = default.scale("apparent_mass", _spectrum([1, 2], measured, std), at)
    r = default.residuals("apparent_mass", fitted, measured, scale)
    # (model - measured) / (std / sqrt 2): chi^2 contributions 2 |e|^2 / std^2
    assert np.sum(r**2) == pytest.approx(2 * (0.2**2 / 0.2**2 + 1.0 / 2.0**2))


def test_cost_is_weighted_sum_over_quantities():
    model = paper_model()
    am = synthetic_spectrum(model, "apparent_mass", F, seed=3)
    tr = synthetic_spectrum(model, "transmissibility", F, seed=4)
    result = calibrate(
        model,
        {"apparent_mass": am, "transmissibility": tr},
        ["k1", "c1"],
        weights={"transmissibility": 2.5},
        objective="paper",
        starts=2,
    )
    expected = 0.0
    for q, w in (("apparent_mass", 1.0), ("transmissibility", 2.5)):
        m, d = result.fitted[q].values, {"apparent_mass": am, "transmissibility": tr}[q].values
        expected += w * (
            np.sum((np.abs(m) - np.abs(d)) ** 2) + 0.25 * np.sum((np.angle(m) - np.angle(d)) ** 2)
        )
    assert result.cost == pytest.approx(expected, rel=1e-9)


def test_zero_measured_value_refused_by_relative_objective():
    zero = _spectrum([20.0, 22.0], np.array([1.0, 0.0]), name="A.csv")
    with pytest.raises(ValueError, match="A.csv: the measured value at 22 Hz is zero"):
        Objective().scale("apparent_mass", zero, np.arange(2))
    no_std = _spectrum([20.0, 22.0], np.array([1.0, 1.0]), np.array([0.0, 0.1]), "A.csv")
    with pytest.raises(ValueError, match="A.csv: std = 0 at 20 Hz"):
        Objective().scale("apparent_mass", no_std, np.arange(2))


def test_noise_objective_is_log_residual_per_noise_with_a_floor():
    measured = np.array([2.0 + 0j, 0.0 + 10.0j, 1.0 + 1.0j])
    fitted = measured * np.exp(np.array([0.02, -0.01, 0.0]) + 1j * np.array([0.0, 0.03, 0.0]))
    spectrum = _spectrum([1, 2, 3], measured)
    noise = Objective("noise", noise={"apparent_mass": (0.01, np.array([0.02, 0.01, 0.02]))})
    scale = noise.scale("apparent_mass", spectrum, np.arange(3))
    r = noise.residuals("apparent_mass", fitted, measured, scale)
    np.testing.assert_allclose(r, [2.0, -1.0, 0.0, 0.0, 3.0, 0.0], atol=1e-12)
    # noise below the floor is raised to it: clean (digitised) data get finite residuals
    clean = Objective("noise", noise={"apparent_mass": (0.0, 0.0)})
    sigma_m, sigma_p = clean.scale("apparent_mass", spectrum, np.arange(3))
    np.testing.assert_array_equal(sigma_m, NOISE_FLOOR_MAGNITUDE)
    np.testing.assert_array_equal(sigma_p, NOISE_FLOOR_PHASE_RAD)
    assert np.rad2deg(NOISE_FLOOR_PHASE_RAD) == pytest.approx(0.3, abs=0.02)
    # without noise levels it takes them from the std column: std / (|value| sqrt 2)
    std = np.array([0.4, 2.0, 0.1])
    sigma_m, sigma_p = Objective("noise").scale(
        "apparent_mass", _spectrum([1, 2, 3], measured, std), np.arange(3)
    )
    expected = np.maximum(std / np.abs(measured) / np.sqrt(2), NOISE_FLOOR_MAGNITUDE)
    np.testing.assert_allclose(sigma_m, expected)
    with pytest.raises(ValueError, match="needs the noise of apparent_mass"):
        Objective("noise").scale("apparent_mass", spectrum, np.arange(3))


def test_noise_free_data_get_finite_chi2_and_intervals_with_the_noise_objective():
    # a curve computed from the model itself: zero residual, yet a finite interval from the
    # noise floor, as wide as 0.5 % / 0.3 deg noise on every point makes it
    model = paper_model()
    am = synthetic_spectrum(model, "apparent_mass", F, {"k1": 3000.0}, 0.0, 0.0)
    clean = Objective("noise", noise={"apparent_mass": (0.0, 0.0)})
    result = calibrate(model, {"apparent_mass": am}, ["k1", "c1"], objective=clean, starts=2)
    assert result.values["k1"] == pytest.approx(3000.0, rel=1e-6)
    assert result.chi2_reduced is not None and result.chi2_reduced < 1e-6
    lo, hi = result.ci95["k1"]
    assert 0.0005 < (hi - lo) / 3000.0 < 0.05


def test_noise_free_data_get_the_floor_with_a_warning():
    # the default objective without std estimates the noise from the fit: on a computed curve
    # that is zero, so the floor stands in for it (and says so) instead of zero-width intervals
    model = paper_model()
    am = synthetic_spectrum(model, "apparent_mass", F, {"k1": 3000.0}, 0.0, 0.0)
    result = calibrate(model, {"apparent_mass": am}, ["k1", "c1"], starts=2)
    assert any("noise floor" in w for w in result.warnings)
    lo, hi = result.ci95["k1"]
    assert 0.0005 < (hi - lo) / 3000.0 < 0.05
    noisy = synthetic_spectrum(model, "apparent_mass", F, seed=3)
    quiet = calibrate(model, {"apparent_mass": noisy}, ["k1", "c1"], starts=2)
    assert not any("noise floor" in w for w in quiet.warnings)
    clean = Objective("noise", noise={"apparent_mass": (0.0, 0.0)})
    result = calibrate(model, {"apparent_mass": am}, ["k1", "c1"], objective=clean, starts=2)
    assert any("at the noise floor (0.5 % in modulus" in w for w in result.warnings)


def test_rms_relative_error_is_the_complex_relative_rms():
    measured = np.array([1.0 + 0j, 2.0j, -4.0])
    predicted = np.array([1.1 + 0j, 2.0j, -4.0 + 0.4j])
    # |0.1|, 0, |0.1i|: sqrt((0.01 + 0 + 0.01) / 3)
    assert rms_relative_error(measured, predicted) == pytest.approx(np.sqrt(0.02 / 3))
    s = _spectrum([1, 2, 3], measured)
    assert rms_relative_error(s, predicted) == rms_relative_error(measured, predicted)
    assert rms_relative_error(measured, measured) == 0.0


def _spectrum(freq_hz, values, std=None, name=""):
    return Spectrum(np.asarray(freq_hz, float), values, "apparent_mass", std=std, name=name)

"""Screening against independent references: impedance form, limits, the standard's rule."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from screen_helpers import FREQ_HZ, kv_material, named

from app.io import read_spectrum
from app.physics import (
    Spectrum,
    impedance_transmissibility,
    iso10819_rating,
    paper_model,
    transmissibility,
)
from app.physics.glove import SLS_PARAMETERS, standard_linear_solid
from app.resources import data_dir
from app.screen import Population
from app.screen._draws import FitSpace
from app.screen.materials import calibrate_material
from app.screen.population import calibrate_population, demo_subject_paths
from app.screen.screening import screen
from app.synthetic import synthetic_spectrum

DENSE_HZ = np.arange(20.0, 1450.0, 0.25)


def _dense_rating(hand_values: dict, k4: float, c4: float):
    """ISO 10819 rating of a Kelvin-Voigt glove on one hand, from a dense narrow-band TR."""
    p = {**hand_values, "k4": k4, "c4": c4}
    tr = transmissibility(paper_model(), DENSE_HZ, p)
    return iso10819_rating(Spectrum(DENSE_HZ, tr, "transmissibility"))


def test_kelvin_voigt_tr_equals_the_impedance_form_within_the_fit_error(population):
    """Per subject, the calibrated hand's TR equals K_g / (K_g - omega^2 M_ap) of its data."""
    material = kv_material(1379.0, 4.12)
    assert material.law == "kelvin_voigt"
    result = screen(population, [material], draws=20, panels_per_world=5)
    rated = result.materials[0]
    k_g = Spectrum(DENSE_HZ, material.stiffness(DENSE_HZ), "dynamic_stiffness", name="fitted glove")
    for i, hand in enumerate(population.hands):
        imp = iso10819_rating(impedance_transmissibility(hand.apparent_mass, k_g, DENSE_HZ))
        tol = 2 * hand.fit_error  # |d ln TR| <= |TR - 1| |d ln M_ap|, |TR - 1| < 2 here
        assert rated.tr_m.per_subject[i] == pytest.approx(imp.tr_m, rel=tol)
        assert rated.tr_h.per_subject[i] == pytest.approx(imp.tr_h, rel=tol)
        # the screening's own impedance value: the same form on its quadrature grid
        assert rated.tr_m.impedance[i] == pytest.approx(imp.tr_m, rel=2e-3)
        assert rated.tr_h.impedance[i] == pytest.approx(imp.tr_h, rel=2e-3)
        assert hand.fit_error < 0.03


def test_panel_is_the_mean_of_the_subjects_narrow_band_ratings(population):
    """ISO 10819:2013: the glove's value is the arithmetic mean of the subjects' values."""
    material = kv_material(5000.0, 8.0)
    rated = screen(population, [material], draws=10, panels_per_world=5).materials[0]
    k4, c4 = material.values["k4"], material.values["c4"]
    by_hand = [_dense_rating(h.values, k4, c4) for h in population.hands]
    np.testing.assert_allclose(rated.tr_m.per_subject, [r.tr_m for r in by_hand], rtol=2e-4)
    np.testing.assert_allclose(rated.tr_h.per_subject, [r.tr_h for r in by_hand], rtol=2e-4)
    assert rated.tr_m.panel == pytest.approx(np.mean([r.tr_m for r in by_hand]), rel=2e-4)
    assert rated.tr_h.panel == pytest.approx(np.mean([r.tr_h for r in by_hand]), rel=2e-4)


def test_a_material_stiffer_than_every_hand_transmits_everything(population):
    """K_g >> |S_hand| at every ISO frequency: TR -> 1 for every subject, and no pass."""
    grid_hz = np.geomspace(22.0, 1420.0, 50)
    stiffest_hand = np.abs(population.stiffness(grid_hz)).max()
    material = kv_material(1e4 * stiffest_hand, 1.0, noise=1e-4)
    rated = screen(population, [material], draws=20, panels_per_world=5).materials[0]
    np.testing.assert_allclose(rated.tr_m.per_subject, 1.0, atol=1e-3)
    np.testing.assert_allclose(rated.tr_h.per_subject, 1.0, atol=1e-3)
    assert rated.pass_probability == 0.0


def test_pass_probability_is_certain_far_from_the_limits_and_ranks_first(population):
    soft = kv_material(300.0, 0.5, "soft")  # isolates above ~25 Hz: far below both limits
    stiff = kv_material(2e5, 50.0, "stiff")  # transmits nearly everything
    result = screen(population, [stiff, soft], draws=50, panels_per_world=10)
    assert [r.material.name for r in result.materials] == ["soft", "stiff"]
    best, worst = result.materials
    assert best.pass_probability == 1.0 and worst.pass_probability == 0.0
    assert best.tr_m.panel < 0.9 and best.tr_h.panel < 0.6
    assert best.tr_m.p05 <= best.tr_m.median <= best.tr_m.p95
    out = result.to_dict()
    assert out["subjects"] == ["S1", "S2", "S3"]
    assert out["rule"] == "iso10819_2013" and out["panel_size"] == 5
    first = out["materials"][0]
    assert first["name"] == "soft" and first["rank"] == 1
    assert len(first["tr_m"]["per_subject"]) == 3
    assert set(first["tr_h"]) >= {"per_subject", "panel", "p05", "p95"}


def test_the_frequency_dependent_law_is_chosen_only_when_the_data_support_it():
    model = paper_model().extend("sls", SLS_PARAMETERS, glove=standard_linear_solid)
    truth = {"k4": 8000.0, "c4": 6.0, "kz": 4000.0, "fz_hz": 200.0}
    s = synthetic_spectrum(model, "dynamic_stiffness", FREQ_HZ, truth, 0.02, 1.0, 3, True)
    zener = calibrate_material(named(s, "zener.csv"))
    assert zener.law in ("standard_linear_solid", "fractional_kelvin_voigt")
    assert zener.bic[zener.law] < zener.bic["kelvin_voigt"] - 10
    if zener.law == "standard_linear_solid":
        assert zener.values["kz"] == pytest.approx(4000.0, rel=0.1)
        assert zener.values["fz_hz"] == pytest.approx(200.0, rel=0.1)
    plain = kv_material(8000.0, 6.0)
    assert plain.law == "kelvin_voigt"
    assert plain.values["k4"] == pytest.approx(8000.0, rel=0.01)
    assert plain.values["c4"] == pytest.approx(6.0, rel=0.05)


def test_bad_input_is_refused_with_names(population):
    material = kv_material(1379.0, 4.12)
    with pytest.raises(ValueError, match="averaging rule"):
        screen(population, [material], rule="median")
    with pytest.raises(ValueError, match="no materials"):
        screen(population, [])
    with pytest.raises(ValueError, match="expected dynamic_stiffness"):
        calibrate_material(population.hands[0].apparent_mass)


def test_without_calibration_uncertainty_one_subject_has_no_spread(population):
    """One hand, nothing drawn: every simulated panel is that subject, p05 = p95 = its value."""
    empty = FitSpace((), np.zeros(0, bool), np.zeros(0), np.zeros((0, 0)), np.zeros(0), np.zeros(0))
    hand = replace(population.hands[0], space=empty)
    material = kv_material(1379.0, 4.12)
    material = replace(material, space=empty)
    rated = screen(Population((hand,), population.model), [material], draws=5).materials[0]
    for stats in (rated.tr_m, rated.tr_h):
        assert stats.p05 == pytest.approx(stats.per_subject[0], rel=1e-12)
        assert stats.p95 == pytest.approx(stats.per_subject[0], rel=1e-12)
        assert stats.panel == stats.per_subject[0]
    # with the calibration covariance the spread is back, around the calibrated value
    full = screen(Population(population.hands[:1], population.model), [kv_material(1379.0, 4.12)])
    stats = full.materials[0].tr_m
    assert stats.p05 < stats.per_subject[0] < stats.p95


def test_the_demo_foam_on_the_demo_subjects_rates_as_the_measured_glove():
    """The bundled data: 14 subjects' apparent masses (2-350 Hz) and the foam's stiffness.

    The independent reference is `data/transmissibility.csv`, the glove measured on the same
    14 subjects (built from the truth model, arm included, which screening never sees): its
    ISO 10819 rating is TR_M = 0.655, TR_H = 0.365. It is a median over subjects with 3 %
    noise, the panel a mean of ratings: they agree to 0.015.
    """
    population = calibrate_population(demo_subject_paths())
    assert population.names == [f"subject_{i:02d}" for i in range(1, 15)]
    stiffness = read_spectrum(data_dir() / "dynamic_stiffness.csv", "dynamic_stiffness")
    foam = calibrate_material(stiffness)
    rated = screen(population, [foam], draws=10, panels_per_world=5).materials[0]
    worn = read_spectrum(data_dir() / "transmissibility.csv", "transmissibility")
    measured = iso10819_rating(worn)
    assert rated.tr_m.panel == pytest.approx(measured.tr_m, abs=0.015)
    assert rated.tr_h.panel == pytest.approx(measured.tr_h, abs=0.015)
    assert rated.pass_probability == 1.0  # 0.66 and 0.36: far inside both limits
    # the measured apparent masses cover the TR_M bands (22.4-224 Hz), not the TR_H ones
    assert np.all(np.isnan(rated.tr_h.impedance))
    for hand, model_value, impedance in zip(
        population.hands, rated.tr_m.per_subject, rated.tr_m.impedance, strict=True
    ):
        assert model_value == pytest.approx(impedance, rel=2 * hand.fit_error)


@pytest.mark.parametrize("uncertain", ["hand", "material"])
def test_the_calibration_spread_is_the_delta_method_of_the_stated_covariance(population, uncertain):
    """One subject, panels of one: the 5-95 % range of TR_M and TR_H is the calibration's alone.

    Reference: the covariance the calibration states (its standard errors and correlation, the
    log parameters' relative standard error ``stderr / value``) pushed through finite-difference
    gradients of the dense narrow-band rating, ``sd^2 = g C g``; for a Gaussian the range is
    ``2 * 1.645 sd`` (4000 draws: 1.4 % Monte Carlo error on it; 6 % is 4 of those). It checks
    the fit-space covariance, its draws and their propagation.
    """
    empty = FitSpace((), np.zeros(0, bool), np.zeros(0), np.zeros((0, 0)), np.zeros(0), np.zeros(0))
    hand, material = population.hands[0], kv_material(1379.0, 4.12)
    if uncertain == "hand":
        material = replace(material, space=empty)
        source = hand
    else:
        hand = replace(hand, space=empty)
        source = material
    fit = source.calibration
    names = [n for n in fit.free if fit.identifiable[n] and not fit.at_bound[n]]
    assert len(names) >= 2
    log_sd = np.array([fit.stderr[n] / fit.values[n] for n in names])
    index = [fit.free.index(n) for n in names]
    cov = np.asarray(fit.correlation)[np.ix_(index, index)] * np.outer(log_sd, log_sd)

    def rating(offsets):
        values = {**hand.values, **material.values}
        values.update({n: fit.values[n] * np.exp(u) for n, u in zip(names, offsets, strict=True)})
        r = _dense_rating({n: values[n] for n in hand.values}, values["k4"], values["c4"])
        return np.array([r.tr_m, r.tr_h])

    step = 1e-4
    grad = np.stack(
        [(rating(step * e) - rating(-step * e)) / (2 * step) for e in np.eye(len(names))], axis=1
    )  # (2, parameters)
    sd = np.sqrt(np.einsum("ip,pq,iq->i", grad, cov, grad))
    rated = screen(
        Population((hand,), population.model), [material], n_panel=1, draws=4000,
        panels_per_world=1,
    ).materials[0]  # fmt: skip
    for stats, expected in zip((rated.tr_m, rated.tr_h), sd, strict=True):
        assert expected > 1e-4 * stats.panel  # a spread to measure
        assert stats.p95 - stats.p05 == pytest.approx(2 * 1.6449 * expected, rel=0.06)
        assert stats.median == pytest.approx(stats.per_subject[0], abs=0.1 * expected)

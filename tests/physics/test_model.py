"""The paper's hand-glove model against the paper, identities and limits."""

import numpy as np
import pytest
from scipy.signal import find_peaks

from app.physics import (
    Spectrum,
    apparent_mass,
    dynamic_stiffness,
    impedance_transmissibility,
    interpolate,
    paper_model,
    predict,
    transmissibility,
)
from app.physics.model import couple

MODEL = paper_model()


def peaks(f, values):
    idx, _ = find_peaks(np.abs(values))
    return list(f[idx])


def test_apparent_mass_peaks_match_design_reference():
    f = np.arange(0.25, 200.0, 0.25)
    assert peaks(f, apparent_mass(MODEL, f)) == [11.75, 40.5]
    assert peaks(f, apparent_mass(MODEL, f, {"Mt": 61.2})) == [11.75, 40.25]


def test_body_mass_sets_masses_by_paper_rule():
    p = MODEL.resolve({"Mt": 61.2})
    assert p["m1"] == pytest.approx(0.2754)
    assert p["m2"] == pytest.approx(0.0918)
    assert MODEL.resolve({"Mt": 61.2, "m1": 0.3})["m1"] == 0.3


def test_apparent_mass_equals_paper_eq4():
    f = np.linspace(2, 300, 150)
    w = 2 * np.pi * f
    p = MODEL.resolve()
    r = MODEL.hand(p).response(f)
    z1 = r.transmissibility("z1")
    eq4 = p["m_ts"] + (p["k1"] + 1j * w * p["c1"]) * (1 - z1) / (-(w**2))
    np.testing.assert_allclose(apparent_mass(MODEL, f), eq4, rtol=1e-12)


def test_three_dof_transmissibility_equals_impedance_form():
    f = np.linspace(2, 1500, 700)
    w = 2 * np.pi * f
    p = MODEL.resolve({"k1": 3000.0, "c4": 2.0})
    full = couple(MODEL.hand(p), lambda om: MODEL.glove(om, p)).response(f)
    tr3 = full.transmissibility("ts")
    m_ap = apparent_mass(MODEL, f, p)
    k_g = dynamic_stiffness(MODEL, f, p)
    np.testing.assert_allclose(tr3, k_g / (k_g - w**2 * m_ap), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(transmissibility(MODEL, f, p), tr3, rtol=1e-12, atol=1e-12)
    imp = impedance_transmissibility(
        Spectrum(f, m_ap, "apparent_mass"), Spectrum(f, k_g, "dynamic_stiffness")
    )
    np.testing.assert_allclose(imp.values, tr3, rtol=1e-12, atol=1e-12)


def test_low_frequency_limits():
    f = np.array([1e-4])
    p = MODEL.resolve()
    # with the grounded palm, TR(0) = k4 / (k4 + series(k1, k2)) closed form
    k_static = p["k1"] * p["k2"] / (p["k1"] + p["k2"])
    expected = p["k4"] / (p["k4"] + k_static)
    assert transmissibility(MODEL, f)[0] == pytest.approx(expected, rel=1e-6)
    # a free hand (k2 = c2 = 0) moves rigidly with the surface: TR -> 1
    free = transmissibility(MODEL, np.array([1e-3]), {"k2": 0.0, "c2": 0.0})[0]
    assert abs(free - 1) < 1e-6
    # apparent mass of the free hand tends to its total mass
    am = apparent_mass(MODEL, np.array([1e-3]), {"k2": 0.0, "c2": 0.0})[0]
    assert am.real == pytest.approx(p["m_ts"] + p["m1"] + p["m2"], rel=1e-6)


def test_high_frequency_limits():
    f = np.array([1e5])
    p = MODEL.resolve()
    w = 2 * np.pi * f[0]
    # tissue alone at the contact: M_ap -> m_ts + c1 / (i w) ... -> m_ts
    assert abs(apparent_mass(MODEL, f)[0] - p["m_ts"]) < 0.01 * p["m_ts"]
    # TR -> (k4 + i w c4) / (-w^2 (m_ts) + i w (c4 + c1)) ~ c4 / (c4 + c1 + i w m_ts) -> 0
    tr = transmissibility(MODEL, f)[0]
    assert abs(tr) < 0.01
    approx = 1j * w * p["c4"] / (1j * w * (p["c4"] + p["c1"]) - w**2 * p["m_ts"])
    assert tr == pytest.approx(approx, rel=0.02)


def test_kelvin_voigt_is_eq5():
    f = np.array([10.0, 100.0])
    np.testing.assert_allclose(
        dynamic_stiffness(MODEL, f), 1379 + 1j * 2 * np.pi * f * 4.12, rtol=1e-14
    )


def test_predict_bundles_all_quantities():
    f = np.linspace(2, 300, 150)
    pr = predict(MODEL, f, {"k4": 2000.0})
    np.testing.assert_allclose(pr.transmissibility, transmissibility(MODEL, f, {"k4": 2000.0}))
    assert pr.spectrum("apparent_mass").unit == "kg"


def test_parameter_sweep_broadcasts():
    f = np.linspace(2, 300, 50)
    k1 = np.array([[2000.0], [2345.0], [3000.0]])
    tr = transmissibility(MODEL, f, {"k1": k1})
    assert tr.shape == (3, 50)
    np.testing.assert_allclose(tr[1], transmissibility(MODEL, f), rtol=1e-12)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"kx": 1.0}, "unknown parameter 'kx'"),
        ({"m1": -0.1}, "m1 = -0.1"),
        ({"k4": float("nan")}, "k4 = nan"),
        ({"c1": float("inf")}, "c1 = inf"),
        ({"Mt": -3.0}, "Mt = -3.0"),
        ({"k1": "abc"}, "k1 = 'abc' is not a number"),
    ],
)
def test_bad_parameters_name_parameter_and_value(params, match):
    with pytest.raises(ValueError, match=match):
        transmissibility(MODEL, [10.0], params)


@pytest.mark.parametrize("f", [[0.0, 1.0], [-5.0], [float("nan")], [float("inf")]])
def test_bad_frequency_is_refused(f):
    with pytest.raises(ValueError, match="freq_hz"):
        apparent_mass(MODEL, f)


def test_interpolation_is_exact_for_power_law_and_refuses_extrapolation():
    f = np.geomspace(10, 1000, 30)
    values = 3.0 * f**1.5 * np.exp(1j * 0.002 * np.log(f))
    s = Spectrum(f, values, "dynamic_stiffness")
    fq = np.geomspace(11, 900, 77)
    np.testing.assert_allclose(
        interpolate(s, fq).values, 3.0 * fq**1.5 * np.exp(1j * 0.002 * np.log(fq)), rtol=1e-12
    )
    with pytest.raises(ValueError, match="no extrapolation"):
        interpolate(s, [5.0, 20.0])


def test_impedance_model_on_different_grids():
    f1 = np.linspace(5, 400, 300)
    f2 = np.linspace(2, 500, 211)
    m = Spectrum(f1, apparent_mass(MODEL, f1), "apparent_mass")
    k = Spectrum(f2, dynamic_stiffness(MODEL, f2), "dynamic_stiffness")
    tr = impedance_transmissibility(m, k)
    np.testing.assert_allclose(tr.values, transmissibility(MODEL, f1), rtol=1e-2)
    with pytest.raises(ValueError, match="expected an apparent_mass"):
        impedance_transmissibility(k, k)


def test_maxwell_branch_closed_form_and_limits():
    from app.physics.glove import maxwell_branch, standard_linear_solid

    k, f_hz = 1500.0, 40.0
    # at its relaxation frequency, k i / (1 + i) = k (1 + i) / 2: storage and loss both k / 2
    at = maxwell_branch(2 * np.pi * f_hz, k, f_hz)
    assert at.real == pytest.approx(k / 2) and at.imag == pytest.approx(k / 2)
    # omega -> 0: storage k (omega tau)^2, loss k omega tau; omega -> infinity: the spring k
    omega_tau = 1e-4
    low = maxwell_branch(2 * np.pi * f_hz * omega_tau, k, f_hz)
    assert low.real == pytest.approx(k * omega_tau**2, rel=1e-6)
    assert low.imag == pytest.approx(k * omega_tau, rel=1e-6)
    assert maxwell_branch(2 * np.pi * f_hz * 1e6, k, f_hz) == pytest.approx(k, rel=1e-5)
    # the standard linear solid is the Kelvin-Voigt glove with that branch in parallel
    omega = np.geomspace(1.0, 1e4, 7)
    p = {"k4": 1379.0, "c4": 4.12, "kz": k, "fz_hz": f_hz}
    tau = 1 / (2 * np.pi * f_hz)
    expected = 1379.0 + 1j * omega * 4.12 + k * 1j * omega * tau / (1 + 1j * omega * tau)
    assert np.allclose(standard_linear_solid(omega, p), expected, rtol=1e-12)

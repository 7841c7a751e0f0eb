"""The diagnosis's honesty rules: a delay must be a delay, probabilities under misspecification."""

import dataclasses
import re
import types

import numpy as np
import pytest

from app.bench.diagnose import build_case
from app.diagnose import diagnose, extensions
from app.diagnose.diagnosis import EXPLAINED_PROBABILITY, _calibrate_base
from app.diagnose.evidence import evaluate, gather, normalised_residuals
from app.diagnose.locate import Mismatch, bands, locate
from app.diagnose.search import (
    BIC_MARGIN,
    NAMED_INCLUSION,
    RHO_MAX,
    START_STEPS,
    SetFit,
    _folds,
    _moved,
    _outside_plausible,
    _rival,
    _Searcher,
    _slopes_agree,
    _unknown_chi2,
    _weights,
    bic_difference,
    correlation_inflation,
)
from app.physics import (
    ParameterTable,
    apparent_mass,
    dynamic_stiffness,
    paper_model,
    transmissibility,
)
from app.synthetic import make_dataset
from tests.diagnose.test_diagnosis import F_TR, noisy, spectra


def _searcher(data):
    model, evidence = paper_model(), gather(data)
    base = _calibrate_base(model, evidence, (20.0, 200.0), {})
    mismatches = locate(evidence, normalised_residuals(evidence, evaluate(model, evidence, base)))
    modules = extensions.discover()
    sr = _Searcher(model, evidence, modules, base, mismatches)
    for m in modules:
        sr.identifiable[m.name] = extensions.identifiable(m, evidence.spectra)
    return sr, sr.fit_null()


def _delay_fit(data):
    sr, null = _searcher(data)
    return sr, sr.polish(sr.fit_set(("sensor_delay",), null, START_STEPS))


def test_slopes_agree_within_noise_or_a_factor_two_of_one_sign():
    assert _slopes_agree((100e-6, 1e-6), (150e-6, 1e-6))  # factor 1.5, one sign
    assert not _slopes_agree((100e-6, 1e-6), (250e-6, 1e-6))  # factor 2.5, beyond noise
    assert not _slopes_agree((-20e-6, 1e-6), (150e-6, 1e-6))  # opposite signs
    assert _slopes_agree((-20e-6, 60e-6), (150e-6, 30e-6))  # within 3 sd of the difference


def test_a_misfit_the_refit_moves_within_a_measurement_stays_a_feature_of_the_data():
    def band(q, lo, hi, kind="phase"):
        return Mismatch(q, lo, hi, kind, 5.0, 5.0)

    base = (band("apparent_mass", 10, 16), band("transmissibility", 300, 800))
    # the refit removed the apparent mass's band and left two others there: they count
    away = (band("apparent_mass", 228, 252), band("apparent_mass", 286, 400, "magnitude_under"))
    # a band of the stiffness, which the base fits, is the refit's (bent for another quantity)
    bent = (band("dynamic_stiffness", 100, 200),)
    # the transmissibility keeps a band overlapping the base's: nothing there moved
    kept = (band("transmissibility", 500, 600, "magnitude_under"), band("transmissibility", 40, 60))
    assert _moved(base, away + bent + kept) == away
    assert _moved(base, kept) == ()
    assert _moved((), away) == ()  # no base band: nothing to move
    # the refit fits the apparent mass worse than the base: bent there for another quantity
    assert _moved(base, away + kept, bent=("apparent_mass",)) == ()


@pytest.mark.slow
def test_a_small_uncancelled_mass_whose_band_the_refit_moves_is_still_named():
    # 0.4 g not cancelled in the apparent mass (a sweep's 0.15 strength): the base calibrated to
    # the apparent mass alone misses its phase at 10-16 Hz; refitted to all the data it fits
    # there and misses 228-400 Hz instead, where a mass shows. Those bands used to count for
    # nothing (no band of the base overlaps them), no candidate was tested: `no_mismatch`
    record, data = build_case("sweep", 7, 424249)
    assert "0.40 g" in record["description"] and "not cancelled" in record["description"]
    result = diagnose(data)
    assert [e.effect for e in result.left_out] == ["uncancelled_mass"], result.rejected
    assert result.left_out[0].parameters["m_ua"] == pytest.approx(4e-4, rel=0.3)


@pytest.mark.slow
def test_a_rigid_palm_adapter_is_named_and_the_over_cancelled_rig_it_equals_is_left_to_it():
    # 17.5 g on a stiff contact (6e5 N/m) in the transmissibility test is the hand's contact
    # mass + 17.5 g there, which an apparent-mass rig over-cancelled by 17.5 g shows as well
    # (the same data exactly): the fixture-mass candidate leaves that to the palm adapter the
    # test puts there, and says so; the adapter is recovered
    record, data = build_case("noise", 3, 424245)
    assert "palm adapter 17.5 g" in record["description"]
    result = diagnose(data)
    assert result.top == "interface_mass", result.rejected
    assert result.left_out[0].parameters["m_i"] == pytest.approx(0.0175, rel=0.1)
    assert "interface_mass" in result.rejected["uncancelled_mass"]
    assert "over-cancelled" in result.rejected["uncancelled_mass"]


@pytest.mark.slow
def test_an_adapter_whose_contact_the_data_leave_open_is_named_without_the_glove_test():
    # 14.6 g on a 3e5 N/m contact, apparent mass and transmissibility only: the glove is
    # calibrated to the transmissibility, the contact compliance trades with it (1.2e-5
    # +- 6e-6 m/N, beyond the plausible 1e-5 but within 2 sd of the rigid contact, itself
    # plausible). Refused as bent, the adapter left a glove law named at probability 1
    record, data = build_case("subsets", 11, 16)
    assert "palm adapter 14.6 g" in record["description"]
    assert set(data) == {"apparent_mass", "transmissibility"}
    result = diagnose(data)
    assert [e.effect for e in result.left_out] == ["interface_mass"], result.rejected
    assert result.left_out[0].parameters["m_i"] == pytest.approx(0.0146, rel=0.15)


@pytest.mark.slow
def test_a_fold_refit_that_would_leave_the_basin_does_not_veto_a_true_filter():
    # an order-6 Butterworth filter in the transmissibility's reference channel, 7 % noise on
    # a coarse grid: the delay set fits within the noise, but refitted to half the bands the
    # palm-arm stiffness (at its bound in the full fit) jumped six decades and the held-out
    # chi-square rose by 2600; confined near the full fit, the folds measure prediction
    record, data = build_case("noise", 4, 5)
    assert "Butterworth" in record["description"]
    result = diagnose(data)
    assert result.top == "sensor_delay", (result.verdict, result.rejected)


@pytest.mark.slow
def test_a_resonance_q_driven_to_its_bound_is_fixed_at_its_null_and_not_counted():
    # a nearly undamped mount (Q = 100, the bound) at 1400 Hz in the transmissibility's
    # response channel, measured to 1000 Hz: the data see its flank, not its Q; the Q is
    # fixed at its null and the resonance frequency alone is fitted, to the truth
    truth = extensions.get("sensor_resonance").apply(paper_model())
    data = noisy(spectra(truth, {"t_res_tr": 1 / 1400.0, "q_res_tr": 100.0}), 3)
    sr, null = _searcher(data)
    s = sr.polish(sr.fit_set(("sensor_resonance",), null, START_STEPS))
    assert "q_res_tr" in s.fixed and s.values["q_res_tr"] == 10.0
    assert 1 / s.values["t_res_tr"] == pytest.approx(1400.0, rel=0.03)
    assert not s.reason
    # a Q the data do resolve (1.5 at 700 Hz, inside the band) is fitted, to the truth
    data = noisy(spectra(truth, {"t_res_tr": 1 / 700.0, "q_res_tr": 1.5}), 3)
    sr, null = _searcher(data)
    s = sr.polish(sr.fit_set(("sensor_resonance",), null, START_STEPS))
    assert "q_res_tr" in s.free and s.values["q_res_tr"] == pytest.approx(1.5, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 3, 5])
def test_delay_refused_on_a_tissue_layer_where_opposite_sign_delays_cancel(seed):
    """The known failure: AM and TR of a weak tissue layer fitted by a delay in each, of
    opposite signs, cancelling through the refitted hand."""
    ds = make_dataset("tissue_layer", seed)
    sr, s = _delay_fit({q: ds.data[q] for q in ("apparent_mass", "transmissibility")})
    assert s.chi2 < sr.fits[()].chi2 - 100  # the delays do fit (the failure's premise)
    assert s.values["tau_am"] * s.values["tau_tr"] < 0  # of opposite signs
    reason = sr.slope_reason("sensor_delay", s)
    assert "not linear in frequency" in reason, reason


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2, 4, 6])
def test_a_true_delay_passes_the_slope_rule(seed):
    ds = make_dataset("sensor_delay", seed)
    sr, s = _delay_fit(ds.data)
    assert sr.slope_reason("sensor_delay", s) == ""


@pytest.mark.slow
def test_probabilities_are_tempered_when_the_truth_is_no_candidate():
    """A rocking transmissibility mount: an anti-resonance at 600 Hz below a resonance at
    900 Hz in the response channel (a pole-zero pair; the candidates' mounting resonance has a
    pole only): nothing may be named with confidence, and the weight of physics outside the
    candidates must be what is left."""

    def observe(quantity, omega, values, p):
        if quantity != "transmissibility":
            return values
        f = omega / (2 * np.pi)
        return (
            values
            * (1 - (f / 600.0) ** 2 + 1j * f / 3000.0)
            / (1 - (f / 900.0) ** 2 + 1j * f / 4500.0)
        )

    truth = paper_model().extend("rocking_mount", ParameterTable([]), observe=observe)
    result = diagnose(noisy(spectra(truth), 8))
    assert result.verdict != "explained"
    for e in result.left_out:
        assert e.probability < EXPLAINED_PROBABILITY or result.unexplained


def test_unknown_hypothesis_takes_the_weight_of_a_set_that_leaves_mismatches():
    """The weights, against a hand calculation: the description of the null's mismatches
    removes no more chi-square than the null has, and the null-plus-unknown hypothesis is
    weighted by exp(-(penalty - described / c) / 2) against the null."""
    ds = make_dataset("arm_inertia", 0, transmissibility_data=False)
    sr, null = _searcher(ds.data)
    complete, unknown, implausible, c = _weights(sr, set(), set())
    described, penalty = _unknown_chi2(sr, null)
    assert null.remaining and set(complete) == {()} and set(unknown) == {()}
    assert c == null.dispersion  # one admissible set: its own dispersions
    for q, chi2 in described.items():
        assert 0 < chi2 <= null.chi2_by_quantity[q]
    assert penalty > np.log(null.n)
    removed = sum(chi2 / c[q] for q, chi2 in described.items())
    expected = 1 / (1 + np.exp((penalty - removed) / 2))
    assert unknown[()] == pytest.approx(expected, rel=1e-9, abs=1e-300)
    assert complete[()] + unknown[()] == pytest.approx(1.0)
    assert implausible == {}


@pytest.mark.slow
def test_a_fit_refused_as_implausible_weighs_as_physics_outside_the_candidates():
    """A weak, stiff tissue layer (0.3 g and 0.4 g layers, modes near 7 kHz): a tissue layer
    fits it best, at 1 g, below its plausible mass, and a delay in the apparent mass and the
    transmissibility fits it nearly as well (phase only, tens of microseconds). The delay was
    named with probability 1 and verdict explained; the implausible fit now weighs as physics
    outside the candidates (by hand: exp(-score / 2) against the delay's), and nothing is
    named."""
    record, data = build_case("sweep", 1, 4)
    assert "skin 0.3 g" in record["description"]
    result = diagnose(data)
    assert result.verdict != "explained" and not result.left_out
    assert any("weaker than plausible" in n and "tissue_layer" in n for n in result.limitations)
    sr, null = _searcher(data)
    tissue = sr.polish(sr.fit_set(("tissue_layer",), null, START_STEPS))
    delay = sr.polish(sr.fit_set(("sensor_delay",), null, START_STEPS))
    assert "outside the plausible" in tissue.reason and not delay.reason
    complete, unknown, implausible, c = _weights(sr, set(), set())
    assert ("tissue_layer",) in implausible and ("tissue_layer",) not in complete
    assert implausible[("tissue_layer",)] <= unknown[("tissue_layer",)]

    def score(s):
        return s.scaled_chi2(c) + s.k * np.log(s.n)

    ratio = implausible[("tissue_layer",)] / complete[("sensor_delay",)]
    assert ratio == pytest.approx(np.exp(-(score(tissue) - score(delay)) / 2), rel=1e-9)
    assert ratio > 1  # the implausible fit is the better description


@pytest.mark.slow
def test_arm_told_from_tissue_with_the_low_frequency_plateau():
    """The apparent mass from 10 Hz shows the plateau an arm raises: the arm is named and the
    tissue layer, fitted too, is not; no limitation about telling them apart."""
    result = diagnose(make_dataset("arm_inertia", 0, transmissibility_data=False).data)
    assert result.top == "arm_inertia" and "tissue_layer" not in result.improved_extensions
    assert not any("wrist resonance" in n for n in result.limitations)


@pytest.mark.slow
def test_arm_and_tissue_reported_as_alternatives_without_the_plateau():
    """Without an apparent mass the arm is seen through the transmissibility only: whichever
    is named, the other is an alternative, the limitation says so and the verdict is not
    explained."""
    ds = make_dataset("arm_inertia", 1)
    result = diagnose({q: ds.data[q] for q in ("dynamic_stiffness", "transmissibility")})
    named = {e.effect for e in result.left_out}
    rivals = {e for a in result.alternatives for e in a["effects"]}
    assert named & {"arm_inertia", "tissue_layer"} and rivals & {"arm_inertia", "tissue_layer"}
    assert any("wrist resonance" in n for n in result.limitations), result.limitations
    assert result.verdict != "explained"


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.8])
def test_correlation_inflation_is_the_ar1_long_run_variance_factor(rho):
    # residuals of an AR(1) sequence in frequency: the inflation estimates (1 + rho) / (1 - rho)
    rng = np.random.default_rng(3)
    n = 20000
    parts = []
    for _ in range(2):
        e = rng.standard_normal(n)
        x = np.empty(n)
        x[0] = e[0]
        for i in range(1, n):
            x[i] = rho * x[i - 1] + np.sqrt(1 - rho**2) * e[i]
        parts.append(x)
    r = {"apparent_mass": parts[0] + 1j * parts[1]}
    got = correlation_inflation(r, {"apparent_mass": np.ones(n, bool)})["apparent_mass"]
    assert got == pytest.approx((1 + rho) / (1 - rho), rel=0.05, abs=0.05)


def test_correlation_inflation_ignores_left_out_points_and_clips():
    smooth = np.sin(np.linspace(0.0, np.pi, 200)) * (1 + 1j)  # a smooth leftover: rho near 1
    keep = np.ones(200, bool)
    assert correlation_inflation({"q": smooth}, {"q": keep})["q"] == pytest.approx(
        (1 + RHO_MAX) / (1 - RHO_MAX)
    )
    # an outlier left out of the fits does not count: white noise with a spike, masked
    noise = np.random.default_rng(1).standard_normal(400).view(complex)
    spiked = noise.copy()
    spiked[100] = 1e3 * (1 + 1j)
    masked = keep.copy()
    masked[100] = False
    assert correlation_inflation({"q": spiked}, {"q": masked})["q"] < 1.3
    alternating = np.array([1.0, -1.0] * 100) * (1 + 1j)  # anti-correlated: clipped to 1
    assert correlation_inflation({"q": alternating}, {"q": keep})["q"] == 1.0


@pytest.mark.slow
def test_a_resonance_in_one_channel_costs_and_reports_that_channel_only():
    # an accelerometer on a compliant mount in the motion channel of the dynamic stiffness
    # (a two-mass mount, divided into F / x): the other channels show nothing and are fixed
    record, data = build_case("single", 6, 7)
    assert "motion channel of the dynamic stiffness" in record["description"]
    result = diagnose(data)
    assert result.top == "sensor_resonance", (result.verdict, result.rejected)
    top = result.left_out[0]
    assert set(top.parameters) == {"t_res_ks", "q_res_ks"}
    assert top.parameters["t_res_ks"] < 0  # in the denominator
    f_r = 1 / abs(top.parameters["t_res_ks"])
    assert f_r == pytest.approx(1016.0, rel=0.05)  # the truth's mount resonance
    assert {"t_res_am", "q_res_am", "t_res_tr", "q_res_tr"} <= set(top.fixed)


def test_a_channel_bent_to_something_else_does_not_veto_the_one_that_resonates():
    # a mount resonance at 827 Hz in the motion channel of the dynamic stiffness; fitted with
    # it, the transmissibility channel runs to a 5.5 kHz resonance with its Q at the bound (a
    # quadratic gain standing in for a small misfit): that channel is fixed at its null, and
    # the stiffness channel's resonance is named, not the whole effect refused
    record, data = build_case("single", 6, 8)
    assert "motion channel of the dynamic stiffness" in record["description"]
    sr, null = _searcher(data)
    s = sr.fit_set(("sensor_resonance",), null, 60)
    assert not s.reason, s.reason
    assert {"t_res_tr", "q_res_tr"} <= set(s.fixed) and s.values["t_res_tr"] == 0.0
    assert 1 / abs(s.values["t_res_ks"]) == pytest.approx(827.0, rel=0.05)
    result = diagnose(data)
    assert result.top == "sensor_resonance" and result.verdict == "explained"


@pytest.mark.slow
def test_a_fixture_mass_in_the_apparent_mass_is_told_by_the_transmissibility():
    # 10.74 g of handle left uncancelled: the hand calibrated to the apparent mass absorbs it,
    # and only the transmissibility's mismatch with that hand shows it
    record, data = build_case("single", 7, 8)
    assert "not cancelled in the apparent mass" in record["description"]
    result = diagnose(data)
    assert result.top == "uncancelled_mass", (result.verdict, result.rejected)
    assert result.left_out[0].parameters["m_ua"] == pytest.approx(0.01074, rel=0.05)


@pytest.mark.slow
def test_a_glove_scaled_alike_is_not_told_from_a_hand_that_differs_between_tests():
    # TR = K_g / (K_g + S): the glove x1.6 in the transmissibility test (storage and loss
    # alike) is exactly a hand whose driving-point stiffness there is S / 1.6
    truth = extensions.get("glove_preload").apply(paper_model())
    data = noisy(spectra(truth, {"preload_k": 1.6, "preload_c": 1.6}), 5)
    result = diagnose(data)
    assert result.top == "glove_preload", (result.verdict, result.rejected)
    assert result.left_out[0].probability == pytest.approx(0.5, abs=0.01)  # even odds
    assert result.verdict == "partly_explained"
    assert any(
        "cannot tell glove_preload from the hand differing between the tests" in n
        for n in result.limitations
    )
    # and exactly a dynamic stiffness measured 1 / 1.6 of the glove's
    assert _gain_note(result) == pytest.approx(1 / 1.6, rel=0.03)


#: The two readings of the equal-factor preload note (`_preload_or_stiffness_gain`).
STIFFNESS_READ, TR_READ = "dynamic stiffness measured ", "nearly a transmissibility read "


def _gain_note(result, reading: str = STIFFNESS_READ) -> float | None:
    """The factor `reading` of the equal-factor note of a named glove preload, None without."""
    notes = [n for n in result.limitations if n.startswith("glove_preload scales the glove's")]
    return float(re.search(reading + r"x([0-9.]+)", notes[0])[1]) if notes else None


@pytest.mark.parametrize(
    ("quantity", "gain", "reading", "rel"),
    [
        # exactly: the transmissibility test sees the glove 1 / 0.9 as stiff, storage and loss
        ("dynamic_stiffness", 0.9, STIFFNESS_READ, 0.03),
        # nearly: above the glove-on-hand resonance TR ~ s K / S, a glove softened alike
        ("transmissibility", 0.93, TR_READ, 0.05),
    ],
)
def test_a_measurement_read_with_a_gain_error_is_said_to_be_one(quantity, gain, reading, rel):
    # a transducer's sensitivity (or the specimen's contact area) off by `gain`: no candidate
    # is a gain error; a glove preload scaled alike stands in and must say what else it is
    def observe(q, omega, values, p):
        return gain * values if q == quantity else values

    truth = paper_model().extend("gain", ParameterTable([]), observe=observe)
    result = diagnose(noisy(spectra(truth), 1, sigma=0.03, sigma_deg=1.5, with_std=False))
    assert result.verdict != "explained"
    assert [e.effect for e in result.left_out] == ["glove_preload"]
    assert _gain_note(result, reading) == pytest.approx(gain, rel=rel)


def test_a_preload_of_unequal_factors_is_not_said_to_be_a_gain_error():
    truth = extensions.get("glove_preload").apply(paper_model())
    result = diagnose(noisy(spectra(truth, {"preload_k": 1.8, "preload_c": 1.0}), 5))
    assert result.top == "glove_preload", (result.verdict, result.rejected)
    assert _gain_note(result) is None


STAND_INS = [
    # the palm tissue x1.67 stiffer and x1.45 more damped in the transmissibility test only:
    # no candidate describes it; a glove preload stands in, but the palm tissue differing
    # between the tests (the preload's rival) fits the transmissibility better, at the truth's
    # factors (x1.65 and x1.45 fitted)
    (("oov", 4, 6), "hand gripping harder", "glove_preload",
     ["contact tissue in the transmissibility test is x1.65 as stiff and x1.45 as damped",
      "the palm tissue differing between the tests"]),
    # a 0.6 g palm adapter in the transmissibility test: the delay fitted in the apparent mass
    # alone removed a transmissibility phase band, carried there by the refitted hand; its
    # signature is the apparent mass's phase
    (("sweep", 3, 424245), "palm adapter 0.6 g", "sensor_delay",
     ["not the kind it can cause", "apparent_mass phase)"]),
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(("case", "truth", "effect", "reasons"), STAND_INS)
def test_a_candidate_that_stands_in_for_other_physics_is_refused_and_says_why(
    case, truth, effect, reasons
):
    record, data = build_case(*case)
    assert truth in record["description"]
    result = diagnose(data)
    assert effect not in {e.effect for e in result.left_out}
    for reason in reasons:
        assert reason in result.rejected[effect]
    assert result.verdict != "explained" and result.unexplained


@pytest.mark.slow
def test_an_effect_that_bends_its_part_away_from_its_measurement_is_refused(monkeypatch):
    # a three-branch Prony foam (40-275 Hz) with the glove candidate's relaxation held at its
    # null, as the search holds what the data cannot identify: the power law fits the foam only
    # in part, and a tissue layer took up the rest of the transmissibility by bending the hand
    # away from the measured apparent mass (chi-square up by 22 for 3 parameters), which a
    # truer hand would not do
    identifiable = extensions.identifiable

    def power_law_only(module, spectra):
        names = identifiable(module, spectra)
        if module.name != "glove_viscoelasticity":
            return names
        return tuple(n for n in names if n not in module.terms["relaxation"])

    monkeypatch.setattr(extensions, "identifiable", power_law_only)
    record, data = build_case("single", 10, 11)
    assert "Prony-series foam" in record["description"]
    result = diagnose(data)
    assert "tissue_layer" not in {e.effect for e in result.left_out}
    reason = result.rejected["tissue_layer"]
    assert "apparent mass, the measurement of the part it changes, is fitted worse" in reason
    assert result.verdict != "explained"
    # with its relaxation the candidate is the foam: one branch of 1-3 kN/m within the band
    monkeypatch.setattr(extensions, "identifiable", identifiable)
    result = diagnose(data)
    assert [e.effect for e in result.left_out] == ["glove_viscoelasticity"]
    fitted = result.left_out[0].parameters
    assert set(fitted) == {"k_mx", "f_mx"} and 40.0 <= fitted["f_mx"] <= 275.0, fitted


@pytest.mark.slow
def test_an_effect_whose_evidence_lies_within_the_unexplained_features_gets_even_odds():
    # a thumb (24 g on its own spring, 256 Hz) gripping the handle: no candidate holds it; a
    # tissue layer reshapes the thumb's feature and wins the weights, but away from the
    # features that stay unexplained the data do not speak for it
    record, data = build_case("oov", 1, 2)
    assert "thumb" in record["description"]
    result = diagnose(data)
    assert result.verdict != "explained" and result.unexplained
    for e in result.left_out:
        assert e.probability <= 0.5, (e.effect, e.probability)
    assert any("lies within the features that stay unexplained" in n for n in result.limitations)


@pytest.mark.slow
def test_effects_supported_away_from_what_stays_unexplained_keep_their_weight():
    # two tissue layers in series and a glove compressed harder in the transmissibility test:
    # the one-layer candidate and the preload hold their bands; what a second layer has and
    # one layer has not stays unexplained, and both effects keep their confidence
    record, data = build_case("compound", 6, 8)
    text = record["description"]
    assert "two tissue layers" in text and "glove compressed" in text
    result = diagnose(data)
    assert {e.effect for e in result.left_out} == {"tissue_layer", "glove_preload"}
    assert result.unexplained
    assert min(e.probability for e in result.left_out) > 0.95


def _tr_bands(sr, s, inside=True):
    """Return the significant transmissibility bands of `s` that start inside (or beyond) the
    band the apparent mass and the stiffness were measured in."""
    top = min(sr.evidence.spectra[q].freq_hz[-1] for q in ("apparent_mass", "dynamic_stiffness"))
    return [
        m
        for m in s.remaining
        if m.quantity == "transmissibility" and m.significance > 8 and (m.f_low_hz < top) == inside
    ]


@pytest.mark.slow
def test_a_transmissibility_band_counts_for_the_part_whose_measurement_removes_it():
    # a viscoelastic glove (fractional term of 3 kN/m, order 0.3) seen in all three tests:
    # the base's transmissibility bands are the glove's. With the measured stiffness in place
    # of the modelled glove they go; with the measured apparent mass in place of the modelled
    # hand they stay; with both measured (the impedance model) nothing is left for the coupling
    truth = extensions.get("glove_viscoelasticity").apply(paper_model())
    data = noisy(spectra(truth, {"k_frac": 3000.0, "beta_frac": 0.3}), 3)
    sr, null = _searcher(data)
    tr = _tr_bands(sr, null)
    assert tr, null.remaining
    for m in tr:
        assert sr.through_share("glove_viscoelasticity", null, m) > 0.8, m
        assert sr.through_share("tissue_layer", null, m) < 0.2, m
        assert sr.through_share("interface_mass", null, m) < 0.2, m
    # a band above the apparent mass's and the stiffness's range cannot be judged
    beyond = _tr_bands(sr, null, inside=False)
    assert beyond and all(sr.through_share("tissue_layer", null, m) == 1.0 for m in beyond)
    # bands of the directly measured quantities are not judged
    ks = next(m for m in null.remaining if m.quantity == "dynamic_stiffness")
    assert sr.through_share("tissue_layer", null, ks) == 1.0


@pytest.mark.slow
def test_a_coupling_mass_keeps_the_transmissibility_bands_no_measured_part_removes():
    # a 10 g mass between glove and palm: the impedance model (both parts measured) misses the
    # transmissibility as the base does, so its bands are the coupling's and no part's
    truth = extensions.get("interface_mass").apply(paper_model())
    data = noisy(spectra(truth, {"m_i": 0.010}), 4)
    sr, null = _searcher(data)
    tr = _tr_bands(sr, null)
    assert tr, null.remaining
    for m in tr:
        assert sr.through_share("interface_mass", null, m) > 0.8, m
        assert sr.through_share("tissue_layer", null, m) < 0.2, m


def test_a_glove_law_rival_must_be_passive():
    # the rival of an uncancelled stiffness-rig mass: K_g + mu omega^2 in the glove law; a
    # storage stiffness falling with frequency is inertia, not a material (each relaxation of a
    # passive material raises it)
    module = extensions.get("uncancelled_mass")
    (rival,) = [r for r in module.rivals if r.name == "glove_omega2"]
    model = rival.apply(paper_model())
    f = np.linspace(10.0, 400.0, 60)
    assert rival.admissible(model, f, {"mu_glove": 0.002}) == ""
    assert "falls" in rival.admissible(model, f, {"mu_glove": -0.002})


@pytest.mark.slow
def test_a_glove_relaxing_at_the_top_of_its_stiffness_test_is_its_relaxation_not_a_rig_mass():
    # a Prony foam with branches relaxing at 355-512 Hz, no transmissibility: below them its
    # stiffness rises as omega^2, as a stiffness rig over-cancelled by 0.2 g would, but through
    # them it bends over, which a mass does not: the glove's relaxation is named (BIC lower by
    # 16 than the fixture mass), relaxing among the truth's branches
    record, data = build_case("subsets", 10, 424252)
    assert "Prony-series foam" in record["description"] and "transmissibility" not in data
    result = diagnose(data)
    assert [e.effect for e in result.left_out] == ["glove_viscoelasticity"]
    assert 355.0 <= result.left_out[0].parameters["f_mx"] <= 512.0
    assert "glove_viscoelasticity explains the data better" in result.rejected["uncancelled_mass"]


def _maxwell_glove(model, k_mx: float, f_mx_hz: float):
    """`model` whose glove law has a Maxwell branch ``k i w tau / (1 + i w tau)`` (a relaxation
    at `f_mx_hz`): the form of the glove candidate's relaxation term, written out here."""
    table = ParameterTable([])

    def transform(omega, k_g, p):
        wt = 1j * omega / (2 * np.pi * f_mx_hz)
        return k_g + k_mx * wt / (1 + wt)

    return model.vary("maxwell_test", table, "glove", transform)


@pytest.mark.slow
def test_a_rival_of_one_channel_takes_that_channel_only():
    # 8 g left in the apparent-mass rig and a glove relaxing at 1.5 kHz, above the stiffness
    # test's band: the fixture-mass set fits the relaxation's flank with an over-cancelled
    # stiffness rig (m_uk < 0). Its rival, a glove law with an omega^2 term, stands in for
    # m_uk alone: fitted in its place with m_ua kept it fits better (the transmissibility sees
    # the glove's stiffening, and a fixture mass of the stiffness rig is not there)
    truth = _maxwell_glove(extensions.get("uncancelled_mass").apply(paper_model()), 6000, 1500)
    sr, null = _searcher(noisy(spectra(truth, {"m_ua": 0.008}), 5))
    s = sr.polish(sr.fit_set(("uncancelled_mass",), null, START_STEPS))
    assert {"m_ua", "m_uk"} <= set(s.free) and s.values["m_uk"] < 0, s.values
    module = extensions.get("uncancelled_mass")
    partial = _rival(sr, s, "uncancelled_mass")
    assert partial.replaced == ("m_uk",)
    assert partial.delta_bic > BIC_MARGIN, partial
    whole = dataclasses.replace(module.rivals[0], replaces=())
    module.rivals, kept = (whole,), module.rivals
    try:
        entire = _rival(sr, s, "uncancelled_mass")
    finally:
        module.rivals = kept
    # fitted in place of the whole effect, it must take the 8 g too: it runs outside its
    # plausible range (or falls with frequency), and does not count
    assert entire is None, entire


def test_the_folds_hold_out_inner_bands_only_each_framed_by_fitted_ones():
    # every inner band held out once, edges never; a fold trains on all it does not test
    _, data = build_case("null", 0, 3)
    evidence = gather(data)
    masks = {q: np.ones(s.freq_hz.size, bool) for q, s in evidence.spectra.items()}
    masks["apparent_mass"][5] = False  # a point left out of the fits is in no fold
    folds = _folds(evidence, masks)
    assert len(folds) == 2
    for q, s in evidence.spectra.items():
        groups = bands(s.freq_hz)
        tested = [np.flatnonzero(test[q]) for _, test in folds]
        assert not set(tested[0]) & set(tested[1])
        inner = np.concatenate(groups[1:-1])
        assert sorted(np.concatenate(tested)) == sorted(i for i in inner if masks[q][i])
        for train, test in folds:
            np.testing.assert_array_equal(train[q], masks[q] & ~test[q])
            assert train[q][groups[0]].any() and train[q][groups[-1]].any()
        for k, g in enumerate(groups[1:-1]):  # interleaved: neighbours in different folds
            assert folds[k % 2][1][q][g[masks[q][g]]].all()


@pytest.mark.slow
def test_a_fit_is_not_refused_for_what_its_folds_extrapolate_below_the_data():
    # a distributed forearm (4 segments, first mode 87 Hz) behind a wrist of 9.9 kN/m: the
    # one-mass arm fits best (chi-square 432, the tissue layer's 480). Held out, the lowest
    # apparent-mass band (10 Hz) was predicted from the bands above it alone: the fold's
    # palm-arm stiffness, pinned by that band only, moved, and the held-out chi-square rose
    # by 734 there (1333 against the null's 846); the arm was refused and a tissue layer named
    record, data = build_case("single", 8, 11)
    assert "distributed arm" in record["description"]
    result = diagnose(data)
    assert [e.effect for e in result.left_out] == ["arm_inertia"], result.rejected
    assert result.left_out[0].scores["held_out_chi2_reduction"] > 0


@pytest.mark.slow
def test_a_fixture_mass_is_named_with_a_mount_resonance_whose_idle_channels_it_frees():
    # a mount resonance in the transmissibility's reference channel and a 4 g handle not
    # cancelled in the apparent mass (compound #5 seed 11): with the mass, two of the
    # resonance's channels are idle and the set has fewer free parameters than the resonance
    # alone; scored with the resonance's dispersions (the apparent mass missed by 100x its
    # noise) the mass was left out and the resonance named at 1/2
    record, data = build_case("compound", 5, 11)
    assert "compliant mount" in record["description"] and "not cancelled" in record["description"]
    result = diagnose(data)
    assert result.verdict == "explained"
    assert {e.effect for e in result.left_out} == {"sensor_resonance", "uncancelled_mass"}


@pytest.mark.slow
def test_an_effect_refused_from_one_set_is_tried_again_in_the_next():
    # two tissue layers and a glove compressed harder in the transmissibility test (compound
    # #6 seed 11): the preload, refused from the empty set (what it removed there the
    # refitted hand carried), was never tried again once the tissue layer was accepted
    record, data = build_case("compound", 6, 11)
    assert "two tissue layers" in record["description"]
    assert "glove compressed" in record["description"]
    named = {e.effect for e in diagnose(data).left_out}
    assert named == {"tissue_layer", "glove_preload"}


@pytest.mark.slow
def test_a_step_that_refuses_what_it_added_does_not_use_up_an_effect():
    # a fractional Zener foam and a 550 Hz mount resonance in the stiffness test's motion
    # channel (compound #4 seed 6): a delay and a preload, each added and then refused, used
    # two of the three forward steps, the resonance's last try fell short of the margin, and
    # the glove law was named alone at 1/2
    record, data = build_case("compound", 4, 6)
    assert "fractional Zener" in record["description"]
    assert "compliant mount" in record["description"]
    result = diagnose(data)
    assert result.verdict == "explained"
    assert {e.effect for e in result.left_out} == {"glove_viscoelasticity", "sensor_resonance"}


def _scored(effects, k: int, chi2: float, n: int = 600) -> SetFit:
    """A set fit scored on one quantity: `k` free parameters, chi-square `chi2` of `n`."""
    return SetFit(
        effects=effects, model=None, values={}, free=tuple(f"p{i}" for i in range(k)),
        fixed=(), chi2=chi2, n=n, chi2_by_quantity={"apparent_mass": chi2}, remaining=(),
        n_by_quantity={"apparent_mass": n},
    )  # fmt: skip


def test_a_set_holding_more_effects_is_the_larger_model_whatever_channels_it_left_idle():
    # a mount resonance in three channels (13 parameters) misfits by 5x its noise; with a
    # fixture mass added, two of its channels are idle (12 parameters) and the fit is within
    # noise: the set with both is the larger model, and its dispersion scores the comparison
    small = _scored(("sensor_resonance",), 13, 3000.0)
    both = _scored(("sensor_resonance", "uncancelled_mass"), 12, 620.0)
    c_both, c_small = 620.0 / (600 - 12), 3000.0 / (600 - 13)
    assert bic_difference(small, both) == pytest.approx((620 - 3000) / c_both - np.log(600))
    # a set that does not hold the other's effects: neither is nested, the larger dispersion
    other = _scored(("sensor_delay",), 12, 620.0)
    expected = (620 - 3000) / max(c_both, c_small) - np.log(600)
    assert bic_difference(small, other) == pytest.approx(expected)


def test_the_held_out_score_is_of_the_fit_given_not_of_an_earlier_fit_of_its_effects():
    # a rival fixes m_uk at its null and the set is refitted (`at_null`): the same effects,
    # another fit, and the acceptance rules judge that fit's held-out chi-square
    truth = _maxwell_glove(extensions.get("uncancelled_mass").apply(paper_model()), 6000, 1500)
    sr, null = _searcher(noisy(spectra(truth, {"m_ua": 0.008}), 5))
    s = sr.polish(sr.fit_set(("uncancelled_mass",), null, START_STEPS))
    before = sr.held_out(s)
    fixed = sr.at_null(s, "uncancelled_mass", ("m_uk",))
    after = sr.held_out(fixed)
    sr._cv.clear()
    assert after == sr.held_out(fixed)  # what a fresh search computes for that fit
    assert before == sr.held_out(s)
    assert after != pytest.approx(before, rel=1e-6)


def test_a_tissue_layer_mode_must_be_damped_as_tissue_is():
    # the layer mass between its two layers, the palm side held: damping ratio
    # (eta c1 / q + c1 / (1 - q)) / (2 sqrt((k1 / q + k1 / (1 - q)) m)); an undamped outer layer
    # is tissue while the inner one damps the mode, a mode damped by neither is not
    module = extensions.get("tissue_layer")
    model = module.apply(paper_model())
    layer = {"m_layer": 0.007, "q_layer": 0.1, "eta_layer": 0.001, "k1": 1700.0}
    zeta = (0.001 * 8.0 / 0.1 + 8.0 / 0.9) / (2 * np.sqrt((1700 / 0.1 + 1700 / 0.9) * 0.007))
    assert zeta == pytest.approx(0.39, abs=0.01)
    assert module.admissible(model, F_TR, {**layer, "c1": 8.0}) == ""
    assert "damping ratio" in module.admissible(model, F_TR, {**layer, "c1": 0.5})  # 0.024
    # damped far beyond critical, the layer's mass moves with the tissue on one side: no
    # second resonance (an arm's mass fitted as a rigid outer layer and a dashpot, 7x critical)
    assert "damping ratio" in module.admissible(model, F_TR, {**layer, "c1": 45.0})  # 2.2


@pytest.mark.slow
@pytest.mark.parametrize("case", [("single", 9, 10), ("single", 9, 12)])
def test_hysteretic_tissue_layers_are_named_with_an_undamped_outer_layer(case):
    # two hysteretic layers (loss factors 0.16-0.55): at a few hundred Hz their damping is far
    # below a viscous layer's, and the candidate's outer layer runs to its undamped bound while
    # the inner one damps the layer's mode (damping ratio 0.2-0.4); that is tissue
    record, data = build_case(*case)
    assert "hysteretic layers" in record["description"]
    result = diagnose(data)
    assert "tissue_layer" in {e.effect for e in result.left_out}, result.rejected
    assert set(e.effect for e in result.left_out) <= {"tissue_layer"}


@pytest.mark.slow
def test_a_fixture_mass_the_calibrated_hand_absorbs_is_found_through_the_transmissibility():
    # 8 g left in the apparent-mass rig: the calibrated hand takes it as tissue mass, so that
    # only the transmissibility (where the true tissue mass acts and the rig's does not) is
    # mismatched; the fixture mass is tried for it (its `requires`) and recovered
    truth = extensions.get("uncancelled_mass").apply(paper_model())
    result = diagnose(noisy(spectra(truth, {"m_ua": 0.008}), 5))
    assert result.verdict == "explained" and result.top == "uncancelled_mass", result.rejected
    (effect,) = result.left_out
    assert effect.parameters["m_ua"] == pytest.approx(0.008, rel=0.1)


def test_an_over_cancelled_apparent_mass_rig_is_a_mass_at_the_palm_exactly():
    # M_meas = M(m_ts + m) - m = M(m_ts), and the transmissibility sees m_ts + m: the rig
    # over-cancelled by m is the hand with a rigid interface mass m riding on the palm, so the
    # fixture-mass candidate leaves m_ua < 0 to the palm adapter (its admissible)
    module, adapter = extensions.get("uncancelled_mass"), extensions.get("interface_mass")
    m, m_ts = 0.004, paper_model().params["m_ts"].default
    over, palm = module.apply(paper_model()), adapter.apply(paper_model())
    f = np.geomspace(10.0, 1250.0, 80)
    for func in (apparent_mass, dynamic_stiffness, transmissibility):
        np.testing.assert_allclose(
            func(over, f, {"m_ua": -m, "m_ts": m_ts + m}), func(palm, f, {"m_i": m}), rtol=1e-9
        )
    assert "interface_mass" in module.admissible(over, f, {"m_ua": -m})
    assert module.admissible(over, f, {"m_ua": m}) == ""


@pytest.mark.slow
def test_a_glove_relaxing_above_its_stiffness_test_is_named_its_relaxation_not_a_mass():
    # a Maxwell branch of 3 kN/m relaxing at 800 Hz, above the stiffness test's 400 Hz: the
    # transmissibility's top rises; an interface mass on a contact resonance near 900 Hz and a
    # fixture mass bending the calibrated hand fitted it (named at 1.0 and 0.83 before the
    # glove candidate had a relaxation); now the glove's relaxation is named, with its values
    result = diagnose(noisy(spectra(_maxwell_glove(paper_model(), 3000.0, 800.0)), 5))
    assert [e.effect for e in result.left_out] == ["glove_viscoelasticity"]
    fitted = result.left_out[0].parameters
    assert fitted["k_mx"] == pytest.approx(3000.0, rel=0.15)
    assert fitted["f_mx"] == pytest.approx(800.0, rel=0.1)
    # with 8 g left in the apparent-mass rig as well, and the branch (6 kN/m) at 1 kHz: both
    # are found, and the interface mass that took the glove's stiffening (a 7 g adapter on a
    # contact resonance near 1.3 kHz, named at 1.0 once) is not named
    truth = _maxwell_glove(extensions.get("uncancelled_mass").apply(paper_model()), 6000, 1000)
    result = diagnose(noisy(spectra(truth, {"m_ua": 0.008}), 5))
    named = {e.effect: e for e in result.left_out}
    assert set(named) == {"glove_viscoelasticity", "uncancelled_mass"}, result.rejected
    assert named["uncancelled_mass"].parameters["m_ua"] == pytest.approx(0.008, rel=0.05)
    assert named["glove_viscoelasticity"].parameters["f_mx"] == pytest.approx(1000.0, rel=0.1)


@pytest.mark.slow
def test_an_effect_weighing_less_than_two_thirds_is_not_named():
    # a 0.07 g platen left in the stiffness rig: a stiffness phase mismatch of 1.8 deg at
    # 254-400 Hz that a delay of 16 us (weight 0.55) and the platen's mass (0.45) fit alike;
    # the delay was named. A name needs NAMED_INCLUSION: neither is, and the delay's reason
    # says why
    record, data = build_case("sweep", 15, 16)
    assert "platen of 0.07 g" in record["description"]
    result = diagnose(data)
    assert not result.left_out and result.verdict != "explained"
    assert f"below the {NAMED_INCLUSION:.2f}" in result.rejected["sensor_delay"]
    weights = {tuple(a["effects"]): a["probability"] for a in result.alternatives}
    assert 0.3 < weights[("sensor_delay",)] < NAMED_INCLUSION


@pytest.mark.slow
def test_candidates_that_share_the_weight_are_listed_when_none_is_named(monkeypatch):
    # an order-4 Butterworth filter at 2.4 kHz in the stiffness test's reference channel, 6-8 %
    # noise: a phase lead exp(i omega tau) on K = k4 + i omega c4 is, to second order in
    # omega tau, K - omega^2 (c4 tau) (with c4 refitted): a fixture mass c4 |tau| left in the
    # stiffness rig. The two fit alike, neither reaches the probability a name needs, and the
    # diagnosis says which candidates share the weight instead of naming none in silence
    import app.diagnose.diagnosis as diagnosis_module

    found = {}

    def spy(*args, **kwargs):
        found["search"] = result = search(*args, **kwargs)
        return result

    search = diagnosis_module.search
    monkeypatch.setattr(diagnosis_module, "search", spy)
    record, data = build_case("noise", 4, 6)
    assert "Butterworth" in record["description"] and "dynamic stiffness" in record["description"]
    result = diagnose(data)
    assert result.verdict == "unexplained" and not result.left_out
    fits = found["search"].fits
    delay, mass = fits[("sensor_delay",)].values, fits[("uncancelled_mass",)].values
    assert mass["m_uk"] == pytest.approx(delay["c4"] * abs(delay["tau_ks"]), rel=0.1)
    split = [text for text in result.limitations if text.startswith("Candidates describe")]
    assert len(split) == 1, result.limitations
    assert "sensor_delay (probability 0.4" in split[0]
    assert "uncancelled_mass (probability 0.5" in split[0]
    assert f"{NAMED_INCLUSION:.2f} a name needs" in split[0]


@pytest.mark.slow
def test_a_stiffness_channel_delay_and_a_rig_mass_are_told_apart_only_at_high_frequency():
    # an order-4 Butterworth filter (group delay 2.61 / omega_c, 171 us) in the reference
    # channel of the dynamic stiffness, 6-8 % noise: to first order in omega tau the delay is a
    # fixture mass -c4 tau on the Kelvin-Voigt glove, so that both fit alike; the diagnosis
    # names neither and says why, with a fixture mass the delay predicts within 10 % of the
    # one fitted
    record, data = build_case("noise", 4, 6)
    assert "Butterworth" in record["description"] and "dynamic stiffness" in record["description"]
    result = diagnose(data)
    assert not result.left_out
    (text,) = [t for t in result.limitations if t.startswith("A delay in the glove dynamic")]
    predicted, fitted = (float(x) for x in re.findall(r"([-\d.]+) g", text))
    assert predicted == pytest.approx(fitted, rel=0.1)
    assert predicted > 0  # a lead in the reference channel reads as a mass, not a lighter rig


def _fitted(name: str, value: float, stderr: float):
    """A fit of one parameter with its standard error, as `_outside_plausible` reads it."""
    return types.SimpleNamespace(
        values={name: value}, summary=types.SimpleNamespace(stderr={name: stderr})
    )


@pytest.mark.parametrize(
    ("h_c", "stderr", "plausible"),
    [
        (1.1e-5, 1e-6, True),  # 1 sd beyond the plausible 1e-5 m/N, 11 sd from the rigid null
        (1.1e-5, 4e-7, False),  # 2.5 sd beyond it: the data put it outside
        # within 2 sd of the range and of the rigid null, itself a plausible contact: the data
        # leave the contact open (an element, not the adapter's size)
        (1.1e-5, 6e-6, True),
        (8e-6, 1e-4, True),  # inside the range, whatever the error
    ],
)
def test_a_value_is_implausible_only_beyond_its_errors(h_c, stderr, plausible):
    module = extensions.get("interface_mass")
    assert module.plausible["h_c"] == (0.0, 1e-5) and extensions.null(module)["h_c"] == 0.0
    reason = _outside_plausible(module, _fitted("h_c", h_c, stderr), "h_c")
    assert (reason == "") == plausible, reason


@pytest.mark.parametrize(
    ("m_i", "stderr", "plausible"),
    [
        (8e-4, 3e-4, True),  # within 2 sd of the plausible 1 g, 2.7 sd from the null
        (8e-4, 5e-4, False),  # within 2 sd of the range, but of the null too: too weak to tell
        (8e-4, 5e-5, False),  # 4 sd below the range: the data put it outside
    ],
)
def test_a_size_consistent_with_its_null_is_too_weak_to_be_plausible(m_i, stderr, plausible):
    # the size's null (no adapter) lies outside its plausible range: a value the data cannot
    # tell from it is no evidence of an adapter of plausible mass
    module = extensions.get("interface_mass")
    assert module.plausible["m_i"] == (0.001, 0.06) and extensions.null(module)["m_i"] == 0.0
    reason = _outside_plausible(module, _fitted("m_i", m_i, stderr), "m_i")
    assert (reason == "") == plausible, reason

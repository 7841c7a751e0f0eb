"""Calibration against synthetic data with a known truth, closed forms and the paper."""

import json

import numpy as np
import pytest
from scipy.signal import find_peaks

from app.calibrate import (
    GLOVE_FREE,
    HAND_FREE,
    PAPER_CAPS,
    Objective,
    calibrate,
    calibrate_glove,
    calibrate_hand,
    local,
    prepare,
    search,
    summarise,
)
from app.physics import Parameter, ParameterTable, Spectrum, apparent_mass, paper_model
from app.synthetic import synthetic_spectrum

F = np.arange(2.0, 300.0 + 1, 2.0)  # the paper's grid
IDENTIFIABLE_HAND = ("k1", "c1", "kr3", "m_ts")


@pytest.fixture(scope="module")
def model():
    return paper_model()


def test_noise_free_hand_recovers_truth_exactly(model):
    truth = {"k1": 3100.0, "c1": 12.0, "kr3": 6.0, "cr3": 0.008, "m_ts": 0.009}
    am = synthetic_spectrum(model, "apparent_mass", F, truth, 0.0, 0.0)
    result = calibrate_hand(model, am, free=tuple(truth), profile="none")
    for name, value in truth.items():
        assert result.values[name] == pytest.approx(value, rel=1e-5), name
    assert result.cost < 1e-12
    assert result.rms_relative_error["apparent_mass"] < 1e-6


def test_noisy_hand_recovers_identifiable_and_flags_k2_c2(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=11)
    result = calibrate_hand(model, am)
    assert result.free == HAND_FREE
    for name in IDENTIFIABLE_HAND:
        assert result.identifiable[name], name
        assert result.values[name] == pytest.approx(model.params[name].default, rel=0.06)
        lo, hi = result.ci95[name]
        assert lo < result.values[name] < hi
    for name in ("k2", "c2"):
        assert not result.identifiable[name]
        assert any(w.startswith(f"{name} is not identifiable") for w in result.warnings)
    # the in-band error is the noise (3 % magnitude, 2 deg phase: 4.6 % complex RMS)
    assert 0.035 < result.rms_relative_error["apparent_mass"] < 0.06
    assert result.n_best >= 2 and result.n_starts <= 8


def test_paper_values_k2_c2_not_identifiable_even_with_caps(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=5)
    result = calibrate_hand(model, am, objective="paper", paper_caps=True)
    assert result.values["k2"] <= PAPER_CAPS["k2"] * (1 + 1e-12)
    assert result.values["c2"] <= PAPER_CAPS["c2"] * (1 + 1e-12)
    assert result.bounds["k2"][1] == PAPER_CAPS["k2"]
    assert not result.identifiable["k2"] and not result.identifiable["c2"]
    assert result.identifiable["k1"] and result.identifiable["kr3"]


def test_paper_objective_fit_has_resonances_near_12_and_40_hz(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=2)
    result = calibrate_hand(model, am, objective="paper", profile="none")
    fine = np.arange(2.0, 300.0, 0.25)
    mag = np.abs(apparent_mass(model, fine, result.values))
    peaks, _ = find_peaks(mag)
    assert len(peaks) == 2
    assert fine[peaks[0]] == pytest.approx(12.0, abs=1.5)
    assert fine[peaks[1]] == pytest.approx(40.0, abs=2.5)


def test_kelvin_voigt_closed_form_equals_nonlinear_fit(model):
    ks = synthetic_spectrum(model, "dynamic_stiffness", F, seed=3)
    for objective in ("default", "paper"):
        closed = calibrate_glove(model, ks, objective=objective)
        nonlinear = calibrate_glove(model, ks, objective=objective, closed_form=False)
        assert closed.method == "closed_form" and nonlinear.method == "multi_start"
        for name in GLOVE_FREE:
            assert closed.values[name] == pytest.approx(nonlinear.values[name], rel=1e-7)
            assert closed.stderr[name] == pytest.approx(nonlinear.stderr[name], rel=1e-4)
        assert closed.cost == pytest.approx(nonlinear.cost, rel=1e-9)


def test_kelvin_voigt_closed_form_matches_hand_derived_solution(model):
    # default objective: Re and Im decouple: k4 = sum(Re K / |K|^2) / sum(1 / |K|^2), likewise c4
    ks = synthetic_spectrum(model, "dynamic_stiffness", F, seed=4).band(20, 200)
    w = 1 / np.abs(ks.values) ** 2
    omega = 2 * np.pi * ks.freq_hz
    k4 = np.sum(w * ks.values.real) / np.sum(w)
    c4 = np.sum(w * omega * ks.values.imag) / np.sum(w * omega**2)
    result = calibrate_glove(model, ks)
    assert result.values["k4"] == pytest.approx(k4, rel=1e-10)
    assert result.values["c4"] == pytest.approx(c4, rel=1e-10)


def test_fixing_one_glove_parameter_uses_its_value(model):
    ks = synthetic_spectrum(model, "dynamic_stiffness", F, {"c4": 6.0}, seed=4)
    result = calibrate_glove(model, ks, free=("k4",), params={"c4": 6.0})
    assert result.free == ("k4",) and result.values["c4"] == 6.0
    assert result.values["k4"] == pytest.approx(1379.0, rel=0.03)


def test_joint_hand_calibration_with_transmissibility(model):
    truth = {"k1": 2800.0, "kr3": 9.5}
    am = synthetic_spectrum(model, "apparent_mass", F, truth, seed=7, with_std=True)
    tr = synthetic_spectrum(model, "transmissibility", F, truth, seed=8, with_std=True)
    result = calibrate_hand(
        model,
        am,
        transmissibility=tr,
        weights={"transmissibility": 1.0},
        free=("k1", "c1", "kr3", "m_ts"),
    )
    assert set(result.rms_relative_error) == {"apparent_mass", "transmissibility"}
    for name, value in truth.items():
        lo, hi = result.ci95[name]
        assert lo < value < hi
    single = calibrate_hand(model, am, free=("k1", "c1", "kr3", "m_ts"))
    # the second measurement narrows the intervals
    assert result.stderr["k1"] < single.stderr["k1"]
    # with std known, chi^2 / nu is about 1
    assert 0.75 < result.chi2_reduced < 1.3


def test_std_weighted_fit_has_chi2_near_one_and_none_without_std(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=9, with_std=True)
    result = calibrate_hand(model, am, free=IDENTIFIABLE_HAND)
    assert 0.7 < result.chi2_reduced < 1.3
    bare = synthetic_spectrum(model, "apparent_mass", F, seed=9)
    assert calibrate_hand(model, bare, free=IDENTIFIABLE_HAND).chi2_reduced is None


def test_profile_and_wald_agree_for_a_well_determined_parameter(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=12)
    wald = calibrate_hand(model, am, free=IDENTIFIABLE_HAND, profile="none")
    prof = calibrate_hand(model, am, free=IDENTIFIABLE_HAND, profile="all")
    for name in IDENTIFIABLE_HAND:
        (a, b), (c, d) = wald.ci95[name], prof.ci95[name]
        assert c == pytest.approx(a, abs=0.1 * (b - a)), name
        assert d == pytest.approx(b, abs=0.1 * (b - a)), name


def test_parameter_at_bound_gets_profile_interval_to_the_bound(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=1)
    result = calibrate_hand(model, am, free=("k1", "c1", "kr3", "m_ts", "c2"), profile="auto")
    assert result.at_bound["c2"]
    lo, hi = result.ci95["c2"]
    assert lo == pytest.approx(model.params["c2"].bounds[0])
    # c2 matters only when its force is comparable to the others' at 20 Hz: hi is finite
    assert 1e-3 < hi < model.params["c2"].bounds[1]
    assert any("c2 = " in w and "lower bound" in w for w in result.warnings)
    # the interval says where it came from, with the profile's half-widths beside the stderr
    assert result.interval_method["c2"] == "profile"
    below, above = result.profile_halfwidth["c2"]
    assert below == pytest.approx(result.values["c2"] - lo)
    assert above == pytest.approx(hi - result.values["c2"])
    entry = result.to_dict()["parameters"]["c2"]
    assert entry["interval_method"] == "profile" and len(entry["profile_halfwidth"]) == 2
    quiet = calibrate_hand(model, am, free=("k1", "c1", "kr3", "m_ts", "c2"), profile="none")
    assert set(quiet.interval_method.values()) == {"covariance"}
    assert quiet.profile_halfwidth == {}


def test_extension_parameter_in_linear_space(model):
    # a sensor delay (linear, lower bound 0): the fit space is scaled, not logarithmic
    def observe(quantity, omega, values, p):
        return values * np.exp(-1j * omega * p["tau"])

    table = ParameterTable([Parameter("tau", "s", 0.0, (0.0, 2e-3), "delay", "time", False)])
    extended = model.extend("sensor_delay", table, observe=observe)
    am = synthetic_spectrum(extended, "apparent_mass", F, {"tau": 4e-4}, 0.0, 0.0)
    result = calibrate_hand(extended, am, free=("k1", "tau"))
    assert result.values["tau"] == pytest.approx(4e-4, rel=1e-6)
    assert result.model == "paper+sensor_delay"


def test_deterministic_and_progress_reported(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=4)
    seen = []
    a = calibrate_hand(model, am, seed=3, progress=lambda f, s: seen.append((f, s)))
    b = calibrate_hand(model, am, seed=3)
    assert a.values == b.values and a.cost == b.cost
    fractions = [f for f, _ in seen]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0
    assert fractions == sorted(fractions)


def test_warm_start_from_previous_result(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=6)
    first = calibrate_hand(model, am)
    again = calibrate_hand(model, am, params=first.values, starts=1)
    assert again.cost <= first.cost * (1 + 1e-6)
    assert again.n_starts == 1


def test_result_json_shape(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=6)
    d = json.loads(json.dumps(calibrate_hand(model, am).to_dict()))
    k1 = d["parameters"]["k1"]
    assert set(k1) >= {"value", "stderr", "ci95", "at_bound", "identifiable", "free"}
    assert k1["free"] and len(k1["ci95"]) == 2
    assert d["parameters"]["m1"]["free"] is False
    assert set(d["fit"]) >= {"rms_relative_error", "aic", "bic", "chi2_reduced", "n_points"}
    assert d["fit"]["n_points"] == 91
    assert d["starts"]["n"] >= d["starts"]["reached_best"] >= 1
    assert isinstance(d["warnings"], list)
    assert len(d["correlation"]["matrix"]) == len(HAND_FREE)


def test_aic_prefers_the_true_model_over_a_wrong_one(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=13)
    good = calibrate_hand(model, am, free=IDENTIFIABLE_HAND)
    wrong = calibrate_hand(model, am, free=("k1", "c1", "m_ts"), params={"kr3": 4.0})
    assert good.aic < wrong.aic and good.bic < wrong.bic


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"band_hz": (200.0, 20.0)}, "band 200-20 Hz is empty"),
        ({"band_hz": (400.0, 500.0)}, "band 400-500 Hz lies outside the apparent_mass data"),
        ({"free": ()}, "all parameters are fixed"),
        ({"free": ("k1", "kx")}, "unknown parameter 'kx'"),
        ({"free": ("k1", "k1")}, "k1 is listed twice"),
        ({"bounds": {"k1": (5000.0, 100.0)}}, "bounds of k1 are inverted"),
        ({"bounds": {"kq": (1.0, 2.0)}}, "bounds: unknown parameter 'kq'"),
        ({"params": {"k1": 5.0}}, "start k1 = 5 N/m is outside its bounds"),
        ({"band_hz": (20.0, 25.0)}, "hold 3 data points but 7 parameters are free"),
        ({"objective": "fmincon"}, "objective 'fmincon' is not one of default, paper"),
        ({"starts": 0}, "starts = 0 must be a positive integer"),
        ({"weights": {"transmissibility": 1.0}}, "weights name transmissibility"),
        ({"params": {"c1": -1.0}}, "c1 = -1.0"),
    ],
)
def test_bad_input_refused(model, kw, message):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=0)
    args = {"free": HAND_FREE, **kw}
    with pytest.raises(ValueError, match=message):
        calibrate(model, {"apparent_mass": am}, **args)


def test_data_must_match_its_quantity(model):
    ks = synthetic_spectrum(model, "dynamic_stiffness", F, seed=0)
    with pytest.raises(ValueError, match="holds a dynamic_stiffness spectrum"):
        calibrate(model, {"apparent_mass": ks}, HAND_FREE)
    with pytest.raises(ValueError, match="no data"):
        calibrate(model, {}, HAND_FREE)


@pytest.mark.slow
def test_intervals_cover_truth_in_40_seeded_trials(model):
    hits = {name: 0 for name in (*IDENTIFIABLE_HAND, *GLOVE_FREE)}
    flagged = {"k2": 0, "c2": 0}
    trials = 40
    for seed in range(trials):
        am = synthetic_spectrum(model, "apparent_mass", F, seed=seed)
        hand = calibrate_hand(model, am)
        ks = synthetic_spectrum(model, "dynamic_stiffness", F, seed=1000 + seed)
        glove = calibrate_glove(model, ks)
        for result, names in ((hand, IDENTIFIABLE_HAND), (glove, GLOVE_FREE)):
            for name in names:
                lo, hi = result.ci95[name]
                hits[name] += lo <= model.params[name].default <= hi
                assert result.identifiable[name]
        for name in flagged:
            flagged[name] += not hand.identifiable[name]
    for name, n in hits.items():
        assert n / trials >= 0.85, (name, n)
    # k2 and c2 are ~0 in truth; a 95 % interval excludes 0 in about 5 % of the datasets, and
    # there the data do bound them: flagged in all but a few
    for name, n in flagged.items():
        assert n / trials >= 0.9, (name, n)


def test_other_glove_law_fitted_nonlinearly(model):
    # a Zener (standard linear solid) foam: no closed form, the nonlinear path takes over
    def zener(omega, p):
        tau = 1 / (2 * np.pi * p["fz_hz"])
        return p["k4"] + p["kz"] * 1j * omega * tau / (1 + 1j * omega * tau) + 1j * omega * p["c4"]

    table = ParameterTable(
        [
            Parameter("kz", "N/m", 300.0, (1.0, 1e5), "Zener arm stiffness", "stiffness"),
            Parameter("fz_hz", "Hz", 100.0, (1.0, 2000.0), "Zener corner frequency", "other"),
        ]
    )
    zmodel = model.extend("zener", table, glove=zener)
    truth = {"k4": 3600.0, "c4": 12.0, "kz": 500.0, "fz_hz": 150.0}
    ks = synthetic_spectrum(zmodel, "dynamic_stiffness", F, truth, 0.0, 0.0)
    result = calibrate_glove(zmodel, ks, free=("k4", "c4", "kz", "fz_hz"), band_hz=(2, 300))
    assert result.method == "multi_start"
    for name, value in truth.items():
        assert result.values[name] == pytest.approx(value, rel=1e-5), name


def test_band_per_quantity_and_bounds_override(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=14)
    tr = synthetic_spectrum(model, "transmissibility", F, seed=15)
    result = calibrate(
        model,
        {"apparent_mass": am, "transmissibility": tr},
        ("k1", "c1", "kr3", "m_ts"),
        band_hz={"apparent_mass": (20.0, 200.0), "transmissibility": (30.0, 100.0)},
        bounds={"k1": (2500.0, 5000.0)},
    )
    assert result.band_hz == {"apparent_mass": (20.0, 200.0), "transmissibility": (30.0, 100.0)}
    assert result.n_points == 91 + 36
    assert result.bounds["k1"] == (2500.0, 5000.0)
    assert result.values["k1"] == pytest.approx(2500.0)  # truth 2345 lies below the bounds
    assert result.at_bound["k1"]
    with pytest.raises(ValueError, match="band_hz names dynamic_stiffness"):
        calibrate(model, {"apparent_mass": am}, ("k1",), band_hz={"dynamic_stiffness": (20, 200)})


def test_calibrate_is_prepare_search_summarise(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=21)
    whole = calibrate_hand(model, am, free=IDENTIFIABLE_HAND, seed=2)
    problem = prepare(model, {"apparent_mass": am}, IDENTIFIABLE_HAND)
    pieces = summarise(problem, search(problem, seed=2))
    assert pieces.values == whole.values and pieces.ci95 == whole.ci95
    assert pieces.cost == whole.cost and pieces.warnings == whole.warnings


def test_mask_fits_exactly_the_points_it_keeps(model):
    # a cross-validation fold: the masked fit is the fit of the kept points alone
    am = synthetic_spectrum(model, "apparent_mass", F, seed=22)
    keep = (np.arange(F.size) // 5) % 2 == 0
    masked = prepare(model, {"apparent_mass": am}, ("k1", "c1"), masks={"apparent_mass": keep})
    kept = Spectrum(F[keep], am.values[keep], "apparent_mass")
    alone = prepare(model, {"apparent_mass": kept}, ("k1", "c1"))
    u = masked.start()[None, :] + np.array([[0.1, -0.2]])
    assert masked.n_points == alone.n_points == int(np.sum(keep & (F >= 20) & (F <= 200)))
    assert masked.costs(u)[0] == pytest.approx(alone.costs(u)[0], rel=1e-12)
    with pytest.raises(ValueError, match="mask of apparent_mass must be a boolean array"):
        prepare(model, {"apparent_mass": am}, ("k1",), masks={"apparent_mass": keep[:-1]})


def test_warm_starts_with_a_step_budget(model):
    am = synthetic_spectrum(model, "apparent_mass", F, seed=23)
    problem = prepare(model, {"apparent_mass": am}, IDENTIFIABLE_HAND)
    best = search(problem)
    start = dict(zip(IDENTIFIABLE_HAND, problem.space.to_x(best.u), strict=True))
    again = search(problem, warm_starts=[start], max_nfev=5)
    assert again.method == "warm_start" and again.n_starts == 1
    assert again.cost <= best.cost * (1 + 1e-9)
    # two steps from Table 2 get part of the way only; the full budget gets all the way
    table2 = {n: model.params[n].default * 1.3 for n in IDENTIFIABLE_HAND}
    short = search(problem, warm_starts=[table2], max_nfev=2)
    full = search(problem, warm_starts=[table2])
    assert full.cost <= short.cost and full.cost == pytest.approx(best.cost, rel=1e-6)
    with pytest.raises(ValueError, match="warm start 0 lacks the free parameter"):
        search(problem, warm_starts=[{"k1": 2000.0}])


def test_noise_objective_chi2_and_bic_use_the_noise(model):
    # 2 % magnitude and 1 degree phase noise, known: chi2 / nu near 1 at the truth
    rng = np.random.default_rng(5)
    truth = apparent_mass(model, F)
    sm, sp = 0.02, np.deg2rad(1.0)
    noisy = truth * np.exp(sm * rng.standard_normal(F.size) + 1j * sp * rng.standard_normal(F.size))
    am = Spectrum(F, noisy, "apparent_mass")
    objective = Objective("noise", noise={"apparent_mass": (sm, sp)})
    result = calibrate_hand(model, am, free=IDENTIFIABLE_HAND, objective=objective)
    assert result.objective == "noise"
    assert 0.7 < result.chi2_reduced < 1.3
    assert result.bic == pytest.approx(result.cost + 4 * np.log(2 * result.n_points))
    for name in IDENTIFIABLE_HAND:  # the noise-scaled errors are the right size: 3 sigma
        miss = abs(result.values[name] - model.params[name].default)
        assert miss < 3 * result.stderr[name], name


def test_profile_end_when_the_profile_starts_above_the_threshold(monkeypatch):
    """Re-optimisation round-off above the threshold at the optimum gives the optimum, no crash.

    On noise-free data the profile's threshold sits a round-off above the best cost; a
    re-optimised profile point can land above it even at the optimum, and Brent's method had no
    bracket ("f(a) and f(b) must have different signs").
    """
    from app.calibrate import uncertainty

    def profile_cost(problem, start, j, t):
        return 1.0 + abs(t - 0.5), start  # above the threshold (0.9) everywhere

    monkeypatch.setattr(uncertainty, "_profile_cost", profile_cost)
    u = np.array([0.5, 2.0])
    end = uncertainty._profile_end(None, u, 0, threshold=0.9, bound=3.0, first_step=0.1)
    assert end == 0.5


def test_local_solve_within_a_radius_stays_in_its_box_and_unconfined_reaches_the_truth(model):
    truth = {"k1": 3100.0, "c1": 12.0, "kr3": 6.0, "cr3": 0.008, "m_ts": 0.009}
    am = synthetic_spectrum(model, "apparent_mass", F, truth, 0.0, 0.0)
    problem = prepare(model, {"apparent_mass": am}, ("k1", "c1"), dict(truth, k1=800.0, c1=40.0))
    space = problem.space
    u0 = space.to_u(np.array([800.0, 40.0]))
    u, cost = local(problem, u0, 200, radius=0.05)
    reach = 0.05 * (space.hi_u - space.lo_u)
    assert np.all(np.abs(u - u0) <= reach * (1 + 1e-9))
    assert np.any(np.abs(u - u0) >= reach * 0.999)  # the truth lies outside: it ends at the box
    u, cost = local(problem, u0, 200)
    np.testing.assert_allclose(space.to_x(u), [3100.0, 12.0], rtol=1e-6)
    assert cost < 1e-12

"""The whole diagnosis on synthetic data with a known truth, the JSON contract (v2) and the CLI."""

import json
import re

import numpy as np
import pytest

from app.cli import main
from app.diagnose import (
    VERDICTS,
    Diagnosis,
    check_data,
    diagnose,
    rms_relative_error,
    to_json,
)
from app.diagnose.noise import FLOOR_MAGNITUDE
from app.diagnose.report import format_report
from app.io import read_spectrum, write_spectrum_csv
from app.physics import (
    ParameterTable,
    Spectrum,
    apparent_mass,
    dynamic_stiffness,
    paper_model,
    spring_damper,
    transmissibility,
)
from app.synthetic import make_dataset

QUANTITIES = ("apparent_mass", "dynamic_stiffness", "transmissibility")
KEYS = {
    "verdict",
    "measurements",
    "mismatches",
    "attribution",
    "left_out",
    "unexplained",
    "alternatives",
    "improvement",
    "limitations",
    "warnings",
}
MISMATCH_KEYS = {"quantity", "f_low_hz", "f_high_hz", "kind", "size", "significance"}
LEFT_OUT_KEYS = {"effect", "title", "explanation", "parameters", "probability", "evidence"}
SHAPES = {"resonance", "gain", "phase_slope", "other"}


def check_contract(d: dict, quantities):
    """Assert the diagnosis JSON, version 2 (docs/contracts.md), and its consistency rules."""
    assert set(d) == KEYS
    assert d["verdict"] in VERDICTS
    assert d["measurements"] == list(quantities)
    for m in d["mismatches"] + d["unexplained"]:
        assert set(m) - {"shape", "description"} == MISMATCH_KEYS
        assert m["quantity"] in quantities
        assert m["kind"] in {"magnitude_under", "magnitude_over", "phase"}
        assert m["f_low_hz"] <= m["f_high_hz"] and m["size"] >= 0 and m["significance"] > 0
    for m in d["unexplained"]:
        assert m["shape"] in SHAPES and m["description"]
    assert set(d["attribution"]) == {"transmissibility"}
    assert d["attribution"]["transmissibility"] in {"hand", "glove", "coupling", "none"}
    for c in d["left_out"]:
        assert set(c) == LEFT_OUT_KEYS
        assert all(isinstance(v, float) for v in c["parameters"].values())
        assert 0 <= c["probability"] <= 1
        assert c["evidence"]["delta_bic"] < 0
    for a in d["alternatives"]:
        assert set(a) == {"effects", "delta_bic", "probability"} and a["effects"]
    assert set(d["improvement"]) == set(quantities)
    for v in d["improvement"].values():
        assert set(v) == {"before", "after"} and np.isfinite(v["before"] + v["after"])
    # the verdict rules
    if d["verdict"] == "explained":
        assert d["left_out"] and not d["unexplained"]
    if d["verdict"] == "unexplained":
        assert not d["left_out"] and d["mismatches"]
    if d["verdict"] == "no_mismatch":
        assert not d["left_out"] and not d["unexplained"]
    if d["verdict"] == "partly_explained":
        assert d["left_out"]
    json.dumps(d, allow_nan=False)


def noisy(clean: dict, seed: int, sigma=0.02, sigma_deg=1.0, with_std=True) -> dict:
    """Return multiplicative log-normal noise on clean spectra (with their true std)."""
    rng = np.random.default_rng(seed)
    out = {}
    for q, s in clean.items():
        n = s.freq_hz.size
        factor = np.exp(
            sigma * rng.standard_normal(n) + 1j * np.deg2rad(sigma_deg) * rng.standard_normal(n)
        )
        std = np.abs(s.values) * np.hypot(sigma, np.deg2rad(sigma_deg)) if with_std else None
        out[q] = Spectrum(s.freq_hz, s.values * factor, q, std=std, name=f"test {q}")
    return out


F_AM = np.arange(10.0, 400.5, 2.0)
F_TR = np.arange(20.0, 1000.5, 4.0)
FUNCS = {
    "apparent_mass": apparent_mass,
    "dynamic_stiffness": dynamic_stiffness,
    "transmissibility": transmissibility,
}


def spectra(model, params=None, quantities=QUANTITIES) -> dict:
    grids = {"apparent_mass": F_AM, "dynamic_stiffness": F_AM, "transmissibility": F_TR}
    return {q: Spectrum(grids[q], FUNCS[q](model, grids[q], params), q) for q in quantities}


def two_segment_arm(model):
    """A forearm and an upper arm behind the palm (not the candidate's one-mass form)."""
    base = model.hand

    def hand(p):
        return base(p).with_changes(
            dofs=("forearm", "upper"),
            mass={("forearm", "forearm"): 0.9, ("upper", "upper"): 1.5},
            elements=(
                spring_damper("wrist", ("z1", "forearm"), 3.0e4, 30.0),
                spring_damper("elbow", ("forearm", "upper"), 3.0e3, 40.0),
                spring_damper("shoulder", ("upper",), 1.0e3, 50.0),
            ),
        )

    return model.extend("two_segment_arm", ParameterTable([]), hand=hand)


def transducer_resonance(model, f_r=800.0, q=5.0):
    """A second-order mounting resonance on the transmissibility's response channel."""

    def observe(quantity, omega, values, p):
        if quantity != "transmissibility":
            return values
        f = omega / (2 * np.pi)
        return values / (1 - (f / f_r) ** 2 + 1j * f / (q * f_r))

    return model.extend("transducer", ParameterTable([]), observe=observe)


def zener_glove(model):
    """A standard-linear-solid foam (a Maxwell branch relaxing at 60 Hz)."""
    tau = 1 / (2 * np.pi * 60.0)

    def glove(omega, p):
        wt = 1j * omega * tau
        return p["k4"] + 1j * omega * p["c4"] + 1.2 * p["k4"] * wt / (1 + wt)

    return model.extend("zener", ParameterTable([]), glove=glove)


@pytest.fixture(scope="module")
def base_result():
    return diagnose(make_dataset("none", 7).data)


def test_base_model_data_leave_nothing_out(base_result):
    assert isinstance(base_result, Diagnosis)
    assert base_result.left_out == () and base_result.top == "none"
    assert base_result.verdict == "no_mismatch"
    d = base_result.to_dict()
    check_contract(d, QUANTITIES)
    assert d["attribution"]["transmissibility"] == "none"
    for v in d["improvement"].values():
        assert v["after"] < 0.08  # noise is 2-4 % magnitude, 1-3 deg phase


def test_plotting_attributes(base_result):
    for q, measured in base_result.measured.items():
        for spectra_ in (base_result.base, base_result.improved):
            assert isinstance(spectra_[q], Spectrum)
            np.testing.assert_array_equal(spectra_[q].freq_hz, measured.freq_hz)


# one dataset per concealed effect; seeds fixed so the test is deterministic
CASES = [
    ("arm_inertia", 0, "hand"),
    ("glove_viscoelasticity", 1, "glove"),
    ("interface_mass", 0, "coupling"),
    ("sensor_delay", 1, None),
]


@pytest.mark.slow
@pytest.mark.parametrize(("effect", "seed", "part"), CASES)
def test_concealed_effect_is_found_and_improves_the_fit(effect, seed, part):
    ds = make_dataset(effect, seed)
    result = diagnose(ds.data)
    assert result.top == effect, (result.verdict, result.rejected)
    assert result.verdict in ("explained", "partly_explained")
    top = result.left_out[0]
    assert top.explanation and top.title.lower() in top.explanation.lower()
    assert top.probability > 0.5
    for name, (lo, hi) in top.ci95.items():
        assert lo <= top.parameters[name] <= hi
    for q, (before, after) in result.improvement.items():
        assert after <= before * 1.05 + 0.005, q
    if part is not None:
        assert result.attribution.verdict in {part, "none"}
    # the improved spectra are the improved model's, and their error is the reported "after"
    assert set(result.improved_extensions) == {e.effect for e in result.left_out}
    for q, spectrum in result.improved.items():
        assert rms_relative_error(result.measured[q], spectrum.values) == pytest.approx(
            result.improvement[q][1]
        )
    check_contract(result.to_dict(), tuple(ds.data))


@pytest.mark.slow
def test_two_effects_at_once_are_both_named_and_both_in_the_improved_model():
    truth = zener_glove(two_segment_arm(paper_model()))
    result = diagnose(noisy(spectra(truth), 11))
    named = [e.effect for e in result.left_out]
    assert {"arm_inertia", "glove_viscoelasticity"} <= set(named), (named, result.rejected)
    assert set(result.improved_extensions) == set(named)
    for e in result.left_out:
        # at even odds at worst: the fractional law leaves part of the Zener relaxation
        # unexplained, and its evidence lies within it (search._support)
        assert e.probability >= 0.5
        within = any("lies within the features" in n for n in result.limitations)
        assert e.probability > 0.95 or within
    bics = [e.scores["delta_bic"] for e in result.left_out]
    assert bics == sorted(bics)  # strongest first
    check_contract(result.to_dict(), QUANTITIES)


@pytest.mark.slow
@pytest.mark.parametrize(
    "quantities",
    [
        ("apparent_mass",),
        ("apparent_mass", "transmissibility"),
        ("dynamic_stiffness", "transmissibility"),
    ],
)
def test_any_subset_of_measurements(quantities):
    clean = spectra(paper_model(), quantities=quantities)
    result = diagnose(noisy(clean, 3))
    d = to_json(result)
    check_contract(d, quantities)
    assert result.verdict == "no_mismatch" and not result.left_out
    if "transmissibility" not in quantities:
        assert any("No transmissibility" in n for n in d["limitations"])
    if "dynamic_stiffness" not in quantities:
        assert any("No dynamic stiffness" in n for n in d["limitations"])


@pytest.mark.slow
def test_hand_alone_finds_an_arm_and_never_tests_coupling_effects():
    result = diagnose(
        noisy(spectra(two_segment_arm(paper_model()), quantities=("apparent_mass",)), 5)
    )
    assert result.top == "arm_inertia", result.rejected
    untested = " ".join(n for n in result.limitations if n.startswith("Not tested"))
    for effect in ("interface_mass", "glove_preload", "glove_viscoelasticity"):
        assert effect in untested and effect not in result.rejected
    # a delay of a channel that was not supplied is not a parameter of the explanation
    for e in result.left_out:
        assert not set(e.parameters) & {"tau_ks", "tau_tr", "t_res_tr", "t_res_ks"}


@pytest.mark.slow
def test_out_of_vocabulary_resonance_is_described_not_named():
    truth = transducer_resonance(paper_model(), f_r=800.0, q=5.0)
    effects = [
        "arm_inertia",
        "tissue_layer",
        "glove_viscoelasticity",
        "interface_mass",
        "sensor_delay",
    ]
    result = diagnose(noisy(spectra(truth), 8), effects=effects)
    assert result.verdict in ("unexplained", "partly_explained"), [
        e.effect for e in result.left_out
    ]
    assert result.verdict != "explained"
    tr = [r for r in result.unexplained if r.mismatch.quantity == "transmissibility"]
    assert tr, result.unexplained
    resonances = [r.shape.values["f_r_hz"] for r in tr if r.shape.shape == "resonance"]
    assert resonances and any(600 <= f <= 1000 for f in resonances), [r.shape for r in tr]
    check_contract(to_json(result), QUANTITIES)


@pytest.mark.slow
def test_a_tissue_layer_beside_an_arm_faces_the_rest_of_the_arm():
    # a two-segment arm held at the shoulder, read off a figure (3 significant digits, 0.5 deg):
    # at that precision the one-segment arm leaves a mode that a tissue layer took up, both
    # named at probability 1, verdict "explained"; the rest of the arm fits about as well
    clean = spectra(two_segment_arm(paper_model()))
    read = {}
    for q, s in clean.items():
        mag = np.abs(s.values)
        step = 10.0 ** (np.floor(np.log10(mag)) - 2)
        phase = np.deg2rad(np.round(np.angle(s.values, deg=True) / 0.5) * 0.5)
        read[q] = Spectrum(s.freq_hz, np.round(mag / step) * step * np.exp(1j * phase), q)
    result = diagnose(read)
    assert result.verdict != "explained"
    names = {e.effect: e.probability for e in result.left_out}
    assert "arm_inertia" in names
    if "tissue_layer" in names:
        assert names["tissue_layer"] <= 0.5
        assert any("the rest of the arm" in n for n in result.limitations)


def test_a_parts_own_measurement_refitted_over_its_range_holds_no_band_of_the_calibration():
    # the model's own data: the base calibrated in 20-200 Hz misses the apparent mass below 20
    # Hz (the hand's grounding is not identified in band); the hand refitted to the apparent
    # mass alone over its whole range fits it, so that band is no feature of the data
    from app.diagnose.diagnosis import _calibrate_base, own_part_mismatches
    from app.diagnose.evidence import evaluate, gather, normalised_residuals
    from app.diagnose.locate import locate

    model = paper_model()
    evidence = gather(noisy(spectra(model), 1, sigma=0.03, sigma_deg=1.5, with_std=False))
    base = _calibrate_base(model, evidence, (20.0, 200.0), {})
    calibrated = locate(evidence, normalised_residuals(evidence, evaluate(model, evidence, base)))
    assert any(m.quantity == "apparent_mass" and m.f_high_hz < 20.0 for m in calibrated)
    assert own_part_mismatches(model, evidence, base) == ()
    # a part that cannot fit its own measurement keeps the band: an arm behind the palm
    arm = gather(noisy(spectra(two_segment_arm(model)), 1, sigma=0.03, sigma_deg=1.5))
    base = _calibrate_base(model, arm, (20.0, 200.0), {})
    assert any(m.quantity == "apparent_mass" for m in own_part_mismatches(model, arm, base))


@pytest.mark.slow
def test_unexplained_features_are_the_datas_not_the_refits():
    # a transmissibility read with the other sign convention (phase leads); the apparent mass
    # and the dynamic stiffness are the model's own, so no feature of theirs can be reported,
    # although the base refitted to all three bends the hand and glove to absorb the phase
    clean = spectra(paper_model())
    tr = clean["transmissibility"]
    clean["transmissibility"] = Spectrum(tr.freq_hz, np.conj(tr.values), "transmissibility")
    result = diagnose(noisy(clean, 1, sigma=0.03, sigma_deg=1.5, with_std=False))
    assert result.verdict == "unexplained" and not result.left_out
    assert result.unexplained
    assert {r.mismatch.quantity for r in result.unexplained} == {"transmissibility"}
    assert any("the refit bends the model there" in n for n in result.limitations)
    assert result.improvement["apparent_mass"][1] > 2 * result.improvement["apparent_mass"][0]


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_a_high_pass_in_the_stiffness_rig_is_not_called_a_relaxation_with_confidence(seed):
    # a 3 Hz first-order high-pass (an AC-coupled force channel) on a Kelvin-Voigt glove:
    # above 10 Hz it is the tail of a Maxwell branch relaxing below the band (seed 1 names
    # one at 5.4 Hz, verdict "explained" before the rule); the data cannot tell them apart
    clean = spectra(paper_model())
    ks = clean["dynamic_stiffness"]
    x = 1j * ks.freq_hz / 3.0
    clean["dynamic_stiffness"] = Spectrum(ks.freq_hz, ks.values * x / (1 + x), ks.quantity)
    result = diagnose(noisy(clean, seed, sigma=0.03, sigma_deg=1.5, with_std=False))
    assert result.verdict != "explained"
    if any(e.effect == "glove_viscoelasticity" for e in result.left_out):
        note = next(n for n in result.limitations if "high-pass in the measurement" in n)
        assert 1.5 <= float(re.search(r"corner near ([0-9.]+) Hz", note)[1]) <= 6.0


@pytest.mark.parametrize("seed", [1, 2])
def test_a_delay_that_is_a_resonances_seismic_lag_is_not_called_explained(seed):
    # 1 / (1 - (f / f_r)^2 + i f / (Q f_r)) is the candidate's mounted form times a lag that
    # below the resonance is a 1 / (2 pi Q f_r) = 59 us delay: a delay named beside it was at
    # probability 1 and the verdict "explained"; the data cannot tell the two stories apart
    truth = transducer_resonance(paper_model(), f_r=900.0, q=3.0)
    result = diagnose(noisy(spectra(truth), seed, sigma=0.03, sigma_deg=1.5, with_std=False))
    names = [e.effect for e in result.left_out]
    assert names[0] == "sensor_resonance" and set(names) <= {"sensor_resonance", "sensor_delay"}
    assert 1 / result.left_out[0].parameters["t_res_tr"] == pytest.approx(900.0, rel=0.03)
    assert result.verdict != "explained"
    if "sensor_delay" in names:
        assert result.left_out[names.index("sensor_delay")].probability == 0.5
        note = next(n for n in result.limitations if "seismic transducer's form" in n)
        assert float(re.search(r"with Q = ([0-9.]+)", note)[1]) == pytest.approx(3.0, rel=0.2)


@pytest.mark.parametrize(("top_hz", "checked"), [(1250.0, True), (500.0, False)])
def test_third_octave_transmissibility_alone_is_diagnosed(top_hz, checked):
    """ISO 10819 reports a transmissibility in third-octave bands (25-1250 Hz: 18 values). The
    two-fold held-out check holds out inner bands only (the edge bands train both folds): 12
    of the 18 frequencies train each fold, enough for the 11 parameters of the hand, the glove
    and a resonance; to 500 Hz (14 values) a fold trains on fewer, and the diagnosis still
    runs, says that check was not made, and names the mounting resonance at its frequency."""
    f = 1000 * 2.0 ** (np.arange(-16, 2) / 3)
    f = f[f <= top_hz * 1.01]
    truth = transducer_resonance(paper_model(), f_r=700.0, q=5.0)
    clean = {"transmissibility": Spectrum(f, transmissibility(truth, f), "transmissibility")}
    result = diagnose(noisy(clean, 1, sigma=0.03, sigma_deg=1.5, with_std=False))
    d = to_json(result)
    check_contract(d, ("transmissibility",))
    assert [e["effect"] for e in d["left_out"]] == ["sensor_resonance"]
    effect = d["left_out"][0]
    note = "Too few frequencies for the held-out check"
    too_few = any(n.startswith(note) for n in d["limitations"])
    if checked:
        assert effect["evidence"]["held_out_chi2_reduction"] > 0 and not too_few
    else:
        assert effect["evidence"]["held_out_chi2_reduction"] is None and too_few
        assert "cannot be checked on held-out bands" in effect["explanation"]
    # the response accelerometer's resonance multiplies the ratio: t_res > 0, 1 / t_res = f_r
    assert 1 / effect["parameters"]["t_res_tr"] == pytest.approx(700.0, rel=0.1)


@pytest.mark.parametrize("seed", [2, 3])
def test_a_std_column_from_three_repeats_finds_nothing_in_the_base_models_data(seed):
    # each std scatters as sqrt(chi2_2 / 2): the points where it is chance-low read as
    # mismatches ("unexplained" before the std column was checked); as a standard error of
    # 9 repeats (a third of the scatter) likewise, with a warning naming it
    data = noisy(spectra(paper_model()), seed, sigma=0.03, sigma_deg=1.5)
    rng = np.random.default_rng(seed + 100)
    chi = {q: np.sqrt(rng.chisquare(2, s.freq_hz.size) / 2) for q, s in data.items()}
    few = {q: Spectrum(s.freq_hz, s.values, q, std=s.std * chi[q]) for q, s in data.items()}
    assert diagnose(few).verdict == "no_mismatch"
    sem = {q: Spectrum(s.freq_hz, s.values, q, std=s.std / 3, name=s.name) for q, s in data.items()}
    result = diagnose(sem)
    assert result.verdict == "no_mismatch"
    assert sum("std column is" in w for w in result.warnings) == 3


def test_noise_free_input_gives_finite_scores_and_the_floor_warning():
    clean = spectra(paper_model())
    result = diagnose(clean)
    d = to_json(result)
    check_contract(d, QUANTITIES)
    assert result.verdict == "no_mismatch"
    assert any("noise floor" in w for w in d["warnings"]), d["warnings"]
    for level in result.noise.values():
        assert np.all(level.magnitude >= FLOOR_MAGNITUDE)


@pytest.mark.parametrize("seed", [1, 2])
def test_a_lab_fft_grid_of_half_a_hertz_finds_nothing_in_the_base_models_data(seed):
    # 991 + 991 + 1241 frequencies, linear: the fits see 100 log-spaced of each, few at the
    # top of the band where the grid holds most; fitted on those alone, the chosen (null) set
    # left a band there that the full data show (unexplained at both seeds before the chosen
    # set was polished on every frequency)
    f_am, f_tr = np.arange(5.0, 500.25, 0.5), np.arange(10.0, 1250.5, 1.0)
    grids = {"apparent_mass": f_am, "dynamic_stiffness": f_am, "transmissibility": f_tr}
    model = paper_model()
    clean = {q: Spectrum(f, FUNCS[q](model, f), q) for q, f in grids.items()}
    d = to_json(diagnose(noisy(clean, seed, sigma=0.03, sigma_deg=1.5, with_std=False)))
    check_contract(d, QUANTITIES)
    assert d["verdict"] == "no_mismatch", d["unexplained"]


def test_a_table_rounded_to_two_digits_is_not_read_as_physics():
    # a curve copied from a table: magnitudes to 2 significant digits (steps up to 5 %),
    # phases to whole degrees; before the rounding bounded the noise this came back
    # `unexplained`, the steps read as many-sigma mismatches
    rounded = {}
    for q, sp in spectra(paper_model()).items():
        m = sp.magnitude
        step = 10.0 ** (np.floor(np.log10(m)) - 1)
        ph = np.round(np.angle(sp.values, deg=True))
        values = np.round(m / step) * step * np.exp(1j * np.deg2rad(ph))
        rounded[q] = Spectrum(sp.freq_hz, values, q)
    d = to_json(diagnose(rounded))
    check_contract(d, QUANTITIES)
    assert d["verdict"] == "no_mismatch", d["unexplained"]
    assert any("2 significant digits" in w and "steps of 1 deg" in w for w in d["warnings"])


@pytest.mark.slow
def test_a_noise_free_two_segment_arm_is_not_given_a_tissue_layer():
    # computed from a published-style model (no noise, the floor governs): the arm's second
    # segment is the tissue layer's rival, which fits it exactly; judged by the dispersions
    # of the tissue layer's smooth misfit it lost, and the layer was named at 0.99
    d = to_json(diagnose(spectra(two_segment_arm(paper_model()))))
    named = {e["effect"]: e["probability"] for e in d["left_out"]}
    assert "arm_inertia" in named, d["left_out"]
    assert named.get("tissue_layer", 0.0) < 2 / 3, d["left_out"]


@pytest.mark.slow
def test_same_data_same_diagnosis_whatever_the_start_parameters():
    ds = make_dataset("glove_viscoelasticity", 1)
    a = to_json(diagnose(ds.data))
    b = to_json(diagnose(ds.data, params={"k1": 5000.0, "c4": 20.0, "k4": 3000.0}))
    assert a == b
    # reversed insertion order of the data: the same object
    c = to_json(diagnose(dict(reversed(list(ds.data.items())))))
    assert c == a


def test_start_option_is_checked():
    ds = make_dataset("none", 0)
    with pytest.raises(ValueError, match="start 'slider'"):
        diagnose(ds.data, start="slider")


def test_no_measurement_is_refused():
    with pytest.raises(ValueError, match="at least one measured spectrum"):
        diagnose({})


def test_data_too_sparse_for_the_calibration_band_are_refused_before_any_fit():
    # 10 log-spaced frequencies 10-400 Hz: 6 in the 20-200 Hz band, for 7 hand parameters
    f = np.geomspace(10.0, 400.0, 10)
    data = {"apparent_mass": Spectrum(f, apparent_mass(paper_model(), f), "apparent_mass")}
    message = (
        "apparent_mass: 6 frequencies in the calibration band 20-200 Hz (data cover 10-400 Hz), "
        "too few to calibrate the 7 parameters fitted to it (k1, c1, k2, c2, kr3, cr3, m_ts)"
    )
    with pytest.raises(ValueError, match=re.escape(message)):
        check_data(data)
    with pytest.raises(ValueError, match=re.escape(message)):
        diagnose(data)
    check_data(data, band_hz=(10.0, 400.0))  # the whole range holds all 10


def test_band_without_data_is_refused():
    ds = make_dataset("none", 0)
    with pytest.raises(ValueError, match="calibration band 500-600 Hz"):
        diagnose(ds.data, band_hz=(500.0, 600.0))


def _write(tmp_path, data):
    paths = {}
    for q, s in data.items():
        paths[q] = tmp_path / f"{q}.csv"
        write_spectrum_csv(s, paths[q])
    return paths


def test_cli_json_is_exactly_the_object(tmp_path, capsys):
    paths = _write(tmp_path, make_dataset("none", 3, with_std=False).data)
    argv = ["diagnose", "--json"]
    for q in QUANTITIES:
        argv += [f"--{q.replace('_', '-')}", str(paths[q])]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    check_contract(json.loads(out), QUANTITIES)
    assert "100 %" in err  # the progress bar went to stderr


def test_cli_report_subset_and_bad_input(tmp_path, capsys):
    paths = _write(tmp_path, make_dataset("none", 4).data)
    assert main(["diagnose", "--transmissibility", str(paths["transmissibility"])]) == 0
    out, _ = capsys.readouterr()
    assert "Verdict:" in out and "Left out (most important first):" in out
    assert "No apparent mass" in out and "No dynamic stiffness" in out
    assert main(["diagnose"]) == 2
    _, err = capsys.readouterr()
    assert "at least one measurement" in err and "Traceback" not in err
    bad = tmp_path / "bad.csv"
    bad.write_text("frequency_hz,real,imag\n10,abc,0\n")
    assert main(["diagnose", "--apparent-mass", str(bad)]) == 2
    _, err = capsys.readouterr()
    assert err.startswith("glovelab diagnose: error:") and "Traceback" not in err


def test_data_failing_the_sanity_checks_get_no_physics_named():
    clean = spectra(two_segment_arm(paper_model()))
    am = clean["apparent_mass"]
    # an impedance F / v = i omega M handed in as an apparent mass
    clean["apparent_mass"] = Spectrum(
        am.freq_hz, 1j * 2 * np.pi * am.freq_hz * am.values, "apparent_mass"
    )
    result = diagnose(noisy(clean, 2))
    d = to_json(result)
    check_contract(d, QUANTITIES)
    assert result.verdict == "unexplained" and not result.left_out
    assert any("sanity checks" in n for n in d["limitations"])
    # no delay, resonance or gain is read off the misread apparent mass
    failing = [u for u in d["unexplained"] if u["quantity"] == "apparent_mass"]
    assert failing and all(u["description"].startswith("not described") for u in failing)
    assert all(u["shape"] == "other" for u in failing)
    report = format_report(result)
    assert "base refitted to all the data" in report
    # each unexplained feature once, with every band of it beneath
    for u in d["unexplained"]:
        assert report.count(f"  - {u['description']}:") == 1
    assert report.count("      the model ") == len(d["unexplained"])


def test_start_current_outside_the_bounds_names_the_parameter():
    ds = make_dataset("none", 0)
    lo, _ = paper_model().params["k1"].bounds
    with pytest.raises(ValueError, match="parameter k1 = .*outside its bounds"):
        diagnose(ds.data, params={"k1": lo / 10}, start="current")


@pytest.mark.slow
def test_a_hand_arm_impedance_on_a_handle_adopts_nothing_held_out_data_are_against():
    # what a hand-arm lab stores (ISO 10068): driving-point impedance of a hand with a
    # two-segment arm on a handle, 10-500 Hz in 5 Hz steps, in N*s/m, 3 % noise; a hand alone
    from app.diagnose.search import CV_TOLERANCE

    f = np.arange(10.0, 505.0, 5.0)
    m = apparent_mass(two_segment_arm(paper_model()), f)
    rng = np.random.default_rng(17)
    scatter = rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)
    z = 2j * np.pi * f * m * (1 + 0.03 / np.sqrt(2) * scatter)
    rows = "\n".join(f"{a:.17g},{b.real:.17g},{b.imag:.17g}" for a, b in zip(f, z, strict=True))
    text = f"frequency_hz,real (N*s/m),imag (N*s/m)\n{rows}\n".encode()
    spectrum = read_spectrum(text, "apparent_mass", name="handle_zh.csv")
    assert spectrum.meta["source_quantity"] == "impedance"
    result = diagnose({"apparent_mass": spectrum})
    check_contract(result.to_dict(), ("apparent_mass",))
    n_test = f.size  # half the points (one fold), two parts each
    for e in result.left_out:
        assert e.scores["held_out_chi2_reduction"] > -CV_TOLERANCE * np.sqrt(2 * n_test), e
    assert any("transmissibility" in n for n in result.limitations)  # coupling untestable


def _moduli(data: dict, quantities) -> dict:
    """The spectra of `quantities` as magnitude-only measurements (an ISO 10819 table)."""
    return {
        q: Spectrum(s.freq_hz, np.abs(s.values), q, name=s.name, phase_known=False)
        if q in quantities
        else s
        for q, s in data.items()
    }


def test_the_base_seen_through_a_magnitude_only_transmissibility_shows_no_mismatch():
    data = _moduli(noisy(spectra(paper_model()), seed=1, with_std=False), ("transmissibility",))
    d = to_json(diagnose(data))
    assert d["verdict"] == "no_mismatch", d["left_out"]
    assert any("magnitude only" in w and "transmissibility" in w for w in d["warnings"])
    assert all(m["kind"] != "phase" for m in d["mismatches"] if m["quantity"] == "transmissibility")


def test_a_mounting_resonance_is_named_from_moduli_and_a_delay_is_not_looked_for_there():
    from app.diagnose import extensions

    truth = transducer_resonance(paper_model(), f_r=800.0, q=5.0)
    data = _moduli(noisy(spectra(truth), seed=2, with_std=False), ("transmissibility",))
    delay = extensions.get("sensor_delay")
    # a delay changes phases only: a magnitude-only transmissibility cannot show one
    assert extensions.identifiable(delay, data) == ("tau_am", "tau_ks")
    assert extensions.identifiable(delay, {"transmissibility": data["transmissibility"]}) == ()
    d = to_json(diagnose(data))
    named = {e["effect"]: e for e in d["left_out"]}
    assert "sensor_resonance" in named, (d["verdict"], d["left_out"], d["unexplained"])
    assert "sensor_delay" not in named
    # the mount is the transmissibility's: 800 Hz within a fifth
    t_res = named["sensor_resonance"]["parameters"]["t_res_tr"]
    assert 1 / abs(t_res) == pytest.approx(800.0, rel=0.2)
    # a resonance changes the phase too, and the transmissibility came without one: named, not
    # confirmed
    assert d["verdict"] == "partly_explained"
    assert any("no phase of it was supplied" in n for n in d["limitations"])


def test_a_foam_is_named_from_moduli_alone():
    data = _moduli(noisy(spectra(zener_glove(paper_model())), seed=1, with_std=False), QUANTITIES)
    d = to_json(diagnose(data))
    assert [e["effect"] for e in d["left_out"]] == ["glove_viscoelasticity"], d["rejected"]
    assert d["verdict"] == "partly_explained"  # its phases were never seen
    unseen = [n for n in d["limitations"] if "no phase of it was supplied" in n]
    assert len(unseen) == 1 and "glove dynamic stiffness and transmissibility" in unseen[0]
    # the same foam with the stiffness's phase measured is confirmed
    some = _moduli(noisy(spectra(zener_glove(paper_model())), seed=1), ("transmissibility",))
    d = to_json(diagnose(some))
    assert [e["effect"] for e in d["left_out"]] == ["glove_viscoelasticity"]
    assert d["verdict"] == "explained", d["limitations"]

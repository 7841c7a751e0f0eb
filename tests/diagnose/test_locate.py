"""Noise estimation, mismatch location and attribution on synthetic cases with known answers."""

import numpy as np
import pytest

from app.diagnose import attribute, estimate_noise, locate, noise_level
from app.diagnose.evidence import evaluate, gather, normalised_residuals
from app.diagnose.locate import bands
from app.physics import Spectrum, apparent_mass, paper_model
from app.synthetic import make_dataset

MODEL = paper_model()
F = np.arange(10.0, 400.5, 1.0)


def noisy(values, quantity, sigma_mag, sigma_deg, seed, std=False):
    rng = np.random.default_rng(seed)
    factor = np.exp(
        sigma_mag * rng.standard_normal(values.size)
        + 1j * np.deg2rad(sigma_deg) * rng.standard_normal(values.size)
    )
    s = np.abs(values) * np.hypot(sigma_mag, np.deg2rad(sigma_deg)) if std else None
    return Spectrum(F, values * factor, quantity, std=s)


@pytest.mark.parametrize("seed", range(5))
def test_noise_estimate_recovers_known_levels(seed):
    s = noisy(apparent_mass(MODEL, F), "apparent_mass", 0.03, 2.0, seed)
    sm, sp = estimate_noise(s)
    assert sm == pytest.approx(0.03, rel=0.2)
    assert np.rad2deg(sp) == pytest.approx(2.0, rel=0.2)


def test_noise_from_std_column():
    s = noisy(apparent_mass(MODEL, F), "apparent_mass", 0.03, 0.0, 1, std=True)
    level = noise_level(s)
    assert level.source == "std" and level.understated == 1.0 and not level.warning("am")
    raw = 0.03 / np.sqrt(2) * np.abs(apparent_mass(MODEL, F)) / s.magnitude
    # the column's level, raised only where below its neighbours' median (by its own scatter)
    assert np.all(level.magnitude >= raw * (1 - 1e-12))
    assert np.median(level.magnitude / raw) == pytest.approx(1.0, abs=0.02)


def test_std_from_a_few_repeats_is_raised_where_chance_low():
    # a std from 3 repeats is sigma sqrt(chi2_2 / 2): a tenth of its values are below sigma / 3,
    # where a residual of 1 sigma would read as 3
    s = noisy(apparent_mass(MODEL, F), "apparent_mass", 0.03, 0.0, 2, std=True)
    chi = np.sqrt(np.random.default_rng(7).chisquare(2, F.size) / 2)
    repeats = Spectrum(F, s.values, "apparent_mass", std=s.std * chi)
    sigma = 0.03 / np.sqrt(2) * np.abs(apparent_mass(MODEL, F)) / s.magnitude
    assert np.mean(repeats.std / s.std < 1 / 3) > 0.05
    level = noise_level(repeats)
    assert np.mean(level.magnitude < sigma / 2) < 0.02
    assert np.median(level.magnitude / sigma) == pytest.approx(1.0, abs=0.25)


@pytest.mark.parametrize("factor", [1 / 3, 1 / 10])
def test_std_column_below_the_scatter_is_scaled_up_with_a_warning(factor):
    # a standard error of the mean of 9 or 100 repeats given for the spectrum's own noise
    s = noisy(apparent_mass(MODEL, F), "apparent_mass", 0.03, 1.5, 3, std=True)
    level = noise_level(Spectrum(F, s.values, "apparent_mass", std=s.std * factor))
    assert level.understated == pytest.approx(1 / factor, rel=0.25)
    sigma = np.hypot(0.03, np.deg2rad(1.5)) / np.sqrt(2)  # per part, of the complex std
    assert np.median(level.phase) == pytest.approx(sigma, rel=0.25)
    assert "std column is" in level.warning("test am")
    # a std column above the scatter (repeats that vary more than one record's noise) is kept
    over = noise_level(Spectrum(F, s.values, "apparent_mass", std=s.std * 3))
    assert over.understated == 1.0 and np.median(over.phase) == pytest.approx(3 * sigma, rel=0.1)


def _rounded(values, digits=None, step=None, phase_step_deg=None, parts=False):
    """Return `values` rounded as a table would be: the magnitude to `digits` significant
    digits or to `step`, or (`parts`) the real and imaginary parts to `step`; the phase to
    `phase_step_deg`."""
    if parts:
        return np.round(values.real / step) * step + 1j * np.round(values.imag / step) * step
    m = np.abs(values)
    if digits:
        e = 10.0 ** (np.floor(np.log10(m)) + 1 - digits)
        m = np.round(m / e) * e
    elif step:
        m = np.round(m / step) * step
    ph = np.angle(values, deg=True)
    if phase_step_deg:
        ph = np.round(ph / phase_step_deg) * phase_step_deg
    return m * np.exp(1j * np.deg2rad(ph))


def test_rounded_values_get_the_rounding_error_as_their_noise_with_a_warning():
    am = apparent_mass(MODEL, F)
    # two significant digits: the error is uniform over 10^(e - 1), sd step / sqrt(12)
    s = Spectrum(F, _rounded(am, digits=2, phase_step_deg=2.0), "apparent_mass")
    level = noise_level(s)
    step = 10.0 ** (np.floor(np.log10(s.magnitude)) - 1)
    expected = step / np.sqrt(12) / s.magnitude
    assert np.all(level.magnitude >= expected * (1 - 1e-9))
    assert np.all(level.phase >= np.deg2rad(2.0) / np.sqrt(12) * (1 - 1e-9))
    governed = expected > level.magnitude * (1 - 1e-9)
    assert np.mean(governed) > 0.5  # the scatter of a quantised smooth curve reads less
    warning = level.warning("am")
    assert "2 significant digits" in warning and "steps of 2 deg" in warning
    # real and imaginary parts to a fixed step: both parts of every point
    parts = Spectrum(F, _rounded(am, step=0.01, parts=True), "apparent_mass")
    level = noise_level(parts)
    floor = 0.01 / np.sqrt(12) / parts.magnitude
    assert np.all(level.magnitude >= floor * (1 - 1e-9))
    assert np.all(level.phase >= floor * (1 - 1e-9))
    assert "real parts to steps of 0.01" in level.warning("am")


def test_unrounded_or_finely_rounded_values_keep_their_scatter():
    s = noisy(apparent_mass(MODEL, F), "apparent_mass", 0.03, 2.0, 4)
    plain = noise_level(s)
    assert not plain.rounding and not plain.warning("am")
    # six significant digits (a CSV written with %g) are far below the noise: no change
    six = noise_level(Spectrum(F, _rounded(s.values, digits=6), "apparent_mass"))
    assert not six.rounding
    assert np.allclose(six.magnitude, plain.magnitude, rtol=1e-3)


def test_too_few_points_to_estimate_noise_is_refused():
    s = Spectrum(F[:5], apparent_mass(MODEL, F[:5]), "apparent_mass")
    with pytest.raises(ValueError, match="too few to estimate the noise"):
        estimate_noise(s)


def test_bands_cover_every_frequency_once():
    idx = np.concatenate(bands(F))
    np.testing.assert_array_equal(idx, np.arange(F.size))
    assert min(b.size for b in bands(F)) >= 4


def _residuals(data, model_values):
    ev = gather(data)
    return ev, normalised_residuals(ev, model_values)


def _data(am_values, ks_values=None):
    from app.physics import dynamic_stiffness

    ks = dynamic_stiffness(MODEL, F) if ks_values is None else ks_values
    return {
        "apparent_mass": noisy(am_values, "apparent_mass", 0.03, 2.0, 11),
        "dynamic_stiffness": noisy(ks, "dynamic_stiffness", 0.03, 2.0, 12),
    }


def test_model_within_noise_has_no_mismatch():
    hits = 0
    for seed in range(20):
        ds = make_dataset("none", seed)
        ev = gather(ds.data)
        clean = {q: s.values for q, s in ds.clean.items()}
        hits += bool(locate(ev, normalised_residuals(ev, clean)))
    assert hits <= 1  # false discovery rate 0.1 % per test set


def test_known_band_error_is_located_with_kind_size_and_band():
    am = apparent_mass(MODEL, F)
    bump = np.where((F >= 60) & (F <= 120), 1.15, 1.0)  # measured 15 % above the model
    data = _data(am * bump)
    ev, res = _residuals(
        data, {"apparent_mass": am, "dynamic_stiffness": data["dynamic_stiffness"].values}
    )
    found = [m for m in locate(ev, res) if m.quantity == "apparent_mass"]
    assert len(found) == 1
    m = found[0]
    assert m.kind == "magnitude_under"  # the model is below the measurement
    assert 50 <= m.f_low_hz <= 65 and 110 <= m.f_high_hz <= 135  # 1/6-octave resolution
    assert m.size == pytest.approx(1 - 1 / 1.15, abs=0.04)
    assert m.significance > 10


def test_phase_error_is_located_as_phase():
    am = apparent_mass(MODEL, F)
    data = _data(am * np.exp(-2j * np.pi * F * 2e-4))  # 0.2 ms delay: 14 deg at 200 Hz
    ev, res = _residuals(
        data, {"apparent_mass": am, "dynamic_stiffness": data["dynamic_stiffness"].values}
    )
    kinds = {m.kind for m in locate(ev, res) if m.quantity == "apparent_mass"}
    assert kinds == {"phase"}


@pytest.mark.parametrize(
    ("effect", "verdict"),
    [
        ("none", "none"),
        ("arm_inertia", "hand"),
        ("glove_viscoelasticity", "glove"),
        ("interface_mass", "coupling"),
    ],
)
def test_attribution_of_transmissibility_error(effect, verdict):
    # the base model at the truth's base parameters: any TR error is the concealed effect's
    seed = {"arm_inertia": 3, "glove_viscoelasticity": 1}.get(effect, 0)
    ds = make_dataset(effect, seed, with_std=True)
    ev = gather(ds.data)
    p = MODEL.resolve(ds.params)
    res = normalised_residuals(ev, evaluate(MODEL, ev, p))
    tr_mismatch = any(m.quantity == "transmissibility" for m in locate(ev, res))
    assert tr_mismatch == (effect != "none")
    assert attribute(ev, MODEL, p, tr_mismatch).verdict == verdict


def test_no_transmissibility_no_attribution():
    ds = make_dataset("none", 0, transmissibility_data=False)
    ev = gather(ds.data)
    assert attribute(ev, MODEL, MODEL.resolve(ds.params), False) is None


def test_noise_from_coherence_follows_bendat_and_piersol():
    # coherence dipping to 0.5 between 100 and 150 Hz; 40 averages; noise drawn at eps(f)
    g2 = np.where((F > 100) & (F < 150), 0.5, 0.98)
    eps = np.sqrt((1 - g2) / g2) / np.sqrt(2 * 40)
    rng = np.random.default_rng(4)
    am = apparent_mass(MODEL, F)
    values = am * np.exp(eps * rng.standard_normal(F.size) + 1j * eps * rng.standard_normal(F.size))
    known = Spectrum(F, values, "apparent_mass", coherence=g2, meta={"n_averages": 40})
    level = noise_level(known)
    assert level.source == "coherence"
    np.testing.assert_allclose(level.magnitude, np.maximum(eps, 0.005), rtol=1e-12)
    # without the number of averages the shape comes from the coherence, the scale from the data
    scaled = noise_level(Spectrum(F, values, "apparent_mass", coherence=g2))
    ratio = scaled.magnitude / np.maximum(eps, 0.005)
    assert np.median(ratio) == pytest.approx(1.0, abs=0.25)


def test_coherence_with_too_many_averages_stated_is_scaled_up_with_a_warning():
    # 10 independent averages stated as 40 (overlapping segments counted): the noise the
    # coherence gives is half the scatter; stated as 10 when 40 were taken, it is kept
    g2 = np.where((F > 100) & (F < 150), 0.5, 0.98)
    rng = np.random.default_rng(4)
    am = apparent_mass(MODEL, F)
    for n_true, n_stated, factor in [(10, 40, 2.0), (40, 10, 1.0)]:
        eps = np.sqrt((1 - g2) / g2) / np.sqrt(2 * n_true)
        noise = eps * rng.standard_normal(F.size) + 1j * eps * rng.standard_normal(F.size)
        measured = Spectrum(
            F, am * np.exp(noise), "apparent_mass", coherence=g2, meta={"n_averages": n_stated}
        )
        level = noise_level(measured)
        assert level.understated == pytest.approx(factor, rel=0.25)
        assert ("number of averages" in level.warning("am")) == (factor > 1)
        stated = np.maximum(np.sqrt((1 - g2) / g2) / np.sqrt(2 * n_stated), 0.005)
        assert np.median(level.magnitude / stated) == pytest.approx(factor, rel=0.25)


def test_local_noise_follows_noise_growing_with_frequency():
    sigma = 0.01 + 0.05 * (F - F[0]) / (F[-1] - F[0])  # 1 % at 10 Hz to 6 % at 400 Hz
    rng = np.random.default_rng(6)
    am = apparent_mass(MODEL, F)
    s = Spectrum(F, am * np.exp(sigma * rng.standard_normal(F.size)), "apparent_mass")
    level = noise_level(s)
    top, bottom = F > 300, F < 60
    assert np.median(level.magnitude[top] / sigma[top]) == pytest.approx(1.0, abs=0.3)
    assert np.median(level.magnitude[bottom]) < 0.5 * np.median(level.magnitude[top])


def test_outliers_are_flagged_and_do_not_make_a_band():
    am = apparent_mass(MODEL, F)
    data = _data(am)
    spoiled = data["apparent_mass"].values.copy()
    where = [50, 150, 300]
    spoiled[where] *= np.array([1.6, 0.5, 1.4 * np.exp(0.6j)])
    data["apparent_mass"] = Spectrum(F, spoiled, "apparent_mass")
    ev = gather(data)
    assert np.flatnonzero(~ev.keep["apparent_mass"]).tolist() == where
    assert any("outlying point" in w for w in ev.warnings)
    res = normalised_residuals(
        ev, {"apparent_mass": am, "dynamic_stiffness": data["dynamic_stiffness"].values}
    )
    assert locate(ev, res) == ()

"""H1/H2 estimation against known lumped systems, random error, mass cancellation, Wh r.m.s."""

import numpy as np
import pytest
import scipy.signal

from app.io import TimeHistory
from app.measure import (
    cross_spectra,
    effective_averages,
    low_coherence_bands,
    measure_spectrum,
    weighted_rms,
)
from app.physics import (
    apparent_mass,
    dynamic_stiffness,
    paper_model,
    transmissibility,
    wh_weighting,
)

FS = 1024.0
N = 65536  # 64 s


def _simulate(response, seed, input_noise=0.0, output_noise=0.0, band=(4.0, 400.0)):
    """Random acceleration a (flat in `band`) and y = response(f) * a, plus sensor noise.

    The product in the frequency domain of the whole record is the exact periodic steady state.
    Noise levels are standard deviations relative to the clean signals' r.m.s.
    """
    rng = np.random.default_rng(seed)
    f = np.fft.rfftfreq(N, 1 / FS)
    inside = (f >= band[0]) & (f <= band[1])
    spec = np.fft.rfft(rng.standard_normal(N)) * inside
    h = np.zeros(f.size, dtype=complex)
    h[inside] = response(f[inside])
    a = np.fft.irfft(spec, N)
    y = np.fft.irfft(spec * h, N)
    a_meas = a + input_noise * np.std(a) * rng.standard_normal(N)
    y_meas = y + output_noise * np.std(y) * rng.standard_normal(N)
    return a_meas, y_meas


def _history(a, y, output_unit="N"):
    return TimeHistory(FS, {"accel": a, "force": y}, {"accel": "m/s^2", "force": output_unit})


MODEL = paper_model()


def _am(f):
    return apparent_mass(MODEL, f)


def test_h1_recovers_a_known_apparent_mass_within_its_reported_std():
    a, y = _simulate(_am, seed=1, output_noise=0.03)
    result = measure_spectrum(
        _history(a, y), "apparent_mass", "accel", "force", 1.0, f_min_hz=8, f_max_hz=380
    )
    s = result.spectrum
    truth = _am(s.freq_hz)
    good = s.coherence > 0.95
    assert good.sum() > 150
    z = np.abs(s.values - truth)[good] / s.std[good]
    assert np.mean(z <= 2) > 0.95
    # the std is not inflated either: E|dH|^2 = std^2, so mean z^2 is about 1
    assert 0.6 < np.mean(z**2) < 1.5
    assert result.n_averages == 127 and 115 < result.n_effective < 127


def test_h2_and_h1_bracket_the_truth_with_input_noise():
    a, y = _simulate(_am, seed=2, input_noise=0.3, output_noise=0.005)
    h = _history(a, y)
    h1 = measure_spectrum(h, "apparent_mass", "accel", "force", 1.0, f_min_hz=8, f_max_hz=380)
    h2 = measure_spectrum(h, "apparent_mass", "accel", "force", 1.0, "H2", f_min_hz=8, f_max_hz=380)
    truth = np.abs(_am(h1.spectrum.freq_hz))
    r1, r2 = h1.spectrum.magnitude / truth, h2.spectrum.magnitude / truth
    # H1 is biased low by the input noise-to-signal ratio of the spectral densities: the noise
    # (0.3 of the r.m.s.) is white to 512 Hz, the signal flat over 4-400 Hz ...
    np.testing.assert_allclose(np.median(r1), 1 / (1 + 0.09 * 396 / 512), rtol=0.01)
    # ... H2 is not (only the output noise, 0.5 %, biases it, upwards)
    assert 0.99 < np.median(r2) < 1.02
    bracket = (r1 < 1) & (h2.spectrum.magnitude + 2 * h2.spectrum.std > truth)
    assert np.mean(bracket) > 0.95
    assert np.mean(r1 < r2) == 1.0


def test_mass_cancellation_removes_a_known_adapter_mass():
    adapter = 0.0123

    def loaded(f):
        return _am(f) + adapter

    a, y = _simulate(loaded, seed=3, output_noise=0.05)
    rec = _history(a, y)
    raw = measure_spectrum(rec, "apparent_mass", "accel", "force", 1.0, f_min_hz=8, f_max_hz=380)
    cut = measure_spectrum(
        rec,
        "apparent_mass",
        "accel",
        "force",
        1.0,
        cancel_mass_kg=adapter,
        f_min_hz=8,
        f_max_hz=380,
    )
    truth = _am(cut.spectrum.freq_hz)
    assert np.median(np.abs(raw.spectrum.values - truth)) == pytest.approx(adapter, rel=0.05)
    assert np.mean(np.abs(cut.spectrum.values - truth) <= 2 * cut.spectrum.std) > 0.95
    # an empty-rig recording (the adapter alone) does the same, as a complex function
    ea, ey = _simulate(lambda f: np.full(f.size, adapter, complex), seed=4, output_noise=0.05)
    rig = measure_spectrum(
        rec,
        "apparent_mass",
        "accel",
        "force",
        1.0,
        empty_rig=_history(ea, ey),
        f_min_hz=8,
        f_max_hz=380,
    )
    assert np.mean(np.abs(rig.spectrum.values - truth) <= 2 * rig.spectrum.std) > 0.95
    assert rig.cancelled_mass_kg == 0


def test_dynamic_stiffness_from_force_and_acceleration_or_displacement():
    def k_over_a(f):  # force per acceleration of a glove sample: F/a = -K / omega^2
        return -dynamic_stiffness(MODEL, f) / (2 * np.pi * f) ** 2

    a, y = _simulate(k_over_a, seed=5, output_noise=0.05)
    rec = _history(a, y)
    k = measure_spectrum(rec, "dynamic_stiffness", "accel", "force", 1.0, f_min_hz=8, f_max_hz=380)
    truth = dynamic_stiffness(MODEL, k.spectrum.freq_hz)
    assert np.mean(np.abs(k.spectrum.values - truth) <= 2 * k.spectrum.std) > 0.95
    # the same with a displacement channel (in mm): x = a / (i omega)^2
    spec = np.fft.rfft(a)
    w = 2 * np.pi * np.fft.rfftfreq(N, 1 / FS)
    w[0] = 1.0
    x_mm = 1e3 * np.fft.irfft(spec / (1j * w) ** 2, N)
    disp = TimeHistory(FS, {"disp": x_mm, "force": y}, {"disp": "mm", "force": "N"})
    kd = measure_spectrum(disp, "dynamic_stiffness", "disp", "force", 1.0, f_min_hz=8, f_max_hz=380)
    assert np.mean(np.abs(kd.spectrum.values - truth) <= 2 * kd.spectrum.std) > 0.95
    assert kd.weighted_rms == pytest.approx(k.weighted_rms, rel=1e-3)


def test_transmissibility_motion_over_motion():
    def tr(f):
        return transmissibility(MODEL, f)

    a, y = _simulate(tr, seed=6, output_noise=0.05)
    rec = TimeHistory(FS, {"plate": a, "palm": y}, {"plate": "m/s^2", "palm": "m/s^2"})
    s = measure_spectrum(
        rec, "transmissibility", "plate", "palm", 1.0, f_min_hz=8, f_max_hz=380
    ).spectrum
    assert np.mean(np.abs(s.values - tr(s.freq_hz)) <= 2 * s.std) > 0.95
    with pytest.raises(ValueError, match="not to transmissibility"):
        measure_spectrum(rec, "transmissibility", "plate", "palm", cancel_mass_kg=0.01)


def test_weighted_rms_of_a_sine_is_its_rms_times_wh():
    t = np.arange(int(8 * FS)) / FS
    a = 5.0 * np.sin(2 * np.pi * 80.0 * t)
    aw, rms = weighted_rms(a, FS)
    assert rms == pytest.approx(5 / np.sqrt(2), rel=1e-3)
    assert aw == pytest.approx(5 / np.sqrt(2) * abs(wh_weighting(80.0)[0]), rel=5e-3)


def test_effective_averages_of_overlapped_hann_segments():
    w = scipy.signal.get_window("hann", 1024)
    assert effective_averages(w, 1024, 10) == 10  # no overlap: independent
    # Hann at 50 %: rho_1 = 1/6 (Welch 1967)
    assert effective_averages(w, 512, 10) == pytest.approx(10 / (1 + 2 * 0.9 / 36))


def test_cross_spectra_use_conj_x_times_y():
    a, y = _simulate(lambda f: np.exp(-2j * np.pi * f * 0.001), seed=7)  # a 1 ms delay
    cs = cross_spectra(a, y, FS, 2.0, f_min_hz=10, f_max_hz=300)
    np.testing.assert_allclose(cs.h1, np.exp(-2j * np.pi * cs.freq_hz * 0.001), atol=1e-2)
    np.testing.assert_allclose(cs.coherence, 1, atol=1e-3)


def test_low_coherence_bands():
    f = np.arange(1.0, 11.0)
    coh = np.array([0.5, 0.95, 0.95, 0.2, 0.3, 0.99, 0.99, 0.99, 0.1, 0.1])
    assert low_coherence_bands(f, coh) == ((1.0, 1.0), (4.0, 5.0), (9.0, 10.0))
    assert low_coherence_bands(f, np.ones(10)) == ()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(kind="mass"), "kind 'mass'"),
        (dict(estimator="H3"), "estimator 'H3'"),
        (dict(input="disp"), "no channel 'disp'"),
        (dict(resolution_hz=0.001), "needs segments of"),
        (dict(resolution_hz=-1), "positive frequency step"),
        (dict(cancel_mass_kg=-0.1), "cancel_mass_kg"),
        (dict(f_max_hz=600), "below the Nyquist"),
        (dict(input_motion="jerk"), "input_motion 'jerk'"),
    ],
)
def test_bad_requests_are_value_errors(kwargs, message):
    a, y = _simulate(_am, seed=8)
    args = {"kind": "apparent_mass", "input": "accel", "output": "force", **kwargs}
    with pytest.raises(ValueError, match=message):
        measure_spectrum(_history(a[:8192], y[:8192]), **args)


def test_a_dead_channel_is_refused():
    a, y = _simulate(_am, seed=8)
    with pytest.raises(ValueError, match="no power at 1 Hz"):
        measure_spectrum(_history(a, 0 * y), "apparent_mass", "accel", "force", 1.0)


def test_channel_units_are_checked():
    a, y = _simulate(_am, seed=9)
    with pytest.raises(ValueError, match="unit 'V'"):
        measure_spectrum(_history(a, y, "V"), "apparent_mass", "accel", "force")
    rec = TimeHistory(FS, {"accel": a, "force": y}, {"accel": "m/s", "force": "N"})
    with pytest.raises(ValueError, match="not a acceleration|which is not"):
        measure_spectrum(rec, "apparent_mass", "accel", "force", input_motion="acceleration")

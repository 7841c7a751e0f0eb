"""The mechanical-impedance model: glove transmissibility from any apparent mass and stiffness.

For a massless glove of dynamic stiffness ``K_g`` pressed on a hand of apparent mass ``M_ap``,
force balance at the palm gives ``TR = K_g / (K_g - omega^2 (M_ap + m_i))``, ``m_i`` any mass
between glove and palm (palm adapter, glove material). With the model's own ``M_ap`` and ``K_g``
this is identical to the coupled model; with measured spectra it is the mechanical-impedance
model the paper compares against (its refs. 4, 5).

Measured spectra rarely share a grid. They are interpolated in modulus and phase: log-modulus and
unwrapped phase, both linear in log-frequency. Interpolating real and imaginary parts linearly
cuts the chord across a rotating phasor and dents the modulus between samples near a resonance
(by up to 1 - cos(dphi / 2) for a phase step dphi); modulus/phase interpolation keeps the modulus
between its neighbours and the phase monotone where it is. Nothing is extrapolated.
"""

from __future__ import annotations

import numpy as np

from .params import check_freq_hz
from .spectrum import Spectrum

__all__ = ["common_grid", "impedance_transmissibility", "interpolate"]


def interpolate(spectrum: Spectrum, freq_hz) -> Spectrum:
    """Return `spectrum` interpolated onto `freq_hz` (modulus/phase in log-frequency).

    Parameters
    ----------
    spectrum : Spectrum
        Source spectrum.
    freq_hz : array_like
        Target frequency [Hz]; must lie within the spectrum's range.
    """
    f = check_freq_hz(freq_hz)
    lo, hi = spectrum.freq_hz[0], spectrum.freq_hz[-1]
    tol = 1e-9 * hi
    if f[0] < lo - tol or f[-1] > hi + tol:
        raise ValueError(
            f"cannot interpolate {spectrum.name or spectrum.quantity} onto "
            f"{f[0]:g}-{f[-1]:g} Hz: it covers only {lo:g}-{hi:g} Hz (no extrapolation)"
        )
    if spectrum.freq_hz.size == f.size and np.allclose(spectrum.freq_hz, f, rtol=1e-12):
        return spectrum
    x, xq = np.log(spectrum.freq_hz), np.log(np.clip(f, lo, hi))
    mag = np.abs(spectrum.values)
    tiny = np.finfo(float).tiny
    log_mag = np.interp(xq, x, np.log(np.maximum(mag, tiny)))
    phase = np.interp(xq, x, np.unwrap(np.angle(spectrum.values)))
    values = np.exp(log_mag + 1j * phase)
    std = None if spectrum.std is None else np.interp(xq, x, spectrum.std)
    coh = None if spectrum.coherence is None else np.interp(xq, x, spectrum.coherence)
    return Spectrum(
        f, values, spectrum.quantity, spectrum.unit, std, coh, spectrum.name, dict(spectrum.meta),
        spectrum.phase_known,
    )  # fmt: skip


def common_grid(*spectra: Spectrum) -> np.ndarray:
    """Return the first spectrum's frequencies that lie inside every spectrum's range [Hz]."""
    lo = max(s.freq_hz[0] for s in spectra)
    hi = min(s.freq_hz[-1] for s in spectra)
    if lo >= hi:
        names = ", ".join(s.name or s.quantity for s in spectra)
        raise ValueError(f"the spectra {names} share no frequency range")
    f = spectra[0].freq_hz
    return f[(f >= lo) & (f <= hi)]


def impedance_transmissibility(
    apparent_mass: Spectrum,
    dynamic_stiffness: Spectrum,
    freq_hz=None,
    added_mass_kg: float = 0.0,
) -> Spectrum:
    """Return TR = K_g / (K_g - omega^2 (M_ap + m_i)) on a common grid.

    Parameters
    ----------
    apparent_mass : Spectrum
        Apparent mass at the palm [kg], measured or modelled.
    dynamic_stiffness : Spectrum
        Glove dynamic stiffness [N/m], measured or modelled.
    freq_hz : array_like, optional
        Output grid [Hz]; default the apparent-mass frequencies inside both ranges.
    added_mass_kg : float
        Mass between glove and palm [kg].
    """
    if apparent_mass.quantity != "apparent_mass":
        raise ValueError(f"expected an apparent_mass spectrum, got {apparent_mass.quantity}")
    if dynamic_stiffness.quantity != "dynamic_stiffness":
        raise ValueError(f"expected a dynamic_stiffness spectrum, got {dynamic_stiffness.quantity}")
    if not np.isfinite(added_mass_kg) or added_mass_kg < 0:
        raise ValueError(f"added_mass_kg = {added_mass_kg!r} must be a finite mass >= 0")
    for s in (apparent_mass, dynamic_stiffness):
        if not s.phase_known:
            raise ValueError(
                f"{s.name or s.quantity} is magnitude only: the mechanical-impedance "
                "transmissibility combines complex values and needs its phase"
            )
    f = common_grid(apparent_mass, dynamic_stiffness) if freq_hz is None else freq_hz
    m = interpolate(apparent_mass, f)
    k = interpolate(dynamic_stiffness, m.freq_hz)
    w2 = (2 * np.pi * m.freq_hz) ** 2
    tr = k.values / (k.values - w2 * (m.values + added_mass_kg))
    return Spectrum(m.freq_hz, tr, "transmissibility", name="mechanical-impedance model")

"""Noise levels of measured spectra: from ``std`` when given, else estimated from the data.

Residuals are taken in the log domain, ``log(model / measured) = d ln|.| + i d phase``: the real
part is the relative magnitude error, the imaginary part the phase error [rad]. Each part is
normalised by its own noise level.

With a ``std`` column (standard deviation of the complex value, circular noise) the relative
noise of each part is ``std / (|measured| sqrt 2)``.

Without one, the noise is estimated from the scatter of the data about a smooth curve: the
fourth divided difference of ``log(values)`` (log modulus and unwrapped phase, separately) over
five neighbouring frequencies annihilates any cubic, so on a grid fine enough to resolve the
resonances it is pure noise, with variance ``sigma^2 * sum(w^2)`` for the difference weights
``w``. The scale is the median absolute deviation (times 1.4826) of the normalised differences,
robust against the few differences that straddle a sharp resonance. The estimate is one level
per quantity and part (a constant relative noise, as for magnitude noise in per cent and phase
noise in degrees).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.physics import Spectrum

__all__ = ["NoiseLevel", "estimate_noise", "noise_level"]

#: Floor on the relative noise, so that perfectly clean data still give finite residuals.
NOISE_FLOOR = 1e-4


@dataclass(frozen=True)
class NoiseLevel:
    """Relative noise of one spectrum, per frequency.

    Attributes
    ----------
    magnitude : ndarray
        Standard deviation of ``ln|values|`` [1] (relative magnitude noise).
    phase : ndarray
        Standard deviation of the phase [rad].
    source : str
        ``"std"`` (from the data's std column) or ``"estimated"``.
    """

    magnitude: np.ndarray
    phase: np.ndarray
    source: str


def _difference_weights(x: np.ndarray, order: int) -> np.ndarray:
    """Return the divided-difference weights of every window of ``order + 1`` points."""
    n = x.size - order
    windows = np.lib.stride_tricks.sliding_window_view(x, order + 1)
    w = np.empty((n, order + 1))
    for j in range(order + 1):
        others = np.delete(windows, j, axis=1)
        w[:, j] = 1.0 / np.prod(windows[:, [j]] - others, axis=1)
    return w


def estimate_noise(spectrum: Spectrum) -> tuple[float, float]:
    """Return ``(sigma_magnitude, sigma_phase_rad)`` estimated from the data's scatter.

    Parameters
    ----------
    spectrum : Spectrum
        Measured spectrum, at least 8 frequencies.
    """
    n = spectrum.freq_hz.size
    if n < 8:
        raise ValueError(
            f"{spectrum.name or spectrum.quantity}: {n} frequencies are too few to estimate the "
            "noise; give a std column"
        )
    x = np.log(spectrum.freq_hz)
    z = np.log(np.maximum(spectrum.magnitude, np.finfo(float).tiny))
    phase = np.unwrap(np.angle(spectrum.values))
    w = _difference_weights(x, 4)
    norm = np.sqrt(np.sum(w**2, axis=1))
    out = []
    for part in (z, phase):
        d = np.sum(w * np.lib.stride_tricks.sliding_window_view(part, 5), axis=1) / norm
        out.append(max(1.4826 * float(np.median(np.abs(d - np.median(d)))), NOISE_FLOOR))
    return out[0], out[1]


def noise_level(spectrum: Spectrum) -> NoiseLevel:
    """Return the relative noise of `spectrum`: from its ``std`` or estimated (see module)."""
    if spectrum.std is not None:
        rel = spectrum.std / np.maximum(spectrum.magnitude, np.finfo(float).tiny) / np.sqrt(2)
        rel = np.maximum(rel, NOISE_FLOOR)
        return NoiseLevel(rel, rel, "std")
    sm, sp = estimate_noise(spectrum)
    n = spectrum.freq_hz.size
    return NoiseLevel(np.full(n, sm), np.full(n, sp), "estimated")

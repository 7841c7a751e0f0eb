"""Measured spectra with their noise and outliers; normalised log-domain residuals of a model."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from app.calibrate import check_spectra, log_residuals
from app.physics import (
    QUANTITIES,
    Model,
    Spectrum,
    apparent_mass,
    dynamic_stiffness,
    transmissibility,
)

from .noise import NoiseLevel, noise_level, outliers

__all__ = ["LABELS", "MODEL_FUNCTIONS", "Evidence", "evaluate", "gather", "normalised_residuals"]

#: The model function of each quantity.
MODEL_FUNCTIONS = {
    "apparent_mass": apparent_mass,
    "dynamic_stiffness": dynamic_stiffness,
    "transmissibility": transmissibility,
}

#: Quantity names in words.
LABELS = {
    "apparent_mass": "apparent mass",
    "dynamic_stiffness": "glove dynamic stiffness",
    "transmissibility": "transmissibility",
}


@dataclass(frozen=True)
class Evidence:
    """The supplied measurements, their noise and outliers, in the fixed order of `QUANTITIES`.

    Attributes
    ----------
    spectra : dict
        ``{quantity: Spectrum}`` as supplied (any non-empty subset of the three).
    noise : dict
        ``{quantity: NoiseLevel}``.
    keep : dict
        ``{quantity: bool array}``: False at outlying points, which take no part in any fit
        or test.
    warnings : tuple of str
        What the reader should know about the data (noise floor, outliers).
    """

    spectra: dict[str, Spectrum]
    noise: dict[str, NoiseLevel]
    keep: dict[str, np.ndarray]
    warnings: tuple[str, ...] = ()


def gather(data: Mapping[str, Spectrum]) -> Evidence:
    """Check the supplied spectra and attach their noise levels and outlier masks.

    Parameters
    ----------
    data : mapping
        ``{quantity: Spectrum}``: any non-empty subset of apparent mass, dynamic stiffness and
        transmissibility.
    """
    data = check_spectra(
        data,
        empty="the diagnosis needs at least one measured spectrum: an apparent mass, a dynamic "
        "stiffness or a transmissibility",
    )
    for quantity, spectrum in data.items():
        if np.any(spectrum.magnitude == 0):
            f = spectrum.freq_hz[np.flatnonzero(spectrum.magnitude == 0)[0]]
            raise ValueError(f"{quantity}: measured values must be non-zero (zero at {f:g} Hz)")
    spectra = {q: data[q] for q in QUANTITIES if q in data}
    noise, keep, warnings = {}, {}, []
    for q, s in spectra.items():
        label = s.name or LABELS[q]
        level = noise_level(s)
        flagged = outliers(s, level)
        noise[q], keep[q] = level, ~flagged
        if not s.phase_known:
            warnings.append(
                f"{label}: magnitude only (no phase was supplied): the model is compared with "
                "it in modulus alone, and what changes only a phase (a delay) cannot show in it"
            )
        if level.warning(label):
            warnings.append(level.warning(label))
        if flagged.any():
            where = ", ".join(f"{f:.4g}" for f in s.freq_hz[flagged])
            warnings.append(
                f"{label}: {int(flagged.sum())} outlying point(s) left out of every fit and "
                f"test, at {where} Hz"
            )
    return Evidence(spectra, noise, keep, tuple(warnings))


def evaluate(model: Model, evidence: Evidence, params) -> dict[str, np.ndarray]:
    """Return the model's values at every measured frequency, ``{quantity: (..., nf)}``."""
    return {q: MODEL_FUNCTIONS[q](model, s.freq_hz, params) for q, s in evidence.spectra.items()}


def normalised_residuals(evidence: Evidence, predicted: Mapping[str, np.ndarray]) -> dict:
    """Return ``{quantity: complex residual}``: ``ln|model/measured| / sigma_m + i dphi / sigma_p``.

    The real part is the relative magnitude error, the imaginary part the phase error, each in
    units of its noise standard deviation (so both are standard normal where the model is
    right); zero at outlying points, and the phase error zero where the phase was not measured
    (the model's moduli compared: `Spectrum.as_measured`).
    """
    out = {}
    for q, values in predicted.items():
        spectrum, noise = evidence.spectra[q], evidence.noise[q]
        # the calibration's log residual (`app.calibrate.log_residuals`), so that fits and
        # tests agree; the noise levels are already floored (`app.diagnose.noise`)
        out[q] = log_residuals(
            spectrum.as_measured(values), spectrum.values, noise.magnitude, noise.phase
        )
        out[q] = out[q] * evidence.keep[q]
    return out

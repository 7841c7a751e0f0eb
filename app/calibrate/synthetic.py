"""Synthetic measured spectra: a model's response with seeded magnitude and phase noise."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from app.physics import Model, Spectrum

from .problem import PREDICTORS

__all__ = ["synthetic_spectrum"]


def synthetic_spectrum(
    model: Model,
    quantity: str,
    freq_hz,
    params: Mapping[str, float] | None = None,
    magnitude_noise: float = 0.03,
    phase_noise_deg: float = 2.0,
    seed: int = 0,
    with_std: bool = False,
) -> Spectrum:
    """Return the model's spectrum times ``(1 + e_m) exp(i e_p)`` with Gaussian ``e_m, e_p``.

    Parameters
    ----------
    model : Model
        Model generating the truth.
    quantity : str
        ``apparent_mass``, ``dynamic_stiffness`` or ``transmissibility``.
    freq_hz : array_like
        Frequency [Hz].
    params : mapping, optional
        True parameter values over the defaults.
    magnitude_noise : float
        Standard deviation of the relative magnitude error [1].
    phase_noise_deg : float
        Standard deviation of the phase error [deg].
    seed : int
        Seed of the noise.
    with_std : bool
        Attach ``std``, the standard deviation of the complex value,
        ``|truth| sqrt(magnitude_noise^2 + phase_noise^2)`` (phase in rad, first order).
    """
    if quantity not in PREDICTORS:
        raise ValueError(f"quantity {quantity!r} is not one of {', '.join(PREDICTORS)}")
    f = np.asarray(freq_hz, dtype=float)
    truth = PREDICTORS[quantity](model, f, params)
    rng = np.random.default_rng(seed)
    phase_sd = np.deg2rad(phase_noise_deg)
    noise = (1 + magnitude_noise * rng.standard_normal(f.size)) * np.exp(
        1j * phase_sd * rng.standard_normal(f.size)
    )
    std = np.abs(truth) * np.hypot(magnitude_noise, phase_sd) if with_std else None
    return Spectrum(f, truth * noise, quantity, std=std, name=f"synthetic {quantity} seed {seed}")

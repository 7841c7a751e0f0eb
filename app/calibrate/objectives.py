"""Calibration objectives: the paper's eq. 7 / eq. 8 and the relative complex default.

An objective turns model values and one measured spectrum into a vector of real residuals; the
calibration minimises the sum of their squares.

``default``
    The complex residual relative to the measured value, ``(model - measured) / |measured|``,
    real and imaginary parts. When the spectrum carries a ``std`` (standard deviation of the
    complex value) the residual is ``(model - measured) / (std / sqrt(2))`` instead, so that each
    real component has unit variance and the sum of squares is chi^2. Why it is better than the
    paper's: it is scale-free across frequency (a 5 % miss at 200 Hz, where the apparent mass is
    small, counts as much as a 5 % miss at the 12 Hz peak), it weighs magnitude and phase
    consistently through one complex number (no arbitrary 0.25 between kilograms and radians),
    it has no branch cut (no 2 pi jumps of ``angle``), and with ``std`` it is the maximum-
    likelihood objective, which makes the covariance and chi^2 / nu meaningful.
``paper``
    Exactly the paper's sums. Apparent mass (eq. 7):
    ``E = sum (|m_p| - |m_m|)^2 + 0.25 * sum (angle(m_p) - angle(m_m))^2`` (angles in radians,
    as MATLAB's ``angle``); dynamic stiffness (eq. 8):
    ``E = sum (Re d_p - Re d_m)^2 + sum (Im d_p - Im d_m)^2``. The paper did not fit the
    transmissibility; it is treated like the apparent mass (eq. 7 form). The residuals are
    ``|.|`` differences and ``0.5 * angle`` differences, so that their sum of squares is E.
"""

from __future__ import annotations

import numpy as np

__all__ = ["OBJECTIVES", "residual_scale", "residuals"]

#: Objective names accepted by `app.calibrate.calibrate`.
OBJECTIVES: tuple[str, ...] = ("default", "paper")


def residual_scale(objective: str, freq_hz, measured, std, label: str):
    """Return the divisor of the complex residual for the ``default`` objective.

    Parameters
    ----------
    objective : str
        ``default`` or ``paper`` (``paper`` returns None: no scaling).
    freq_hz : ndarray
        Frequency [Hz], for error messages.
    measured : ndarray
        Measured complex values [unit of the quantity].
    std : ndarray or None
        Standard deviation of the complex values [same unit].
    label : str
        Name of the spectrum, for error messages.
    """
    if objective == "paper":
        return None
    if std is not None:
        if np.any(std <= 0):
            i = int(np.flatnonzero(std <= 0)[0])
            raise ValueError(
                f"{label}: std = {float(std[i]):g} at {float(freq_hz[i]):g} Hz in the band; "
                "std must be > 0"
            )
        return std / np.sqrt(2.0)
    scale = np.abs(measured)
    if np.any(scale == 0):
        i = int(np.flatnonzero(scale == 0)[0])
        raise ValueError(
            f"{label}: the measured value at {float(freq_hz[i]):g} Hz is zero; the relative "
            "objective needs non-zero values (use objective='paper' or narrow the band)"
        )
    return scale


def residuals(
    objective: str, quantity: str, model: np.ndarray, measured: np.ndarray, scale
) -> np.ndarray:
    """Return the real residual vectors, shape ``(..., 2 nf)``.

    Parameters
    ----------
    objective : str
        ``default`` or ``paper``.
    quantity : str
        ``apparent_mass``, ``dynamic_stiffness`` or ``transmissibility``.
    model : ndarray
        Model values, shape ``(..., nf)``, complex.
    measured : ndarray
        Measured values, shape ``(nf,)``, complex.
    scale : ndarray or None
        From `residual_scale`.
    """
    if objective == "default":
        r = (model - measured) / scale
        return np.concatenate([r.real, r.imag], axis=-1)
    if quantity == "dynamic_stiffness":  # eq. 8
        d = model - measured
        return np.concatenate([d.real, d.imag], axis=-1)
    # eq. 7: modulus difference, and 0.5 * angle difference (squared: 0.25 * ...)
    return np.concatenate(
        [np.abs(model) - np.abs(measured), 0.5 * (np.angle(model) - np.angle(measured))], axis=-1
    )

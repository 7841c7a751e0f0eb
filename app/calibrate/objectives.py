"""Calibration objectives: relative complex (default), the paper's eq. 7 / 8, noise-normalised.

An objective turns model values and one measured spectrum into a vector of real residuals; the
calibration minimises the sum of their squares.

``default`` (relative)
    The complex residual relative to the measured value, ``(model - measured) / |measured|``,
    real and imaginary parts. When the spectrum carries a ``std`` (standard deviation of the
    complex value) the residual is ``(model - measured) / (std / sqrt(2))`` instead, so that each
    real component has unit variance and the sum of squares is chi^2. Why it is better than the
    paper's: it is scale-free across frequency (a 5 % miss at 200 Hz, where the apparent mass is
    small, counts as much as a 5 % miss at the 12 Hz peak), it weighs magnitude and phase
    consistently through one complex number (no arbitrary 0.25 between kilograms and radians),
    it has no branch cut (no 2 pi jumps of ``angle``), and with ``std`` it is the maximum-
    likelihood objective, which makes the covariance and chi^2 / nu meaningful. Without a
    ``std`` the residual variance comes from the fit (``cost / dof``), but at least that of
    noise at the floor (`Objective.floor_variance`), with a warning.
``paper``
    Exactly the paper's sums. Apparent mass (eq. 7):
    ``E = sum (|m_p| - |m_m|)^2 + 0.25 * sum (angle(m_p) - angle(m_m))^2`` (angles in radians,
    as MATLAB's ``angle``); dynamic stiffness (eq. 8):
    ``E = sum (Re d_p - Re d_m)^2 + sum (Im d_p - Im d_m)^2``. The paper did not fit the
    transmissibility; it is treated like the apparent mass (eq. 7 form). The residuals are
    ``|.|`` differences and ``0.5 * angle`` differences, so that their sum of squares is E.
``noise``
    Noise-normalised in the log domain: ``ln|model / measured| / sigma_m`` and
    ``angle(model / measured) / sigma_p``, with a separate relative magnitude noise ``sigma_m``
    [1] and phase noise ``sigma_p`` [rad] per quantity and frequency (given, or from the
    ``std`` column as ``std / (|measured| sqrt 2)`` for both). Both parts are standard normal
    where the model is right, so the cost is chi^2. Each noise level is at least the floor
    (`NOISE_FLOOR_MAGNITUDE`, `NOISE_FLOOR_PHASE_RAD` unless given): noise-free input (a
    curve digitised from a paper, or computed from a published model) then gets a finite
    chi-square and finite intervals instead of zero-width ones.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "NOISE_FLOOR_MAGNITUDE",
    "NOISE_FLOOR_PHASE_RAD",
    "OBJECTIVES",
    "Objective",
    "log_residuals",
]

#: Objective names (`Objective.name`).
OBJECTIVES: tuple[str, ...] = ("default", "paper", "noise")
#: Smallest relative magnitude noise of the ``noise`` objective [1] (0.5 %): about the
#: reading precision of a curve digitised from a published figure, and the calibration
#: accuracy of a good laboratory transducer.
NOISE_FLOOR_MAGNITUDE = 0.005
#: Smallest phase noise of the ``noise`` objective [rad] (about 0.3 degrees: the phase of
#: the same 0.5 % as a complex error).
NOISE_FLOOR_PHASE_RAD = 5e-3
#: Residual given to a model value whose log ratio to the data is not finite (zero or NaN).
_NOT_FINITE = 50.0


def log_residuals(model, measured, sigma_magnitude, sigma_phase) -> np.ndarray:
    """Return the complex noise-normalised log residual ``ln(model / measured)`` per noise.

    Parameters
    ----------
    model : ndarray
        Model values, shape ``(..., nf)``, complex.
    measured : ndarray
        Measured values, shape ``(nf,)``, complex, non-zero.
    sigma_magnitude : ndarray
        Relative magnitude noise (standard deviation of ``ln|measured|``) [1].
    sigma_phase : ndarray
        Phase noise [rad].

    Returns
    -------
    ndarray
        ``ln|model / measured| / sigma_magnitude + i angle(model / measured) / sigma_phase``;
        where the ratio is zero or not finite, ``50`` (in noise units) instead.
    """
    # the modulus and the angle of the ratio, not its complex log: the same numbers (a complex
    # log is the log of the modulus and the angle), in a third of the time
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ratio = model / measured
        magnitude = np.log(np.abs(ratio))
    phase = np.angle(ratio)
    finite = np.isfinite(magnitude) & np.isfinite(phase)
    return (
        np.where(finite, magnitude, _NOT_FINITE) / sigma_magnitude
        + 1j * np.where(finite, phase, 0.0) / sigma_phase
    )


def _first_bad(bad: np.ndarray, freq_hz) -> tuple[int, float]:
    i = int(np.flatnonzero(bad)[0])
    return i, float(np.asarray(freq_hz)[i])


@dataclass(frozen=True)
class Objective:
    """How model values and a measured spectrum become real residuals.

    Parameters
    ----------
    name : str
        ``default`` (relative complex), ``paper`` (eq. 7 / 8) or ``noise`` (module docstring).
    noise : mapping, optional
        For ``noise``: ``{quantity: (sigma_magnitude, sigma_phase)}`` [1, rad], scalars or
        arrays on the quantity's full data grid. A quantity without an entry takes its noise
        from the spectrum's ``std`` column.
    floor : (float, float)
        Smallest ``(sigma_magnitude, sigma_phase)`` of the ``noise`` objective [1, rad].
    """

    name: str = "default"
    noise: Mapping[str, tuple] | None = field(default=None, compare=False)
    floor: tuple[float, float] = (NOISE_FLOOR_MAGNITUDE, NOISE_FLOOR_PHASE_RAD)

    def __post_init__(self) -> None:
        if self.name not in OBJECTIVES:
            raise ValueError(f"objective {self.name!r} is not one of {', '.join(OBJECTIVES)}")
        if self.noise is not None and self.name != "noise":
            raise ValueError(f"objective {self.name!r} takes no noise levels (only 'noise' does)")
        if not all(np.isfinite(v) and v > 0 for v in self.floor):
            raise ValueError(f"noise floor {self.floor!r} must be two positive numbers")

    @property
    def floor_variance(self) -> float:
        """Variance of a real part of the ``default`` residual at the noise floor [1].

        A relative magnitude error ``e_m`` and a phase error ``e_p`` make the relative complex
        residual ``e_m + i e_p`` (rotated), so each real part has ``(e_m^2 + e_p^2) / 2``.
        """
        return (self.floor[0] ** 2 + self.floor[1] ** 2) / 2

    def standardised(self, spectra: Mapping) -> bool:
        """Whether the residuals have unit variance (their sum of squares is chi^2).

        Parameters
        ----------
        spectra : mapping
            ``{quantity: Spectrum}`` fitted.
        """
        if self.name == "noise":
            return True
        return self.name == "default" and all(s.std is not None for s in spectra.values())

    def scale(self, quantity: str, spectrum, index: np.ndarray):
        """Return what `residuals` divides by for the points `index` of `spectrum`.

        Parameters
        ----------
        quantity : str
            Measured quantity.
        spectrum : Spectrum
            The measured spectrum (full grid).
        index : ndarray of int
            The points fitted.

        Returns
        -------
        None (``paper``), an array (``default``) or a pair of arrays (``noise``).
        """
        label = spectrum.name or quantity
        f, values = spectrum.freq_hz[index], spectrum.values[index]
        std = None if spectrum.std is None else spectrum.std[index]
        if self.name == "paper":
            return None
        if self.name == "default" and std is not None and np.any(std <= 0):
            i, at = _first_bad(std <= 0, f)
            raise ValueError(
                f"{label}: std = {float(std[i]):g} at {at:g} Hz in the band; std must be > 0"
            )
        magnitude = np.abs(values)
        if np.any(magnitude == 0):
            _, at = _first_bad(magnitude == 0, f)
            raise ValueError(
                f"{label}: the measured value at {at:g} Hz is zero; the {self.name} objective "
                "needs non-zero values (use objective='paper' or narrow the band)"
            )
        part_std = None if std is None else spectrum.part_std[index]
        if self.name == "default":
            return magnitude if std is None else part_std
        given = (self.noise or {}).get(quantity)
        if given is None:
            if std is None:
                raise ValueError(
                    f"{label}: the noise objective needs the noise of {quantity} (give noise "
                    "levels or a std column)"
                )
            sigma_m = sigma_p = part_std / magnitude
        else:
            n = spectrum.freq_hz.size
            sigma_m, sigma_p = (np.broadcast_to(np.asarray(s, float), (n,))[index] for s in given)
        return np.maximum(sigma_m, self.floor[0]), np.maximum(sigma_p, self.floor[1])

    def residuals(self, quantity: str, model, measured, scale) -> np.ndarray:
        """Return the real residual vectors, shape ``(..., 2 nf)``.

        Parameters
        ----------
        quantity : str
            ``apparent_mass``, ``dynamic_stiffness`` or ``transmissibility``.
        model : ndarray
            Model values, shape ``(..., nf)``, complex.
        measured : ndarray
            Measured values, shape ``(nf,)``, complex.
        scale : None, ndarray or tuple
            From `scale`.
        """
        if self.name == "default":
            r = (model - measured) / scale
        elif self.name == "noise":
            r = log_residuals(model, measured, *scale)
        elif quantity == "dynamic_stiffness":  # eq. 8
            r = model - measured
        else:  # eq. 7: modulus difference, and 0.5 * angle difference (squared: 0.25 * ...)
            return np.concatenate(
                [np.abs(model) - np.abs(measured), 0.5 * (np.angle(model) - np.angle(measured))],
                axis=-1,
            )
        return np.concatenate([r.real, r.imag], axis=-1)

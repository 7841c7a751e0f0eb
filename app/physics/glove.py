"""Glove material laws: the paper's massless Kelvin-Voigt glove (eq. 5), a standard linear solid."""

from __future__ import annotations

import numpy as np

from .params import Parameter, ParameterTable

__all__ = [
    "GLOVE_PARAMETERS",
    "SLS_PARAMETERS",
    "kelvin_voigt",
    "maxwell_branch",
    "standard_linear_solid",
]

GLOVE_PARAMETERS = ParameterTable(
    [
        Parameter("k4", "N/m", 1379.0, (10.0, 1e6), "glove material stiffness", "stiffness"),
        Parameter("c4", "N*s/m", 4.12, (1e-3, 1e3), "glove material damping", "damping"),
    ]
)


def kelvin_voigt(omega: np.ndarray, p: dict) -> np.ndarray:
    """Return the Kelvin-Voigt dynamic stiffness ``k4 + i omega c4`` [N/m].

    Parameters
    ----------
    omega : ndarray
        Angular frequency [rad/s].
    p : dict
        Parameters with ``k4`` [N/m] and ``c4`` [N*s/m]; arrays broadcast for sweeps.
    """
    return p["k4"] + 1j * omega * p["c4"]


def maxwell_branch(omega: np.ndarray, k: np.ndarray, f_hz: np.ndarray) -> np.ndarray:
    """Return the dynamic stiffness of a Maxwell branch, ``k x / (1 + x)``, ``x = i omega /
    (2 pi f_hz)`` [N/m]: a spring `k` [N/m] in series with a dashpot ``k / (2 pi f_hz)``
    [N*s/m], relaxing at `f_hz` [Hz] (storage rising as ``omega^2`` and loss as ``omega``
    below it, ``k`` above it). Arrays broadcast; `omega` [rad/s]."""
    x = 1j * omega / (2 * np.pi * f_hz)
    return k * x / (1 + x)


SLS_PARAMETERS = ParameterTable(
    [
        Parameter("kz", "N/m", 1000.0, (1.0, 1e6), "relaxing (Maxwell-arm) stiffness", "stiffness"),
        Parameter("fz_hz", "Hz", 100.0, (1.0, 1e4), "relaxation frequency", "other"),
    ]
)


def standard_linear_solid(omega: np.ndarray, p: dict) -> np.ndarray:
    """Return the standard-linear-solid dynamic stiffness with a parallel dashpot [N/m].

    ``K = k4 + i omega c4 + kz i omega tau / (1 + i omega tau)``, ``tau = 1 / (2 pi fz_hz)``: a
    Kelvin-Voigt element in parallel with a Maxwell arm (spring ``kz`` in series with a dashpot
    ``kz tau``). The storage stiffness rises from ``k4`` to ``k4 + kz`` through ``fz_hz``, and
    the Maxwell arm's loss peaks there; ``kz = 0`` is the Kelvin-Voigt glove exactly (Zener,
    1948; the dynamic stiffness of glove foams in Dong et al., 2009).

    Parameters
    ----------
    omega : ndarray
        Angular frequency [rad/s].
    p : dict
        Parameters ``k4`` [N/m], ``c4`` [N*s/m], ``kz`` [N/m], ``fz_hz`` [Hz]; arrays broadcast.
    """
    return kelvin_voigt(omega, p) + maxwell_branch(omega, p["kz"], p["fz_hz"])

"""Glove material laws: the massless Kelvin-Voigt glove of the paper (eq. 5)."""

from __future__ import annotations

import numpy as np

from .params import Parameter, ParameterTable

__all__ = ["GLOVE_PARAMETERS", "kelvin_voigt"]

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

"""The paper's two-DOF hand (palm, rotating fingers) with palm tissue at the contact.

Reference: the seed paper, section 2 (Fig. 1, Tables 1 and 2). The palm ``m1`` moves vertically
(``z1``); the fingers ``m2``, a rigid box of length ``l2`` and depth ``d2`` hinged at the palm and
inclined at ``theta0``, rotate by ``theta``. Palm tissue ``m_ts`` sits at the contact and moves with
the driven surface in the apparent-mass test. ``k1, c1`` join tissue and palm, ``k2, c2`` the palm
and the grounded lower arm, ``kr3, cr3`` (rotational) the fingers and the palm.

With ``a = l2 / 2`` and ``I2 = m2 (l2^2 + d2^2) / 12`` about the finger centroid, the kinetic energy
``T = 1/2 (m1 + m2) z1'^2 - m2 a cos(theta0) z1' theta' + 1/2 (I2 + m2 a^2) theta'^2`` gives the
mass matrix ``[[m1 + m2, -m2 a cos(theta0)], [-m2 a cos(theta0), I2 + m2 a^2]]`` (the paper's
``I2 theta'^2`` read as ``1/2 I2 theta'^2``). The palm's Table 1 size (l1 = 0.106 m,
d1 = 0.045 m) does not enter the dynamics: the palm only translates.
"""

from __future__ import annotations

import numpy as np

from .params import Parameter, ParameterTable
from .system import LumpedSystem, spring_damper

__all__ = [
    "BODY_MASS_KG",
    "HAND_PARAMETERS",
    "masses_from_body_mass",
    "paper_hand",
]

#: Body mass of the paper's subject [kg] (Table 1).
BODY_MASS_KG = 61.2

HAND_PARAMETERS = ParameterTable(
    [
        Parameter("m1", "kg", 0.28, (0.05, 2.0), "palm mass (Table 2; 0.75*0.006*Mt)", "mass"),
        Parameter("m2", "kg", 0.09, (0.01, 1.0), "finger mass (Table 2; 0.25*0.006*Mt)", "mass"),
        Parameter("m_ts", "kg", 0.006, (1e-4, 0.1), "palm tissue mass at the contact", "mass"),
        Parameter("k1", "N/m", 2345.0, (10.0, 1e6), "tissue-palm stiffness", "stiffness"),
        Parameter("c1", "N*s/m", 17.66, (0.01, 1e3), "tissue-palm damping", "damping"),
        Parameter("k2", "N/m", 0.018, (1e-3, 1e5), "palm-lower arm stiffness", "stiffness"),
        Parameter("c2", "N*s/m", 0.0002, (1e-5, 1e3), "palm-lower arm damping", "damping"),
        Parameter(
            "kr3", "N*m/rad", 8.14, (1e-2, 1e3), "finger-palm rotational stiffness", "stiffness"
        ),
        Parameter(
            "cr3", "N*m*s/rad", 0.005, (1e-5, 10.0), "finger-palm rotational damping", "damping"
        ),
        Parameter("l2", "m", 0.079, (0.03, 0.15), "finger length (Table 1)", "length", False),
        Parameter("d2", "m", 0.019, (0.005, 0.05), "finger depth (Table 1)", "length", False),
        Parameter(
            "theta0_deg", "deg", 5.0, (0.0, 45.0), "initial finger inclination", "angle", False
        ),
    ]
)


def masses_from_body_mass(body_mass_kg: float) -> dict[str, float]:
    """Return ``{"m1", "m2"}`` from a body mass by the paper's rule (0.75 / 0.25 of 0.006 Mt).

    Parameters
    ----------
    body_mass_kg : float
        Total body mass Mt [kg].
    """
    if not np.isfinite(body_mass_kg) or body_mass_kg <= 0:
        raise ValueError(f"parameter Mt = {body_mass_kg!r} kg must be a positive body mass")
    return {"m1": 0.75 * 0.006 * body_mass_kg, "m2": 0.25 * 0.006 * body_mass_kg}


def paper_hand(p: dict) -> LumpedSystem:
    """Return the hand as a lumped system with DOFs ``ts`` (contact), ``z1`` and ``theta``.

    Parameters
    ----------
    p : dict
        Resolved parameters (see `HAND_PARAMETERS`); values may be arrays for sweeps.
    """
    a = p["l2"] / 2
    inertia = p["m2"] * (p["l2"] ** 2 + p["d2"] ** 2) / 12
    coupling = -p["m2"] * a * np.cos(np.deg2rad(p["theta0_deg"]))
    mass = {
        ("ts", "ts"): p["m_ts"],
        ("z1", "z1"): p["m1"] + p["m2"],
        ("z1", "theta"): coupling,
        ("theta", "theta"): inertia + p["m2"] * a**2,
    }
    elements = (
        spring_damper("k1/c1", ("ts", "z1"), p["k1"], p["c1"]),
        spring_damper("k2/c2", ("z1",), p["k2"], p["c2"]),
        spring_damper("kr3/cr3", ("theta",), p["kr3"], p["cr3"]),
    )
    return LumpedSystem(("ts", "z1", "theta"), mass, elements, "ts")

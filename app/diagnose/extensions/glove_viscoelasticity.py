"""Glove viscoelasticity: a fractional-derivative (power-law) term and a relaxation beyond
Kelvin-Voigt.

Physics: foams and gels are not Kelvin-Voigt solids: their storage stiffness rises slowly with
frequency and their loss factor is nearly constant, where Kelvin-Voigt has a constant stiffness
and a loss growing in proportion to frequency. A fractional Kelvin-Voigt element adds
``k_frac * (i omega / omega_r)^beta`` (``omega_r = 2 pi 100 rad/s``, ``0 < beta < 1``) in
parallel with ``k4 + i omega c4``: ``beta`` near 0 behaves like extra stiffness, near 1 like a
dashpot; in between it is the power-law relaxation of polymer foams. A power law keeps rising;
a material whose relaxation times cluster (a Zener or Prony-series foam: the glass transition
of its cell walls, a filled elastomer) stiffens through a band and levels off above it. One
Maxwell branch, a spring ``k_mx`` in series with a dashpot, adds
``k_mx (i omega / omega_mx) / (1 + i omega / omega_mx)`` (``omega_mx = 2 pi f_mx``): storage
rising as ``omega^2`` and loss as ``omega`` below ``f_mx``, a stiffer plateau above it, the
loss peaking at it (the standard linear solid with the Kelvin-Voigt ``k4``). A power law fitted
to a material that levels off leaves a storage stiffness falling away from it at the top of the
band, which a fixture mass in the stiffness rig (``uncancelled_mass``) would otherwise take up.

Measurement changed: the glove dynamic stiffness, and through the glove the transmissibility;
the apparent mass is unchanged.

Signature: a ``glove``-stage variant adding ``k_frac`` [N/m] (the term's modulus at 100 Hz;
negative values soften the spring), ``beta_frac`` [1], ``k_mx`` [N/m] and ``f_mx`` [Hz]; it
changes the dynamic stiffness and the transmissibility in magnitude and phase, broadly (a
power law has no band; a relaxation may lie anywhere in or above the tested band). All four
are identifiable from the dynamic stiffness, or from a transmissibility with the apparent mass
(which fixes the hand, so that the glove follows from the transmissibility); ``beta_frac``
acts only with a non-zero ``k_frac``, ``f_mx`` only with a non-zero ``k_mx``. The two are
independent ``terms``: one that the data do not need, or that fits only bent to something else,
is fixed at its null and not counted (the search treats terms as channels).
Null: ``k_frac = 0``, ``k_mx = 0`` (the Kelvin-Voigt glove exactly).

Ranges: ``k_frac`` -20 to +200 kN/m, plausible -10 to +100 kN/m: glove materials loaded by a
palm-sized area have dynamic stiffnesses of about 10^3-10^5 N/m (the paper's k4 = 1379 N/m),
and the fractional term is of the order of the whole. ``beta_frac`` 0-1, plausible 0.02-0.9:
its loss factor is ``tan(beta pi / 2)``, and polymer foams and gels have loss factors of about
0.05-1 (beta 0.03-0.5; Nashif, Jones & Henderson, Vibration Damping, 1985); at 0 the term is a
spring and at 1 a dashpot, the Kelvin-Voigt glove's own ``k4`` and ``c4`` again. ``k_mx``
0-1 MN/m, plausible 0-100 kN/m (a relaxation strength of the order of the whole stiffness, as
the fractional term's; passive, ``k_mx >= 0``); ``f_mx`` 5 Hz-20 kHz (a relaxation below the
band is a stiffer ``k4``, one far above it a smaller ``c4``; no narrower plausible range).

Reference: Bagley & Torvik (1983), J. Rheol. 27, 201 (fractional calculus model of
viscoelasticity); Ferry, Viscoelastic Properties of Polymers, 3rd ed., 1980, chapter 3 (the
relaxation spectrum, Maxwell branches and the standard linear solid); Dong et al. (2009) on
glove material dynamic stiffness.
"""

from __future__ import annotations

import numpy as np

from app.physics import Model, Parameter, ParameterTable
from app.physics.glove import maxwell_branch

from . import CONTRACT

__all__ = [*CONTRACT, "OMEGA_REF", "depends", "plausible", "terms"]

name = "glove_viscoelasticity"
title = "Frequency-dependent glove stiffness and damping (fractional Kelvin-Voigt, relaxation)"
stage = "glove"
applies_to = "glove"
measurement = "glove dynamic stiffness (and, through the glove, transmissibility)"
physics = (
    "viscoelastic glove material whose stiffness and damping change with frequency (a "
    "fractional Kelvin-Voigt law, and a relaxation that levels off), where the paper's "
    "Kelvin-Voigt glove has a constant spring and a viscous dashpot"
)

#: Reference angular frequency of the fractional term [rad/s].
OMEGA_REF = 2 * np.pi * 100.0

PARAMETERS = ParameterTable(
    [
        Parameter("k_frac", "N/m", 0.0, (-2e4, 2e5), "fractional term at 100 Hz", "other", False),
        Parameter("beta_frac", "1", 0.3, (0.0, 1.0), "fractional order", "other", False),
        Parameter("k_mx", "N/m", 0.0, (0.0, 1e6), "Maxwell branch stiffness", "stiffness"),
        Parameter("f_mx", "Hz", 100.0, (5.0, 2e4), "Maxwell branch relaxation", "other"),
    ]
)

#: Physically plausible fitted values (a loss factor of 0.03-6, terms of the glove's size).
plausible = {"k_frac": (-1e4, 1e5), "beta_frac": (0.02, 0.9), "k_mx": (0.0, 1e5)}

_GLOVE = (("dynamic_stiffness",), ("apparent_mass", "transmissibility"))
requires = {"k_frac": _GLOVE, "beta_frac": _GLOVE, "k_mx": _GLOVE, "f_mx": _GLOVE}
depends = {"beta_frac": "k_frac", "f_mx": "k_mx"}
#: The two terms act alone (a power law, a relaxation); one the data do not need, or fit only
#: bent to something else, is fixed at its null and not counted.
terms = {"fractional": ("k_frac", "beta_frac"), "relaxation": ("k_mx", "f_mx")}

signature = {
    "dynamic_stiffness": ("magnitude", "phase"),
    "transmissibility": ("magnitude", "phase"),
}
band_hz = None

grid = {
    "k_frac": (-1000.0, -300.0, 300.0, 1000.0, 3000.0, 1e4, 3e4, 8e4),
    "beta_frac": (0.05, 0.2, 0.4, 0.6, 0.8),
    "k_mx": (0.0, 1e3, 8e3, 8e4),
    "f_mx": (20.0, 60.0, 200.0),
}


def transform(omega: np.ndarray, k_g: np.ndarray, p: dict) -> np.ndarray:
    """Return the glove law `k_g` [N/m] with the fractional term and the Maxwell branch added
    in parallel."""
    fractional = p["k_frac"] * (1j * omega / OMEGA_REF) ** p["beta_frac"]
    return k_g + fractional + maxwell_branch(omega, p["k_mx"], p["f_mx"])


def apply(model: Model) -> Model:
    """Return `model` with the fractional term and the Maxwell branch in its glove law."""
    return model.vary(name, PARAMETERS, stage, transform)

"""Rivals shared by several candidates (`app.diagnose.extensions.Rival`); not a candidate.

``glove_relaxation``: the glove material relaxing at a frequency the stiffness test barely
reaches. A polymer foam's storage modulus is a sum of relaxations (Ferry, Viscoelastic
Properties of Polymers, 3rd ed., 1980, chapter 3); one branch of it, a spring ``k_rx`` in
series with a dashpot (a Maxwell branch), adds ``k_rx (i omega / omega_rx) / (1 + i omega /
omega_rx)`` to the glove law, ``omega_rx = 2 pi f_rx``: below ``f_rx`` a storage part growing as
``omega^2`` and a loss part as ``omega``, above it a stiffer glove. The dynamic stiffness is
commonly measured to 400-500 Hz, the transmissibility to 1250 Hz (ISO 10819:2013): a branch
relaxing near or above the top of the stiffness test shows in the stiffness as a few-percent
flank and in the transmissibility as a glove stiffer at the top of its band, where the impedance
model cannot check the transmissibility against the stiffness. There, an interface mass riding
on its contact resonance, or a fixture mass in the apparent mass bending the calibrated hand,
can describe what the glove does. The branch is passive by construction (``k_rx >= 0``). The
candidate ``glove_viscoelasticity`` holds one such branch (``k_mx``, ``f_mx``) and competes
with the effect in the search itself; the rival is fitted in the effect's place in the chosen
set, so that where that set holds the candidate's branch already, it is a further one.

Parameters: ``k_rx`` 0-1 MN/m, plausible 0-100 kN/m (of the order of the glove's whole
stiffness, as the fractional term's); ``f_rx`` 50 Hz-20 kHz.
"""

from __future__ import annotations

import numpy as np

from app.physics import Parameter, ParameterTable
from app.physics.glove import maxwell_branch

from . import Rival

__all__ = ["GLOVE_RELAXATION"]


def _relaxation(omega: np.ndarray, k_g: np.ndarray, p: dict) -> np.ndarray:
    """Return the glove law `k_g` [N/m] with one Maxwell branch in parallel."""
    return k_g + maxwell_branch(omega, p["k_rx"], p["f_rx"])


def _describe(values: dict) -> str:
    return (
        f"a glove material relaxing near {values['f_rx']:.0f} Hz (a Maxwell branch of "
        f"{values['k_rx']:.3g} N/m)"
    )


#: The glove relaxing near or above the top of its stiffness test.
GLOVE_RELAXATION = Rival(
    name="glove_relaxation",
    title="a glove material relaxing near the top of its stiffness test",
    stage="glove",
    PARAMETERS=ParameterTable(
        [
            Parameter("k_rx", "N/m", 0.0, (0.0, 1e6), "Maxwell branch stiffness", "stiffness"),
            Parameter("f_rx", "Hz", 2000.0, (50.0, 2e4), "Maxwell branch relaxation", "other"),
        ]
    ),
    plausible={"k_rx": (0.0, 1e5), "f_rx": (50.0, 2e4)},
    grid={"k_rx": (1e3, 1e4), "f_rx": (500.0, 1500.0, 5000.0)},
    transform=_relaxation,
    describe=_describe,
    advice=(
        "Measure the glove's dynamic stiffness over the band of the transmissibility: the "
        "glove's relaxation shows there, a mass at the palm or in the apparent mass does not."
    ),
)

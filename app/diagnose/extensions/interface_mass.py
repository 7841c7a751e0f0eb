"""Interface mass: a mass between glove and palm in the transmissibility test.

Physics: in an ISO 10819 test the motion is measured on a palm adapter pressed between glove
and palm; the adapter, and the glove material that moves with the palm, add a mass ``m_i``
between the glove spring and the hand. Force balance at the palm then gives
``TR = K_g / (K_g - omega^2 (M_ap + m_i))``: the glove resonance moves down and the
transmissibility above it falls. The bare-hand apparent mass and the glove stiffness, measured
without the adapter, do not see it.

The adapter does not sit on the palm rigidly: it rests on the skin and the tissue under it, a
contact stiffness and damping ``K_c = 1 / h_c + i omega c_c`` between adapter and palm (``h_c``
the contact compliance). The hand then reaches the adapter through ``K_c`` in series,
``S_series = 1 / (1 / S_hand + 1 / K_c)``, and the adapter mass rides on that: a second
resonance of the adapter on its contact, and a phase lead or lag across it that no rigid mass
gives (and that a delay or a tissue layer would otherwise be asked to absorb).

Measurement changed: the glove transmissibility only (a coupling effect).

Signature: a ``coupling``-stage variant adding ``m_i`` [kg], ``h_c`` [m/N] and ``c_c``
[N*s/m]: the hand's driving-point stiffness seen by the glove becomes
``S_hand / (1 + S_hand h_c / (1 + i omega c_c h_c)) - omega^2 m_i``, so that with a rigid
contact (``h_c = 0``) ``1 / TR' = 1 / TR - omega^2 m_i / K_g`` exactly, with the final
(composed) glove law. It changes the transmissibility only, in magnitude and phase, broadly
(most above the glove-on-hand resonance). ``m_i`` and ``h_c`` are identifiable from a
transmissibility with the apparent mass: without the apparent mass the hand is seen only
through the transmissibility, whose contact mass is then ``m_ts + m_i`` (the tissue mass
absorbs it). ``c_c`` acts only through a compliant contact (``depends``).
Null: ``m_i = 0``, ``h_c = 0`` (a rigid contact; ``c_c`` then does nothing).

Rival: the glove relaxing near or above the top of its stiffness test
(`app.diagnose.extensions._rivals`): an adapter on a contact resonance near 1 kHz raises the
transmissibility at the top of its band as a glove stiffer there does, where the stiffness
test does not reach.

Ranges: ``m_i`` 0-150 g, plausible 1-60 g. A palm adapter (the light shell that holds a
miniature triaxial accelerometer between glove and palm in the ISO 10819:2013 test) weighs from
a few grams to some 15 g with its accelerometer; the glove material and lining between glove
spring and palm add a few grams; heavier instrumented adapters of older studies, and finger
adapters of 2.2 g (Measurement 137 (2019) 362-374), span the rest. A lighter "mass" than a gram
is no adapter. Contact stiffness of an adapter on the palm: 10^5-10^7 N/m (``h_c`` up to
1e-5 m/N, plausible; bounds to 1e-4 m/N), the stiffness of some square centimetres of
pre-compressed palm skin and tissue (its contact resonance with the adapter mass lies near
and above 1 kHz: the adapter's frequency response that ISO 10819:2013 asks to check); contact
damping 1-1000 N*s/m.

Reference: ISO 10819:2013, annex on the palm adapter; Dong et al. (2009), "Evaluation of the
mechanical-impedance method", with the added-mass form of the impedance model.
"""

from __future__ import annotations

import numpy as np

from app.physics import Model, Parameter, ParameterTable

from . import CONTRACT
from ._rivals import GLOVE_RELAXATION

__all__ = [*CONTRACT, "depends", "plausible", "rivals"]

name = "interface_mass"
title = "Mass between glove and palm (adapter or glove material)"
stage = "coupling"
applies_to = "coupling"
measurement = "transmissibility"
physics = (
    "a mass between the glove and the palm (the palm adapter or the glove material moving "
    "with the palm) that the mechanical-impedance coupling of hand and glove leaves out"
)

PARAMETERS = ParameterTable(
    [
        Parameter("m_i", "kg", 0.0, (0.0, 0.15), "mass between glove and palm", "mass", False),
        Parameter(
            "h_c", "m/N", 0.0, (0.0, 1e-4), "contact compliance, adapter on the palm", "other"
        ),
        Parameter(
            "c_c", "N*s/m", 50.0, (1.0, 1000.0), "contact damping, adapter on the palm", "damping"
        ),  # fmt: skip
    ]
)

#: Physically plausible fitted values: an adapter and glove material of 1-60 g [kg], on a
#: contact of 10^5 N/m or stiffer [m/N] (rigid included).
plausible = {"m_i": (0.001, 0.06), "h_c": (0.0, 1e-5)}

requires = {
    "m_i": (("apparent_mass", "transmissibility"),),
    "h_c": (("apparent_mass", "transmissibility"),),
    "c_c": (("apparent_mass", "transmissibility"),),
}
depends = {"c_c": "h_c"}

signature = {"transmissibility": ("magnitude", "phase")}
band_hz = None

grid = {
    "m_i": (0.002, 0.005, 0.012, 0.025, 0.05),
    "h_c": (0.0, 2e-6, 8e-6),
    "c_c": (8.0, 120.0),
}


def transform(omega: np.ndarray, s_hand: np.ndarray, k_g: np.ndarray, p: dict):
    """Return ``(S_series - omega^2 m_i, K_g)``: the interface mass rides on the hand through
    its contact (``S_series = S_hand`` for a rigid contact)."""
    h = p["h_c"]
    s_series = s_hand / (1.0 + s_hand * h / (1.0 + 1j * omega * p["c_c"] * h))
    return s_series - omega**2 * p["m_i"], k_g


def apply(model: Model) -> Model:
    """Return `model` whose transmissibility carries the interface mass."""
    return model.vary(name, PARAMETERS, stage, transform)


#: Physics outside the candidates that gives the same transmissibility: the glove stiffening
#: above its stiffness test, where an adapter on its contact resonance raises it as well.
rivals = (GLOVE_RELAXATION,)

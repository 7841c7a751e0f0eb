"""Interface mass: a mass between glove and palm in the transmissibility test.

Physics: in an ISO 10819 test the motion is measured on a palm adapter pressed between glove
and palm; the adapter, and the glove material that moves with the palm, add a mass ``m_i``
between the glove spring and the hand. Force balance at the palm then gives
``TR = K_g / (K_g - omega^2 (M_ap + m_i))``: the glove resonance moves down and the
transmissibility above it falls. The bare-hand apparent mass and the glove stiffness, measured
without the adapter, do not see it.

Measurement changed: the glove transmissibility only (a coupling effect).

Signature: ``apply(model) -> Model`` adding ``m_i`` [kg]; implemented as the exact update
``1 / TR' = 1 / TR - omega^2 m_i / K_g`` of the model's transmissibility.
Null: ``m_i = 0``.

Reference: ISO 10819:2013, annex on the palm adapter; Dong et al. (2009), "Evaluation of the
mechanical-impedance method", with the added-mass form of the impedance model.
"""

from __future__ import annotations

from app.physics import Model, Parameter, ParameterTable

__all__ = ["PARAMETERS", "apply", "applies_to", "grid", "measurement", "name", "null", "physics"]
__all__ += ["title"]

name = "interface_mass"
title = "Mass between glove and palm (adapter or glove material)"
applies_to = "coupling"
measurement = "transmissibility"
physics = (
    "a mass between the glove and the palm (the palm adapter or the glove material moving "
    "with the palm) that the mechanical-impedance coupling of hand and glove leaves out"
)

PARAMETERS = ParameterTable(
    [Parameter("m_i", "kg", 0.0, (0.0, 0.3), "mass between glove and palm", "mass", False)]
)

null = {"m_i": 0.0}

grid = {"m_i": (0.005, 0.015, 0.04)}


def apply(model: Model) -> Model:
    """Return `model` whose transmissibility carries the interface mass."""
    glove, previous = model.glove, model.observe

    def observe(quantity, omega, values, p):
        if previous is not None:
            values = previous(quantity, omega, values, p)
        if quantity != "transmissibility":
            return values
        return 1.0 / (1.0 / values - omega**2 * p["m_i"] / glove(omega, p))

    return model.extend(name, PARAMETERS, observe=observe)

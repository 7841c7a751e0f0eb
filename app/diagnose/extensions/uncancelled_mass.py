"""Uncancelled mass: fixture mass left in a measured apparent mass or dynamic stiffness.

Physics: the force transducers of a handle or of a material-test rig sit below part of the
fixture (the handle cap or the measuring plate above the sensors, the loading platen on the
glove material). That mass ``m`` moves with the measured motion, so the transducers read the
force on it on top of the force on the specimen: ``F_meas = F + m a``. Mass cancellation
subtracts it, by computing ``m a`` from the measured acceleration or by subtracting the response
measured with the fixture alone; not done, done with the wrong mass, or done with a phase error,
it leaves ``m_u`` (positive: under-cancelled, negative: over-cancelled) in the result. For an
apparent mass ``F / a`` that is ``M_meas = M + m_ua``; for a dynamic stiffness ``F / x`` with
``a = -omega^2 x``, ``K_meas = K - omega^2 m_uk``.

Measurement changed: the measured apparent mass and/or the measured glove dynamic stiffness, in
magnitude and phase (a real mass added to a complex response), relatively most where the
response is small: the apparent mass above its resonances, where it falls towards the tissue
mass ``m_ts`` (6 g), so that one gram is a 15 % error at high frequency; the dynamic stiffness
where ``omega^2 m_uk`` approaches ``k4`` (10 g against 1.4 kN/m at about 60 Hz). The
transmissibility is measured with the palm adapter and does not carry it.

Signature: a ``fixture``-stage variant adding ``m_ua`` [kg] (apparent mass) and ``m_uk`` [kg]
(dynamic stiffness), each on its own quantity (``channel``), magnitude and phase, growing with
frequency (from about 30 Hz up). ``m_uk`` is identifiable from the dynamic stiffness alone (a
Kelvin-Voigt glove has no mass term). ``m_ua`` is not identifiable from the apparent mass alone:
it adds to the apparent mass exactly as the tissue mass ``m_ts`` does; it is told apart only by
a transmissibility, where the true ``m_ts`` acts and ``m_ua`` does not (``requires``). Even then
an over-cancelled ``m_ua < 0`` is the same data as an interface mass ``m_i = -m_ua`` on a
tissue mass ``m_ts + m_ua`` (both make the transmissibility see more mass than the apparent
mass shows): one cannot be told from the other without an independent tissue mass.
Null: ``m_ua = m_uk = 0``.

Rival: a glove law with an ``omega^2`` term. In the dynamic stiffness alone ``K - omega^2
m_uk`` is also a glove whose stiffness differs from the candidate glove laws by ``-omega^2
m_uk``: with ``m_uk < 0`` the low-frequency flank of a relaxation of the material above the
measured band (a Maxwell branch ``k_m i omega tau / (1 + i omega tau)`` has the storage part
``k_m omega^2 tau^2`` there), with ``m_uk > 0`` the glove law bending below a form that does
not fit it. The glove law acts in the transmissibility too and the fixture mass does not, so
a transmissibility tells them apart. The rival ``glove_omega2`` is ``K_g + mu omega^2`` in the
glove law in place of ``m_uk`` (`rivals`), admissible only where the glove's storage
stiffness ``Re K_g`` does not fall with frequency over the supplied band: a passive
material's storage modulus is a sum of relaxations, each rising with frequency (Ferry,
Viscoelastic Properties of Polymers, 3rd ed., 1980, chapter 3), so a stiffness falling as
``omega^2`` is inertia, not the glove. The apparent-mass fixture mass ``m_ua`` has a rival as
well: it is told from the tissue mass only by the transmissibility, and at the top of the
transmissibility's band, above the stiffness test, a glove material relaxing there
(`app.diagnose.extensions._rivals`) changes it as the hand bent by ``m_ua`` does; that rival
is ``glove_relaxation`` in place of ``m_ua``. An over-cancelled ``m_ua < 0`` is exactly a mass
``-m_ua`` riding on the palm in the transmissibility test (above): the palm adapter that ISO
10819 puts there, the candidate ``interface_mass``; of the two, the candidate claims the part
of the test as specified, not the error that would mimic it (`admissible`).

Ranges: bounds -100 to +100 g, plausible -50 to +100 g. Handle caps and measuring plates above
the force sensors weigh from tens of grams to several hundred grams, and a cancellation that is
wrong by a few per cent of them (a mass not weighed, an accelerometer sensitivity off, the
cap's own resonance) leaves grams to tens of grams; not cancelling a light cap at all leaves up
to about 100 g. Over-cancellation cannot exceed the cancelled fixture and is typically smaller.

Reference: ISO 10068:2012 (driving-point mechanical impedance of the hand-arm system, measured
with the handle mass between transducers and hand cancelled); ISO 10819:2013, annex on the
instrumented handle; ISO 7626-1:2011 (mass cancellation of impedance heads and attachments); the
hand-arm biodynamics literature (Dong, Rakheja, Marcotte and co-workers) cancels the handle
mass in the frequency domain, ``F - m_handle a``, before forming the apparent mass.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from app.physics import Model, Parameter, ParameterTable

from . import CONTRACT, Rival
from ._rivals import GLOVE_RELAXATION

__all__ = [*CONTRACT, "admissible", "channel", "plausible", "rivals"]

name = "uncancelled_mass"
title = "Fixture mass left in a measurement (mass cancellation)"
stage = "fixture"
applies_to = "coupling"
measurement = "apparent mass and/or glove dynamic stiffness (the force transducers' fixture)"
physics = (
    "fixture mass between the force transducers and the hand or glove that the mass "
    "cancellation did not remove, or removed too much of"
)

PARAMETERS = ParameterTable(
    [
        Parameter(
            "m_ua", "kg", 0.0, (-0.1, 0.1), "uncancelled mass in the apparent mass", "other", False
        ),
        Parameter(
            "m_uk",
            "kg",
            0.0,
            (-0.1, 0.1),
            "uncancelled mass in the glove stiffness",
            "other",
            False,
        ),
    ]
)

#: Physically plausible fitted values [kg] (over-cancellation is limited by the fixture).
plausible = {"m_ua": (-0.05, 0.1), "m_uk": (-0.05, 0.1)}

channel = {"m_ua": "apparent_mass", "m_uk": "dynamic_stiffness"}
requires = {
    "m_ua": (("apparent_mass", "transmissibility"),),
    "m_uk": (("dynamic_stiffness",),),
}

signature = {
    "apparent_mass": ("magnitude", "phase"),
    "dynamic_stiffness": ("magnitude", "phase"),
}
band_hz = (30.0, float("inf"))

grid = {
    "m_ua": (-0.02, -0.003, 0.0, 0.001, 0.005, 0.02, 0.07),
    "m_uk": (-0.02, -0.003, 0.0, 0.001, 0.005, 0.02, 0.07),
}

#: Quantity -> (parameter, multiplier of the mass): ``M + m``, ``K - omega^2 m``.
_ADDS = {
    "apparent_mass": ("m_ua", lambda omega: 1.0),
    "dynamic_stiffness": ("m_uk", lambda omega: -(omega**2)),
}


def transform(quantity: str, omega: np.ndarray, values: np.ndarray, p: dict) -> np.ndarray:
    """Return the measured `values` with the uncancelled fixture mass of `quantity` added."""
    if quantity not in _ADDS:
        return values
    parameter, factor = _ADDS[quantity]
    return values + factor(omega) * p[parameter]


def apply(model: Model) -> Model:
    """Return `model` whose measured apparent mass and dynamic stiffness carry fixture mass."""
    return model.vary(name, PARAMETERS, stage, transform)


def _omega2(omega: np.ndarray, k_g: np.ndarray, p: dict) -> np.ndarray:
    """Return ``K_g + mu omega^2``: the glove law with an ``omega^2`` storage term."""
    return k_g + omega**2 * p["mu_glove"]


def _describe_omega2(values: dict) -> str:
    mu = values["mu_glove"]
    return f"a glove law whose storage stiffness differs by omega^2 times {1e3 * mu:.3g} g " + (
        "(the flank of a relaxation of the material above the measured band)"
        if mu >= 0
        else "(the glove bending below the fitted law, its stiffness still rising)"
    )


def _passive(model: Model, freq_hz: np.ndarray, values: dict) -> str:
    """Return why the glove law of `model` is not passive (its storage stiffness falls)."""
    storage = model.glove_stiffness(2 * np.pi * freq_hz, model.resolve(values)).real
    if np.any(np.diff(storage) < -1e-9 * np.abs(storage[:-1])):
        return "the glove's storage stiffness falls with frequency: inertia, not a material"
    return ""


def admissible(model: Model, freq_hz: np.ndarray, values: dict) -> str:
    """Return why a fitted over-cancelled apparent-mass rig is not claimed, or empty.

    ``m_ua < 0`` is, in every measurement, a mass ``-m_ua`` riding on the palm in the
    transmissibility test with the tissue mass ``m_ts + m_ua`` (the module's docstring): the
    palm adapter that ISO 10819 puts there, the candidate ``interface_mass``. Of the two, the
    diagnosis names the part of the test as specified, not the error that would mimic it.
    """
    m_ua = values.get("m_ua", 0.0)
    if m_ua < 0:
        return (
            f"m_ua = {m_ua:.4g} kg: an apparent-mass rig over-cancelled by {-1e3 * m_ua:.3g} g is "
            f"the same data as a mass of {-1e3 * m_ua:.3g} g on the palm in the transmissibility "
            "test (interface_mass), which the test puts there"
        )
    return ""


rivals = (
    Rival(
        name="glove_omega2",
        title="a glove law with an omega^2 term",
        stage="glove",
        PARAMETERS=ParameterTable(
            [Parameter("mu_glove", "kg", 0.0, (-0.1, 0.1), "glove omega^2 storage term", "other")]
        ),
        plausible={"mu_glove": (-0.05, 0.05)},
        grid={"mu_glove": (-0.003, -0.0003, 0.0003, 0.003, 0.02)},
        transform=_omega2,
        describe=_describe_omega2,
        advice=(
            "Measure the transmissibility with this glove: the glove's stiffness acts there, a "
            "fixture mass of the stiffness rig does not."
        ),
        replaces=("m_uk",),
        admissible=_passive,
    ),
    dataclasses.replace(GLOVE_RELAXATION, replaces=("m_ua",)),
)

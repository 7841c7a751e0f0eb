"""Sensor resonance: a transducer's mounting resonance in one measurement channel.

Physics: an accelerometer or force transducer is a mass on the stiffness and damping of its
mounting (a stud, wax, adhesive, a magnet, the housing of an adapter), driven through that
mounting by the surface it sits on. Its response to the true motion is the base-excitation
transmissibility of that mounted mass, ``H = (1 + i f / (Q f_r)) / (1 - (f / f_r)^2 + i f /
(Q f_r))`` (the mount's spring and damper both carry the motion: the damper's force puts the
zero ``1 + i f / (Q f_r)`` in the numerator): unity far below the mounted resonance ``f_r``, a
peak of height about ``sqrt(1 + Q^2)`` at it, and already below it a gain rising as
``(f / f_r)^2`` with a phase lag of only ``(f / f_r)^3 / Q`` [rad] (the numerator's lead
cancels the first-order lag of the denominator). A measured
ratio carries the transducer's transfer in its numerator or in its denominator: the force
transducer of an apparent mass ``F / a`` or a dynamic stiffness ``F / x``, and the response
(palm adapter) accelerometer of a transmissibility, multiply the ratio by ``H`` (a peak); the
motion transducer of ``F / a`` and ``F / x`` (the handle or platen accelerometer) and the
reference (handle) accelerometer of a transmissibility divide it by ``H`` (a dip, a phase
lead). Compliant mounts are more common on accelerometers than on force transducers, so the
divided form is the usual one. One resonance per measured quantity, each with its own ``f_r``,
``Q`` and side.

Parameterisation: each resonance is fitted as a signed period ``t_res`` [s] and its quality
factor ``q_res`` [1]: ``|t_res| = 1 / f_r``; ``t_res > 0`` is a transducer in the numerator
(the ratio times ``H``), ``t_res < 0`` one in the denominator (the ratio divided by ``H``).
``t_res = 0`` is no resonance (the null, exact for any ``q_res``). The two sides join smoothly
there: to leading order both change the ratio by ``1 + sign(t) (f t)^2``, the gain
quadratically through zero and the phase at higher order, and the fit never has to run to an
infinite ``f_r`` to switch the effect off or to choose a side. ``q_res`` acts only while its
``t_res`` is non-zero. A phase growing linearly with frequency below the resonance is not a
mount's (it is a delay or a filter: ``sensor_delay``).

Measurement changed: the magnitude and phase of the quantity whose channel resonates, from about
a quarter of ``f_r`` upwards (``band_hz``: 100 Hz up, for the plausible ``f_r`` of 400 Hz up);
the model's other quantities are unchanged.

Signature: a ``sensor``-stage variant adding ``t_res_am``, ``t_res_ks``, ``t_res_tr`` [s] and
``q_res_am``, ``q_res_ks``, ``q_res_tr`` [1]; each pair changes the magnitude and phase of its
own quantity only (``channel``), and is identifiable only when that quantity was supplied
(``requires``).
Null: every ``t_res = 0``.

Ranges: ``f_r`` from 200 Hz up (``|t_res|`` 0 to 5 ms), plausible from 400 Hz (``|t_res|`` up
to 2.5 ms); ``q_res`` 1-100 (no narrower plausible range; it matters only with a resonance). A
stud-mounted accelerometer resonates at tens of kHz with a Q of several tens; adhesive, wax and
magnet mounts, mounting blocks and plastic adapter housings lower the mounted resonance to a few
kHz and damp it (ISO 5348:1998); a loose or compliant mount lowers it further, to the upper
hundreds of Hz. A resonance whose frequency follows the glove or the hand (an adapter mass
riding on the glove material or the palm: about 800 Hz and above for a 2.2 g finger adapter on
vibration-reducing material, Measurement 137 (2019) 362-374) is not a transfer of the channel
but a mass in the test (``interface_mass``).

Reference: ISO 5348:1998 (mechanical mounting of accelerometers: mounted resonance); ISO
10819:2013, annex on the palm adapter and its frequency response; ISO 5349-1:2001 (measurement
chain up to 1250 Hz); Harris' Shock and Vibration Handbook (transducer mounting).
"""

from __future__ import annotations

import numpy as np

from app.physics import Model, Parameter, ParameterTable

from . import CONTRACT

__all__ = [*CONTRACT, "CHANNELS", "channel", "depends", "plausible"]

name = "sensor_resonance"
title = "Transducer mounting resonance in a measurement channel"
stage = "sensor"
applies_to = "coupling"
measurement = "magnitude and phase of one measured quantity, near and below the resonance"
physics = (
    "a mounting resonance of a transducer in one measurement channel (a mass on the compliance "
    "of its mount or adapter), which raises the gain and lags the phase towards the resonance"
)

#: ``(t_res, q_res)`` parameter names of each quantity's channel.
CHANNELS = {
    "apparent_mass": ("t_res_am", "q_res_am"),
    "dynamic_stiffness": ("t_res_ks", "q_res_ks"),
    "transmissibility": ("t_res_tr", "q_res_tr"),
}

PARAMETERS = ParameterTable(
    [
        parameter
        for q, (t, qf) in CHANNELS.items()
        for parameter in (
            Parameter(
                t,
                "s",
                0.0,
                (-5e-3, 5e-3),
                f"signed resonance period +-1/f_r (- in the denominator), {q.replace('_', ' ')}",
                "other",  # signed: not a duration
            ),
            Parameter(qf, "1", 10.0, (1.0, 100.0), f"resonance Q, {q.replace('_', ' ')}", "other"),
        )
    ]
)

#: Physically plausible fitted values: a mounted resonance from 400 Hz up, on either side of
#: the ratio (any Q within the bounds: a wax or soft mount is damped to Q near 1, a stud mount
#: has Q of several tens).
plausible = {t: (-2.5e-3, 2.5e-3) for t, _ in CHANNELS.values()}

requires = {p: ((q,),) for q, pair in CHANNELS.items() for p in pair}
channel = {p: q for q, pair in CHANNELS.items() for p in pair}
depends = {qf: t for t, qf in CHANNELS.values()}

signature = {q: ("magnitude", "phase") for q in CHANNELS}
#: The change is concentrated at and above a quarter of the resonance (400 Hz and up).
band_hz = (100.0, float("inf"))

grid = {
    name_: values
    for t, qf in CHANNELS.values()
    for name_, values in (
        (t, (-2.2e-3, -1.4e-3, -8e-4, -3e-4, 0.0, 3e-4, 8e-4, 1.4e-3, 2.2e-3)),
        (qf, (3.0, 25.0)),
    )
}


def transform(quantity: str, omega: np.ndarray, values: np.ndarray, p: dict) -> np.ndarray:
    """Return the measured `values` of `quantity` through its channel's mounted resonance
    (times ``H`` for ``t_res > 0``, divided by ``H`` for ``t_res < 0``)."""
    t_res, q_res = (p[n] for n in CHANNELS[quantity])
    ft = omega / (2 * np.pi) * np.abs(t_res)
    damper = 1.0 + 1j * ft / q_res
    inverse = (damper - ft**2) / damper  # 1 / H
    return values * np.where(np.asarray(t_res) < 0, inverse, 1.0 / inverse)


def apply(model: Model) -> Model:
    """Return `model` whose measured quantities carry the channels' mounting resonances."""
    return model.vary(name, PARAMETERS, stage, transform)

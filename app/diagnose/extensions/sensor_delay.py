"""Sensor delay: a time delay in a measurement channel (anti-alias filter, DAQ skew).

Physics: an anti-alias filter or an inter-channel sampling skew delays one signal relative to the
other, so that a measured ratio (force / acceleration, output / input motion) carries an extra
phase ``-omega tau`` that grows linearly with frequency, with the modulus unchanged. A Butterworth
filter well below its cut-off behaves as a pure delay equal to its group delay. One delay per
measured ratio: ``tau_am`` (apparent mass), ``tau_ks`` (glove dynamic stiffness), ``tau_tr``
(transmissibility); positive when the response channel lags.

Measurement changed: the phase of whichever measured quantity the delayed channel belongs to; a
delayed apparent mass or stiffness then biases the calibrated hand or glove and shows up in the
predicted transmissibility too.

Signature: a ``sensor``-stage variant adding ``tau_am``, ``tau_ks``, ``tau_tr`` [s]; the
measured quantity ``q`` becomes ``q * exp(-i omega tau_q)``. Each delay changes the phase of
its own quantity only (``channel``), never a modulus, from about 30 Hz up (the phase grows
in proportion to frequency); it is identifiable only when its quantity was supplied
(``requires``). It cannot stand in for a mass or a stiffness, whose changes show in the modulus.
Null: all delays 0.

Ranges: -2 to +2 ms, plausible -1 to +1 ms. A Butterworth anti-alias filter delays by about
``0.1 n / f_c`` at low frequency (order ``n``, cut-off ``f_c``: 0.42 ms for order 4 at 1 kHz,
0.82 ms for order 8 at 1 kHz, 0.16 ms for order 8 at 5 kHz); a channel pair differs by a
fraction of that when the filters differ, or by a sampling skew of one sample of a multiplexed
converter (0.1-0.2 ms at 5-10 kHz). A measurement chain for ISO 10819 (to 1250 Hz, ISO
5349-1:2001) filters well above 1250 Hz, so delays beyond a millisecond mean a wrongly
configured chain, which a lab would see.

Reference: Bendat & Piersol, Random Data (4th ed.), section 9.1 (time-delay bias of frequency
response estimates); ISO 10819:2013 clause on the measurement chain.
"""

from __future__ import annotations

import numpy as np

from app.physics import Model, Parameter, ParameterTable

from . import CONTRACT

__all__ = [*CONTRACT, "CHANNELS", "channel", "plausible"]

name = "sensor_delay"
title = "Time delay in a measurement channel"
stage = "sensor"
applies_to = "coupling"
measurement = "phase of a measured quantity (any of the three)"
physics = (
    "a time delay in one measurement channel (an anti-alias filter or sampling skew) that adds a "
    "phase lag growing linearly with frequency"
)

#: Delay parameter of each quantity.
CHANNELS = {
    "apparent_mass": "tau_am",
    "dynamic_stiffness": "tau_ks",
    "transmissibility": "tau_tr",
}

PARAMETERS = ParameterTable(
    [
        Parameter(
            tau, "s", 0.0, (-0.002, 0.002), f"delay of the {q.replace('_', ' ')}", "other", False
        )
        for q, tau in CHANNELS.items()
    ]
)

#: Physically plausible fitted delays [s]: at most a millisecond either way.
plausible = {tau: (-0.001, 0.001) for tau in CHANNELS.values()}

requires = {tau: ((q,),) for q, tau in CHANNELS.items()}
channel = {tau: q for q, tau in CHANNELS.items()}

signature = {q: ("phase",) for q in CHANNELS}
band_hz = (30.0, float("inf"))

grid = {tau: (-6e-4, -1.5e-4, 0.0, 1.5e-4, 6e-4) for tau in CHANNELS.values()}


def transform(quantity: str, omega: np.ndarray, values: np.ndarray, p: dict) -> np.ndarray:
    """Return the measured `values` of `quantity` delayed by its channel's ``tau``."""
    return values * np.exp(-1j * omega * p[CHANNELS[quantity]])


def apply(model: Model) -> Model:
    """Return `model` whose measured quantities carry the channel delays."""
    return model.vary(name, PARAMETERS, stage, transform)

"""Glove preload: the glove compressed differently in the transmissibility test.

Physics: a glove material's dynamic stiffness depends strongly on its static compression. Foams
stiffen as their cells close (the plateau-to-densification rise of cellular solids) and gels
and air bladders change their contact area with the load, so that a material tested for
dynamic stiffness under one static preload behaves differently between hand and handle, where
ISO 10819:2013 prescribes a 30 N grip and a 50 N push and the palm adapter concentrates the
load. This extension lets the glove seen in the transmissibility test differ from the glove of
the dynamic-stiffness test by a factor ``preload_k`` on its storage stiffness and a factor
``preload_c`` on its loss stiffness: ``K_g' = preload_k Re K_g + i preload_c Im K_g``, applied
to the composed glove law (any ``glove``-stage variant included). Equal factors scale the whole
glove; a Kelvin-Voigt glove ``k4 + i omega c4`` becomes ``preload_k k4 + i omega preload_c c4``.

Measurement changed: the glove transmissibility only (magnitude and phase: the glove resonance
on the hand moves with ``sqrt(preload_k)`` and its peak with the damping); the dynamic stiffness
and the apparent mass are measured without it.

Signature: a ``coupling``-stage variant adding ``preload_k`` [1] and ``preload_c`` [1]; it
changes ``transmissibility`` in magnitude and phase, broadly (from the glove-on-hand resonance,
typically 20-300 Hz, upwards). Both factors need the dynamic stiffness (the glove they scale)
and the transmissibility (where the scaled glove is seen). The apparent mass makes them
clear-cut; without it, a glove scaled by ``s`` looks like a hand whose driving-point stiffness
is scaled by ``1 / s``, and the two are told apart only because the palm and finger masses
``m1, m2`` are held at the body-mass rule (strongly correlated, not degenerate). With equal
factors ``s`` it is exactly a hand whose whole driving-point stiffness in the transmissibility
test is ``1 / s`` times that of the apparent-mass test (``TR = s K / (s K + S) = K / (K + S /
s)``): a hand gripping harder in one test than in the other shows as this effect.
Null: ``preload_k = preload_c = 1`` (the glove of the dynamic-stiffness test exactly).

Rival (``rivals``): the hand differing between the tests, its driving-point stiffness in the
transmissibility test ``S' = grip_k Re S_hand + i grip_c Im S_hand`` (a harder grip or push
compresses the palm tissue, another posture changes the arm's share; Dong et al. 2005 measured
the hand's driving-point impedance changing with grip and push force). No candidate describes
it, and with equal factors it is exactly this effect (``grip = 1 / preload``); with different
factors the two differ, because the glove's and the hand's stiffness change differently with
frequency, and the data decide when they can. The effect is at most as likely as it is against
the best plausible rival, and a rival better by more than the search's BIC margin removes it:
the transmissibility test then differs from the others by physics no candidate names. Hand
factors are plausible within 0.4-2.5 (bounds 0.125-8). The second rival is the palm tissue
differing between the tests, what a harder grip changes first: the contact tissue ``k1 + i omega
c1`` of the transmissibility test scaled by ``tissue_k`` (storage) and ``tissue_c`` (loss), the
rest of the hand behind it (recovered from ``S_hand``: ``1 / (S_hand + omega^2 m_ts) - 1 /
E_t``) kept; same plausible factors.

Ranges: the factors fit in log space within 0.2-8; plausible 0.5-4. The tangent (dynamic)
stiffness of a foam depends on its static strain: past the linear-elastic start the cell walls
buckle and it drops onto the stress plateau, then it rises several-fold as the cells close
towards densification (Gibson & Ashby, Cellular Solids, 2nd ed., 1997, ch. 5), so that the same
material pressed harder or less hard between hand and handle than in its stiffness test reads
from about half to about four times as stiff; gels and air bladders change their contact area
with the load to similar effect. A larger factor means the two tests are not of the same
material state.

Reference: ISO 10819:2013, clause 6 (grip 30 N, push 50 N on the instrumented handle); ISO
13753:2008 (transmissibility of resilient materials loaded by the hand-arm system, with its
static load); Dong et al. (2009) on glove material dynamic stiffness under the mechanical-
impedance method; Dong, R. G. et al. (2005), Effects of hand grip and push forces on the
driving-point impedance of the hand-arm system (J. Sound Vib.); Gibson & Ashby (1997).
"""

from __future__ import annotations

import numpy as np

from app.physics import Model, Parameter, ParameterTable

from . import CONTRACT, Rival

__all__ = [*CONTRACT, "plausible", "rivals"]

name = "glove_preload"
title = "Glove compressed differently in the transmissibility test"
stage = "coupling"
applies_to = "coupling"
measurement = "transmissibility (the glove between hand and handle, not the glove tested alone)"
physics = (
    "a glove compressed differently between hand and handle than in its dynamic-stiffness test, "
    "so that its stiffness and damping in the transmissibility test differ by a factor"
)

PARAMETERS = ParameterTable(
    [
        Parameter(
            "preload_k", "1", 1.0, (0.2, 8.0), "storage-stiffness factor in the TR test", "other"
        ),
        Parameter(
            "preload_c", "1", 1.0, (0.2, 8.0), "loss-stiffness factor in the TR test", "other"
        ),
    ]
)

#: Physically plausible fitted factors (Gibson & Ashby: two- to four-fold stiffening).
plausible = {"preload_k": (0.5, 4.0), "preload_c": (0.5, 4.0)}

_GLOVE_IN_TR = (("dynamic_stiffness", "transmissibility"),)
requires = {"preload_k": _GLOVE_IN_TR, "preload_c": _GLOVE_IN_TR}

signature = {"transmissibility": ("magnitude", "phase")}
band_hz = None

grid = {
    "preload_k": (0.5, 0.8, 1.3, 2.0, 3.0),
    "preload_c": (0.5, 1.0, 2.5),
}


def transform(omega: np.ndarray, s_hand: np.ndarray, k_g: np.ndarray, p: dict):
    """Return ``(S_hand, preload_k Re K_g + i preload_c Im K_g)``: the glove as preloaded."""
    return s_hand, p["preload_k"] * k_g.real + 1j * p["preload_c"] * k_g.imag


def apply(model: Model) -> Model:
    """Return `model` whose transmissibility sees the differently compressed glove."""
    return model.vary(name, PARAMETERS, stage, transform)


def _hand_in_tr(omega: np.ndarray, s_hand: np.ndarray, k_g: np.ndarray, p: dict):
    """Return ``(grip_k Re S_hand + i grip_c Im S_hand, K_g)``: the hand of the TR test."""
    return p["grip_k"] * s_hand.real + 1j * p["grip_c"] * s_hand.imag, k_g


def _tissue_in_tr(omega: np.ndarray, s_hand: np.ndarray, k_g: np.ndarray, p: dict):
    """Return the hand of the TR test with its contact tissue ``k1 + i omega c1`` scaled by
    ``tissue_k`` (storage) and ``tissue_c`` (loss), and `k_g` unchanged.

    The hand is the contact mass ``m_ts`` on the tissue element ``E_t`` in series with the
    rest of the hand behind it: ``S_hand = -omega^2 m_ts + 1 / (1 / E_t + Y_in)``. The rest's
    compliance ``Y_in = 1 / (S_hand + omega^2 m_ts) - 1 / E_t`` follows from `s_hand` (whatever
    the hand variants put behind the tissue: an arm at the palm), and is kept.
    """
    e_t = p["k1"] + 1j * omega * p["c1"]
    y_in = 1.0 / (s_hand + omega**2 * p["m_ts"]) - 1.0 / e_t
    e_tr = p["tissue_k"] * p["k1"] + 1j * omega * p["tissue_c"] * p["c1"]
    return -(omega**2) * p["m_ts"] + 1.0 / (1.0 / e_tr + y_in), k_g


def _describe_tissue(values: dict) -> str:
    return (
        "a hand whose contact tissue in the transmissibility test is "
        f"x{values['tissue_k']:.3g} as stiff and x{values['tissue_c']:.3g} as damped as in the "
        "apparent-mass test (the palm tissue compressed by a harder grip or push)"
    )


def _describe_hand(values: dict) -> str:
    return (
        "a hand whose driving-point stiffness in the transmissibility test is "
        f"x{values['grip_k']:.3g} (storage) and x{values['grip_c']:.3g} (loss) that of the "
        "apparent-mass test (a harder or lighter grip or push, another posture)"
    )


#: What tells either rival from a preload: the other measurements under the same grip and load.
_GRIP_ADVICE = (
    "Measure the apparent mass under the transmissibility test's grip and push, or the "
    "glove's dynamic stiffness under its static load there."
)

rivals = (
    Rival(
        name="hand_in_tr",
        title="the hand differing between the tests",
        stage="coupling",
        PARAMETERS=ParameterTable(
            [
                Parameter("grip_k", "1", 1.0, (0.125, 8.0), "hand storage factor in TR", "other"),
                Parameter("grip_c", "1", 1.0, (0.125, 8.0), "hand loss factor in TR", "other"),
            ]
        ),
        plausible={"grip_k": (0.4, 2.5), "grip_c": (0.4, 2.5)},
        grid={"grip_k": (0.5, 0.8, 1.25, 2.0), "grip_c": (0.5, 1.0, 2.0)},
        transform=_hand_in_tr,
        describe=_describe_hand,
        advice=_GRIP_ADVICE,
    ),
    Rival(
        name="hand_tissue_in_tr",
        title="the palm tissue differing between the tests",
        stage="coupling",
        PARAMETERS=ParameterTable(
            [
                Parameter("tissue_k", "1", 1.0, (0.125, 8.0), "tissue stiffness factor", "other"),
                Parameter("tissue_c", "1", 1.0, (0.125, 8.0), "tissue damping factor", "other"),
            ]
        ),
        plausible={"tissue_k": (0.4, 2.5), "tissue_c": (0.4, 2.5)},
        grid={"tissue_k": (0.5, 0.8, 1.25, 2.0), "tissue_c": (0.5, 1.0, 2.0)},
        transform=_tissue_in_tr,
        describe=_describe_tissue,
        advice=_GRIP_ADVICE,
    ),
)

"""Tissue layer: the palm tissue as two compliant layers in series, with a mass between them.

Physics: the paper lumps the palm's soft tissue into one mass ``m_ts`` on one spring and damper
``k1, c1``. Real palm tissue is layered (skin, subcutaneous fat, muscle). This extension splits
the tissue element ``k1 + i omega c1`` into an outer and an inner layer in series with a tissue
mass ``m_layer`` between them: the outer layer takes the share ``q_layer`` of the compliance
(``(k1 + i omega eta_layer c1) / q_layer``), the inner one the rest (``(k1 + i omega c1) /
(1 - q_layer)``), so that with a massless middle node and equal damping ratios the series
combination is exactly the paper's element. The middle mass adds a second tissue resonance
(typically 60-300 Hz) to the apparent mass.

Measurement changed: the apparent mass at the palm, above all above 30 Hz, and through the hand
the glove transmissibility; the glove dynamic stiffness is unchanged.

Signature: a ``hand``-stage variant adding ``m_layer`` [kg], ``q_layer`` [1] (outer share of
the compliance), ``eta_layer`` [1] (outer damping factor). It replaces the base hand's element
``k1/c1`` between ``ts`` and ``z1``. It changes the apparent mass and the transmissibility in
magnitude and phase, broadly (the second tissue resonance may lie anywhere from tens of Hz to
beyond the measured range, and its share of the compliance shifts the first). All three are
identifiable from the apparent mass, or from a transmissibility with the dynamic stiffness
(which fixes the glove, so that the hand's driving-point stiffness follows).
Null: ``m_layer = 0``, ``eta_layer = 1`` (any ``q_layer``).

Ranges: ``m_layer`` 0-80 g, plausible 2-60 g: the paper's contact tissue ``m_ts`` is 6 g, and
the soft tissue of the palm that can move against the metacarpals (skin, fat pad, the thenar and
hypothenar muscles) weighs some tens of grams. ``q_layer`` 0.001-0.999 and ``eta_layer``
0.001-100 (plausible 0.001-50: an undamped outer layer is physical, the layer's mode being
damped by the inner one; the mode itself must be damped as tissue is, a damping ratio in
`ZETA_RANGE`, `admissible`), both fitted in log space: skin over a fat pad is stiffer and
less damped than the tissue below it, so that the truth-equivalent points of layered tissue lie
at small shares and damping factors (``q_layer`` 0.002-0.06, ``eta_layer`` 0.01-0.03), which the
grid reaches.

Rival: beside a named arm, the rest of the arm (an upper arm behind the elbow, held at the
shoulder: `rivals`) adds a mode to the hand as the layer does; the one-segment arm candidate
short of a real arm leaves one, which the layer would otherwise take up.

Reference: Wu, Dong et al., J. Biomech. 37 (2004) 1921 (multi-layer finger tissue); Dong et
al., J. Sound Vib. 2005, on palm tissue layers and hand-arm apparent mass; ISO 10068:2012 (the
tissue masses of its lumped hand-arm models).
"""

from __future__ import annotations

from app.physics import (
    LumpedSystem,
    Model,
    Parameter,
    ParameterTable,
    complex_element,
    spring_damper,
)

from . import CONTRACT, Rival

__all__ = [*CONTRACT, "ZETA_RANGE", "admissible", "plausible", "rivals"]

name = "tissue_layer"
title = "A further tissue layer at the contact"
stage = "hand"
applies_to = "hand"
measurement = "apparent mass (and, through the hand, transmissibility)"
physics = (
    "a second compliant layer of palm tissue with its own mass, in series with the contact "
    "tissue that the paper models as a single mass on one spring"
)

PARAMETERS = ParameterTable(
    [
        Parameter(
            "m_layer", "kg", 0.0, (0.0, 0.08), "mass between the tissue layers", "mass", False
        ),
        Parameter(
            "q_layer", "1", 0.5, (1e-3, 0.999), "outer layer's share of the compliance", "other"
        ),
        Parameter("eta_layer", "1", 1.0, (1e-3, 100.0), "outer layer damping factor", "damping"),
    ]
)

#: Physically plausible fitted values: a tissue layer of at least 2 g (the contact tissue
#: m_ts is about 6 g) and at most 60 g; an outer layer from undamped (the fitting bound: skin
#: over a fat pad may carry hardly any of the layer's damping) to 50 times more damped than the
#: tissue below it.
plausible = {"m_layer": (0.002, 0.06), "q_layer": (1e-3, 0.999), "eta_layer": (1e-3, 50.0)}

#: The damping ratios of the layer's own mode (the layer mass between its two layers, the palm
#: side held) that tissue can have: soft tissue is lossy (loss factors of skin and subcutaneous
#: tissue of about 0.1-1, damping ratios of 0.05-0.5), so that a sharper mode is no tissue (it
#: would be a transducer's mounting resonance); and a layer whose mode is damped far beyond
#: critical adds no second resonance (the extension's physics): its mass moves with the tissue
#: on one side, a contact mass or an arm behind the palm by another name. (The benchmark's
#: layered-tissue truths are fitted at 0.18-1.4.)
ZETA_RANGE = (0.05, 2.0)


def admissible(model: Model, freq_hz, values: dict) -> str:
    """Return why the fitted layer is not tissue (its mode's damping ratio outside
    `ZETA_RANGE`), or empty."""
    p = model.resolve(values)
    q, m = p["q_layer"], p["m_layer"]
    if m <= 0:
        return ""
    stiffness = p["k1"] / q + p["k1"] / (1 - q)
    damping = p["eta_layer"] * p["c1"] / q + p["c1"] / (1 - q)
    zeta = damping / (2 * (stiffness * m) ** 0.5)
    lo, hi = ZETA_RANGE
    if not lo <= zeta <= hi:
        return f"its mode's damping ratio {zeta:.3g} is outside the {lo:g}-{hi:g} of soft tissue"
    return ""


_HAND = (("apparent_mass",), ("dynamic_stiffness", "transmissibility"))
requires = {"m_layer": _HAND, "q_layer": _HAND, "eta_layer": _HAND}

signature = {
    "apparent_mass": ("magnitude", "phase"),
    "transmissibility": ("magnitude", "phase"),
}
band_hz = None

grid = {
    "m_layer": (0.003, 0.008, 0.02, 0.05),
    "q_layer": (0.002, 0.006, 0.02, 0.06, 0.2, 0.6),
    "eta_layer": (0.003, 0.02, 0.1, 0.5, 2.0, 10.0),
}


def transform(system: LumpedSystem, p: dict) -> LumpedSystem:
    """Return the hand `system` with its element ``k1/c1`` split into two layers and a mass."""
    q, eta = p["q_layer"], p["eta_layer"]
    outer = complex_element(
        "outer", ("ts", "layer"), lambda w: (p["k1"] + 1j * w * eta * p["c1"]) / q
    )
    inner = complex_element(
        "inner", ("layer", "z1"), lambda w: (p["k1"] + 1j * w * p["c1"]) / (1 - q)
    )
    return system.with_changes(
        dofs=("layer",),
        mass={("layer", "layer"): p["m_layer"]},
        elements=(outer, inner),
        remove=("k1/c1",),
    )


def apply(model: Model) -> Model:
    """Return `model` with the layered palm tissue."""
    return model.vary(name, PARAMETERS, stage, transform)


def _rest_of_arm(system: LumpedSystem, p: dict) -> LumpedSystem:
    """Return the hand `system` with an upper arm behind the arm's DOF (behind the palm when
    the model has no arm), held to the body at the shoulder."""
    behind = "arm" if "arm" in system.dofs else "z1"
    return system.with_changes(
        dofs=("upper",),
        mass={("upper", "upper"): p["m_up"]},
        elements=(
            spring_damper("k_up/c_up", (behind, "upper"), p["k_up"], p["c_up"]),
            spring_damper("k_sh/c_sh", ("upper",), p["k_sh"], p["c_sh"]),
        ),
    )


def _describe_rest_of_arm(v: dict) -> str:
    joints = (("k_up", "elbow"), ("k_sh", "shoulder"))
    held = ", ".join(f"{v[n]:.3g} N/m at the {joint}" for n, joint in joints if n in v)
    return f"an upper arm of {v['m_up']:.2g} kg behind the arm" + (f" ({held})" if held else "")


#: Beside a named arm, a tissue layer adds a second mode to the hand; so does the rest of the
#: arm (the candidate arm is one segment, free behind the wrist; a real arm is a forearm and an
#: upper arm, held at the shoulder). With the arm's form short of the truth, the tissue layer
#: takes up what the arm leaves (on a fine grid, or noise-free data, a two-segment arm was named
#: an arm and a tissue layer at probability 1). This rival is that rest of the arm in its place.
rivals = (
    Rival(
        name="upper_arm",
        title="the rest of the arm (an upper arm behind the elbow, held at the shoulder)",
        stage="hand",
        PARAMETERS=ParameterTable(
            [
                Parameter("m_up", "kg", 0.0, (0.0, 5.0), "upper arm mass", "mass"),
                Parameter("k_up", "N/m", 5e3, (10.0, 1e7), "elbow stiffness", "stiffness"),
                Parameter("c_up", "N*s/m", 20.0, (0.01, 5e3), "elbow damping", "damping"),
                Parameter("k_sh", "N/m", 0.0, (0.0, 1e6), "shoulder stiffness", "stiffness"),
                Parameter("c_sh", "N*s/m", 0.0, (0.0, 5e3), "shoulder damping", "damping"),
            ]
        ),
        plausible={"m_up": (0.1, 5.0)},
        grid={
            "m_up": (0.5, 1.5),
            "k_up": (2e3, 2e4),
            "c_up": (10.0, 50.0),
            "k_sh": (0.0, 1e3),
            "c_sh": (0.0, 50.0),
        },
        transform=_rest_of_arm,
        describe=_describe_rest_of_arm,
        advice=(
            "A layered palm tissue and the rest of the arm both add a mode to the hand: measure "
            "the apparent mass down to a few hertz (where the arm's segments move with the "
            "palm and the shoulder holds them) and the transmissibility to the palm over a wide "
            "band, to tell them apart."
        ),
        needs=("arm_inertia",),
        optional=("k_sh", "c_sh"),
    ),
)

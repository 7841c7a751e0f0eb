"""Concealed truth models and noisy synthetic datasets for proving the diagnosis.

Each truth model contains one effect in a form that is *not* the candidate extension's form, with
parameters drawn per seed, so that the benchmark tests whether the diagnosis recognises the
physics rather than its own equations:

``none``
    The paper's model alone (hand and glove parameters varied per seed).
``arm_inertia``
    A two-segment arm: palm -(wrist)- forearm mass -(elbow)- upper-arm mass -(shoulder)- ground.
``tissue_layer``
    Two further tissue layers in series: contact -(skin)- skin mass -(fat)- fat mass -(k1)- palm
    (the candidate splits ``k1`` into one pair of layers with one mass).
``glove_viscoelasticity``
    A power-law foam ``k4 (i omega / omega_r)^alpha + i omega c4`` or a Zener (standard linear
    solid) foam ``k4 + i omega c4 + k_m i omega tau / (1 + i omega tau)``.
``interface_mass``
    A palm adapter of mass ``m_a`` on a finite contact stiffness between glove and palm, the
    transmissibility measured on the adapter.
``sensor_delay``
    A Butterworth anti-alias filter (order 4-8, cut-off 1-4 kHz: magnitude droop and phase) in
    one channel of one measured ratio.

Noise is multiplicative: log-normal in magnitude (2-4 %) and normal in phase (1-3 deg), drawn
per quantity; about half the datasets carry the true ``std`` column, the rest leave the noise
to be estimated.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from app.physics import (
    Model,
    ParameterTable,
    Spectrum,
    apparent_mass,
    dynamic_stiffness,
    paper_model,
    spring_damper,
    transmissibility,
)

__all__ = ["EFFECTS", "SyntheticDataset", "base_parameters", "make_dataset", "truth_model"]

#: Truth families, ``none`` first.
EFFECTS = (
    "none",
    "arm_inertia",
    "tissue_layer",
    "glove_viscoelasticity",
    "interface_mass",
    "sensor_delay",
)

_NO_PARAMS = ParameterTable([])


@dataclass(frozen=True)
class SyntheticDataset:
    """One synthetic measurement set with its concealed truth.

    Attributes
    ----------
    effect : str
        The truth family (one of `EFFECTS`).
    description : str
        The truth model in words, with its drawn parameter values.
    params : dict
        Base-model parameter values of the truth.
    truth : dict
        Parameters of the concealed effect.
    data : dict
        ``{quantity: Spectrum}``, noisy.
    clean : dict
        ``{quantity: Spectrum}``, noise free.
    noise : dict
        ``{quantity: (sigma_magnitude, sigma_phase_deg)}``.
    """

    effect: str
    description: str
    params: dict
    truth: dict
    data: dict
    clean: dict
    noise: dict = field(default_factory=dict)


def base_parameters(rng: np.random.Generator) -> dict:
    """Return paper-model parameters scattered around Table 2 (identifiable ones +-30 %).

    The palm and finger masses stay at Table 2 (the paper derives them from the body mass).
    """
    scale = {"k1": 0.3, "c1": 0.3, "kr3": 0.3, "cr3": 0.3, "m_ts": 0.3, "k4": 0.3, "c4": 0.3}
    p = {
        name: paper_model().params[name].default * rng.uniform(1 - s, 1 + s)
        for name, s in scale.items()
    }
    return p  # m1, m2 at Table 2: known from the body mass, as in the paper


def _two_segment_arm(model: Model, rng):
    t = {
        "m_forearm": rng.uniform(0.4, 1.2),
        "k_wrist": 10 ** rng.uniform(4.0, 5.0),
        "c_wrist": rng.uniform(10.0, 50.0),
        "m_upper": rng.uniform(0.8, 2.0),
        "k_elbow": 10 ** rng.uniform(3.0, 4.0),
        "c_elbow": rng.uniform(20.0, 80.0),
        "k_shoulder": 10 ** rng.uniform(2.5, 3.5),
        "c_shoulder": rng.uniform(20.0, 80.0),
    }
    base = model.hand

    def hand(p):
        return base(p).with_changes(
            dofs=("forearm", "upper"),
            mass={("forearm", "forearm"): t["m_forearm"], ("upper", "upper"): t["m_upper"]},
            elements=(
                spring_damper("wrist", ("z1", "forearm"), t["k_wrist"], t["c_wrist"]),
                spring_damper("elbow", ("forearm", "upper"), t["k_elbow"], t["c_elbow"]),
                spring_damper("shoulder", ("upper",), t["k_shoulder"], t["c_shoulder"]),
            ),
        )

    text = (
        f"two-segment arm: forearm {t['m_forearm']:.2f} kg (wrist {t['k_wrist']:.3g} N/m, "
        f"{t['c_wrist']:.3g} N*s/m), upper arm {t['m_upper']:.2f} kg (elbow {t['k_elbow']:.3g} "
        f"N/m), shoulder {t['k_shoulder']:.3g} N/m"
    )
    return model.extend("two_segment_arm", _NO_PARAMS, hand=hand), t, text


def _two_layer_tissue(model: Model, rng):
    t = {
        "m_skin": rng.uniform(0.004, 0.012),
        "m_fat": rng.uniform(0.008, 0.025),
        "k_skin": 10 ** rng.uniform(3.8, 4.6),
        "c_skin": rng.uniform(1.0, 6.0),
        "k_fat": 10 ** rng.uniform(3.6, 4.4),
        "c_fat": rng.uniform(2.0, 10.0),
    }
    base = model.hand

    def hand(p):
        # contact -(skin)- skin mass -(fat)- fat mass -(k1, c1)- palm: two layers in series
        return base(p).with_changes(
            dofs=("skin", "fat"),
            mass={("skin", "skin"): t["m_skin"], ("fat", "fat"): t["m_fat"]},
            elements=(
                spring_damper("k1/c1", ("fat", "z1"), p["k1"], p["c1"]),
                spring_damper("skin", ("ts", "skin"), t["k_skin"], t["c_skin"]),
                spring_damper("fat", ("skin", "fat"), t["k_fat"], t["c_fat"]),
            ),
            remove=("k1/c1",),
        )

    text = (
        f"two tissue layers in series: skin {t['m_skin'] * 1e3:.1f} g on {t['k_skin']:.3g} N/m, "
        f"fat {t['m_fat'] * 1e3:.1f} g on {t['k_fat']:.3g} N/m, then k1 to the palm"
    )
    return model.extend("two_layer_tissue", _NO_PARAMS, hand=hand), t, text


def _foam(model: Model, rng):
    omega_r = 2 * np.pi * 100.0
    if rng.random() < 0.5:
        t = {"law": "power", "alpha": rng.uniform(0.08, 0.2)}

        def glove(omega, p):
            return p["k4"] * (1j * omega / omega_r) ** t["alpha"] + 1j * omega * p["c4"]

        text = f"power-law foam: k4 (i omega / omega_r)^{t['alpha']:.3f} + i omega c4"
    else:
        t = {
            "law": "zener",
            "k_ratio": rng.uniform(0.5, 1.5),
            "tau": 1 / (2 * np.pi * rng.uniform(30.0, 150.0)),
        }

        def glove(omega, p):
            wt = 1j * omega * t["tau"]
            return p["k4"] + 1j * omega * p["c4"] + t["k_ratio"] * p["k4"] * wt / (1 + wt)

        text = (
            f"Zener foam: Maxwell branch {t['k_ratio']:.2f} k4 with relaxation at "
            f"{1 / (2 * np.pi * t['tau']):.0f} Hz"
        )
    return model.extend("foam", _NO_PARAMS, glove=glove), t, text


def _adapter(model: Model, rng):
    t = {
        "m_adapter": rng.uniform(0.005, 0.02),
        "k_contact": 10 ** rng.uniform(5.0, 6.0),
        "c_contact": rng.uniform(20.0, 100.0),
    }
    glove, hand = model.glove, model.hand

    def observe(quantity, omega, values, p):
        if quantity != "transmissibility":
            return values
        s_hand = hand(p).response(omega / (2 * np.pi), motion=False).driving_stiffness
        k_c = t["k_contact"] + 1j * omega * t["c_contact"]
        # adapter DOF between glove and palm tissue: its driving stiffness seen by the glove
        s_adapter = -(omega**2) * t["m_adapter"] + k_c * s_hand / (k_c + s_hand)
        k_g = glove(omega, p)
        return k_g / (k_g + s_adapter)

    text = (
        f"palm adapter {t['m_adapter'] * 1e3:.1f} g on contact stiffness {t['k_contact']:.3g} N/m"
    )
    return model.extend("adapter", _NO_PARAMS, observe=observe), t, text


def _filter(model: Model, rng):
    quantity = ("apparent_mass", "dynamic_stiffness", "transmissibility")[rng.integers(3)]
    t = {
        "quantity": quantity,
        "order": int(rng.integers(4, 9)),
        "f_cut_hz": rng.uniform(1000.0, 4000.0),
        "sign": int(rng.choice((-1, 1))),
    }
    b, a = signal.butter(t["order"], 2 * np.pi * t["f_cut_hz"], analog=True)

    def observe(q, omega, values, p):
        if q != quantity:
            return values
        h = signal.freqs(b, a, worN=omega)[1]
        return values * h ** t["sign"]

    where = "response" if t["sign"] > 0 else "reference"
    text = (
        f"order-{t['order']} Butterworth filter at {t['f_cut_hz']:.0f} Hz in the {where} "
        f"channel of the {quantity.replace('_', ' ')}"
    )
    return model.extend("filter", _NO_PARAMS, observe=observe), t, text


_TRUTHS = {
    "arm_inertia": _two_segment_arm,
    "tissue_layer": _two_layer_tissue,
    "glove_viscoelasticity": _foam,
    "interface_mass": _adapter,
    "sensor_delay": _filter,
}


def truth_model(effect: str, rng: np.random.Generator):
    """Return ``(model, effect_params, description)`` for one concealed truth family."""
    if effect not in EFFECTS:
        raise ValueError(f"unknown truth effect {effect!r}; known: {', '.join(EFFECTS)}")
    model = paper_model()
    if effect == "none":
        return model, {}, "the paper's model alone"
    return _TRUTHS[effect](model, rng)


def _noisy(clean: Spectrum, sigma_mag: float, sigma_deg: float, with_std: bool, rng):
    n = clean.freq_hz.size
    factor = np.exp(
        sigma_mag * rng.standard_normal(n) + 1j * np.deg2rad(sigma_deg) * rng.standard_normal(n)
    )
    values = clean.values * factor
    std = None
    if with_std:
        std = np.abs(clean.values) * np.hypot(sigma_mag, np.deg2rad(sigma_deg))
    return Spectrum(
        clean.freq_hz, values, clean.quantity, std=std, name=f"synthetic {clean.quantity}"
    )


def make_dataset(
    effect: str,
    seed: int,
    with_std: bool | None = None,
    transmissibility_data: bool = True,
) -> SyntheticDataset:
    """Return one noisy dataset whose truth contains `effect` (``none``: base model only).

    Parameters
    ----------
    effect : str
        Truth family, one of `EFFECTS`.
    seed : int
        Seeds the truth parameters, the grids and the noise.
    with_std : bool, optional
        Attach the true ``std``; default: drawn (about half the datasets).
    transmissibility_data : bool
        Include a measured transmissibility (20-800 Hz).
    """
    rng = np.random.default_rng([seed, EFFECTS.index(effect)])
    model, truth, description = truth_model(effect, rng)
    params = base_parameters(rng)
    if with_std is None:
        with_std = bool(rng.random() < 0.5)
    step = rng.choice((1.0, 2.0, 2.5))
    grids = {
        "apparent_mass": np.arange(10.0, 400.0 + step / 2, step),
        "dynamic_stiffness": np.arange(10.0, 400.0 + step / 2, step),
    }
    if transmissibility_data:
        grids["transmissibility"] = np.arange(20.0, 800.0 + 2 * step, 2 * step)
    funcs = {
        "apparent_mass": apparent_mass,
        "dynamic_stiffness": dynamic_stiffness,
        "transmissibility": transmissibility,
    }
    clean, data, noise = {}, {}, {}
    for quantity, f in grids.items():
        clean[quantity] = Spectrum(f, funcs[quantity](model, f, params), quantity, name="truth")
        noise[quantity] = (rng.uniform(0.02, 0.04), rng.uniform(1.0, 3.0))
        data[quantity] = _noisy(clean[quantity], *noise[quantity], with_std, rng)
    return SyntheticDataset(effect, description, params, truth, data, clean, noise)

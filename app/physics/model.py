"""Hand-glove models: apparent mass, glove dynamic stiffness and glove transmissibility.

A `Model` bundles a hand (a function of the parameters returning a `LumpedSystem` whose contact
DOF ``ts`` is the palm surface), a glove law (complex dynamic stiffness ``K_g(omega)``,
massless) and an optional measurement hook. The glove on the hand is the hand system with one
more DOF ``y``
(the glove's outer face, driven) joined to ``ts`` by the glove; transmissibility is ``z_ts / y``
(paper eq. 6). For a massless glove this equals ``K_g / (K_g - omega^2 M_ap)``.

Candidate physics extensions (`app.diagnose.extensions`) return modified `Model` objects.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from .glove import GLOVE_PARAMETERS, kelvin_voigt
from .hand import HAND_PARAMETERS, masses_from_body_mass, paper_hand
from .params import ParameterTable, check_freq_hz
from .spectrum import Spectrum
from .system import LumpedSystem, complex_element

__all__ = [
    "Model",
    "Prediction",
    "apparent_mass",
    "couple",
    "dynamic_stiffness",
    "paper_model",
    "predict",
    "transmissibility",
]

HandBuilder = Callable[[dict], LumpedSystem]
GloveLaw = Callable[[np.ndarray, dict], np.ndarray]
Observer = Callable[[str, np.ndarray, np.ndarray, dict], np.ndarray]


@dataclass(frozen=True)
class Model:
    """A hand-glove model: parameter table, hand system, glove law, measurement hook.

    Parameters
    ----------
    name : str
        Identifier (``paper``, or ``paper+arm_inertia`` once extended).
    params : ParameterTable
        Every parameter the model takes, with defaults and bounds.
    hand : callable
        ``hand(p) -> LumpedSystem`` with contact DOF ``ts``.
    glove : callable
        ``glove(omega, p) -> K_g`` [N/m], ``omega`` in rad/s.
    observe : callable, optional
        ``observe(quantity, omega, values, p) -> values``: what the measurement chain does to the
        true response (a sensor delay, say). Identity when None.
    extensions : tuple of str
        Effect ids applied on top of the base model.
    """

    name: str
    params: ParameterTable
    hand: HandBuilder
    glove: GloveLaw
    observe: Observer | None = None
    extensions: tuple[str, ...] = field(default=())

    def resolve(self, params: Mapping[str, object] | None = None) -> dict:
        """Merge `params` over the defaults and validate them.

        A body mass ``Mt`` [kg] may be given instead of ``m1`` and ``m2``; it then sets them by
        the paper's rule unless they are also given.
        """
        values = dict(params or {})
        if "Mt" in values:
            body = values.pop("Mt")
            try:
                body = float(body)
            except (TypeError, ValueError):
                raise ValueError(f"parameter Mt = {body!r} is not a number") from None
            for key, value in masses_from_body_mass(body).items():
                values.setdefault(key, value)
        return self.params.resolve(values)

    def extend(self, name: str, params: ParameterTable, hand=None, glove=None, observe=None):
        """Return a copy with extra parameters and replaced hand, glove or observer."""
        return replace(
            self,
            name=f"{self.name}+{name}",
            params=self.params + params,
            hand=hand or self.hand,
            glove=glove or self.glove,
            observe=observe or self.observe,
            extensions=(*self.extensions, name),
        )


def paper_model() -> Model:
    """Return the paper's model: 2-DOF hand with palm tissue, Kelvin-Voigt glove (Table 2)."""
    return Model("paper", HAND_PARAMETERS + GLOVE_PARAMETERS, paper_hand, kelvin_voigt)


def couple(hand: LumpedSystem, glove: Callable[[np.ndarray], np.ndarray]) -> LumpedSystem:
    """Return the glove-on-hand system: DOF ``y`` (driven) joined to the contact by the glove.

    Parameters
    ----------
    hand : LumpedSystem
        The hand, contact DOF ``ts`` (its contact mass is the tissue plus any interface mass).
    glove : callable
        ``glove(omega) -> K_g`` [N/m], massless.
    """
    element = complex_element("glove", ("y", hand.contact), glove)
    return replace(hand, dofs=("y", *hand.dofs), elements=(*hand.elements, element), contact="y")


def _hand_stiffness(model: Model, f: np.ndarray, p: dict) -> np.ndarray:
    """Driving-point dynamic stiffness of the hand at the palm contact [N/m]."""
    return model.hand(p).response(f, motion=False).driving_stiffness


def _glove_stiffness(model: Model, omega: np.ndarray, p: dict) -> np.ndarray:
    """Glove dynamic stiffness [N/m], broadcast to the frequency axis."""
    k_g = np.asarray(model.glove(omega, p), dtype=complex)
    return np.broadcast_to(k_g, np.broadcast_shapes(k_g.shape, omega.shape)).copy()


def _observe(model: Model, quantity: str, omega, values, p):
    return values if model.observe is None else model.observe(quantity, omega, values, p)


def apparent_mass(model: Model, freq_hz, params=None) -> np.ndarray:
    """Return the apparent mass at the palm, F / a at the contact [kg] (paper eq. 4).

    Parameters
    ----------
    model : Model
        The hand-glove model.
    freq_hz : array_like
        Frequency [Hz], shape ``(nf,)``.
    params : mapping, optional
        Parameter values over the defaults; arrays of shape ``(P, 1)`` give ``(P, nf)`` results.
    """
    f = check_freq_hz(freq_hz)
    p = model.resolve(params)
    omega = 2 * np.pi * f
    values = -_hand_stiffness(model, f, p) / omega**2
    return _observe(model, "apparent_mass", omega, values, p)


def dynamic_stiffness(model: Model, freq_hz, params=None) -> np.ndarray:
    """Return the glove dynamic stiffness K_g = F / x [N/m] (paper eq. 5).

    Parameters
    ----------
    model : Model
        The hand-glove model.
    freq_hz : array_like
        Frequency [Hz].
    params : mapping, optional
        Parameter values over the defaults.
    """
    f = check_freq_hz(freq_hz)
    p = model.resolve(params)
    omega = 2 * np.pi * f
    values = _glove_stiffness(model, omega, p)
    return _observe(model, "dynamic_stiffness", omega, values, p)


def transmissibility(model: Model, freq_hz, params=None) -> np.ndarray:
    """Return the glove transmissibility to the palm, z_ts / y [1] (paper eq. 6).

    Parameters
    ----------
    model : Model
        The hand-glove model.
    freq_hz : array_like
        Frequency [Hz].
    params : mapping, optional
        Parameter values over the defaults.
    """
    f = check_freq_hz(freq_hz)
    p = model.resolve(params)
    omega = 2 * np.pi * f
    # Substructuring: the massless glove joins y to the hand's contact, so
    # z_ts / y = K_g / (K_g + S_hand) with S_hand the hand's driving-point stiffness. This is
    # the coupled system `couple(hand, glove)` solved exactly (tests check it to 1e-12) at the
    # cost of the hand alone.
    k_g = _glove_stiffness(model, omega, p)
    values = k_g / (k_g + _hand_stiffness(model, f, p))
    return _observe(model, "transmissibility", omega, values, p)


@dataclass(frozen=True)
class Prediction:
    """Model spectra on one grid.

    Attributes
    ----------
    freq_hz : ndarray
        Frequency [Hz].
    apparent_mass : ndarray
        Apparent mass at the palm [kg], complex.
    dynamic_stiffness : ndarray
        Glove dynamic stiffness [N/m], complex.
    transmissibility : ndarray
        Glove transmissibility to the palm [1], complex.
    params : dict
        The resolved parameter values.
    model : str
        Model name.
    """

    freq_hz: np.ndarray
    apparent_mass: np.ndarray
    dynamic_stiffness: np.ndarray
    transmissibility: np.ndarray
    params: dict
    model: str

    def spectrum(self, quantity: str) -> Spectrum:
        """Return one quantity as a `Spectrum`."""
        return Spectrum(self.freq_hz, getattr(self, quantity), quantity, name=self.model)


def predict(model: Model, freq_hz, params=None) -> Prediction:
    """Return apparent mass, glove dynamic stiffness and transmissibility on one grid.

    The hand is solved once: apparent mass and transmissibility share its driving-point
    stiffness (the same values `apparent_mass` and `transmissibility` return).
    """
    f = check_freq_hz(freq_hz)
    p = model.resolve(params)
    omega = 2 * np.pi * f
    s_hand = _hand_stiffness(model, f, p)
    k_g = _glove_stiffness(model, omega, p)
    return Prediction(
        f,
        _observe(model, "apparent_mass", omega, -s_hand / omega**2, p),
        _observe(model, "dynamic_stiffness", omega, k_g, p),
        _observe(model, "transmissibility", omega, k_g / (k_g + s_hand), p),
        p,
        model.name,
    )

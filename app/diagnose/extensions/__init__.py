"""Candidate physics extensions, one self-describing module per effect, found automatically.

Every module in this package (not starting with ``_``) is a candidate. It defines:

``name``
    The effect id (``arm_inertia``), used in the diagnosis JSON.
``title``
    A short human title.
``stage``
    Where the effect enters the model, one of `app.physics.STAGES` (the stage contract below).
``applies_to``
    ``"hand"``, ``"glove"`` or ``"coupling"``: the part of the model the diagnosis attributes the
    effect to (its stage for those three; a fixture or sensor effect sits in a measurement
    chain and says which part that chain's mismatch points to).
``measurement``
    Which measured quantities it changes, in words.
``physics``
    One sentence naming the physics, used in the plain-language explanation.
``PARAMETERS``
    An `app.physics.ParameterTable` (name, unit, default, bounds, description). The defaults
    are the *null* values: they reproduce the base model exactly (the extension switched off);
    `null` returns them.
``grid``
    ``{name: values}``: a coarse grid over the parameters that matter most, screened in one
    vectorised evaluation to start the nonlinear fit away from the null point.
``transform``
    The stage's transform (the contract below).
``apply(model) -> Model``
    The model with the effect added: ``model.vary(name, PARAMETERS, stage, transform)``.

Optionally ``plausible = {name: (low, high)}``: the physically plausible range of a fitted
value, narrower than the fitting bounds; a fit outside it is rejected as implausible. And
optionally ``admissible(model, freq_hz, values) -> str``: why a fit (the extended `model`, its
resolved `values`, on the supplied frequencies [Hz]) is not physical although each value is
plausible (a property of several parameters together, a tissue mode's damping), or empty.

The stage contract (`app.physics.model`). A model evaluates its variants stage by stage,
``hand``, ``glove``, ``coupling``, ``fixture``, ``sensor``, whatever order they were added in,
and within a stage in the order of the effect ids. Each transform receives the final result of
the stages below it at evaluation time and must not capture any part of the model:

``hand``: ``transform(system, p) -> LumpedSystem``
    Modify the hand system (add DOFs, mass, elements; replace an element by name).
``glove``: ``transform(omega, k_g, p) -> k_g``
    Modify the glove law ``K_g(omega, p)`` [N/m] (the dynamic-stiffness test and the glove in
    the transmissibility test alike).
``coupling``: ``transform(omega, s_hand, k_g, p) -> (s_hand, k_g)``
    What the transmissibility test adds between glove and hand: the pair entering
    ``TR = K_g / (K_g + S_hand)`` (``S_hand`` the hand's driving-point stiffness [N/m]); e.g. a
    mass between them, ``S_hand -> S_hand - omega^2 m_i``, or a glove compressed differently,
    ``K_g -> factor K_g``. Only the transmissibility changes.
``fixture``: ``transform(quantity, omega, values, p) -> values``
    Mechanical and additive, per measured quantity: return ``values + delta`` (a fixture mass
    left in a measured apparent mass, ``M + m_u``, or dynamic stiffness, ``K - omega^2 m_u``),
    `values` unchanged for the quantities it does not touch.
``sensor``: ``transform(quantity, omega, values, p) -> values``
    Multiplicative transfer of one measurement channel: return ``values * H(omega)`` (a delay
    ``exp(-i omega tau)``, a transducer mounting resonance).

Because fixture transforms only add and sensor transforms only multiply, any set of extensions
gives one model whatever the order (tests/diagnose/test_extensions.py checks every pair).
Adding an effect means adding a file here, nothing else.

The declaration contract: what an effect can change and what identifies it, declared by every
module (`DECLARED`), checked by `discover` for form and by tests/diagnose/test_extensions.py
against the model itself, so that the diagnosis can hold a candidate to it:

``signature``
    ``{quantity: parts}``, parts ``("magnitude", "phase")``, ``("magnitude",)`` or
    ``("phase",)``: what the effect can change in each measured quantity with the base
    parameters held (a hand effect changes the transmissibility through the hand, so it lists
    it). A quantity not listed is unchanged; a part not listed is unchanged exactly (a delay
    keeps every modulus). A refitted base may carry a mismatch into other quantities; that is
    the diagnosis' to allow for, not part of the signature.
``band_hz``
    ``(lo, hi)`` [Hz] (``hi`` may be ``inf``) where the change is concentrated: for parameter
    values in the plausible range, no quantity changes by more than a tenth of the effect's
    largest change outside it (judged on 2-2000 Hz); None when it can act anywhere (broad).
``requires``
    ``{parameter: alternatives}`` for every parameter, each alternative a tuple of quantities:
    the parameter is identifiable when every quantity of at least one alternative was supplied
    (`identifiable`). Otherwise the data cannot tell it from the base parameters (a fixture
    mass in the apparent mass is the tissue mass ``m_ts`` unless a transmissibility shows the
    true one), and the diagnosis fixes it at its null and does not count it.

Optionally:

``channel``
    ``{parameter: quantity}`` for a parameter that acts on that measured quantity only (a
    sensor or fixture in its measurement chain).
``terms``
    ``{term: parameters}``: independent terms of one law (a glove's fractional term and its
    relaxation), each of which acts alone; the search treats them as the channels of a
    channel-wise effect (a term within its noise of the null, or fitted implausibly, while
    another is not, is fixed at its null and not counted).
``depends``
    ``{parameter: size}``: the parameter acts only while the parameter `size` is away from its
    null (a wrist stiffness without an arm mass, a resonance's Q without the resonance); with
    `size` fixed at its null it is fixed there too and not counted.
``rivals``
    A tuple of `Rival`: physics outside the candidates that changes the same measurement in a
    similar way (a glove compressed harder in the transmissibility test, and a hand gripping
    harder there). The search fits each rival in the effect's place; the effect's probability
    is at most its BIC weight against the best plausible rival, and a rival better by more
    than `app.diagnose.search.BIC_MARGIN` removes it (`app.diagnose.search`).

And of the fitting starts: the first ``grid`` parameter is the effect's size (a mass, a
factor, a delay), and the grid reaches across the plausible range, so that starts drawn from
it can reach every physically possible fit.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cache
from types import ModuleType

import numpy as np

from app.physics import QUANTITIES, STAGES, Model, ParameterTable, Spectrum

__all__ = [
    "APPLIES_TO",
    "CONTRACT",
    "DECLARED",
    "PARTS",
    "REQUIRED",
    "Rival",
    "at_hand",
    "discover",
    "get",
    "identifiable",
]
__all__ += ["null"]

#: Parts of the model the diagnosis attributes an effect to.
APPLIES_TO = ("hand", "glove", "coupling")

#: Attributes every extension module must define.
REQUIRED = (
    "name",
    "title",
    "stage",
    "applies_to",
    "measurement",
    "physics",
    "PARAMETERS",
    "grid",
    "transform",
    "apply",
)


#: Declarations every extension module must make (the declaration contract).
DECLARED = ("signature", "band_hz", "requires")

#: What every extension module exports: its ``__all__`` starts with these, then its optional names.
CONTRACT = REQUIRED + DECLARED

#: Parts of a complex quantity a signature may name.
PARTS = ("magnitude", "phase")


@dataclass(frozen=True)
class Rival:
    """Physics outside the candidates that can stand in for an effect (module ``rivals``).

    A rival is never named as an explanation: it is what the data would equally be if the
    effect were not there, so that an effect is only as likely as it is against its rivals.

    Attributes
    ----------
    name : str
        Its id (a model variant's effect id; not a candidate's).
    title : str
        What it is, in words ("the hand differing between the tests").
    stage : str
        Its stage (the stage contract above).
    PARAMETERS : ParameterTable
        Its parameters; the defaults are its null.
    plausible : dict
        ``{name: (low, high)}``: a rival fitted outside this range does not count.
    grid : dict
        ``{name: values}``: fitting starts.
    transform : callable
        The stage's transform.
    describe : callable
        ``describe(values) -> str``: the fitted rival in words, for the diagnosis' limitations.
    advice : str
        The measurement that would tell the effect from the rival.
    replaces : tuple of str
        The effect's parameters it stands in for (a channel of a channel-wise effect: the
        stiffness rig's fixture mass, not the apparent-mass rig's); empty: the whole effect.
    admissible : callable, optional
        ``admissible(model, freq_hz, values) -> str``: why the fitted rival (`model` with it,
        fitted `values`, on the supplied frequencies [Hz]) is not physical, or empty; a
        rival that is not does not count.
    needs : tuple of str
        Effects the set must hold besides the effect for the rival to stand in for it (the
        rest of an arm needs the arm); empty: none.
    optional : tuple of str
        Parameters of an element the data may not see (the shoulder holding the upper arm):
        the rival is fitted with them at their null too, the nested form with fewer
        parameters, and the form the BIC prefers counts; empty: none.
    """

    name: str
    title: str
    stage: str
    PARAMETERS: ParameterTable
    plausible: dict
    grid: dict
    transform: Callable
    describe: Callable[[dict], str]
    advice: str
    replaces: tuple[str, ...] = ()
    admissible: Callable[[Model, np.ndarray, dict], str] | None = None
    needs: tuple[str, ...] = ()
    optional: tuple[str, ...] = ()

    def apply(self, model: Model) -> Model:
        """Return `model` with the rival added."""
        return model.vary(self.name, self.PARAMETERS, self.stage, self.transform)


def null(module: ModuleType) -> dict[str, float]:
    """Return the extension's null values (its parameter defaults): the base model exactly."""
    return module.PARAMETERS.defaults()


@cache
def discover() -> tuple[ModuleType, ...]:
    """Return every extension module of this package, sorted by effect id."""
    modules = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        missing = [attr for attr in REQUIRED if not hasattr(module, attr)]
        if missing:
            raise ValueError(f"extension module {info.name} lacks {', '.join(missing)}")
        if module.stage not in STAGES:
            raise ValueError(
                f"extension module {info.name}: stage {module.stage!r} is not one of "
                f"{', '.join(STAGES)}"
            )
        _check_declarations(info.name, module)
        modules.append(module)
    return tuple(sorted(modules, key=lambda m: m.name))


def at_hand(module: ModuleType, spectra: Mapping[str, Spectrum]) -> set[str]:
    """Return the quantities of `spectra` at hand for `module`: those it does not change, and
    those whose measured parts hold one it changes there (not a delay's phase in moduli)."""
    return {
        q
        for q, spectrum in spectra.items()
        if set(module.signature.get(q, PARTS)) & set(spectrum.parts)
    }


def identifiable(module: ModuleType, supplied) -> tuple[str, ...]:
    """Return the parameters of `module` identifiable from the `supplied` quantities.

    Parameters
    ----------
    module : module
        An extension.
    supplied : iterable of str, or mapping of Spectrum
        The measured quantities at hand (``apparent_mass``, ...), or ``{quantity: Spectrum}``:
        then a quantity whose measured parts hold none of those the effect changes there (a
        delay, phase only, in a magnitude-only transmissibility) is not at hand for it.

    Returns
    -------
    tuple of str
        In parameter-table order; a parameter that `depends` on one not identifiable is not
        identifiable either.
    """
    have = set(supplied)
    if isinstance(supplied, Mapping) and all(isinstance(s, Spectrum) for s in supplied.values()):
        have = at_hand(module, supplied)
    found = {
        name
        for name in module.PARAMETERS
        if any(set(alternative) <= have for alternative in module.requires[name])
    }
    depends = getattr(module, "depends", {})
    return tuple(n for n in module.PARAMETERS if n in found and depends.get(n, n) in found)


def _check_declarations(label: str, module: ModuleType) -> None:
    """Raise ValueError naming the module and the field when a declaration is malformed."""

    def fail(what: str):
        raise ValueError(f"extension module {label}: {what}")

    missing = [attr for attr in DECLARED if not hasattr(module, attr)]
    if missing:
        fail(f"lacks {', '.join(missing)} (the declaration contract)")
    params = set(module.PARAMETERS)
    for quantity, parts in module.signature.items():
        if quantity not in QUANTITIES:
            fail(f"signature names {quantity!r}, not one of {', '.join(QUANTITIES)}")
        if not parts or not set(parts) <= set(PARTS):
            fail(f"signature of {quantity} is {parts!r}; give a tuple of {', '.join(PARTS)}")
    if module.band_hz is not None:
        lo, hi = module.band_hz
        if not 0 <= lo < hi:
            fail(f"band_hz = {module.band_hz!r} must be (lo, hi) with 0 <= lo < hi [Hz] or None")
    if set(module.requires) != params:
        fail(f"requires must name every parameter ({', '.join(module.PARAMETERS)}) exactly")
    for name, alternatives in module.requires.items():
        if not alternatives or any(not a or not set(a) <= set(QUANTITIES) for a in alternatives):
            fail(f"requires[{name!r}] = {alternatives!r} is not a tuple of quantity tuples")
    for name, quantity in getattr(module, "channel", {}).items():
        if name not in params or quantity not in module.signature:
            fail(f"channel[{name!r}] = {quantity!r} needs a parameter and a signature quantity")
    members = [n for group in getattr(module, "terms", {}).values() for n in group]
    if not set(members) <= params or len(members) != len(set(members)):
        fail(f"terms must share out some of its parameters ({', '.join(module.PARAMETERS)})")
    for name, size in getattr(module, "depends", {}).items():
        if name not in params or size not in params or name == size:
            fail(f"depends[{name!r}] = {size!r} must name two different parameters")
    for rival in getattr(module, "rivals", ()):
        if not isinstance(rival, Rival) or rival.stage not in STAGES:
            fail(f"rivals holds {rival!r}; give Rival objects of a known stage")
        if set(rival.plausible) - set(rival.PARAMETERS) or set(rival.grid) - set(rival.PARAMETERS):
            fail(f"rival {rival.name}: plausible and grid may name its parameters only")


def get(name: str) -> ModuleType:
    """Return the extension with effect id `name`; ValueError lists the known ids."""
    for module in discover():
        if module.name == name:
            return module
    known = ", ".join(m.name for m in discover())
    raise ValueError(f"unknown effect {name!r}; known effects: {known}")

"""Candidate physics extensions, one self-describing module per effect, found automatically.

Every module in this package (not starting with ``_``) is a candidate. It defines:

``name``
    The effect id (``arm_inertia``), used in the diagnosis JSON.
``title``
    A short human title.
``applies_to``
    ``"hand"``, ``"glove"`` or ``"coupling"``: which part of the model it changes.
``measurement``
    Which measured quantities it changes, in words.
``physics``
    One sentence naming the physics, used in the plain-language explanation.
``PARAMETERS``
    An `app.physics.ParameterTable` (name, unit, default, bounds, description).
``null``
    ``{name: value}`` for every parameter in ``PARAMETERS``: values that reproduce the base model
    exactly (the extension switched off).
``grid``
    ``{name: values}``: a coarse grid over the parameters that matter most, screened in one
    vectorised evaluation to start the nonlinear fit away from the null point.
``apply(model) -> Model``
    The base model extended by the effect (`app.physics.Model.extend`).

Optionally ``plausible = {name: (low, high)}``: the physically plausible range of a fitted
value, narrower than the fitting bounds; a fit outside it is rejected as implausible.

Adding an effect means adding a file here, nothing else.
"""

from __future__ import annotations

import importlib
import pkgutil
from functools import cache
from types import ModuleType

__all__ = ["APPLIES_TO", "REQUIRED", "discover", "get"]

#: Parts of the model an extension may change.
APPLIES_TO = ("hand", "glove", "coupling")

#: Attributes every extension module must define.
REQUIRED = (
    "name",
    "title",
    "applies_to",
    "measurement",
    "physics",
    "PARAMETERS",
    "null",
    "grid",
    "apply",
)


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
        modules.append(module)
    return tuple(sorted(modules, key=lambda m: m.name))


def get(name: str) -> ModuleType:
    """Return the extension with effect id `name`; ValueError lists the known ids."""
    for module in discover():
        if module.name == name:
            return module
    known = ", ".join(m.name for m in discover())
    raise ValueError(f"unknown effect {name!r}; known effects: {known}")

"""The model registry of the web layer: the paper model and the diagnosis extensions."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from types import ModuleType

from app.diagnose.extensions import discover
from app.physics import GLOVE_PARAMETERS, Model, ParameterTable, paper_model

__all__ = ["ExtensionSpec", "extensions", "model_info", "model_with"]

_PAPER_TITLE = (
    "Paper model: 2-DOF hand (palm, rotating fingers) with palm tissue, Kelvin-Voigt glove"
)


@dataclass(frozen=True)
class ExtensionSpec:
    """A candidate physics extension as the API lists it."""

    name: str
    title: str
    applies_to: str
    params: ParameterTable
    module: ModuleType

    def apply(self, model: Model) -> Model:
        """Return `model` with this extension."""
        return self.module.apply(model)


@cache
def extensions() -> dict[str, ExtensionSpec]:
    """Return every candidate physics extension (`app.diagnose.extensions`) by effect id."""
    return {
        m.name: ExtensionSpec(m.name, m.title, m.applies_to, m.PARAMETERS, m) for m in discover()
    }


@cache
def model_with(names: tuple[str, ...] = ()) -> Model:
    """Return the paper model with the named extensions applied in order (cached)."""
    known = extensions()
    model = paper_model()
    for name in names:
        if name not in known:
            choices = ", ".join(known) or "none available"
            raise ValueError(f"extensions: unknown extension {name!r}; known: {choices}")
        model = known[name].apply(model)
    return model


def _parameters(table: ParameterTable, group) -> list[dict]:
    return [
        {
            "name": p.name,
            "unit": p.unit,
            "default": p.default,
            "min": p.bounds[0],
            "max": p.bounds[1],
            "log": p.log,
            "description": p.description,
            "group": group(p.name),
        }
        for p in table.values()
    ]


def _base_group(name: str) -> str:
    return "glove" if name in GLOVE_PARAMETERS else "hand"


def model_info() -> dict:
    """Return the ``GET /api/models`` object."""
    base = paper_model()
    return {
        "models": [
            {
                "name": base.name,
                "title": _PAPER_TITLE,
                "parameters": _parameters(base.params, _base_group),
            }
        ],
        "extensions": [
            {
                "name": e.name,
                "title": e.title,
                "applies_to": e.applies_to,
                "parameters": _parameters(e.params, lambda _, n=e.name: n),
            }
            for e in extensions().values()
        ],
    }

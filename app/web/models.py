"""The ``GET /api/models`` object: the paper model's and every extension's parameters."""

from __future__ import annotations

from app.physics import GLOVE_PARAMETERS, ParameterTable, paper_model
from app.services import extensions

__all__ = ["model_info"]

_PAPER_TITLE = (
    "Paper model: 2-DOF hand (palm, rotating fingers) with palm tissue, Kelvin-Voigt glove"
)


def _parameters(table: ParameterTable, group) -> list[dict]:
    return [
        {
            "name": p.name,
            "unit": p.unit,
            "default": p.default,
            "min": p.bounds[0],
            "max": p.bounds[1],
            # a logarithmic slider needs a positive lower bound (as the fit space does)
            "log": p.log and p.bounds[0] > 0,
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

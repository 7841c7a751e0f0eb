"""Locations of the bundled static files, templates and demo data.

In a source checkout they are the top-level ``static/``, ``templates/`` and ``data/`` folders; an
installed wheel carries copies under ``app/_bundled/``.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["data_dir", "static_dir", "templates_dir"]

_PACKAGE = Path(__file__).resolve().parent


def _locate(name: str) -> Path:
    for candidate in (_PACKAGE.parent / name, _PACKAGE / "_bundled" / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"GloveLab's {name}/ folder is missing from {_PACKAGE.parent}")


def static_dir() -> Path:
    """Return the folder of static files (JS, CSS)."""
    return _locate("static")


def templates_dir() -> Path:
    """Return the folder of Jinja2 templates."""
    return _locate("templates")


def data_dir() -> Path:
    """Return the folder of bundled demo datasets."""
    return _locate("data")

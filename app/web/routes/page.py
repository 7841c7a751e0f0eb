"""The browser page: the index template and the locally served Plotly.js bundle."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import plotly
from fastapi import APIRouter, Request
from fastapi.responses import FileResponse, HTMLResponse
from fastapi.templating import Jinja2Templates

from app import __version__
from app.resources import templates_dir

__all__ = ["plotly_bundle", "router"]

router = APIRouter(include_in_schema=False)


@lru_cache(maxsize=1)
def _templates() -> Jinja2Templates:
    return Jinja2Templates(directory=str(templates_dir()))


def plotly_bundle() -> Path:
    """Return the path of the Plotly.js bundle shipped with the installed plotly package."""
    return Path(plotly.__file__).resolve().parent / "package_data" / "plotly.min.js"


@router.get("/", response_class=HTMLResponse)
def index(request: Request) -> HTMLResponse:
    """Render the interactive glove-assessment page."""
    return _templates().TemplateResponse(request, "index.html", {"version": __version__})


@router.get("/vendor/plotly.min.js")
def plotly_js() -> FileResponse:
    """Serve Plotly.js from the installed plotly package (the page never uses a CDN)."""
    return FileResponse(
        plotly_bundle(),
        media_type="text/javascript",
        headers={"Cache-Control": "public, max-age=86400"},
    )

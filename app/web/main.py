"""Application factory (minimal page until the web issue fills it)."""

from fastapi import FastAPI
from fastapi.responses import HTMLResponse

from app import __version__

__all__ = ["create_app"]


def create_app() -> FastAPI:
    """Return the FastAPI application."""
    app = FastAPI(title="GloveLab", version=__version__)

    @app.get("/api/health")
    def health() -> dict:
        return {"status": "ok", "version": __version__}

    @app.get("/", response_class=HTMLResponse)
    def index() -> str:
        return "<!doctype html><title>GloveLab</title><h1>GloveLab</h1>"

    return app

"""``GET /api/health``: service and database status."""

from __future__ import annotations

from fastapi import APIRouter

from app import __version__

from ..deps import StoreDep
from ..schemas import Health

__all__ = ["router"]

router = APIRouter(tags=["service"])


@router.get("/api/health", response_model=Health)
def health(store: StoreDep) -> dict:
    """Return the service status, version and whether the database answers."""
    ok = store.ping()
    return {
        "status": "ok" if ok else "degraded",
        "version": __version__,
        "database": "ok" if ok else "unavailable",
        "schema_version": store.version() if ok else 0,
    }

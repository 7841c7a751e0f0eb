"""``GET /api/health``: service and database status."""

from __future__ import annotations

from fastapi import APIRouter, Response
from sqlalchemy.exc import SQLAlchemyError

from app import __version__

from ..deps import StoreDep
from ..schemas import Health

__all__ = ["router"]

router = APIRouter(tags=["service"])


@router.get(
    "/api/health",
    response_model=Health,
    responses={503: {"model": Health, "description": "The database does not answer"}},
)
def health(store: StoreDep, response: Response) -> dict:
    """Return the service status, version and whether the database answers (503 when not)."""
    try:
        version = store.version()
    except SQLAlchemyError:
        version = None
    ok = version is not None
    if not ok:
        response.status_code = 503
    return {
        "status": "ok" if ok else "degraded",
        "version": __version__,
        "database": "ok" if ok else "unavailable",
        "schema_version": version or 0,
    }

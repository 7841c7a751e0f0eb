"""``GET /api/models``: every model's and extension's parameters."""

from __future__ import annotations

from fastapi import APIRouter

from ..models import model_info
from ..schemas import ModelsResponse

__all__ = ["router"]

router = APIRouter(tags=["models"])


@router.get("/api/models", response_model=ModelsResponse)
def models() -> dict:
    """Return every model and extension with its parameters (name, unit, default, bounds)."""
    return model_info()

"""``POST /api/calibrate/hand`` and ``/glove``: fit the model to a stored measurement."""

from __future__ import annotations

import numpy as np
from fastapi import APIRouter, Request

from app.calibrate import calibrate_glove, calibrate_hand

from ..convert import jsonable, spectrum_dict
from ..deps import load_spectrum
from ..models import model_with
from ..schemas import CalibrateRequest, CalibrateResponse, ErrorResponse

__all__ = ["router"]

router = APIRouter(tags=["calibration"])
_ERRORS = {
    404: {"model": ErrorResponse, "description": "No such dataset"},
    422: {"model": ErrorResponse, "description": "Bad parameter, band or dataset quantity"},
}


def _calibrate(body: CalibrateRequest, request: Request, quantity: str, fit) -> dict:
    spectrum = load_spectrum(request, body.dataset_id, "dataset_id", quantity)
    options = {"params": body.parameters, "objective": body.objective}
    if body.free is not None:
        options["free"] = body.free
    if body.band_hz is not None:
        options["band_hz"] = body.band_hz
    if body.starts is not None:
        options["starts"] = body.starts
    with np.errstate(all="ignore"):  # a diverging trial point must not abort the fit
        result = fit(model_with(()), spectrum, **options)
    out = jsonable(result.to_dict())
    out["fitted"] = spectrum_dict(result.fitted[quantity])
    out["values"] = {name: float(v) for name, v in result.values.items()}
    return out


@router.post("/api/calibrate/hand", response_model=CalibrateResponse, responses=_ERRORS)
def calibrate_hand_route(body: CalibrateRequest, request: Request) -> dict:
    """Fit the hand parameters to a stored apparent-mass dataset (multi-start, bounded)."""
    return _calibrate(body, request, "apparent_mass", calibrate_hand)


@router.post("/api/calibrate/glove", response_model=CalibrateResponse, responses=_ERRORS)
def calibrate_glove_route(body: CalibrateRequest, request: Request) -> dict:
    """Fit the glove parameters to a stored dynamic-stiffness dataset."""
    return _calibrate(body, request, "dynamic_stiffness", calibrate_glove)

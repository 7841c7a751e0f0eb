"""Datasets: upload (file or JSON arrays), list, fetch, delete, and the bundled demo data."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError
from starlette.datastructures import UploadFile

from app.io import read_spectrum
from app.physics import QUANTITIES

from ..datasets import check_points, seed_demo, spectrum_from_json, summary
from ..deps import SettingsDep, StoreDep
from ..schemas import (
    DatasetDetail,
    DatasetJSON,
    DatasetList,
    DatasetSummary,
    DemoDatasets,
    ErrorResponse,
    Quantity,
)

__all__ = ["router"]

router = APIRouter(tags=["datasets"])

_FORM_FIELDS = {
    "file": {"type": "string", "format": "binary", "description": "spectrum or time-history file"},
    "quantity": {"type": "string", "enum": list(QUANTITIES)},
    "name": {"type": "string", "maxLength": 300},
    "subject": {"type": "string", "maxLength": 300},
    "kind": {"type": "string", "enum": ["spectrum", "time_history"], "default": "spectrum"},
    "input": {"type": "string", "description": "time history: input channel name"},
    "output": {"type": "string", "description": "time history: output channel name"},
    "estimator": {"type": "string", "enum": ["H1", "H2"], "default": "H1"},
    "resolution_hz": {"type": "number", "exclusiveMinimum": 0},
    "cancel_mass_kg": {"type": "number", "minimum": 0},
}
_UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "properties": _FORM_FIELDS,
                    "required": ["file", "quantity"],
                },
                "encoding": {"file": {"contentType": "text/csv, application/json, */*"}},
            },
            "application/json": {"schema": {"$ref": "#/components/schemas/DatasetJSON"}},
        },
    }
}
_ERRORS = {
    401: {"model": ErrorResponse, "description": "API token missing or wrong"},
    413: {"model": ErrorResponse, "description": "Upload too large"},
    415: {"model": ErrorResponse, "description": "Neither multipart nor JSON"},
    422: {"model": ErrorResponse, "description": "Refused file or field (names line, column)"},
}


def _field_error(field: str, message: str, value=None) -> RequestValidationError:
    return RequestValidationError(
        [{"type": "value_error", "loc": ("body", field), "msg": message, "input": value}]
    )


def _form_text(form, field: str, required: bool = False) -> str | None:
    value = form.get(field)
    if isinstance(value, UploadFile):
        raise _field_error(field, f"{field} must be a text field, not a file")
    if value is None or value == "":
        if required:
            raise _field_error(field, "Field required")
        return None
    if len(value) > 300:
        raise _field_error(field, f"{field} is longer than 300 characters")
    return value


async def _from_form(request: Request, settings, store) -> dict:
    form = await request.form(max_files=1, max_fields=20, max_part_size=settings.max_upload_bytes)
    upload = form.get("file")
    if not isinstance(upload, UploadFile):
        raise _field_error("file", "Field required: send the file as multipart field 'file'")
    quantity = _form_text(form, "quantity", required=True)
    if quantity not in QUANTITIES:
        raise _field_error("quantity", f"quantity must be one of {', '.join(QUANTITIES)}", quantity)
    kind = _form_text(form, "kind") or "spectrum"
    if kind not in ("spectrum", "time_history"):
        raise _field_error("kind", "kind must be spectrum or time_history", kind)
    content = await upload.read(settings.max_upload_bytes + 1)
    if len(content) > settings.max_upload_bytes:
        raise HTTPException(
            413,
            f"file {upload.filename!r} exceeds the upload limit of {settings.max_upload_bytes} "
            "bytes (GLOVELAB_MAX_UPLOAD_BYTES)",
        )
    filename = upload.filename or "upload"
    name = _form_text(form, "name") or filename
    subject = _form_text(form, "subject")
    if kind == "time_history":
        raise HTTPException(
            501, "time-history uploads need app.measure, which this build does not include yet"
        )

    def parse_and_store():
        spectrum = read_spectrum(content, quantity, name=filename)
        check_points(spectrum.freq_hz.size, f"{filename}: frequency rows", settings.max_points)
        return store.add_dataset(
            spectrum, original=content, name=name, subject=subject, kind=kind, filename=filename
        )

    return summary(await run_in_threadpool(parse_and_store))


async def _from_json(request: Request, settings, store) -> dict:
    raw = await request.body()
    try:
        body = DatasetJSON.model_validate_json(raw)
    except ValidationError as exc:
        raise RequestValidationError(
            [{**e, "loc": ("body", *e["loc"])} for e in exc.errors(include_url=False)]
        ) from None

    def parse_and_store():
        spectrum, warnings = spectrum_from_json(body, settings.max_points)
        return store.add_dataset(
            spectrum,
            original=raw,
            name=spectrum.name,
            subject=body.subject,
            filename=None,
            warnings=warnings,
        )

    return summary(await run_in_threadpool(parse_and_store))


@router.post(
    "/api/datasets",
    status_code=201,
    response_model=DatasetSummary,
    responses=_ERRORS,
    openapi_extra=_UPLOAD_BODY,
    summary="Upload a dataset (multipart file or JSON arrays)",
)
async def upload_dataset(request: Request, settings: SettingsDep, store: StoreDep) -> dict:
    """Store a spectrum from a file (multipart ``file`` + ``quantity``) or from JSON arrays.

    The original bytes are kept with the parsed arrays. A refused file answers 422 naming the
    file, line and column.
    """
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype == "multipart/form-data":
        return await _from_form(request, settings, store)
    if ctype == "application/json":
        return await _from_json(request, settings, store)
    raise HTTPException(
        415, f"content type {ctype or 'none'!r}: send multipart/form-data or application/json"
    )


@router.post(
    "/api/datasets/demo",
    status_code=201,
    response_model=DemoDatasets,
    responses={401: _ERRORS[401]},
)
def load_demo(store: StoreDep) -> dict:
    """Store the bundled demo datasets (idempotent: returns them when already stored)."""
    return {"datasets": {q: summary(r) for q, r in seed_demo(store).items()}}


@router.get("/api/datasets", response_model=DatasetList)
def list_datasets(
    store: StoreDep, quantity: Annotated[Quantity | None, Query()] = None
) -> dict:
    """Return every stored dataset's summary, oldest first (optionally one quantity)."""
    return {"datasets": [summary(r) for r in store.list_datasets(quantity)]}


@router.get(
    "/api/datasets/{dataset_id}",
    response_model=DatasetDetail,
    responses={404: {"model": ErrorResponse, "description": "No such dataset"}},
)
def get_dataset(dataset_id: str, store: StoreDep) -> dict:
    """Return one dataset with its arrays."""
    record = store.get_dataset(dataset_id)
    if record is None:
        raise HTTPException(404, f"no dataset with id {dataset_id!r}")
    s = record.spectrum
    return {
        **summary(record),
        "frequency_hz": s.freq_hz.tolist(),
        "real": s.values.real.tolist(),
        "imag": s.values.imag.tolist(),
        "std": None if s.std is None else s.std.tolist(),
        "coherence": None if s.coherence is None else s.coherence.tolist(),
    }


@router.delete(
    "/api/datasets/{dataset_id}",
    status_code=204,
    responses={404: {"model": ErrorResponse, "description": "No such dataset"}, 401: _ERRORS[401]},
)
def delete_dataset(dataset_id: str, request: Request, store: StoreDep) -> Response:
    """Delete a dataset."""
    if not store.delete_dataset(dataset_id):
        raise HTTPException(404, f"no dataset with id {dataset_id!r}")
    request.app.state.spectra.discard(dataset_id)
    return Response(status_code=204)

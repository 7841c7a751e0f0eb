"""Datasets: upload (file or JSON arrays), list, fetch, delete, and the bundled demo data."""

from __future__ import annotations

from typing import Annotated
from urllib.parse import quote

from fastapi import APIRouter, HTTPException, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError
from starlette.datastructures import UploadFile

from app.io import read_spectrum, read_time_history, spectrum_from_json, spectrum_to_json
from app.io.metadata import SOURCE_QUANTITIES, parse_convention
from app.measure import measure_spectrum
from app.measure.conditions import CONDITION_FIELDS, parse_conditions
from app.measure.sanity import check
from app.physics import QUANTITIES
from app.services import seed_demo
from app.store import DatasetInUse, data_sha256

from ..datasets import check_points, check_rows, duplicate_of, summaries, summary
from ..deps import SettingsDep, SpectraDep, StoreDep
from ..errors import error_responses, found
from ..schemas import (
    DatasetDetail,
    DatasetJSON,
    DatasetList,
    DatasetPreview,
    DatasetSummary,
    DemoDatasets,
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
    "from": {
        "type": "string",
        "enum": list(SOURCE_QUANTITIES),
        "description": "what an apparent-mass file holds: apparent_mass [kg], impedance [N*s/m] "
        "(M = Z/(i omega)) or mobility [m/(N*s)] (M = 1/(i omega Y)); default: the file's "
        "column units or '# quantity:' line, else apparent mass",
    },
    "source_quantity": {"type": "string", "enum": list(SOURCE_QUANTITIES), "description": "= from"},
    "convention": {
        "type": "string",
        "description": "time convention of the file's values: plus = exp(+iwt) (GloveLab's), "
        "minus = exp(-iwt) (conjugated); default: the file's '# convention:' line, else plus",
    },
    **{
        key: {
            "type": "string",
            "description": f"test condition{f' [{unit}]' if unit else ''} (also a file line "
            f"'# {key}: ...')",
        }
        for key, (unit, _) in CONDITION_FIELDS.items()
        if key != "subject"
    },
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
            "application/json": {"schema": DatasetJSON.model_json_schema()},
        },
    }
}
_ERRORS = error_responses(
    {
        413: "Upload too large",
        415: "Neither multipart nor JSON",
        422: "Refused file or field (names line, column)",
    }
)


def _field_error(field: str, message: str, value=None) -> RequestValidationError:
    return RequestValidationError(
        [{"type": "value_error", "loc": ("body", field), "msg": message, "input": value}]
    )


def _form_text(form, field: str) -> str | None:
    value = form.get(field)
    if isinstance(value, UploadFile):
        raise _field_error(field, f"{field} must be a text field, not a file")
    if value is None or value == "":
        return None
    if len(value) > 300:
        raise _field_error(field, f"{field} is longer than 300 characters")
    return value


def _number(fields: dict, name: str, default: float | None) -> float | None:
    text = fields[name]
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise _field_error(name, f"{name} = {text!r} is not a number", text) from None


def _measure(content: bytes, filename: str, quantity: str, fields: dict, limit: int):
    """Return the spectrum measured from a recording, and warnings."""
    for name in ("input", "output"):
        if fields[name] is None:
            raise _field_error(name, f"Field required for kind=time_history: the {name} channel")
    history = read_time_history(content, name=filename, max_bytes=limit)
    result = measure_spectrum(
        history,
        quantity,
        fields["input"],
        fields["output"],
        resolution_hz=_number(fields, "resolution_hz", 2.0),
        estimator=fields["estimator"] or "H1",
        cancel_mass_kg=_number(fields, "cancel_mass_kg", 0.0),
    )
    warnings = list(result.spectrum.meta.get("warnings", []))
    warnings += [
        f"coherence below {result.coherence_threshold:g} over {lo:g}-{hi:g} Hz"
        for lo, hi in result.low_coherence_bands
    ]
    return result.spectrum, warnings


def _reading_options(fields: dict, quantity: str) -> dict:
    """Return the `read_spectrum` options of the form: source quantity, convention, conditions."""
    source, alias = fields["from"], fields["source_quantity"]
    if source and alias and source != alias:
        raise _field_error("from", f"from = {source!r} but source_quantity = {alias!r}", source)
    source = source or alias
    field = "from" if fields["from"] else "source_quantity"
    if source is not None and source not in SOURCE_QUANTITIES:
        raise _field_error(field, f"{field} must be one of {', '.join(SOURCE_QUANTITIES)}", source)
    if source not in (None, "apparent_mass") and quantity != "apparent_mass":
        raise _field_error(field, f"a {source} converts to apparent_mass only, not {quantity}")
    convention = fields["convention"]
    if convention is not None:
        try:
            parse_convention(convention)
        except ValueError as exc:
            raise _field_error("convention", str(exc), convention) from None
    stated = {k: fields[k] for k in CONDITION_FIELDS if k != "subject" and fields[k] is not None}
    for key, value in stated.items():
        try:
            parse_conditions({key: value})
        except ValueError as exc:
            raise _field_error(key, str(exc), value) from None
    return {"source_quantity": source, "convention": convention, "conditions": stated or None}


def _finding(f) -> dict:
    return {
        "check": f.check,
        "quantity": f.quantity,
        "passed": f.passed,
        "fraction_failing": f.fraction_failing,
        "likely_cause": f.likely_cause,
        "message": f.message,
    }


async def _read_form(request: Request, settings) -> tuple[dict, bytes, str]:
    limits = {"max_files": 1, "max_fields": 40, "max_part_size": settings.max_upload_bytes}
    async with request.form(**limits) as form:
        upload = form.get("file")
        if not isinstance(upload, UploadFile):
            raise _field_error("file", "Field required: send the file as multipart field 'file'")
        fields = {name: _form_text(form, name) for name in _FORM_FIELDS if name != "file"}
        content = await upload.read(settings.max_upload_bytes + 1)
        filename = upload.filename or "upload"
    if len(content) > settings.max_upload_bytes:
        raise HTTPException(
            413,
            f"file {filename!r} exceeds the upload limit of {settings.max_upload_bytes} "
            "bytes (GLOVELAB_MAX_UPLOAD_BYTES)",
        )
    return fields, content, filename


def _form_choices(fields: dict, filename: str) -> dict:
    """Return the checked quantity, kind, name, subject and reading options of an upload form."""
    quantity = fields["quantity"]
    if quantity is None:
        raise _field_error("quantity", "Field required")
    if quantity not in QUANTITIES:
        raise _field_error("quantity", f"quantity must be one of {', '.join(QUANTITIES)}", quantity)
    kind = fields["kind"] or "spectrum"
    if kind not in ("spectrum", "time_history"):
        raise _field_error("kind", "kind must be spectrum or time_history", kind)
    return {
        "quantity": quantity,
        "kind": kind,
        "name": fields["name"] or filename,
        "subject": fields["subject"],
        "reading": _reading_options(fields, quantity),
    }


def _parse_upload(choices: dict, fields: dict, content: bytes, filename: str, settings) -> dict:
    """Parse an uploaded file as the upload stores it (the one path of upload and preview).

    Returns the `choices` of `_form_choices` plus ``spectrum``, ``warnings`` (reading repairs
    and failed sanity checks), ``findings`` (every sanity check) and ``subject`` (the form's,
    else the file's).
    """
    quantity, reading = choices["quantity"], choices["reading"]
    limit = settings.max_upload_bytes
    if choices["kind"] == "time_history":
        spectrum, warnings = _measure(content, filename, quantity, fields, limit)
        spectrum.meta["conditions"] = parse_conditions(reading["conditions"] or {})
    else:
        check_rows(content, filename, settings.max_points)
        spectrum = read_spectrum(content, quantity, name=filename, max_bytes=limit, **reading)
        warnings = list(spectrum.meta.get("warnings", []))
    check_points(spectrum.freq_hz.size, f"{filename}: frequencies", settings.max_points)
    findings = check(quantity, spectrum)
    warnings += [f.message for f in findings if not f.passed]
    conditions = spectrum.meta.get("conditions")
    subject = choices["subject"] or (conditions.subject if conditions else None)
    return {
        **choices,
        "spectrum": spectrum,
        "warnings": warnings,
        "findings": findings,
        "subject": subject,
    }


async def _from_form(request: Request, settings, store) -> dict:
    fields, content, filename = await _read_form(request, settings)
    choices = _form_choices(fields, filename)  # bad fields are refused before the thread pool

    def parse_and_store():
        parsed = _parse_upload(choices, fields, content, filename, settings)
        record = store.add_dataset(
            parsed["spectrum"],
            original=content,
            name=parsed["name"],
            subject=parsed["subject"],
            kind=parsed["kind"],
            filename=filename,
            warnings=parsed["warnings"],
            meta={"sanity": [_finding(f) for f in parsed["findings"]]},
        )
        return summary(record, duplicate_of(record, store))

    return await run_in_threadpool(parse_and_store)


#: Data rows of the stored spectrum a preview shows.
_PREVIEW_ROWS = 5
_PREVIEW_COLUMNS = ("frequency_hz", "real", "imag", "magnitude", "phase_deg")
_DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab"}
_DECIMAL_NAMES = {".": "point", ",": "comma", "mixed": "mixed", "": None}
_PREVIEW_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "multipart/form-data": _UPLOAD_BODY["requestBody"]["content"]["multipart/form-data"]
        },
    }
}


def _preview(parsed: dict, filename: str, store) -> dict:
    """Return the ``DatasetPreview`` of a parsed upload (nothing is stored)."""
    spectrum = parsed["spectrum"]
    meta = spectrum.meta
    digest = data_sha256(spectrum)
    first = spectrum_to_json(spectrum)
    conditions = meta.get("conditions")
    return {
        "filename": filename,
        "name": parsed["name"],
        "quantity": spectrum.quantity,
        "unit": spectrum.unit,
        "kind": parsed["kind"],
        "subject": parsed["subject"],
        "format": meta.get("format", "time_history" if parsed["kind"] == "time_history" else None),
        "delimiter": _DELIMITER_NAMES.get(meta.get("delimiter")),
        "decimal": _DECIMAL_NAMES[meta.get("decimal", "")],
        "header_line": meta.get("header_line"),
        "columns": meta.get("columns", []),
        "default_unit": meta.get("default_unit") or None,
        "head": [{"line": n, "text": text} for n, text in meta.get("head", [])],
        "n_points": int(spectrum.freq_hz.size),
        "f_min_hz": float(spectrum.freq_hz[0]),
        "f_max_hz": float(spectrum.freq_hz[-1]),
        "first_rows": {
            k: None if first[k] is None else first[k][:_PREVIEW_ROWS] for k in _PREVIEW_COLUMNS
        },
        "source_quantity": meta.get("source_quantity", "apparent_mass")
        if spectrum.quantity == "apparent_mass"
        else None,
        "source_unit": meta.get("source_unit"),
        "convention": meta.get("convention", "plus"),
        "conditions": {} if conditions is None else conditions.to_dict(),
        "notes": list(meta.get("notes", [])),
        "warnings": parsed["warnings"],
        "sanity": [_finding(f) for f in parsed["findings"]],
        "data_sha256": digest,
        "same_data_as": [{"id": r.id, "name": r.name} for r in store.same_data(digest)],
    }


@router.post(
    "/api/datasets/preview",
    response_model=DatasetPreview,
    responses=_ERRORS,
    openapi_extra=_PREVIEW_BODY,
    summary="Read an upload without storing it: what POST /api/datasets would store",
)
async def preview_dataset(request: Request, settings: SettingsDep, store: StoreDep) -> dict:
    """Parse a multipart upload exactly as ``POST /api/datasets`` does, and store nothing.

    The answer shows how the file was read (format, delimiter, decimal separator, the columns
    and their units, the header and first lines as written), the first rows of the spectrum that
    would be stored (SI units, e^(+i omega t)), the quantity, conversions and time convention
    inferred, the warnings and sanity checks, and the stored datasets with the same data. A
    refused file answers 422 exactly as the upload would.
    """
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != "multipart/form-data":
        raise HTTPException(415, f"content type {ctype or 'none'!r}: send multipart/form-data")
    fields, content, filename = await _read_form(request, settings)
    choices = _form_choices(fields, filename)

    def parse():
        parsed = _parse_upload(choices, fields, content, filename, settings)
        return _preview(parsed, filename, store)

    return await run_in_threadpool(parse)


async def _from_json(request: Request, settings, store) -> dict:
    raw = await request.body()
    try:
        body = DatasetJSON.model_validate_json(raw)
    except ValidationError as exc:
        raise RequestValidationError(
            [{**e, "loc": ("body", *e["loc"])} for e in exc.errors(include_url=False)]
        ) from None

    def parse_and_store():
        check_points(len(body.frequency_hz), "frequency_hz", settings.max_points)
        fields = body.model_dump(exclude={"subject"}, exclude_none=True)
        spectrum = spectrum_from_json(fields, name=body.name or f"{body.quantity} (JSON)")
        record = store.add_dataset(
            spectrum,
            original=raw,
            name=spectrum.name,
            subject=body.subject,
            filename=None,
            warnings=list(spectrum.meta.get("warnings", [])),
        )
        return summary(record, duplicate_of(record, store))

    return await run_in_threadpool(parse_and_store)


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

    JSON is the spectrum JSON object (docs/contracts.md) plus ``subject``, read by the same
    parser as a JSON file. The original bytes are kept with the parsed arrays. A refused file
    answers 422 naming the file, line and column (JSON: the element and field).
    """
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype in ("multipart/form-data", "application/x-www-form-urlencoded"):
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
)
def load_demo(store: StoreDep) -> dict:
    """Store the bundled demo datasets (idempotent: returns them when already stored)."""
    return {"datasets": {q: summary(r) for q, r in seed_demo(store).items()}}


@router.get("/api/datasets", response_model=DatasetList)
def list_datasets(store: StoreDep, quantity: Annotated[Quantity | None, Query()] = None) -> dict:
    """Return every stored dataset's summary, oldest first (optionally one quantity).

    A dataset whose data an older one already holds names it in ``duplicate_of``.
    """
    return {"datasets": summaries(store.list_datasets(quantity))}


@router.get(
    "/api/datasets/{dataset_id}",
    response_model=DatasetDetail,
    responses=error_responses({404: "No such dataset"}),
)
def get_dataset(dataset_id: str, store: StoreDep) -> dict:
    """Return one dataset with its arrays."""
    record = found(store.get_dataset(dataset_id), "dataset", dataset_id)
    arrays = spectrum_to_json(record.spectrum)
    for key in ("quantity", "unit", "name"):  # the summary's
        arrays.pop(key)
    return {**summary(record, duplicate_of(record, store)), **arrays}


@router.get(
    "/api/datasets/{dataset_id}/original",
    response_class=Response,
    responses={
        200: {"description": "The bytes as uploaded", "content": {"application/octet-stream": {}}},
        **error_responses({404: "No such dataset"}),
    },
)
def get_original(dataset_id: str, store: StoreDep) -> Response:
    """Return the dataset's file exactly as it was uploaded (JSON uploads: the request body)."""
    filename, content = found(store.original(dataset_id), "dataset", dataset_id)
    name = quote(filename or f"{dataset_id}.json")
    return Response(
        content,
        media_type="application/octet-stream",
        headers={"Content-Disposition": f"attachment; filename*=UTF-8''{name}"},
    )


@router.delete(
    "/api/datasets/{dataset_id}",
    status_code=204,
    responses=error_responses({404: "No such dataset", 409: "Projects use the dataset (named)"}),
)
def delete_dataset(dataset_id: str, store: StoreDep, spectra: SpectraDep) -> Response:
    """Delete a dataset no project uses (409 names the projects that do)."""
    try:
        deleted = store.delete_dataset(dataset_id)
    except DatasetInUse as exc:
        raise HTTPException(409, f"{exc}: delete them or remove the dataset first") from None
    found(deleted, "dataset", dataset_id)
    spectra.forget(dataset_id)
    return Response(status_code=204)

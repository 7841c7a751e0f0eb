"""Compare gloves and subjects: ISO 10819 ratings across projects, subject medians with IQR."""

from __future__ import annotations

import numpy as np
from fastapi import APIRouter, HTTPException

from app.measure import GroupSummary, median_spectrum
from app.measure.conditions import MeasurementConditions, mixed_conditions
from app.services import demo_subjects_group, rate_glove

from ..deps import SpectraDep, StoreDep
from ..errors import error_responses, found
from ..schemas import (
    GroupRequest,
    GroupResponse,
    IsoCompareRequest,
    IsoCompareResponse,
)

__all__ = ["router"]

router = APIRouter(tags=["compare"])
_ERRORS = error_responses(
    {404: "A project or dataset id does not exist", 422: "Bad request (names the field)"}
)


def _pair(magnitude: np.ndarray, phase_deg: np.ndarray | None) -> dict:
    return {
        "magnitude": magnitude.tolist(),
        "phase_deg": None if phase_deg is None else phase_deg.tolist(),
    }


def _group_json(group: GroupSummary, warnings: list[str] = ()) -> dict:
    median = group.spectrum
    return {
        "quantity": median.quantity,
        "unit": median.unit,
        "name": median.name,
        "members": list(group.members),
        "frequency_hz": median.freq_hz.tolist(),
        "median": _pair(median.magnitude, group.phase_median_deg),
        "q1": _pair(group.magnitude_q1, group.phase_q1_deg),
        "q3": _pair(group.magnitude_q3, group.phase_q3_deg),
        "warnings": list(warnings),
    }


@router.post("/api/compare/group", response_model=GroupResponse, responses=_ERRORS)
def subject_group(body: GroupRequest, spectra: SpectraDep) -> dict:
    """Median and 25-75 % band over subjects, per frequency, of modulus and phase.

    Default: the 14 bundled demo subjects' apparent masses. Every spectrum is interpolated onto
    the first one's frequencies inside every spectrum's range; modulus and unwrapped phase are
    summarised separately (`app.measure.median_spectrum`). ``warnings`` names the test
    conditions that differ among the datasets (`app.measure.conditions.mixed_conditions`).
    """
    if body.datasets is None:
        return _group_json(demo_subjects_group())
    loaded = [spectra.load(d, f"datasets[{i}]") for i, d in enumerate(body.datasets)]
    quantities = {s.quantity for s in loaded}
    if len(quantities) > 1:
        raise HTTPException(
            422, f"datasets: hold different quantities ({', '.join(sorted(quantities))})"
        )
    try:
        group = median_spectrum(loaded, name=f"median of {len(loaded)} datasets")
    except ValueError as exc:
        raise HTTPException(422, f"datasets: {exc}") from None
    stated = [s.meta.get("conditions") or MeasurementConditions() for s in loaded]
    mixed = mixed_conditions(stated, list(group.members))
    return _group_json(
        group, [f"{line}: the median mixes different test conditions" for line in mixed]
    )


@router.post("/api/compare/iso", response_model=IsoCompareResponse, responses=_ERRORS)
def iso_across_gloves(body: IsoCompareRequest, store: StoreDep, spectra: SpectraDep) -> dict:
    """ISO 10819 TR_M and TR_H of each project's model, and of its measured transmissibility.

    Each project is rated with its saved parameters and extensions by the one rule of
    ``POST /api/predict`` (64 log-spaced points per band, Simpson's rule); a project with a
    transmissibility dataset over 22.4-1413 Hz gets the measured rating too.
    """
    rows = []
    for i, project_id in enumerate(body.projects):
        record = found(store.get_project(project_id), "project", project_id, f"projects[{i}]")
        content = record.content
        tr_id = (content.get("datasets") or {}).get("transmissibility")
        field = f"projects[{i}].datasets.transmissibility"
        tr = spectra.load(tr_id, field, "transmissibility") if tr_id else None
        extensions = list(content.get("extensions") or [])
        try:
            rating = rate_glove(content.get("parameters") or {}, extensions, tr, body.rule)
        except ValueError as exc:
            raise HTTPException(422, f"projects[{i}] ({record.name!r}): {exc}") from None
        rows.append({"project_id": record.id, "name": record.name, "extensions": extensions,
                     **rating})  # fmt: skip
    return {"rule": body.rule, "rows": rows}

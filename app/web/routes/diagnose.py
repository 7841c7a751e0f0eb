"""``POST /api/diagnose`` starts a diagnosis job; ``GET /api/jobs/{id}`` reports on it."""

from __future__ import annotations

from dataclasses import replace

from fastapi import APIRouter, HTTPException, Request

from app.physics import Model, ParameterTable, paper_model
from app.store import JobRecord

from ..deps import StoreDep, load_spectrum
from ..schemas import DiagnoseRequest, ErrorResponse, Job, JobCreated

try:
    from app.diagnose import diagnose
except ModuleNotFoundError as _exc:  # until the diagnose branch is merged
    if _exc.name != "app.diagnose":
        raise
    diagnose = None

__all__ = ["router"]

router = APIRouter(tags=["diagnosis"])


def _model_from(parameters: dict) -> Model:
    """Return the paper model whose defaults are the given parameter values (validated)."""
    base = paper_model()
    values = base.resolve(parameters)
    table = ParameterTable(replace(p, default=values[p.name]) for p in base.params.values())
    return replace(base, params=table)


def _job_out(job: JobRecord) -> dict:
    return {
        "id": job.id,
        "kind": job.kind,
        "status": job.status,
        "progress": job.progress,
        "stage": job.stage,
        "error": job.error,
        "result": job.result,
        "created": job.created,
        "updated": job.updated,
    }


@router.post(
    "/api/diagnose",
    status_code=202,
    response_model=JobCreated,
    responses={
        404: {"model": ErrorResponse, "description": "No such dataset"},
        503: {"model": ErrorResponse, "description": "Diagnosis not available"},
    },
)
def start_diagnosis(body: DiagnoseRequest, request: Request) -> dict:
    """Start diagnosing the model against the measurements; poll ``GET /api/jobs/{job_id}``."""
    if diagnose is None:
        raise HTTPException(503, "diagnosis is not available: app.diagnose is not in this build")
    data = {
        q: load_spectrum(request, dataset_id, f"datasets.{q}", q)
        for q, dataset_id in body.datasets.model_dump(exclude_none=True).items()
    }
    model = _model_from(body.parameters)

    def job(progress) -> dict:
        result = diagnose(data, model=model, progress=progress)
        return result.to_dict()

    runner = request.app.state.jobs
    record = runner.submit("diagnose", body.model_dump(mode="json"), job)
    return {"job_id": record.id}


@router.get(
    "/api/jobs/{job_id}",
    response_model=Job,
    responses={404: {"model": ErrorResponse, "description": "No such job"}},
)
def get_job(job_id: str, store: StoreDep) -> dict:
    """Return a job's status, progress (0-1), stage, error and, when done, its result."""
    job = store.get_job(job_id)
    if job is None:
        raise HTTPException(404, f"no job with id {job_id!r}")
    return _job_out(job)

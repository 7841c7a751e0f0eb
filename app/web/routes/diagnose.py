"""``POST /api/diagnose`` starts a diagnosis job; ``GET /api/jobs/{id}`` reports on it."""

from __future__ import annotations

from fastapi import APIRouter
from pydantic import ValidationError

from app.services import check_diagnosis_request, diagnosis_result, run_diagnosis
from app.store import JobRecord

from ..deps import JobsDep, SpectraDep, StoreDep
from ..errors import error_responses, found, start_job
from ..schemas import JOB_RESULTS, DiagnoseRequest, Job, JobCreated

__all__ = ["router"]

router = APIRouter(tags=["diagnosis"])


def _job_out(job: JobRecord) -> dict:
    result, error = job.result, job.error
    if result is not None:
        try:
            JOB_RESULTS[job.kind].model_validate(result)
        except ValidationError:  # stored by an older server: its shape is not the contract's
            result = None
            error = "the stored result predates diagnosis JSON version 2: run the job again"
    return {
        "id": job.id,
        "kind": job.kind,
        "status": job.status,
        "progress": job.progress,
        "stage": job.stage,
        "error": error,
        "result": result,
        "created": job.created,
        "updated": job.updated,
    }


@router.post(
    "/api/diagnose",
    status_code=202,
    response_model=JobCreated,
    responses=error_responses({404: "No such dataset", 429: "Too many jobs running or queued"}),
)
def start_diagnosis(body: DiagnoseRequest, spectra: SpectraDep, jobs: JobsDep) -> dict:
    """Start diagnosing the model against the measurements; poll ``GET /api/jobs/{job_id}``."""
    data = {
        q: spectra.load(dataset_id, f"datasets.{q}", q)
        for q, dataset_id in body.datasets.model_dump(exclude_none=True).items()
    }
    params, band_hz, start = dict(body.parameters), tuple(body.band_hz), body.start
    check_diagnosis_request(params, band_hz, start, data)  # refuse now, with 422, not in the job

    def job(progress) -> dict:
        diagnosis = run_diagnosis(
            data, params=params, band_hz=band_hz, progress=progress, start=start
        )
        return diagnosis_result(diagnosis)

    return start_job(jobs, "diagnose", body.model_dump(mode="json"), job)


@router.get(
    "/api/jobs/{job_id}",
    response_model=Job,
    responses=error_responses({404: "No such job"}),
)
def get_job(job_id: str, store: StoreDep) -> dict:
    """Return a job's status, progress (0-1), stage, error and, when done, its result."""
    return _job_out(found(store.get_job(job_id), "job", job_id))

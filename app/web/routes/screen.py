"""``POST /api/screen`` and ``POST /api/design-map``: screening jobs; poll ``/api/jobs/{id}``."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import replace
from threading import Lock

from fastapi import APIRouter, HTTPException

from app.measure.conditions import MeasurementConditions
from app.physics import Spectrum
from app.screen import Population, calibrate_population
from app.screen.population import demo_subject_paths
from app.services.screen import PanelOptions, design_map_law, run_design_map, run_screening
from app.store import Store

from ..deps import JobsDep, Spectra, SpectraDep, StoreDep
from ..errors import error_responses, found, start_job
from ..jobs import JobRunner
from ..schemas import DesignMapRequest, JobCreated, ScreenRequest

__all__ = ["router"]

router = APIRouter(tags=["screening"])

_RESPONSES = error_responses(
    {
        404: "No such dataset or project",
        422: "A dataset holds the wrong quantity",
        429: "Too many jobs running or queued",
    }
)
#: Calibrated populations kept in memory, by their dataset ids (datasets never change).
_CACHE_SIZE = 8
_populations: OrderedDict[tuple[str, ...], Population] = OrderedDict()
_lock = Lock()


def _population(key: tuple[str, ...], spectra: list[Spectrum] | None, progress) -> Population:
    """Return the calibrated population of `key` (``("demo",)`` or dataset ids), cached."""
    with _lock:
        cached = _populations.get(key)
        if cached is not None:
            _populations.move_to_end(key)
            return cached
    population = calibrate_population(
        spectra if spectra is not None else demo_subject_paths(), progress=progress
    )
    with _lock:
        _populations[key] = population
        while len(_populations) > _CACHE_SIZE:
            _populations.popitem(last=False)
    return population


def _spectra(spectra: Spectra, ids, field: str, quantity: str) -> list[Spectrum]:
    return [spectra.load(i, f"{field}[{n}]", quantity) for n, i in enumerate(ids)]


def _check_project(store: Store, project_id: str | None) -> None:
    if project_id is not None:
        found(store.get_project(project_id), "project", project_id, "project_id")


def _store_result(store: Store, project_id: str | None, key: str, result: dict) -> None:
    """Save `result` as ``results[key]`` of the project (if it still exists)."""
    if project_id is None:
        return
    record = store.get_project(project_id)
    if record is not None:
        content = dict(record.content)
        content["results"] = {**content.get("results", {}), key: result}
        store.update_project(project_id, record.name, content)


def _start(body, spectra: Spectra, store: Store, jobs: JobRunner, kinds, work) -> dict:
    """Check the request's datasets and project, then submit the job of kind ``kinds[0]``.

    The job calibrates the hands (to 60 % of its progress, cached), runs
    ``work(population, materials, progress)`` for the rest, and stores the result's dict as the
    project's ``results[kinds[1]]``.
    """
    kind, result_key = kinds
    materials = _spectra(spectra, body.dynamic_stiffness, "dynamic_stiffness", "dynamic_stiffness")
    key, hands = _hands(spectra, store, body.apparent_mass)
    _check_project(store, body.project_id)

    def job(progress) -> dict:
        population = _population(key, hands, lambda f, s: progress(0.6 * f, s))
        result = work(population, materials, lambda f, s: progress(0.6 + 0.4 * f, s)).to_dict()
        _store_result(store, body.project_id, result_key, result)
        return result

    return start_job(jobs, kind, body.model_dump(mode="json"), job)


def _hands(spectra: Spectra, store: Store, ids):
    """Return the population key and its spectra (None: the demo subjects).

    A dataset's ``subject`` (the upload's, else the file's) names its hand.
    """
    if ids is None:
        return ("demo",), None
    hands = []
    for spectrum, dataset_id in zip(
        _spectra(spectra, ids, "apparent_mass", "apparent_mass"), ids, strict=True
    ):
        record = store.get_dataset(dataset_id, arrays=False)
        if record is not None and record.subject:
            stated = spectrum.meta.get("conditions") or MeasurementConditions()
            meta = {**spectrum.meta, "conditions": replace(stated, subject=record.subject)}
            spectrum = replace(spectrum, meta=meta)
        hands.append(spectrum)
    return tuple(ids), hands


@router.post("/api/screen", status_code=202, response_model=JobCreated, responses=_RESPONSES)
def start_screening(
    body: ScreenRequest, spectra: SpectraDep, store: StoreDep, jobs: JobsDep
) -> dict:
    """Start screening materials on a hand population; poll ``GET /api/jobs/{job_id}``.

    The result is the screening JSON of ``glovelab screen --json`` (docs/screening.md):
    materials ranked best first, with TR_M and TR_H per subject and for the panel, their
    5-95 % range over simulated ISO 10819 panels, and the pass probability.
    """

    def work(population, materials, progress):
        return run_screening(population, materials, PanelOptions.of(body), progress)

    return _start(body, spectra, store, jobs, ("screen", "screening"), work)


@router.post("/api/design-map", status_code=202, response_model=JobCreated, responses=_RESPONSES)
def start_design_map(
    body: DesignMapRequest, spectra: SpectraDep, store: StoreDep, jobs: JobsDep
) -> dict:
    """Start a design map; poll ``GET /api/jobs/{job_id}``.

    Give ``c4`` (Kelvin-Voigt glove ``k4 + i omega c4``) or ``eta`` (constant loss factor,
    ``k4 (1 + i eta)``). The result is the JSON of ``glovelab design-map``: panel TR_M, TR_H
    and pass probability on the grid (rows: damping, columns: k4), the contours
    TR_M = 0.90 and TR_H = 0.60, and the marked materials.
    """
    try:
        law, damping = design_map_law(body.k4, body.c4, body.eta)
    except ValueError as exc:
        raise HTTPException(422, str(exc)) from None

    def work(population, materials, progress):
        options = PanelOptions.of(body)
        return run_design_map(
            population, body.k4, law, damping, body.n, options, materials, progress
        )

    return _start(body, spectra, store, jobs, ("design_map", "design_map"), work)

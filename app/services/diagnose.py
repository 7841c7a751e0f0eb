"""Diagnose: check the request, run the diagnosis, and the result object of CLI and API."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import replace

import numpy as np

from app.calibrate import DEFAULT_BAND_HZ
from app.diagnose import Diagnosis, check_data, diagnose, start_parameters, to_json
from app.io import spectrum_to_json
from app.physics import Spectrum, paper_model

from .predict import setup_warnings

__all__ = ["check_diagnosis_request", "diagnosis_result", "run_diagnosis"]


def run_diagnosis(
    data: Mapping[str, Spectrum],
    *,
    progress: Callable[[float, str], None] | None = None,
    **options,
) -> Diagnosis:
    """Check a diagnosis request, then diagnose the paper's model against measured spectra.

    Parameters
    ----------
    data : mapping
        ``{quantity: Spectrum}``, any non-empty subset of the three quantities.
    progress : callable, optional
        ``progress(fraction, stage)``.
    **options
        The keywords of `app.diagnose.diagnose`: ``params``, ``band_hz``, ``effects``,
        ``start``.

    Returns
    -------
    Diagnosis
        Its ``warnings`` also say when the apparent mass and the transmissibility were measured
        in different set-ups (`setup_warnings`): the calibrated hand then predicts a
        transmissibility of another set-up than the one measured.

    Raises
    ------
    ValueError
        A bad band, parameter or start (`check_diagnosis_request`, before the work starts),
        or data too sparse to diagnose (`app.diagnose.diagnose` itself, before any fit),
        naming it.
    """
    check_diagnosis_request(
        options.get("params"),
        options.get("band_hz", DEFAULT_BAND_HZ),
        options.get("start", "defaults"),
    )
    with np.errstate(all="ignore"):
        diagnosis = diagnose(data, paper_model(), progress, **options)
    if not {"apparent_mass", "transmissibility"} <= set(data):
        return diagnosis
    return replace(diagnosis, warnings=(*diagnosis.warnings, *setup_warnings(data)))


def check_diagnosis_request(
    params: Mapping[str, float] | None,
    band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
    start: str = "defaults",
    data: Mapping[str, Spectrum] | None = None,
) -> None:
    """Raise ValueError naming a bad parameter, band or start (before a background job
    starts; with ``start="current"`` a start outside a parameter's bounds too), and, given
    the `data`, what makes them undiagnosable (`app.diagnose.check_data`: too few
    frequencies to estimate a noise, or in the calibration band)."""
    lo, hi = band_hz
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"band_hz = ({lo:g}, {hi:g}): expected 0 < low < high [Hz]")
    start_parameters(paper_model(), params, start)
    if data is not None:
        check_data(data, band_hz)


def diagnosis_result(diagnosis: Diagnosis) -> dict:
    """Return the diagnosis JSON object (version 2) plus its curves and the improved model.

    ``curves``: ``{quantity: {"measured", "base", "improved"}}``, each a spectrum JSON object
    on the measured frequencies; ``improved_model``: the extensions and parameter values that
    reproduce ``improved`` through ``POST /api/predict``.
    """
    out = to_json(diagnosis)
    out["curves"] = {
        q: {
            "measured": spectrum_to_json(measured),
            "base": spectrum_to_json(diagnosis.base[q]),
            "improved": spectrum_to_json(diagnosis.improved[q]),
        }
        for q, measured in diagnosis.measured.items()
    }
    out["improved_model"] = {
        "extensions": list(diagnosis.improved_extensions),
        "parameters": {k: float(v) for k, v in diagnosis.improved_params.items()},
    }
    return out

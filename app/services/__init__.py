"""The operations the CLI and the REST API share: predict with data, calibrate, diagnose.

One place decides the frequency grids, the error measures, the ISO 10819 numbers and the checks
of the inputs; ``app/commands`` and ``app/web/routes`` only translate arguments and requests into
these calls and their results into text or JSON. Nothing here imports the web layer.
"""

from .calibrate import PARTS, run_calibration
from .compare import demo_subjects_group, rate_glove
from .diagnose import check_diagnosis_request, diagnosis_result, run_diagnosis
from .models import ExtensionSpec, extensions, model_with
from .predict import (
    DEFAULT_GRID,
    FitErrors,
    PredictionReport,
    frequency_grid,
    predict_with_data,
    rate_model,
    rms_relative_error,
    setup_warnings,
)
from .store import prepare, seed_demo

__all__ = [
    "DEFAULT_GRID",
    "PARTS",
    "ExtensionSpec",
    "FitErrors",
    "PredictionReport",
    "check_diagnosis_request",
    "demo_subjects_group",
    "diagnosis_result",
    "extensions",
    "frequency_grid",
    "model_with",
    "predict_with_data",
    "prepare",
    "rate_glove",
    "rate_model",
    "rms_relative_error",
    "run_calibration",
    "run_diagnosis",
    "seed_demo",
    "setup_warnings",
]

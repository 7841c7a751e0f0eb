"""Every request and response schema of the REST API, with OpenAPI examples."""

from __future__ import annotations

import json
from datetime import datetime
from typing import Annotated, Any, Literal, get_args

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, field_validator, model_validator

from app.calibrate import DEFAULT_BAND_HZ
from app.io import MIN_ROWS

__all__ = [
    "MAX_PROJECT_EXTENSIONS",
    "MAX_PROJECT_PARAMETERS",
    "MAX_PROJECT_RESULTS_BYTES",
    "Alternative",
    "CalibrateRequest",
    "CalibrateResponse",
    "CalibrationFit",
    "ConditionsOut",
    "Correlation",
    "DatasetDetail",
    "DatasetJSON",
    "DatasetList",
    "DatasetSummary",
    "DemoDatasets",
    "DesignMapJSON",
    "DesignMapRequest",
    "DiagnoseDatasets",
    "DiagnoseRequest",
    "DiagnosisCurves",
    "DiagnosisJSON",
    "DiagnosisJobResult",
    "ErrorResponse",
    "Evidence",
    "ExtensionInfo",
    "FitErrors",
    "FittedParameter",
    "Grid",
    "Health",
    "IsoBand",
    "ImprovedModel",
    "Improvement",
    "IsoRatingOut",
    "JOB_RESULTS",
    "Job",
    "JobCreated",
    "JobResult",
    "LeftOut",
    "Mismatch",
    "ModelInfo",
    "MonteCarlo",
    "ModelsResponse",
    "ParameterInfo",
    "PredictRequest",
    "PredictResponse",
    "Project",
    "ProjectIn",
    "ProjectList",
    "ProjectSummary",
    "Quantity",
    "ResidualsJSON",
    "SanityFindingOut",
    "ScreenBand",
    "ScreenHand",
    "ScreenRating",
    "ScreenRequest",
    "ScreenedMaterial",
    "ScreeningJSON",
    "SpectrumJSON",
    "Starts",
    "Unexplained",
]

Quantity = Literal["apparent_mass", "dynamic_stiffness", "transmissibility"]
#: An ISO 10819 band-averaging rule of TR_M and TR_H: a key of `app.physics.AVERAGING_RULES`.
AveragingRule = Literal["iso10819_2013", "wh_weighted"]
#: A finite JSON number; strict: ``true`` and ``"12"`` are refused, not read as 1.0 and 12.0.
Finite = Annotated[float, Field(strict=True, allow_inf_nan=False)]
#: Frequencies the API accepts [Hz]: 1 mHz to 100 kHz (hand-arm vibration spans 1-5000 Hz).
Frequency = Annotated[float, Field(strict=True, ge=1e-3, le=1e5, allow_inf_nan=False)]


def _whole(value: Any) -> Any:
    """Return a JSON number without a fraction as the integer it is (JSON Schema: 8.0 is 8)."""
    return int(value) if isinstance(value, float) and value.is_integer() else value


#: A JSON integer (``8`` or ``8.0``); strict: ``true``, ``"8"`` and ``8.5`` are refused.
Whole = Annotated[int, Field(strict=True), BeforeValidator(_whole)]
DatasetId = Annotated[str, Field(min_length=1, max_length=64, examples=["3f2a9c..."])]
Name = Annotated[str, Field(max_length=300)]
ParameterName = Annotated[str, Field(min_length=1, max_length=64)]
#: Bounds of a project: parameters, extensions, and its free-form results as JSON [B].
MAX_PROJECT_PARAMETERS = 64
MAX_PROJECT_EXTENSIONS = 32
MAX_PROJECT_RESULTS_BYTES = 1_000_000


class ErrorResponse(BaseModel):
    """A refused request: what was wrong and where."""

    detail: Any = Field(..., examples=["line 7, column 2: 'abc' is not a number"])
    file: str | None = None
    line: int | None = None
    column: int | str | None = None


class Health(BaseModel):
    """Service status."""

    status: Literal["ok", "degraded"] = Field(..., examples=["ok"])
    version: str = Field(..., examples=["0.1.0"])
    database: Literal["ok", "locked", "unavailable"] = Field(..., examples=["ok"])
    schema_version: int = Field(..., examples=[1])


class ParameterInfo(BaseModel):
    """One model parameter, as the page's sliders need it."""

    name: str = Field(..., examples=["k1"])
    unit: str = Field(..., examples=["N/m"])
    default: float = Field(..., examples=[2345.0])
    min: float = Field(..., examples=[10.0])
    max: float = Field(..., examples=[1e6])
    log: bool = Field(..., examples=[True])
    description: str = Field(..., examples=["tissue-palm stiffness"])
    group: str = Field(..., examples=["hand"])


class ModelInfo(BaseModel):
    """A base model and its parameters."""

    name: str = Field(..., examples=["paper"])
    title: str
    parameters: list[ParameterInfo]


class ExtensionInfo(BaseModel):
    """A candidate physics extension and its extra parameters."""

    name: str = Field(..., examples=["arm_inertia"])
    title: str
    applies_to: str = Field(..., examples=["hand"])
    parameters: list[ParameterInfo]


class ModelsResponse(BaseModel):
    """Every model and extension with its parameters."""

    models: list[ModelInfo]
    extensions: list[ExtensionInfo]


class ConditionsOut(BaseModel):
    """Test conditions of a measurement, where stated (file metadata lines or form fields)."""

    push_force_n: float | None = Field(None, examples=[50.0])
    grip_force_n: float | None = Field(None, examples=[30.0])
    direction: Literal["z_h", "x_h", "y_h"] | None = None
    posture: str | None = None
    contact: str | None = Field(None, examples=["palm_adapter", "handle"])
    handle_diameter_mm: float | None = Field(None, examples=[40.0])
    vibration_magnitude_ms2: float | None = Field(None, examples=[2.5])
    subject: str | None = None


class SanityFindingOut(BaseModel):
    """One sanity check of an uploaded spectrum (see ``app.measure.sanity``)."""

    check: Literal["passive_phase", "loss_stiffness", "coherence"]
    quantity: Quantity
    passed: bool
    fraction_failing: float
    likely_cause: str | None = Field(None, examples=["impedance"])
    message: str


class DatasetRef(BaseModel):
    """A stored dataset named by id and name."""

    id: str
    name: str


class DatasetSummary(BaseModel):
    """A stored dataset without its arrays."""

    id: str = Field(..., examples=["6f1c0e5b2a8d4e34b1f0c2a9d8e7f601"])
    name: str = Field(..., examples=["subject3_am.csv"])
    quantity: Quantity
    unit: str = Field(..., examples=["kg"])
    subject: str | None = Field(None, examples=["S3"])
    kind: Literal["spectrum", "time_history"] = "spectrum"
    n_points: int = Field(..., examples=[120])
    f_min_hz: float = Field(..., examples=[5.0])
    f_max_hz: float = Field(..., examples=[300.0])
    created: datetime
    warnings: list[str] = Field(
        default_factory=list,
        description="repairs made on reading and failed sanity checks, with their likely cause",
    )
    conditions: ConditionsOut = Field(
        default_factory=lambda: ConditionsOut(), description="test conditions as stated"
    )
    notes: list[str] = Field(
        default_factory=list,
        examples=[["z.csv: read as impedance [N*s/m] (line 1, column 2); converted to apparent "
                   "mass with M = Z / (i omega) under exp(+iwt)"]],
        description="conversions done on reading (the original bytes are kept unchanged)",
    )  # fmt: skip
    source_quantity: Literal["apparent_mass", "impedance", "mobility"] | None = Field(
        None, description="what an apparent-mass file held before conversion"
    )
    source_unit: str | None = Field(None, examples=["N*s/m"])
    convention: Literal["plus", "minus"] = Field(
        "plus", description="time convention of the file: plus exp(+iwt), minus exp(-iwt)"
    )
    sanity: list[SanityFindingOut] = Field(default_factory=list)
    data_sha256: str | None = Field(
        None,
        description="SHA-256 of the data as stored (quantity, unit, arrays in SI units): equal "
        "for equal data, whatever the file's format, name or comments",
    )
    duplicate_of: DatasetRef | None = Field(
        None, description="the oldest earlier dataset with the same data (null: none)"
    )


class PreviewColumn(BaseModel):
    """A column (CSV), variable (MAT) or field (JSON) of an uploaded file, as read."""

    header: str = Field(..., examples=["Real (N/mm)"], description="as written in the file")
    reads_as: str = Field(
        ..., examples=["real"], description="frequency, real, imag, magnitude, phase, std, ..."
    )
    unit: str = Field("", examples=["N/mm"], description="unit given in the header ('' none)")


class PreviewLine(BaseModel):
    """One line of the file as written."""

    line: int
    text: str


class PreviewRows(BaseModel):
    """The first rows of the spectrum that would be stored (SI units, e^(+i omega t))."""

    frequency_hz: list[float]
    real: list[float] | None = Field(..., description="null for a magnitude-only spectrum")
    imag: list[float] | None = Field(..., description="null for a magnitude-only spectrum")
    magnitude: list[float]
    phase_deg: list[float] | None = Field(..., description="null for a magnitude-only spectrum")


class DatasetPreview(BaseModel):
    """What ``POST /api/datasets`` would store for an upload, read by the same parser."""

    filename: str
    name: str
    quantity: Quantity
    unit: str = Field(..., examples=["kg"], description="unit of the stored values")
    kind: Literal["spectrum", "time_history"]
    subject: str | None = None
    format: str | None = Field(None, examples=["csv"], description="csv, mat, json, time_history")
    delimiter: Literal["comma", "semicolon", "tab"] | None = None
    decimal: Literal["point", "comma", "mixed"] | None = Field(
        None, description="decimal separator of the data rows (null: integers only, or binary)"
    )
    header_line: int | None = None
    columns: list[PreviewColumn] = Field(default_factory=list)
    default_unit: str | None = Field(None, description="unit of a '# unit:' line, if any")
    head: list[PreviewLine] = Field(
        default_factory=list, description="the header and first data lines as written"
    )
    n_points: int
    f_min_hz: float
    f_max_hz: float
    first_rows: PreviewRows
    source_quantity: Literal["apparent_mass", "impedance", "mobility"] | None = None
    source_unit: str | None = None
    convention: Literal["plus", "minus"] = "plus"
    conditions: ConditionsOut = Field(default_factory=lambda: ConditionsOut())
    notes: list[str] = Field(default_factory=list)
    warnings: list[str] = Field(default_factory=list)
    sanity: list[SanityFindingOut] = Field(default_factory=list)
    data_sha256: str
    same_data_as: list[DatasetRef] = Field(
        default_factory=list, description="stored datasets holding the same data, oldest first"
    )


class _SpectrumArrays(BaseModel):
    """The arrays of a spectrum JSON object."""

    frequency_hz: list[float] = Field(..., description="frequency [Hz], increasing")
    real: list[float] | None = Field(..., description="real part [unit]; null without a phase")
    imag: list[float] | None = Field(..., description="imaginary part [unit]; null without a phase")
    magnitude: list[float] = Field(..., description="|value| [unit], the same values as real, imag")
    phase_deg: list[float] | None = Field(
        ..., description="phase angle [deg], -180 to 180; null without a phase"
    )
    std: list[float] | None = Field(
        None, description="standard deviation of the complex value [unit], or null"
    )
    coherence: list[float] | None = Field(None, description="coherence 0-1, or null")
    phase_known: bool = Field(
        True, description="false for a magnitude-only spectrum (an ISO 10819 transmissibility)"
    )


class SpectrumJSON(_SpectrumArrays):
    """A spectrum: the one JSON shape of datasets, predictions, fits and diagnosis curves.

    See docs/contracts.md, "Spectrum JSON"; `app.io.spectrum_from_json` reads it back.
    """

    quantity: Quantity
    unit: str = Field(..., examples=["kg"], description="kg, N/m or 1")
    name: str | None = Field(None, description="label of the spectrum")


class DatasetDetail(DatasetSummary, _SpectrumArrays):
    """A stored dataset: its summary and its spectrum (the spectrum JSON fields)."""


class DatasetList(BaseModel):
    """Stored datasets, oldest first."""

    datasets: list[DatasetSummary]


class DemoDatasets(BaseModel):
    """The bundled demo datasets, one per quantity."""

    datasets: dict[str, DatasetSummary]


class DatasetJSON(BaseModel):
    """A spectrum posted as JSON: the spectrum JSON object (docs/contracts.md) plus ``subject``.

    ``real`` + ``imag``, or ``magnitude`` + ``phase_deg``, or both when they agree, or
    ``magnitude`` alone (a magnitude-only spectrum); the same rules
    as a spectrum file (at least 5 distinct positive frequencies, unsorted rows sorted with a
    warning), checked by the same parser.
    """

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "quantity": "apparent_mass",
                    "name": "S3 apparent mass",
                    "subject": "S3",
                    "frequency_hz": [10.0, 20.0, 40.0, 80.0, 160.0],
                    "real": [0.30, 0.25, 0.05, 0.03, 0.02],
                    "imag": [-0.05, -0.12, -0.08, -0.04, -0.02],
                }
            ],
            # what the parser enforces: one complete pair at least, never half of one
            "anyOf": [{"required": ["real", "imag"]}, {"required": ["magnitude"]}],
            "dependentRequired": {
                "real": ["imag"],
                "imag": ["real"],
                "phase_deg": ["magnitude"],
            },
            # a magnitude without its phase is the magnitude-only form: alone, not beside
            # real and imag
            "dependentSchemas": {
                "magnitude": {
                    "anyOf": [
                        {"required": ["phase_deg"]},
                        {"not": {"anyOf": [{"required": ["real"]}, {"required": ["imag"]}]}},
                    ]
                }
            },
        },
    )

    quantity: Quantity
    unit: str | None = Field(
        None, max_length=20, description="unit of the values (default SI: kg, N/m, 1; or g, N/mm)"
    )
    name: Name | None = None
    subject: Name | None = None
    frequency_hz: list[Frequency] = Field(..., min_length=MIN_ROWS)
    real: list[Finite] | None = None
    imag: list[Finite] | None = None
    magnitude: list[Finite] | None = None
    phase_deg: list[Finite] | None = None
    std: list[Annotated[Finite, Field(ge=0)]] | None = None
    coherence: list[Annotated[Finite, Field(ge=0, le=1)]] | None = None
    phase_known: bool | None = Field(
        None, description="false: the values are magnitudes only (their phase not measured)"
    )


class Grid(BaseModel):
    """A frequency grid."""

    model_config = ConfigDict(extra="forbid")

    f_min_hz: Frequency = 2.0
    f_max_hz: Frequency = 300.0
    n: Whole = Field(150, ge=2)
    spacing: Literal["linear", "log"] = "linear"


class PredictRequest(BaseModel):
    """What to predict; every field optional (``{}`` = Table 2 on 2-300 Hz, 150 points)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "parameters": {"k1": 2500.0, "c4": 4.0},
                    "grid": {"f_min_hz": 2, "f_max_hz": 300, "n": 150, "spacing": "linear"},
                },
                {},
            ],
            # one of them, or neither (null is absent)
            "not": {
                "required": ["grid", "frequency_hz"],
                "properties": {
                    "grid": {"not": {"type": "null"}},
                    "frequency_hz": {"not": {"type": "null"}},
                },
            },
        },
    )

    parameters: dict[str, Finite] = Field(default_factory=dict, examples=[{"k1": 2500.0}])
    extensions: list[str] = Field(default_factory=list, examples=[[]])
    grid: Grid | None = None
    frequency_hz: list[Frequency] | None = Field(None, min_length=1)
    datasets: dict[Quantity, DatasetId] = Field(
        default_factory=dict,
        description="measured spectra to compare with: errors for each, the mechanical-impedance "
        "transmissibility from apparent mass and dynamic stiffness, the rating of a measured "
        "transmissibility",
    )
    measured_curves: bool = Field(
        True,
        strict=True,
        description="return the measured spectra and the mechanical-impedance curve (false: only "
        "the model, the errors and the ratings, for fast updates while the datasets stay)",
    )
    rule: AveragingRule = Field(
        "iso10819_2013",
        description="ISO 10819 averaging rule of the ratings: the 2013 arithmetic band mean, or "
        "the Wh-weighted r.m.s.",
    )


_RMS = "RMS relative error sqrt(mean |model / measured - 1|^2) over the measured frequencies [1]"


class FitErrors(BaseModel):
    """Errors against one measured spectrum (the RMS relative error of docs/contracts.md)."""

    model_rms_relative: float = Field(..., description=f"the model's {_RMS}")
    impedance_rms_relative: float | None = Field(
        None,
        description=f"the mechanical-impedance transmissibility's {_RMS}, at its frequencies "
        "inside the measured range (transmissibility with apparent mass and dynamic stiffness)",
    )


class IsoBand(BaseModel):
    """One one-third-octave band of the ISO 10819 rating."""

    label: str = Field(..., examples=["25"])
    centre_hz: float
    tr: float
    wh: float


class IsoRatingOut(BaseModel):
    """ISO 10819 rating: TR_M (25-200 Hz), TR_H (200-1250 Hz) and the verdict."""

    tr_m: float = Field(..., examples=[0.97])
    tr_h: float = Field(..., examples=[0.58])
    anti_vibration: bool
    rule: str = Field(..., examples=["iso10819_2013"])
    bands: list[IsoBand]


class ResidualsJSON(BaseModel):
    """The model's noise-normalised residuals at one spectrum's measured frequencies."""

    frequency_hz: list[float]
    magnitude: list[float] = Field(
        ..., description="ln|model / measured| / sigma_m [1]: in noise standard deviations"
    )
    phase: list[float] | None = Field(
        ...,
        description="angle(model / measured) / sigma_p [1]: in noise standard deviations; "
        "null for a magnitude-only spectrum",
    )
    noise_source: Literal["std", "coherence", "estimated"] = Field(
        ..., description="the noise levels of the diagnosis: from std, coherence or the scatter"
    )


class PredictResponse(BaseModel):
    """Model spectra, measured spectra, the mechanical-impedance TR, errors and ISO ratings."""

    frequency_hz: list[float]
    parameters: dict[str, float]
    extensions: list[str] = Field(default_factory=list)
    model: dict[Quantity, SpectrumJSON]
    measured: dict[Quantity, SpectrumJSON]
    impedance_transmissibility: SpectrumJSON | None
    errors: dict[Quantity, FitErrors] = Field(
        ..., description="for every measured quantity: the model's (and impedance model's) error"
    )
    iso10819: IsoRatingOut = Field(
        ..., description="the model rated by the one rule of CLI and API (docs/contracts.md)"
    )
    iso10819_measured: IsoRatingOut | None = Field(
        ..., description="the measured transmissibility rated (when it covers 22.4-1413 Hz)"
    )
    warnings: list[str] = Field(
        default_factory=list,
        description="the measured apparent mass and the transmissibility set-up (the measured "
        "one's, else the paper's: palm adapter, about 10 N push) differ",
    )
    residuals: dict[Quantity, ResidualsJSON] = Field(
        default_factory=dict,
        description="for every measured quantity: the model's normalised residuals (the "
        "diagnosis's noise levels; |r| > 2 is a significant miss)",
    )


class CalibrateRequest(BaseModel):
    """Fit the hand (to an apparent mass) or the glove (to a dynamic stiffness)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [{"dataset_id": "6f1c0e5b2a8d4e34b1f0c2a9d8e7f601", "band_hz": [5, 300]}]
        },
    )

    dataset_id: DatasetId
    free: list[str] | None = Field(None, examples=[["k1", "c1", "kr3"]])
    parameters: dict[str, Finite] = Field(default_factory=dict)
    band_hz: tuple[Frequency, Frequency] | None = Field(
        None, description="fitting band [Hz] (default 20-200 Hz, as the paper)"
    )
    objective: Literal["default", "paper"] = "default"
    starts: Annotated[int, Field(strict=True, ge=1, le=64), BeforeValidator(_whole)] | None = Field(
        None, description="local optimisations (default 8)"
    )
    bounds: dict[str, tuple[Finite, Finite]] = Field(
        default_factory=dict,
        examples=[{"k1": [100.0, 1e5]}],
        description="{name: [lo, hi]} replacing a parameter's bounds (the CLI's --bound)",
    )
    transmissibility_id: DatasetId | None = Field(
        None,
        description="hand only: a measured transmissibility fitted jointly with the apparent "
        "mass (glove parameters fixed; the CLI's --transmissibility)",
    )
    weight_transmissibility: float = Field(
        1.0,
        gt=0,
        le=1e3,
        strict=True,
        allow_inf_nan=False,
        description="relative weight of the transmissibility in a joint fit",
    )


class FittedParameter(BaseModel):
    """One parameter after a calibration (fixed ones carry only their value)."""

    value: float | None
    stderr: float | None = Field(..., description="standard error [unit]; null if fixed or inf")
    ci95: list[float | None] | None = Field(..., description="95 % interval (lo, hi) [unit]")
    at_bound: bool
    identifiable: bool | None = Field(..., description="null for a fixed parameter")
    interval_method: Literal["covariance", "profile"] | None = Field(
        None, description="where the 95 % interval came from (null for a fixed parameter)"
    )
    profile_halfwidth: list[float | None] | None = Field(
        None, description="profiled parameters: distances from the value to the interval's ends"
    )
    free: bool


class Correlation(BaseModel):
    """Correlation matrix of the free parameters."""

    order: list[str]
    matrix: list[list[float | None]]


class CalibrationFit(BaseModel):
    """Goodness of fit."""

    rms_relative_error: float | None = Field(..., description=f"pooled in-band {_RMS}")
    rms_relative_error_by_quantity: dict[str, float | None]
    rms_relative_error_out_of_band: dict[str, float | None]
    chi2_reduced: float | None = Field(..., description="chi^2/nu against the std (null: none)")
    aic: float | None
    bic: float | None
    n_points: int
    cost: float | None
    band_hz: dict[str, list[float]] | None = Field(..., description="fitting band [Hz]")


class Starts(BaseModel):
    """Local optimisations run, and how many reached the best cost."""

    n: int
    reached_best: int


class CalibrateResponse(BaseModel):
    """The calibration result (``result.json`` of ``glovelab calibrate``) with the fitted curve."""

    model: str = Field(..., examples=["paper"])
    objective: Literal["default", "paper"]
    method: str = Field(..., examples=["multi_start"], description="multi_start or closed_form")
    parameters: dict[str, FittedParameter]
    correlation: Correlation
    fit: CalibrationFit
    warnings: list[str] = Field(default_factory=list)
    starts: Starts
    fitted: SpectrumJSON = Field(..., description="the fitted model on the measured frequencies")
    values: dict[str, float] = Field(..., description="every parameter's value {name: value}")


def _given(*names: str) -> list[dict]:
    """Return JSON-schema alternatives "`name` is present and not null", one per name."""
    return [{"required": [n], "properties": {n: {"not": {"type": "null"}}}} for n in names]


class DiagnoseDatasets(BaseModel):
    """Dataset ids of the measurements to diagnose: any of the three, at least one."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={"anyOf": _given(*get_args(Quantity))},
    )

    apparent_mass: DatasetId | None = None
    dynamic_stiffness: DatasetId | None = None
    transmissibility: DatasetId | None = None

    @model_validator(mode="after")
    def _at_least_one(self) -> DiagnoseDatasets:
        if (
            self.apparent_mass is None
            and self.dynamic_stiffness is None
            and (self.transmissibility is None)
        ):
            raise ValueError(
                "give at least one dataset: apparent_mass, dynamic_stiffness or transmissibility"
            )
        return self


class DiagnoseRequest(BaseModel):
    """Start a diagnosis of model against measurements."""

    model_config = ConfigDict(extra="forbid")

    datasets: DiagnoseDatasets
    parameters: dict[str, Finite] = Field(
        default_factory=dict,
        description="values of the fixed parameters (Mt, or m1, m2); with start 'current' also "
        "the start of the calibrated ones",
    )
    start: Literal["defaults", "current"] = Field(
        "defaults",
        description="start the calibration from the parameter defaults (the same data give "
        "the same diagnosis) or from `parameters`",
    )
    band_hz: tuple[Frequency, Frequency] = Field(
        DEFAULT_BAND_HZ, description="calibration band of the base model [Hz]"
    )


class JobCreated(BaseModel):
    """A job was accepted."""

    job_id: str


# The diagnosis JSON, version 2 (docs/contracts.md, "Diagnosis JSON").

MismatchKind = Literal["magnitude_under", "magnitude_over", "phase"]


class Mismatch(BaseModel):
    """A band where the calibrated base model misses a measurement significantly."""

    quantity: Quantity
    f_low_hz: float
    f_high_hz: float
    kind: MismatchKind
    size: float = Field(
        ..., description="relative magnitude error [1], or mean phase error [deg] for phase"
    )
    significance: float = Field(..., description="|z| of the band's residual against the noise")


class Evidence(BaseModel):
    """Why an effect is supported; further fields may be present."""

    model_config = ConfigDict(extra="allow")

    delta_bic: float = Field(..., description="BIC of the model with it minus without (< 0)")
    held_out_chi2_reduction: float | None = Field(
        None, description="chi^2 reduction on held-out frequencies"
    )


class LeftOut(BaseModel):
    """An effect of the explanation the data support."""

    effect: str = Field(..., examples=["tissue_layer"], description="effect id")
    title: str
    explanation: str
    parameters: dict[str, float]
    probability: float = Field(
        ..., ge=0, le=1, description="posterior probability that the effect belongs to it"
    )
    evidence: Evidence


class Unexplained(Mismatch):
    """A significant mismatch that remains after the explanation, with its shape."""

    shape: Literal["resonance", "gain", "phase_slope", "other"]
    description: str = Field(
        ..., examples=["a resonance near 810 Hz (Q about 5) in the transmissibility"]
    )


class Alternative(BaseModel):
    """A rival explanation that comes close."""

    effects: list[str]
    delta_bic: float
    probability: float = Field(..., ge=0, le=1)


class Improvement(BaseModel):
    """RMS relative error of the base model and of the improved model (refitted)."""

    before: float | None = Field(..., description=_RMS)
    after: float | None = Field(..., description=_RMS)


class DiagnosisJSON(BaseModel):
    """The diagnosis JSON object, version 2 (``glovelab diagnose --json`` prints the same)."""

    verdict: Literal["no_mismatch", "explained", "partly_explained", "unexplained"]
    measurements: list[Quantity] = Field(..., description="what was supplied")
    mismatches: list[Mismatch] = Field(..., description="the calibrated base model's bands")
    attribution: dict[Literal["transmissibility"], Literal["hand", "glove", "coupling", "none"]]
    left_out: list[LeftOut] = Field(
        ..., description="the explanation, most important first; empty when nothing is supported"
    )
    unexplained: list[Unexplained]
    alternatives: list[Alternative]
    improvement: dict[Quantity, Improvement]
    limitations: list[str] = Field(
        default_factory=list, description="what these data cannot tell (missing measurements)"
    )
    warnings: list[str] = Field(default_factory=list)


class DiagnosisCurves(BaseModel):
    """Measured, base-model and improved-model spectra on the measured frequencies."""

    measured: SpectrumJSON
    base: SpectrumJSON
    improved: SpectrumJSON


class ImprovedModel(BaseModel):
    """What reproduces the improved curves through ``POST /api/predict``."""

    extensions: list[str]
    parameters: dict[str, float]


class DiagnosisJobResult(DiagnosisJSON):
    """A diagnosis job's result: the diagnosis JSON plus curves and the improved model."""

    curves: dict[Quantity, DiagnosisCurves]
    improved_model: ImprovedModel


class ProjectIn(BaseModel):
    """A named set of dataset ids, parameters, extensions and results."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "name": "glove A, subject 3",
                    "datasets": {"apparent_mass": "6f1c0e5b2a8d4e34b1f0c2a9d8e7f601"},
                    "parameters": {"k4": 1379.0},
                    "extensions": [],
                    "results": {},
                }
            ]
        },
    )

    name: Annotated[str, Field(min_length=1, max_length=300)]
    datasets: dict[Quantity, DatasetId] = Field(default_factory=dict)
    parameters: dict[ParameterName, Finite] = Field(
        default_factory=dict, max_length=MAX_PROJECT_PARAMETERS
    )
    extensions: list[Annotated[str, Field(max_length=100)]] = Field(
        default_factory=list, max_length=MAX_PROJECT_EXTENSIONS
    )
    results: dict[Annotated[str, Field(max_length=100)], Any] = Field(
        default_factory=dict,
        description=f"free JSON the page keeps (at most {MAX_PROJECT_RESULTS_BYTES} bytes)",
    )

    @field_validator("results")
    @classmethod
    def _bounded_results(cls, value: dict) -> dict:
        size = len(json.dumps(value, separators=(",", ":"), allow_nan=False))
        if size > MAX_PROJECT_RESULTS_BYTES:
            raise ValueError(
                f"results take {size} bytes as JSON; the limit is {MAX_PROJECT_RESULTS_BYTES}"
            )
        return value


class Project(ProjectIn):
    """A stored project."""

    model_config = ConfigDict(extra="forbid")

    id: str
    created: datetime
    updated: datetime


class ProjectSummary(BaseModel):
    """A stored project without its content (``GET /api/projects/{id}`` has it)."""

    id: str
    name: str
    created: datetime
    updated: datetime


class ProjectList(BaseModel):
    """One page of stored projects, most recently updated first."""

    projects: list[ProjectSummary]
    total: int = Field(..., description="number of stored projects")
    limit: int
    offset: int


# ---------------------------------------------------------------- screening (issue 16)

#: Datasets of one screening request: at most this many materials or subjects (with the limits
#: on draws and panels below, a job's arrays stay under about 100 MB).
_MAX_SCREEN_ITEMS = 50
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Range = Annotated[list[Positive], Field(min_length=2, max_length=2)]


def _subjects(min_length: int, max_length: int, description: str):
    """Return the field of a list of subjects' datasets, None for the bundled demo subjects."""
    return Field(None, min_length=min_length, max_length=max_length, description=description)


class _PanelRequest(BaseModel):
    """What screening and design maps share: the hands, the panel rating and its seed."""

    model_config = ConfigDict(extra="forbid")

    apparent_mass: list[DatasetId] | None = _subjects(
        1, _MAX_SCREEN_ITEMS, "one dataset per subject (default: the 14 bundled demo subjects)"
    )
    rule: AveragingRule = "iso10819_2013"
    panel_size: int = Field(5, ge=1, le=50, description="subjects per simulated panel")
    seed: int = Field(0, ge=0, le=2**32 - 1)


class ScreenRequest(_PanelRequest):
    """Screen glove materials on a hand population (ISO 10819 per subject and for panels)."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"dynamic_stiffness": ["6f1c0e5b2a8d4e34b1f0c2a9d8e7f601"], "seed": 0}]
        },
    )

    dynamic_stiffness: list[DatasetId] = Field(
        ..., min_length=1, max_length=_MAX_SCREEN_ITEMS, description="one dataset per material"
    )
    draws: int = Field(200, ge=1, le=500, description="calibration draws of the Monte Carlo")
    panels: int = Field(20, ge=1, le=200, description="simulated panels per draw")
    project_id: DatasetId | None = Field(
        None, description="store the result in this project's results.screening"
    )


class DesignMapRequest(_PanelRequest):
    """Panel TR_M, TR_H and pass probability over a log grid of glove properties."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"k4": [100.0, 1e6], "c4": [0.01, 1000.0], "n": 60}],
            "oneOf": _given("c4", "eta"),  # a Kelvin-Voigt or a hysteretic map
        },
    )

    k4: Range = Field(..., description="k4 range [N/m]")
    c4: Range | None = Field(None, description="c4 range [N*s/m] (Kelvin-Voigt map)")
    eta: Range | None = Field(None, description="loss-factor range [1] (hysteretic map)")
    n: int = Field(100, ge=2, le=300, description="grid points per axis")
    dynamic_stiffness: list[DatasetId] = Field(
        default_factory=list, max_length=_MAX_SCREEN_ITEMS, description="materials to mark"
    )
    draws: int = Field(4, ge=0, le=20, description="hand calibration draws")
    panels: int = Field(100, ge=1, le=500, description="simulated panels per draw")
    project_id: DatasetId | None = Field(
        None, description="store the result in this project's results.design_map"
    )


class ScreenRating(BaseModel):
    """TR_M or TR_H of one material: per subject, the panel aggregate, its simulated range."""

    per_subject: list[float] = Field(..., description="each subject's value, in subject order")
    panel: float = Field(..., description="the standard's aggregate: mean over the subjects")
    median: float
    p05: float = Field(..., description="5 % point of the panel value of simulated tests")
    p95: float = Field(..., description="95 % point of the panel value of simulated tests")
    impedance: list[float | None] = Field(
        ..., description="mechanical-impedance value per subject (null: bands not covered)"
    )


class ScreenBand(BaseModel):
    """|TR| across the population: median and 5-95 % at each frequency."""

    frequency_hz: list[float]
    median: list[float]
    p05: list[float]
    p95: list[float]


class ScreenedMaterial(BaseModel):
    """One material of a screening, with its rank."""

    rank: int
    name: str
    law: Literal["kelvin_voigt", "fractional_kelvin_voigt", "standard_linear_solid"]
    parameters: dict[str, float]
    stderr: dict[str, float | None]
    bic: dict[str, float]
    kelvin_voigt: dict[str, float]
    fit_rms_relative_error: float
    tr_m: ScreenRating
    tr_h: ScreenRating
    pass_probability: float = Field(..., ge=0, le=1)
    passes_panel: bool
    band: ScreenBand
    warnings: list[str]


class MonteCarlo(BaseModel):
    """The Monte Carlo of a pass probability."""

    draws: int
    panels_per_draw: int
    replicates: int
    seed: int


class ScreenHand(BaseModel):
    """One calibrated hand of the population."""

    name: str
    fit_rms_relative_error: float
    warnings: list[str] = Field(default_factory=list, description="calibration warnings")


class ScreeningJSON(BaseModel):
    """The screening result (``glovelab screen --json``; docs/screening.md)."""

    subjects: list[str]
    rule: str
    rule_description: str
    panel_rule: str
    panel_size: int
    limits: dict[str, float]
    monte_carlo: MonteCarlo
    hands: list[ScreenHand]
    materials: list[ScreenedMaterial]


class DesignMapJSON(BaseModel):
    """The design-map result (``glovelab design-map``): rows damping, columns k4."""

    law: Literal["kelvin_voigt", "hysteretic"]
    axes: dict[str, dict[str, str]]
    k4: list[float]
    c4: list[float] | None = None
    eta: list[float] | None = None
    tr_m: list[list[float]]
    tr_h: list[list[float]]
    pass_probability: list[list[float]]
    contours: dict[str, list[dict[str, float]]]
    limits: dict[str, float]
    subjects: list[str]
    rule: str
    rule_description: str
    panel_rule: str
    panel_size: int
    monte_carlo: MonteCarlo
    materials: list[dict[str, float | str]]


#: The result of each job kind (``Job.kind`` -> model); `JobResult` is their union.
JOB_RESULTS: dict[str, type[BaseModel]] = {
    "diagnose": DiagnosisJobResult,
    "screen": ScreeningJSON,
    "design_map": DesignMapJSON,
    "calibrate": CalibrateResponse,
}
JobResult = DiagnosisJobResult | ScreeningJSON | DesignMapJSON | CalibrateResponse


class Job(BaseModel):
    """A background job's status and, when done, its result (by kind)."""

    id: str
    kind: Literal["diagnose", "screen", "design_map", "calibrate"] = Field(
        ..., examples=["diagnose"]
    )
    status: Literal["queued", "running", "done", "failed"]
    progress: float = Field(..., ge=0, le=1)
    stage: str
    error: str | None
    result: JobResult | None
    created: datetime
    updated: datetime


#: Most projects or datasets one comparison takes.
_MAX_COMPARED = 50
ProjectId = Annotated[str, Field(min_length=1, max_length=64)]


class MagnitudePhase(BaseModel):
    """Modulus and phase of a spectrum (no real and imaginary parts: quartiles of each)."""

    magnitude: list[float] = Field(..., description="modulus [unit]")
    phase_deg: list[float] | None = Field(
        ..., description="unwrapped phase [deg]; null when a member is magnitude-only"
    )


class GroupRequest(BaseModel):
    """Subjects to summarise: stored datasets of one quantity, or the bundled demo subjects."""

    model_config = ConfigDict(extra="forbid")

    datasets: list[DatasetId] | None = _subjects(
        2,
        _MAX_COMPARED,
        "at least 2 datasets of one quantity (default: the 14 demo subjects' apparent masses)",
    )


class GroupResponse(BaseModel):
    """Median and inter-quartile range over subjects, per frequency (docs/contracts.md)."""

    quantity: Quantity
    unit: str
    name: str
    members: list[str] = Field(..., description="names of the subjects' spectra")
    frequency_hz: list[float] = Field(..., description="the first spectrum's frequencies inside "
                                      "every spectrum's range [Hz]")  # fmt: skip
    median: MagnitudePhase
    q1: MagnitudePhase = Field(..., description="25th percentile over subjects")
    q3: MagnitudePhase = Field(..., description="75th percentile over subjects")
    warnings: list[str] = Field(
        default_factory=list,
        description="test conditions that differ among the datasets (the median mixes them), "
        "as glovelab convert --median warns",
    )


class IsoCompareRequest(BaseModel):
    """Gloves to rate side by side: saved projects."""

    model_config = ConfigDict(extra="forbid")

    projects: list[ProjectId] = Field(
        ..., min_length=1, max_length=_MAX_COMPARED, description="project ids"
    )
    rule: Literal["iso10819_2013", "wh_weighted"] = "iso10819_2013"


class IsoCompareRow(BaseModel):
    """One glove (project): the ISO 10819 rating of its model and of its measurement."""

    project_id: str
    name: str
    extensions: list[str]
    model: IsoRatingOut
    measured: IsoRatingOut | None = Field(
        None, description="its measured transmissibility's rating (null: none over 22.4-1413 Hz)"
    )


class IsoCompareResponse(BaseModel):
    """ISO 10819 ratings across gloves, in the order asked."""

    rule: str
    rows: list[IsoCompareRow]

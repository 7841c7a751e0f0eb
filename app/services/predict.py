"""Predict with data: model and measured spectra, errors and ISO 10819 ratings in one report."""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from app.calibrate import PREDICTORS, log_residuals, rms_relative_error
from app.diagnose.noise import NoiseLevel, noise_level
from app.io import spectrum_to_json
from app.measure.conditions import setup_differences
from app.physics import (
    IsoRating,
    Model,
    Prediction,
    Spectrum,
    impedance_transmissibility,
    interpolate,
    iso10819_rating,
    predict,
    transmissibility,
)
from app.physics.iso import iso10819_model_rating, rating_freq_hz

__all__ = [
    "DEFAULT_GRID",
    "FitErrors",
    "PredictionReport",
    "Residuals",
    "covers_rating",
    "frequency_grid",
    "predict_with_data",
    "rate_model",
    "rms_relative_error",
    "setup_warnings",
]

#: The default prediction grid: (f_min [Hz], f_max [Hz], points), linear (2 Hz steps).
DEFAULT_GRID = (2.0, 300.0, 150)
_QUANTITIES = ("apparent_mass", "dynamic_stiffness", "transmissibility")


def frequency_grid(
    f_min_hz: float = DEFAULT_GRID[0],
    f_max_hz: float = DEFAULT_GRID[1],
    n: int | None = None,
    df_hz: float | None = None,
    spacing: str = "linear",
    labels: tuple[str, str, str] = ("f_min_hz", "f_max_hz", "df_hz"),
) -> np.ndarray:
    """Return a prediction grid of `n` points, or with step `df_hz` (linear only) [Hz].

    Parameters
    ----------
    f_min_hz, f_max_hz : float
        First and last frequency [Hz]; with `df_hz` the last point is the last step that does
        not pass `f_max_hz` by more than half a step.
    n : int, optional
        Number of points (default `DEFAULT_GRID`'s when `df_hz` is not given either).
    df_hz : float, optional
        Step [Hz], instead of `n`.
    spacing : str
        ``linear`` or ``log`` (geometric).
    labels : tuple of str
        How the caller names f_min, f_max and the step, for the messages.
    """
    lo_name, hi_name, step_name = labels
    if not f_min_hz < f_max_hz:
        raise ValueError(f"{lo_name} = {f_min_hz:g} Hz must be below {hi_name} = {f_max_hz:g} Hz")
    if df_hz is not None:
        if n is not None or spacing != "linear":
            raise ValueError(f"{step_name} gives a linear grid: do not also give n or spacing")
        if not (np.isfinite(df_hz) and df_hz > 0):
            raise ValueError(f"{step_name} = {df_hz!r} Hz must be a positive step")
        n = int(np.floor((f_max_hz - f_min_hz) / df_hz + 0.5)) + 1
        return np.linspace(f_min_hz, f_min_hz + (n - 1) * df_hz, n)
    n = DEFAULT_GRID[2] if n is None else n
    if spacing not in ("linear", "log"):
        raise ValueError(f"spacing {spacing!r}: expected linear or log")
    return (np.geomspace if spacing == "log" else np.linspace)(f_min_hz, f_max_hz, n)


def rate_model(
    model: Model, params: Mapping[str, float] | None = None, rule: str = "iso10819_2013"
) -> IsoRating:
    """Return the ISO 10819 rating of a modelled glove (`app.physics.iso10819_model_rating`).

    `rule` is the averaging rule, a key of `app.physics.iso.AVERAGING_RULES`.
    """

    def tr(freq_hz: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            values = transmissibility(model, freq_hz, params)
        return _require_finite(values, freq_hz, "model transmissibility")

    return iso10819_model_rating(tr, rule=rule)


def _require_finite(values: np.ndarray, freq_hz: np.ndarray, what: str) -> np.ndarray:
    """Return `values`, or raise ValueError naming `what` and the first bad frequency."""
    bad = ~np.isfinite(values)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{what} is not finite at index {i} ({freq_hz[i]:g} Hz): the model is singular or "
            "overflows for these parameters and frequencies"
        )
    return values


def covers_rating(spectrum: Spectrum) -> bool:
    """Return True when a spectrum covers the ISO 10819 rated range (22.4-1413 Hz)."""
    f, grid = spectrum.freq_hz, rating_freq_hz()
    return f[0] <= grid[0] * (1 + 1e-9) and f[-1] >= grid[-1] * (1 - 1e-9)


def setup_warnings(measured: Mapping[str, Spectrum]) -> list[str]:
    """Warn when the measured hand's set-up differs from the transmissibility's (or the paper's).

    Parameters
    ----------
    measured : mapping
        ``{quantity: Spectrum}``; the apparent mass's ``meta["conditions"]`` are compared with
        the transmissibility's, or with the paper's set-up when there is no transmissibility
        (`app.measure.conditions.setup_differences`).
    """
    hand = measured.get("apparent_mass")
    if hand is None or "conditions" not in hand.meta:
        return []
    sample = measured.get("transmissibility")
    stated = None if sample is None else sample.meta.get("conditions")
    return [
        f"{line}: the set-ups differ, so the predicted transmissibility may not apply"
        for line in setup_differences(hand.meta["conditions"], stated or None)
    ]


def _finite(value: float, what: str) -> float:
    if not np.isfinite(value):
        raise ValueError(
            f"{what} is not finite: a measured value is zero or the model overflows there"
        )
    return float(value)


@dataclass(frozen=True)
class FitErrors:
    """RMS relative errors against one measured spectrum (`rms_relative_error`) [1].

    Attributes
    ----------
    model : float
        ``sqrt(mean |model / measured - 1|^2)`` of the model at the measured frequencies [1].
    impedance : float or None
        The same of the mechanical-impedance model (transmissibility only, when apparent mass
        and dynamic stiffness were measured), at its frequencies inside the measured range [1].
    """

    model: float
    impedance: float | None = None


@dataclass(frozen=True)
class Residuals:
    """Noise-normalised residuals of the model at one spectrum's measured frequencies.

    Attributes
    ----------
    freq_hz : ndarray
        Measured frequencies [Hz].
    magnitude : ndarray
        ``ln|model / measured| / sigma_m`` [1] (in noise standard deviations; > 0: model high).
    phase : ndarray or None
        ``angle(model / measured) / sigma_p`` [1] (in noise standard deviations); None for a
        magnitude-only spectrum.
    noise_source : str
        Where the noise came from: ``std``, ``coherence`` or ``estimated`` (from the scatter).
    """

    freq_hz: np.ndarray
    magnitude: np.ndarray
    phase: np.ndarray | None
    noise_source: str

    def to_dict(self) -> dict:
        """Return the JSON object (``residuals`` of ``POST /api/predict``)."""
        return {
            "frequency_hz": self.freq_hz.tolist(),
            "magnitude": self.magnitude.tolist(),
            "phase": None if self.phase is None else self.phase.tolist(),
            "noise_source": self.noise_source,
        }


#: Noise levels of recently seen spectra, by content (they do not depend on the parameters).
_NOISE_CACHE: dict[str, NoiseLevel] = {}
_NOISE_CACHE_SIZE = 32


def _noise(spectrum: Spectrum) -> NoiseLevel:
    """Return the diagnosis's noise level of `spectrum` (`app.diagnose.noise.noise_level`)."""
    parts = [spectrum.freq_hz, spectrum.values, spectrum.std, spectrum.coherence]
    digest = hashlib.sha1(b"|".join(b"" if a is None else a.tobytes() for a in parts))
    digest.update(str((spectrum.meta.get("n_averages"), spectrum.phase_known)).encode())
    key = digest.hexdigest()
    if key not in _NOISE_CACHE:
        if len(_NOISE_CACHE) >= _NOISE_CACHE_SIZE:
            _NOISE_CACHE.pop(next(iter(_NOISE_CACHE)))
        _NOISE_CACHE[key] = noise_level(spectrum)
    return _NOISE_CACHE[key]


def _residuals(spectrum: Spectrum, at_data: np.ndarray) -> Residuals | None:
    """The model's noise-normalised log residuals against `spectrum` (None: too few points)."""
    try:
        level = _noise(spectrum)
    except ValueError:  # too few points to estimate the noise from the scatter
        return None
    r = log_residuals(spectrum.as_measured(at_data), spectrum.values, level.magnitude, level.phase)
    phase = r.imag if spectrum.phase_known else None
    return Residuals(spectrum.freq_hz, r.real, phase, level.source)


@dataclass(frozen=True)
class PredictionReport:
    """A prediction compared with measurements and rated.

    Attributes
    ----------
    prediction : Prediction
        Model spectra on the requested grid.
    extensions : tuple of str
        Effect ids of the model's extensions.
    measured : dict
        ``{quantity: Spectrum}`` as supplied.
    impedance : Spectrum or None
        Mechanical-impedance transmissibility from the measured apparent mass and dynamic
        stiffness.
    errors : dict
        ``{quantity: FitErrors}`` for every measured quantity.
    iso : IsoRating
        Rating of the modelled glove.
    iso_measured : IsoRating or None
        Rating of the measured transmissibility, when it covers the rated bands.
    warnings : tuple of str
        What the user should know: the measured apparent mass's set-up differs from the
        transmissibility's (or the paper's), so the predicted transmissibility may not apply.
    residuals : dict
        ``{quantity: Residuals}``: the model's noise-normalised residuals at the measured
        frequencies (the diagnosis's noise levels and residual definition).
    """

    prediction: Prediction
    extensions: tuple[str, ...]
    measured: dict
    impedance: Spectrum | None
    errors: dict
    iso: IsoRating
    iso_measured: IsoRating | None
    warnings: tuple[str, ...] = ()
    residuals: dict = field(default_factory=dict)

    def to_dict(self, curves: bool = True) -> dict:
        """Return the JSON object of the report (``POST /api/predict``, ``glovelab predict``).

        Parameters
        ----------
        curves : bool
            Include the measured spectra and the mechanical-impedance curve (False: only what
            depends on the parameters, and the numbers).

        """
        pred = self.prediction
        model = {q: spectrum_to_json(pred.spectrum(q)) for q in _QUANTITIES}
        errors = {
            q: {"model_rms_relative": e.model, "impedance_rms_relative": e.impedance}
            for q, e in self.errors.items()
        }
        shown = self.measured if curves else {}
        impedance = self.impedance if curves else None
        return {
            "frequency_hz": pred.freq_hz.tolist(),
            "parameters": {k: float(v) for k, v in pred.params.items()},
            "extensions": list(self.extensions),
            "model": model,
            "measured": {q: spectrum_to_json(s) for q, s in shown.items()},
            "impedance_transmissibility": None
            if impedance is None
            else spectrum_to_json(impedance),
            "errors": errors,
            "iso10819": _rating_json(self.iso, "ISO 10819 rating of the model"),
            "iso10819_measured": None
            if self.iso_measured is None
            else _rating_json(self.iso_measured, "ISO 10819 rating of the measurement"),
            "warnings": list(self.warnings),
            "residuals": {q: r.to_dict() for q, r in self.residuals.items()},
        }


def _rating_json(rating: IsoRating, what: str) -> dict:
    if not np.all(np.isfinite([rating.tr_m, rating.tr_h])):
        raise ValueError(f"{what} is not finite: the model overflows in the rated bands")
    return rating.to_dict()


def predict_with_data(
    model: Model,
    freq_hz,
    params: Mapping[str, float] | None = None,
    measured: Mapping[str, Spectrum] | None = None,
    rule: str = "iso10819_2013",
) -> PredictionReport:
    """Predict on `freq_hz`, compare with the measured spectra and rate model and measurement.

    Parameters
    ----------
    model : Model
        The model (with its extensions).
    freq_hz : array_like
        Prediction grid [Hz].
    params : mapping, optional
        Parameter values; the rest take their defaults.
    measured : mapping, optional
        ``{quantity: Spectrum}``: each is compared with the model at its own frequencies;
        measured apparent mass and dynamic stiffness give the mechanical-impedance
        transmissibility; a measured transmissibility over 22.4-1413 Hz is rated too.
    rule : str
        ISO 10819 averaging rule of both ratings (``iso10819_2013``, default, or
        ``wh_weighted``).

    Returns
    -------
    PredictionReport

    Raises
    ------
    ValueError
        A model value is not finite (the model is singular or overflows), or a measured value
        is zero where an error is taken; the message names the quantity and frequency.
    """
    with np.errstate(all="ignore"):  # overflow shows as non-finite values, refused by name
        return _report(model, freq_hz, params, dict(measured or {}), rule)


def _report(model, freq_hz, params, measured, rule) -> PredictionReport:
    pred = predict(model, freq_hz, params)
    for q in _QUANTITIES:
        _require_finite(getattr(pred, q), pred.freq_hz, f"model {q}")
    p = pred.params
    for q, s in measured.items():
        if s.quantity != q:
            raise ValueError(f"datasets.{q}: the spectrum holds {s.quantity}, expected {q}")
    impedance, notes = None, list(setup_warnings(measured))
    parts = [measured[q] for q in ("apparent_mass", "dynamic_stiffness") if q in measured]
    if len(parts) == 2 and not all(s.phase_known for s in parts):
        notes.append(
            "no mechanical-impedance transmissibility: it combines the measured apparent mass "
            "and dynamic stiffness as complex values, and "
            + " and ".join(s.quantity.replace("_", " ") for s in parts if not s.phase_known)
            + " came without a phase"
        )
    elif len(parts) == 2:
        impedance = impedance_transmissibility(
            measured["apparent_mass"], measured["dynamic_stiffness"]
        )
    errors, residuals = {}, {}
    for q, s in measured.items():
        at_data = _require_finite(
            PREDICTORS[q](model, s.freq_hz, p), s.freq_hz, f"model {q} at the data"
        )
        error = _finite(rms_relative_error(s, at_data), f"RMS relative error of the model {q}")
        imp_error = None
        if q == "transmissibility" and impedance is not None:
            g = impedance.freq_hz
            inside = g[(g >= s.freq_hz[0]) & (g <= s.freq_hz[-1])]
            if inside.size:
                imp_error = _finite(
                    rms_relative_error(
                        interpolate(s, inside), interpolate(impedance, inside).values
                    ),
                    "RMS relative error of the mechanical-impedance transmissibility",
                )
        errors[q] = FitErrors(error, imp_error)
        r = _residuals(s, at_data)
        if r is not None:
            residuals[q] = r
    tr = measured.get("transmissibility")
    return PredictionReport(
        warnings=tuple(notes),
        prediction=pred,
        extensions=tuple(model.extensions),
        measured=measured,
        impedance=impedance,
        errors=errors,
        iso=rate_model(model, p, rule),
        iso_measured=iso10819_rating(tr, rule=rule)
        if tr is not None and covers_rating(tr)
        else None,
        residuals=residuals,
    )

"""Conversions between core objects (numpy arrays, spectra, ratings) and JSON-ready dicts."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
import orjson
from fastapi.responses import JSONResponse

from app.physics import IsoRating, Spectrum

__all__ = [
    "FastJSONResponse",
    "complex_dict",
    "iso_dict",
    "jsonable",
    "require_finite",
    "spectrum_dict",
]


class FastJSONResponse(JSONResponse):
    """A JSON response rendered by orjson (about ten times faster on long float lists)."""

    def render(self, content) -> bytes:
        """Return the UTF-8 JSON of `content` (finite floats only: check with require_finite)."""
        return orjson.dumps(content)


def require_finite(values: np.ndarray, what: str) -> np.ndarray:
    """Return `values`, or raise ValueError naming `what` when any is NaN or infinite."""
    if not np.all(np.isfinite(values)):
        i = int(np.flatnonzero(~np.isfinite(values))[0])
        raise ValueError(
            f"{what} is not finite at index {i}: the model is singular or overflows for these "
            "parameters and frequencies"
        )
    return values


def complex_dict(values: np.ndarray, what: str = "result") -> dict[str, list[float]]:
    """Return ``{"real", "imag", "magnitude", "phase_deg"}`` lists of complex `values`."""
    v = require_finite(np.asarray(values, dtype=complex), what)
    return {
        "real": v.real.tolist(),
        "imag": v.imag.tolist(),
        "magnitude": np.abs(v).tolist(),
        "phase_deg": np.angle(v, deg=True).tolist(),
    }


def spectrum_dict(spectrum: Spectrum) -> dict[str, list[float]]:
    """Return a spectrum as ``{"frequency_hz", "real", "imag", "magnitude", "phase_deg"}``."""
    what = spectrum.name or spectrum.quantity
    return {"frequency_hz": spectrum.freq_hz.tolist(), **complex_dict(spectrum.values, what)}


def iso_dict(rating: IsoRating) -> dict:
    """Return an ISO 10819 rating as the API's ``iso10819`` object."""
    require_finite(np.array([rating.tr_m, rating.tr_h]), "ISO 10819 rating")
    bands = [
        {"label": label, "centre_hz": float(c), "tr": float(tr), "wh": float(wh)}
        for label, c, tr, wh in zip(
            rating.labels, rating.centres_hz, rating.band_tr, rating.wh, strict=True
        )
    ]
    return {
        "tr_m": rating.tr_m,
        "tr_h": rating.tr_h,
        "anti_vibration": rating.anti_vibration,
        "rule": rating.rule,
        "bands": bands,
    }


def jsonable(obj):
    """Return `obj` with numpy values, dataclasses and tuples made JSON-ready.

    Non-finite floats become None (JSON has no NaN); complex arrays become real/imag dicts.
    """
    if isinstance(obj, Spectrum):
        return spectrum_dict(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return jsonable(dataclasses.asdict(obj))
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        if np.iscomplexobj(obj):
            return {"real": jsonable(obj.real), "imag": jsonable(obj.imag)}
        return jsonable(obj.tolist())
    if isinstance(obj, list | tuple | set | frozenset):
        return [jsonable(v) for v in obj]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, complex | np.complexfloating):
        return {"real": jsonable(obj.real), "imag": jsonable(obj.imag)}
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)

"""Calibrate the hand or the glove: which data each part needs, its defaults and checks."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

import numpy as np

from app.calibrate import (
    DEFAULT_BAND_HZ,
    GLOVE_FREE,
    HAND_FREE,
    CalibrationResult,
    calibrate_glove,
    calibrate_hand,
)
from app.physics import Model, Spectrum, paper_model

from .predict import setup_warnings

__all__ = ["DEFAULT_STARTS", "PARTS", "run_calibration"]

#: The quantity each part is fitted to, the optional joint data, and its default free parameters.
PARTS = {
    "hand": ("apparent_mass", ("transmissibility",), HAND_FREE),
    "glove": ("dynamic_stiffness", (), GLOVE_FREE),
}
#: Local optimisations at most, unless the caller asks for another number.
DEFAULT_STARTS = 8


def run_calibration(
    part: str,
    data: Mapping[str, Spectrum],
    *,
    model: Model | None = None,
    free: Sequence[str] | None = None,
    fix: Sequence[str] = (),
    params: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    band_hz: tuple[float, float] | None = None,
    weights: Mapping[str, float] | None = None,
    objective: str = "default",
    starts: int | None = None,
    seed: int = 0,
    progress: Callable[[float, str], None] | None = None,
    paper_caps: bool = False,
) -> CalibrationResult:
    """Fit `part` (``hand`` or ``glove``) of `model` to measured spectra.

    Parameters
    ----------
    part : str
        ``hand`` (to an apparent mass, optionally jointly with a transmissibility) or ``glove``
        (to a dynamic stiffness).
    data : mapping
        ``{quantity: Spectrum}``.
    model : Model, optional
        Default the paper's model.
    free : sequence of str, optional
        Parameters to fit (default the part's, `PARTS`), less those in `fix`.
    fix : sequence of str
        Parameters held at their given or default values.
    params : mapping, optional
        Start values of free parameters, values of fixed ones.
    bounds : mapping, optional
        ``{name: (lo, hi)}`` replacing a parameter's bounds.
    band_hz : (float, float), optional
        Fitting band [Hz] (default `app.calibrate.DEFAULT_BAND_HZ`, 20-200 Hz as the paper).
    weights : mapping, optional
        ``{quantity: weight}`` of a joint fit.
    objective : str
        ``default`` or ``paper``.
    starts : int, optional
        Local optimisations at most (default `DEFAULT_STARTS`).
    seed : int
        Seed of the candidate starts.
    progress : callable, optional
        ``progress(fraction, stage)``.
    paper_caps : bool
        Cap k2 and c2 as the paper did.

    Returns
    -------
    CalibrationResult
        Its ``warnings`` also say when a joint fit's apparent mass and transmissibility were
        measured in different set-ups (`setup_warnings`).

    Raises
    ------
    ValueError
        Unknown part or parameter, missing or unexpected data; names what is wrong.
    """
    if part not in PARTS:
        raise ValueError(f"part {part!r}: expected one of {', '.join(PARTS)}")
    quantity, joint, default_free = PARTS[part]
    model = model or paper_model()
    if quantity not in data:
        raise ValueError(f"calibrating the {part} needs a measured {quantity}")
    extra = sorted(set(data) - {quantity, *joint})
    if extra:
        raise ValueError(f"calibrating the {part} uses {quantity} data, not {', '.join(extra)}")
    for name in fix:
        if name not in model.params:
            raise ValueError(
                f"fix: unknown parameter {name!r}; known parameters: {', '.join(model.params)}"
            )
    chosen = [n for n in (default_free if free is None else free) if n not in set(fix)]
    options = {
        "params": dict(params or {}),
        "bounds": dict(bounds or {}),
        "band_hz": DEFAULT_BAND_HZ if band_hz is None else tuple(band_hz),
        "weights": weights,
        "objective": objective,
        "starts": DEFAULT_STARTS if starts is None else starts,
        "seed": seed,
        "progress": progress,
        "paper_caps": paper_caps,
    }
    with np.errstate(all="ignore"):  # a diverging trial point must not abort the fit
        if part == "glove":
            return calibrate_glove(model, data[quantity], chosen, **options)
        joint_tr = {k: data[k] for k in joint if k in data}
        result = calibrate_hand(model, data[quantity], chosen, **joint_tr, **options)
    if not joint_tr:
        return result
    return replace(result, warnings=(*result.warnings, *setup_warnings(data)))

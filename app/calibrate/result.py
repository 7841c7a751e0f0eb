"""The calibration result: fitted values, uncertainty, goodness of fit, residual spectra."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CalibrationResult"]


def _num(x):
    """Return a JSON-safe float (None for NaN and infinities)."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of one calibration.

    Attributes
    ----------
    model : str
        Name of the calibrated model.
    values : dict
        Every resolved parameter {name: value} [SI units], free ones at their fitted value.
    free : tuple of str
        The fitted parameters, in the order of `correlation`.
    stderr : dict
        Standard error of each free parameter [its unit] (Jacobian covariance, delta method;
        ``inf`` when the data carry no information on it).
    ci95 : dict
        95 % interval ``(lo, hi)`` of each free parameter [its unit] (Wald interval in the fit
        space, profile likelihood where the parameter sits at a bound or the interval meets one),
        clipped to the bounds.
    at_bound : dict
        {name: bool}, True when the fitted value sits on a bound.
    correlation : ndarray
        Correlation matrix of the free parameters (fit space), shape ``(n_free, n_free)``.
    identifiable : dict
        {name: bool}, False when the data do not determine the parameter (its 95 % interval
        spans more than a factor `IDENTIFIABLE_RATIO`, or reaches both bounds).
    warnings : tuple of str
        Human-readable warnings: at a bound, strongly correlated pairs, not identifiable.
    cost : float
        Objective value: sum of squared residuals (for ``objective="paper"`` this is the
        paper's E, eq. 7 / eq. 8, summed over quantities with their weights).
    n_points : int
        Number of complex data points in the fitting band(s).
    rms_relative_error : dict
        {quantity: RMS of ``|model - measured| / |measured|``} in the band [1].
    rms_relative_error_out : dict
        The same out of the band, for quantities with data there [1].
    chi2_reduced : float or None
        chi^2 / nu of the fit against the measurement ``std`` (None without std).
    aic, bic : float
        Akaike and Bayesian information criteria (Gaussian likelihood of the residuals).
    n_starts : int
        Local optimisations run (1 for the closed form).
    n_best : int
        How many of them reached the best cost.
    residuals : dict
        {quantity: Spectrum of the relative complex residual (model - measured) / measured},
        on the full data grid, unit ``1``.
    fitted : dict
        {quantity: Spectrum of the fitted model} on the full data grid.
    objective : str
        ``default`` or ``paper``.
    method : str
        ``multi_start`` (bounded least squares) or ``closed_form`` (Kelvin-Voigt lstsq).
    band_hz : dict
        {quantity: (lo, hi)} fitting band [Hz].
    bounds : dict
        {name: (lo, hi)} bounds used for every free parameter.
    """

    model: str
    values: dict
    free: tuple
    stderr: dict
    ci95: dict
    at_bound: dict
    correlation: np.ndarray
    identifiable: dict
    warnings: tuple
    cost: float
    n_points: int
    rms_relative_error: dict
    rms_relative_error_out: dict
    chi2_reduced: float | None
    aic: float
    bic: float
    n_starts: int
    n_best: int
    residuals: dict
    fitted: dict
    objective: str = "default"
    method: str = "multi_start"
    band_hz: dict | None = None
    bounds: dict | None = None

    @property
    def rms_relative_error_total(self) -> float:
        """RMS relative complex error pooled over every in-band point of every quantity [1]."""
        num = den = 0.0
        for q, r in self.residuals.items():
            lo, hi = (self.band_hz or {}).get(q, (-np.inf, np.inf))
            keep = (r.freq_hz >= lo) & (r.freq_hz <= hi)
            num += float(np.sum(np.abs(r.values[keep]) ** 2))
            den += int(np.sum(keep))
        return float(np.sqrt(num / den)) if den else float("nan")

    def to_dict(self) -> dict:
        """Return the ``result.json`` object (JSON-safe: infinities become null)."""
        parameters = {}
        for name, value in self.values.items():
            is_free = name in self.free
            parameters[name] = {
                "value": _num(value),
                "stderr": _num(self.stderr[name]) if is_free else None,
                "ci95": [_num(v) for v in self.ci95[name]] if is_free else None,
                "at_bound": bool(self.at_bound[name]) if is_free else False,
                "identifiable": bool(self.identifiable[name]) if is_free else None,
                "free": is_free,
            }
        return {
            "model": self.model,
            "objective": self.objective,
            "method": self.method,
            "parameters": parameters,
            "correlation": {
                "order": list(self.free),
                "matrix": [[_num(v) for v in row] for row in np.asarray(self.correlation)],
            },
            "fit": {
                "rms_relative_error": _num(self.rms_relative_error_total),
                "rms_relative_error_by_quantity": {
                    q: _num(v) for q, v in self.rms_relative_error.items()
                },
                "rms_relative_error_out_of_band": {
                    q: _num(v) for q, v in self.rms_relative_error_out.items()
                },
                "chi2_reduced": _num(self.chi2_reduced),
                "aic": _num(self.aic),
                "bic": _num(self.bic),
                "n_points": int(self.n_points),
                "cost": _num(self.cost),
                "band_hz": {q: [float(lo), float(hi)] for q, (lo, hi) in self.band_hz.items()}
                if self.band_hz
                else None,
            },
            "warnings": list(self.warnings),
            "starts": {"n": int(self.n_starts), "reached_best": int(self.n_best)},
        }

"""The calibration result: fitted values, uncertainty, goodness of fit, residual spectra."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.physics import Spectrum

from .optimise import Search
from .problem import PREDICTORS, Problem
from .uncertainty import assess

__all__ = ["CalibrationResult", "rms_relative_error", "summarise"]

#: Strongly correlated pair threshold for warnings.
_CORR_WARN = 0.95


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
    interval_method : dict
        {name: ``covariance`` or ``profile``}: where each interval came from.
    profile_halfwidth : dict
        {name: (below, above)} for the profiled parameters: the distances from the fitted
        value to the interval's ends [its unit], to read beside `stderr` (which is the
        covariance's and may disagree with a profile interval).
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
        {quantity: `rms_relative_error` of the fit} over the fitted points [1].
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
        ``default``, ``paper`` or ``noise``.
    method : str
        ``multi_start`` (bounded least squares), ``warm_start`` (local solves from given
        starts) or ``closed_form`` (Kelvin-Voigt lstsq).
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
    interval_method: dict = field(default_factory=dict)
    profile_halfwidth: dict = field(default_factory=dict)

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
            if is_free:  # where the interval came from, and the profile's half-widths
                half = self.profile_halfwidth.get(name)
                parameters[name]["interval_method"] = self.interval_method.get(name)
                parameters[name]["profile_halfwidth"] = (
                    None if half is None else [_num(v) for v in half]
                )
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


def rms_relative_error(measured, predicted) -> float:
    """Return the RMS relative complex error ``sqrt(mean |predicted / measured - 1|^2)`` [1].

    The one definition the product uses for "RMS relative error": the complex misfit at each
    frequency relative to the measured value (so that a 5 % miss counts the same at a
    resonance peak and in a trough, in magnitude and phase alike), root-mean-squared over the
    frequencies, each point counting once.

    Parameters
    ----------
    measured : Spectrum or array_like
        Measured complex values (non-zero); a magnitude-only spectrum is compared with the
        moduli of `predicted` (`Spectrum.as_measured`).
    predicted : array_like
        Model values at the same frequencies, complex.
    """
    d = measured.values if isinstance(measured, Spectrum) else np.asarray(measured)
    if isinstance(measured, Spectrum):
        predicted = measured.as_measured(np.asarray(predicted))
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.sqrt(np.mean(np.abs(np.asarray(predicted) / d - 1) ** 2)))


def _floor_note(problem: Problem, s2: float) -> str:
    """Return the warning that the noise floor governs the fit, empty when it does not.

    ``noise``: when the floor is the noise level of most fitted points. ``default`` without a
    std: when the residual variance is below the floor's (`Objective.floor_variance`), which
    then stands in for it, so that noise-free input (a digitised or computed curve) gets
    intervals as wide as the floor's noise makes them rather than zero-width ones.
    """
    objective = problem.objective
    m, p = objective.floor
    floor = f"{100 * m:g} % in modulus, {np.rad2deg(p):.2g} deg in phase"
    if objective.name == "noise":
        floored = sum(int(np.sum((b.scale[0] <= m) | (b.scale[1] <= p))) for b in problem.blocks)
        if floored <= 0.5 * problem.n_points:
            return ""
        share = 100 * floored / problem.n_points
        return (
            f"the noise is at the noise floor ({floor}) at {share:.0f} % of the fitted points "
            "(noise-free, digitised or computed data?): chi-square and intervals assume the floor"
        )
    if objective.name == "default" and s2 < objective.floor_variance:
        return (
            f"the residuals are smaller than the noise floor ({floor}; noise-free, digitised or "
            "computed data?): the intervals assume noise at the floor"
        )
    return ""


def summarise(
    problem: Problem,
    found: Search,
    profile: str = "auto",
    progress: Callable[[float, str], None] | None = None,
) -> CalibrationResult:
    """Return the calibration result of the best point `found` for `problem`.

    Uncertainty by `app.calibrate.uncertainty.assess` (SVD covariance, the profile likelihood
    where it is needed), with the residual variance 1 when the objective is standardised
    (``noise``, or ``default`` with a std on every quantity) and ``cost / dof`` otherwise;
    goodness of fit over the fitted points (and out of the band where there are data);
    warnings for values at a bound, parameters the data do not determine and strongly
    correlated pairs.

    Parameters
    ----------
    problem : Problem
        From `app.calibrate.prepare`.
    found : Search
        From `app.calibrate.search`.
    profile : str
        Profile-likelihood intervals: ``auto`` (where a parameter is at or its interval meets a
        bound, or the cost is far from quadratic), ``all`` or ``none``.
    progress : callable, optional
        ``progress(fraction, stage)``.
    """
    if profile not in ("auto", "all", "none"):
        raise ValueError(f"profile {profile!r} is not one of auto, all, none")
    report = progress or (lambda fraction, stage: None)
    report(0.85, "uncertainty")
    space, model, free = problem.space, problem.model, problem.space.names
    n_res, k = problem.n_observations, len(free)
    standardised = problem.objective.standardised(problem.data)
    dof = n_res - k
    s2 = 1.0 if standardised else (found.cost / dof if dof > 0 else 0.0)
    floor_note = _floor_note(problem, s2)
    if floor_note and not standardised:
        s2 = problem.objective.floor_variance
    unc = assess(problem, found.u, found.cost, s2, profile)

    x_best = space.to_x(found.u)
    values = problem.params(x_best)
    fitted_at = {b.quantity: b.index for b in problem.blocks}
    fitted, residual_spectra, rms_in, rms_out = {}, {}, {}, {}
    chi2, has_std = 0.0, True
    for q, s in problem.data.items():
        pred = PREDICTORS[q](model, s.freq_hz, values)
        fitted[q] = Spectrum(s.freq_hz, pred, q, name=f"{model.name} fit")
        pred = s.as_measured(pred)  # a magnitude-only spectrum is compared in modulus
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.nan_to_num((pred - s.values) / s.values)
        residual_spectra[q] = Spectrum(
            s.freq_hz, rel, q, unit="1", name=f"{s.name or q} relative residual"
        )
        inside = np.zeros(s.freq_hz.size, dtype=bool)
        inside[fitted_at.get(q, [])] = True
        if inside.any():
            rms_in[q] = rms_relative_error(s.values[inside], pred[inside])
        if np.any(~inside):
            rms_out[q] = rms_relative_error(s.values[~inside], pred[~inside])
        if s.std is None or np.any(s.std[inside] <= 0):
            has_std = False
        else:
            miss = np.abs(pred[inside] - s.values[inside]) ** 2
            chi2 += float(np.sum(miss / s.part_std[inside] ** 2))
    if problem.objective.name == "noise":
        chi2, has_std = found.cost, True
    chi2_reduced = chi2 / dof if has_std and dof > 0 else None
    fit_term = found.cost if standardised else n_res * np.log(max(found.cost, 1e-300) / n_res)

    warnings = [*found.warnings, *filter(None, [floor_note])]
    table = model.params
    for j, name in enumerate(free):
        unit = table[name].unit
        if unc.at_bound[j]:
            lower = found.u[j] - space.lo_u[j] < space.hi_u[j] - found.u[j]
            bound = space.lo[j] if lower else space.hi[j]
            side = "lower" if lower else "upper"
            warnings.append(f"{name} = {x_best[j]:.4g} {unit} is at its {side} bound {bound:g}")
        if not unc.identifiable[j]:
            lo, hi = unc.ci95[j]
            warnings.append(
                f"{name} is not identifiable from these data: its 95 % interval is "
                f"{lo:.3g} to {hi:.3g} {unit}"
            )
    for a in range(k):
        for b in range(a + 1, k):
            r = unc.correlation[a, b]
            if abs(r) > _CORR_WARN:
                warnings.append(f"{free[a]} and {free[b]} are strongly correlated (r = {r:+.3f})")
    report(1.0, "done")
    ci95 = {n: (float(lo), float(hi)) for n, (lo, hi) in zip(free, unc.ci95, strict=True)}
    methods = dict(zip(free, unc.method, strict=True))
    return CalibrationResult(
        model=model.name,
        values={n: float(v) for n, v in values.items()},
        free=free,
        stderr=dict(zip(free, map(float, unc.stderr), strict=True)),
        ci95=ci95,
        at_bound=dict(zip(free, map(bool, unc.at_bound), strict=True)),
        correlation=unc.correlation,
        identifiable=dict(zip(free, map(bool, unc.identifiable), strict=True)),
        warnings=tuple(warnings),
        cost=float(found.cost),
        n_points=int(problem.n_points),
        rms_relative_error=rms_in,
        rms_relative_error_out=rms_out,
        chi2_reduced=chi2_reduced,
        aic=float(fit_term + 2 * k),
        bic=float(fit_term + k * np.log(n_res)),
        n_starts=int(found.n_starts),
        n_best=int(found.n_best),
        residuals=residual_spectra,
        fitted=fitted,
        objective=problem.objective.name,
        method=found.method,
        band_hz=dict(problem.bands),
        bounds={n: (float(space.lo[j]), float(space.hi[j])) for j, n in enumerate(free)},
        interval_method=methods,
        profile_halfwidth={
            n: (float(values[n] - ci95[n][0]), float(ci95[n][1] - values[n]))
            for n in free
            if methods[n] == "profile"
        },
    )

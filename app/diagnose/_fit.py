"""Bounded least-squares refit of a model to noise-normalised evidence (private).

The diagnosis refits nested models (the base, and the base plus one extension) to subsets of
the evidence. Residuals are the normalised log-domain residuals of `evidence`; parameters
marked ``log`` are fitted in log space, the others scaled by their range. The Jacobian is a
forward difference evaluated for every parameter in one vectorised model call (``(P, 1)``
parameter arrays).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from app.physics import Model

from .evidence import Evidence, evaluate, normalised_residuals

__all__ = ["Fit", "fit", "residual_vector"]


@dataclass(frozen=True)
class Fit:
    """Outcome of one refit.

    Attributes
    ----------
    values : dict
        Every parameter of the model (fitted and fixed).
    free : tuple of str
        The fitted parameters.
    chi2 : float
        Sum of squared normalised residuals over the fitted points.
    n_points : int
        Number of real residuals fitted.
    ci95 : dict
        ``{name: (low, high)}`` 95 % intervals of the free parameters (linearised).
    at_bound : tuple of str
        Free parameters that ended within 0.1 % of a bound.
    """

    values: dict
    free: tuple[str, ...]
    chi2: float
    n_points: int
    ci95: dict
    at_bound: tuple[str, ...]


def residual_vector(model: Model, evidence: Evidence, params, masks) -> np.ndarray:
    """Return the real residual vector ``(..., 2 * n_masked)`` over the masked frequencies."""
    res = normalised_residuals(evidence, evaluate(model, evidence, params))
    parts = []
    for q, r in res.items():
        r = r[..., masks[q]]
        parts.extend((r.real, r.imag))
    batch = np.broadcast_shapes(*(part.shape[:-1] for part in parts))
    return np.concatenate([np.broadcast_to(p, batch + p.shape[-1:]) for p in parts], axis=-1)


class _Transform:
    """Map between parameter values and the fitting variables (log or range-scaled)."""

    def __init__(self, model: Model, free: Sequence[str]):
        table = model.params
        self.log = np.array([table[n].log and table[n].bounds[0] > 0 for n in free])
        lo = np.array([table[n].bounds[0] for n in free], float)
        hi = np.array([table[n].bounds[1] for n in free], float)
        self.scale = np.where(self.log, 1.0, hi - lo)
        self.lo = self.forward(lo)
        self.hi = self.forward(hi)

    def forward(self, v):
        return np.where(self.log, np.log(np.where(self.log, v, 1.0)), v / self.scale)

    def backward(self, x):
        return np.where(self.log, np.exp(x), x * self.scale)


def fit(
    model: Model,
    evidence: Evidence,
    start: Mapping[str, float],
    free: Sequence[str],
    masks: Mapping[str, np.ndarray],
    max_nfev: int = 80,
) -> Fit:
    """Refit `free` parameters from `start` to the masked evidence.

    Parameters
    ----------
    model : Model
        The model (base or extended).
    evidence : Evidence
        Measurements and noise.
    start : mapping
        Starting values (missing parameters at their defaults); the others stay fixed.
    free : sequence of str
        Parameters to fit.
    masks : mapping
        ``{quantity: bool array}`` frequencies that enter the fit.
    max_nfev : int
        Iteration limit of the trust-region solver.
    """
    free = tuple(free)
    base = model.resolve(start)
    t = _Transform(model, free)
    width = t.hi - t.lo
    x0 = np.clip(t.forward(np.array([base[n] for n in free], float)), t.lo, t.hi)
    x0 = np.clip(x0, t.lo + 1e-9 * width, t.hi - 1e-9 * width)

    def params_of(x):
        p = dict(base)
        v = t.backward(x)
        for i, name in enumerate(free):
            p[name] = v[..., i : i + 1] if np.ndim(v) == 2 else float(v[i])
        return p

    def fun(x):
        return residual_vector(model, evidence, params_of(x), masks)

    def jac(x):
        h = 1e-6 * np.maximum(1.0, np.abs(x))
        h = np.where(x + h > t.hi, -h, h)
        X = np.vstack([x, x + np.diag(h)])
        R = residual_vector(model, evidence, params_of(X), masks)
        return ((R[1:] - R[0]) / h[:, None]).T

    sol = least_squares(
        fun,
        x0,
        jac=jac,
        bounds=(t.lo, t.hi),
        method="trf",
        max_nfev=max_nfev,
        tr_solver="exact" if len(free) <= 4 else "lsmr",
        x_scale="jac",
    )
    values = dict(base)
    v = t.backward(sol.x)
    for i, name in enumerate(free):
        values[name] = float(v[i])
    J = sol.jac
    try:
        cov = np.linalg.pinv(J.T @ J)
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        sd = np.full(len(free), np.inf)
    lo_x, hi_x = sol.x - 1.96 * sd, sol.x + 1.96 * sd
    lo_v, hi_v = t.backward(np.maximum(lo_x, t.lo)), t.backward(np.minimum(hi_x, t.hi))
    ci = {name: (float(lo_v[i]), float(hi_v[i])) for i, name in enumerate(free)}
    near = (sol.x - t.lo < 1e-3 * width) | (t.hi - sol.x < 1e-3 * width)
    at_bound = tuple(n for n, b in zip(free, near, strict=True) if b)
    return Fit(values, free, float(2 * sol.cost), int(sol.fun.size), ci, at_bound)

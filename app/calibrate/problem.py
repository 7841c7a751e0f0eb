"""The calibration problem: fit space (log / scaled), batched residuals and Jacobian."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.physics import Model, apparent_mass, dynamic_stiffness, transmissibility

from .objectives import residuals

__all__ = ["PREDICTORS", "Block", "Problem", "Space", "batched_lm"]

#: Model prediction function of each measurable quantity.
PREDICTORS: dict[str, Callable] = {
    "apparent_mass": apparent_mass,
    "dynamic_stiffness": dynamic_stiffness,
    "transmissibility": transmissibility,
}

#: Parameter sets per batched model call (bounds memory of the screening sweep).
_BATCH = 512
#: Largest change of any fit coordinate in one batched LM iteration (ln units).
_MAX_STEP = 1.0
#: Forward-difference step in the fit space (relative step in log space).
_STEP = 1e-6


@dataclass(frozen=True)
class Space:
    """Map between parameter values and the fit space.

    A parameter fits as ``u = ln x`` when its table marks it logarithmic and its lower bound is
    positive, otherwise as ``u = x / (hi - lo)``; both make a unit step in ``u`` comparable
    across parameters of very different size.

    Attributes
    ----------
    names : tuple of str
        Free parameters.
    lo, hi : ndarray
        Bounds [parameter units].
    log : ndarray of bool
        Logarithmic transform per parameter.
    """

    names: tuple
    lo: np.ndarray
    hi: np.ndarray
    log: np.ndarray

    @property
    def _span(self) -> np.ndarray:
        return np.where(self.log, 1.0, self.hi - self.lo)

    def to_u(self, x) -> np.ndarray:
        """Return fit-space coordinates of values `x` (last axis: parameters)."""
        x = np.asarray(x, dtype=float)
        return np.where(self.log, np.log(np.where(self.log, x, 1.0)), x / self._span)

    def to_x(self, u) -> np.ndarray:
        """Return parameter values of fit-space coordinates `u` (last axis: parameters)."""
        u = np.asarray(u, dtype=float)
        return np.where(self.log, np.exp(np.where(self.log, u, 0.0)), u * self._span)

    @property
    def lo_u(self) -> np.ndarray:
        """Lower bounds in the fit space."""
        return self.to_u(self.lo)

    @property
    def hi_u(self) -> np.ndarray:
        """Upper bounds in the fit space."""
        return self.to_u(self.hi)

    def dx_du(self, x) -> np.ndarray:
        """Return the derivative of the values with respect to the fit coordinates."""
        return np.where(self.log, x, self._span)


@dataclass(frozen=True)
class Block:
    """One measured quantity in its fitting band.

    Attributes
    ----------
    quantity : str
        Measured quantity.
    freq_hz : ndarray
        In-band frequencies [Hz].
    measured : ndarray
        In-band measured complex values.
    scale : ndarray or None
        Residual divisor of the objective (None for the paper's objective).
    weight : float
        Relative weight (multiplies the squared residuals).
    """

    quantity: str
    freq_hz: np.ndarray
    measured: np.ndarray
    scale: np.ndarray | None
    weight: float


@dataclass(frozen=True)
class Problem:
    """Residuals of a model against measured blocks, as a function of the fit coordinates.

    Attributes
    ----------
    model : Model
        The model being calibrated.
    base : dict
        Resolved values of every parameter (fixed ones are used as they are).
    space : Space
        Fit space of the free parameters.
    blocks : tuple of Block
        The data.
    objective : str
        ``default`` or ``paper``.
    """

    model: Model
    base: dict
    space: Space
    blocks: tuple
    objective: str
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def n_residuals(self) -> int:
        """Number of real residual components."""
        return sum(2 * b.freq_hz.size for b in self.blocks)

    def params(self, x) -> dict:
        """Return the full parameter mapping for free values `x`, shape ``(n,)`` or ``(P, n)``."""
        x = np.asarray(x, dtype=float)
        p = dict(self.base)
        for j, name in enumerate(self.space.names):
            p[name] = float(x[j]) if x.ndim == 1 else x[:, j : j + 1]
        return p

    def residuals(self, u) -> np.ndarray:
        """Return the residual vectors, shape ``(P, m)``, for fit coordinates ``(P, n)``."""
        u = np.atleast_2d(u)
        out = np.empty((u.shape[0], self.n_residuals))
        with np.errstate(all="ignore"):  # a diverging trial point is handled below
            self._fill(u, out)
        # a parameter set where the model is singular gives non-finite residuals: make it
        # unattractive rather than crash the optimiser
        return np.nan_to_num(out, nan=1e100, posinf=1e100, neginf=-1e100)

    def _fill(self, u: np.ndarray, out: np.ndarray) -> None:
        for start in range(0, u.shape[0], _BATCH):
            rows = slice(start, start + _BATCH)
            p = self.params(self.space.to_x(u[rows]))
            parts = []
            for b in self.blocks:
                pred = PREDICTORS[b.quantity](self.model, b.freq_hz, p)
                pred = np.broadcast_to(pred, (u[rows].shape[0], b.freq_hz.size))
                r = residuals(self.objective, b.quantity, pred, b.measured, b.scale)
                parts.append(np.sqrt(b.weight) * r)
            out[rows] = np.concatenate(parts, axis=-1)

    def costs(self, u) -> np.ndarray:
        """Return the sum of squared residuals of each row of ``(P, n)`` coordinates."""
        r = self.residuals(u)
        return np.einsum("pm,pm->p", r, r)

    def fun(self, u) -> np.ndarray:
        """Return the residual vector at one point ``(n,)``.

        The same batched model call also evaluates the Jacobian there (it costs little more
        than the point alone) and keeps it for `jac`, which the solver asks for next whenever
        it accepts the point.
        """
        r, jac = self._fun_jac(u)
        self._cache.clear()
        self._cache[u.tobytes()] = jac
        return r

    def jac(self, u) -> np.ndarray:
        """Return the forward-difference Jacobian ``(m, n)`` (one batched model call)."""
        cached = self._cache.get(np.asarray(u, dtype=float).tobytes())
        return cached if cached is not None else self._fun_jac(u)[1]

    def _fun_jac(self, u):
        u = np.asarray(u, dtype=float)
        h = _STEP * np.maximum(1.0, np.abs(u))
        # step inward at the upper bound so that the model stays inside its valid range
        h = np.where(u + h > self.space.hi_u, -h, h)
        r = self.residuals(np.vstack([u, u + np.diag(h)]))
        return r[0], ((r[1:] - r[0]) / h[:, None]).T


def batched_lm(
    problem: Problem, u: np.ndarray, iterations: int, fixed: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Improve many starts at once by Levenberg-Marquardt steps clipped to the bounds.

    Every iteration costs two batched model calls (the Jacobians of all starts, then the trial
    points), whatever the number of starts: a cheap way to carry a whole population of
    candidates into their basins before the exact local solver polishes the best of them.
    Steps are only accepted when they lower the cost, so the returned cost never exceeds the
    starting one.

    Parameters
    ----------
    problem : Problem
        The calibration problem.
    u : ndarray
        Starts in the fit space, shape ``(K, n)``.
    iterations : int
        Number of LM iterations.
    fixed : int, optional
        Index of a fit coordinate held at its starting value (profile likelihood).

    Returns
    -------
    u : ndarray
        Improved points ``(K, n)``.
    cost : ndarray
        Their sums of squared residuals ``(K,)``.
    """
    lo, hi = problem.space.lo_u, problem.space.hi_u
    u = np.clip(np.array(u, dtype=float), lo, hi)
    k, n = u.shape
    moving = np.array([j for j in range(n) if j != fixed], dtype=int)
    nm = moving.size
    damping = np.full(k, 1.0)
    eye = np.eye(n)[moving]  # (nm, n): one perturbed coordinate per row
    eye_m = np.eye(nm)
    cost = None
    for _ in range(iterations):
        h = _STEP * np.maximum(1.0, np.abs(u[:, moving]))
        h = np.where(u[:, moving] + h > hi[moving], -h, h)
        stacked = np.concatenate([u[:, None, :], u[:, None, :] + h[:, :, None] * eye], axis=1)
        r = problem.residuals(stacked.reshape(-1, n)).reshape(k, nm + 1, -1)
        r0 = r[:, 0]
        cost = np.einsum("km,km->k", r0, r0)
        jac = (r[:, 1:] - r0[:, None]) / h[:, :, None]  # (K, nm, m)
        a = jac @ jac.transpose(0, 2, 1)
        g = jac @ r0[:, :, None]
        diag = np.einsum("kii->ki", a)
        lhs = a + (damping[:, None] * np.maximum(diag, 1e-12))[:, :, None] * eye_m
        step = np.zeros_like(u)
        # at most one e-fold per coordinate and iteration: no leaps between basins (clipped
        # per coordinate, so that a flat direction cannot shrink the others' steps)
        step[:, moving] = np.clip(-np.linalg.solve(lhs, g)[..., 0], -_MAX_STEP, _MAX_STEP)
        trial = np.clip(u + step, lo, hi)
        trial_cost = problem.costs(trial)
        better = trial_cost < cost
        u[better] = trial[better]
        cost = np.where(better, trial_cost, cost)
        damping = np.where(better, np.maximum(damping / 3, 1e-7), np.minimum(damping * 4, 1e7))
    if cost is None:
        cost = problem.costs(u)
    return u, cost

"""The calibration problem: data blocks, fit space (log / scaled), batched residuals, Jacobian."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from app.physics import PREDICTORS, QUANTITIES, Model, Spectrum
from app.physics.spectrum import as_measured

from .objectives import Objective

__all__ = [
    "DEFAULT_BAND_HZ",
    "PAPER_CAPS",
    "PREDICTORS",
    "Block",
    "Problem",
    "Space",
    "batched_lm",
    "check_spectra",
    "prepare",
]

#: Upper caps on k2 [N/m] and c2 [N*s/m] reproducing the paper's "optimized but capped to have
#: small values" (section 4): its Table 2 values, where its fit ended.
PAPER_CAPS: dict[str, float] = {"k2": 0.018, "c2": 0.0002}
#: The paper's fitting band [Hz].
DEFAULT_BAND_HZ: tuple[float, float] = (20.0, 200.0)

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
        Fitted frequencies [Hz] (in the band and the mask).
    measured : ndarray
        Their measured complex values.
    scale : None, ndarray or tuple
        What the objective divides the residual by (`Objective.scale`).
    weight : float
        Relative weight (multiplies the squared residuals).
    index : ndarray of int
        Positions of the fitted points on the spectrum's full grid.
    phase_known : bool
        False for a magnitude-only spectrum: the model's moduli are compared with it, and
        each point is one observation, not two (`Spectrum.phase_known`).
    """

    quantity: str
    freq_hz: np.ndarray
    measured: np.ndarray
    scale: object
    weight: float
    index: np.ndarray
    phase_known: bool = True

    @property
    def n_observations(self) -> int:
        """Real observations in the block: two per point, one without the phase."""
        return (2 if self.phase_known else 1) * self.freq_hz.size

    def as_measured(self, values):
        """Return model `values` as the block measures them (moduli without the phase)."""
        return as_measured(values, self.phase_known)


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
    objective : Objective
        How residuals are formed.
    data : dict
        ``{quantity: Spectrum}`` as given (full grids).
    bands : dict
        ``{quantity: (lo, hi)}`` fitting band [Hz].
    """

    model: Model
    base: dict
    space: Space
    blocks: tuple
    objective: Objective
    data: dict = field(default_factory=dict)
    bands: dict = field(default_factory=dict)
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def n_residuals(self) -> int:
        """Number of real residual components (two per point: a magnitude-only block's phase
        components are zero)."""
        return sum(2 * b.freq_hz.size for b in self.blocks)

    @property
    def n_observations(self) -> int:
        """Number of real observations (`n_residuals` less the phases not measured): what a
        residual variance or an information criterion counts."""
        return sum(b.n_observations for b in self.blocks)

    @property
    def n_points(self) -> int:
        """Number of complex data points fitted."""
        return sum(b.freq_hz.size for b in self.blocks)

    def start(self) -> np.ndarray:
        """Return the fit coordinates of the start values (`base`), clipped to the bounds."""
        x0 = np.array([self.base[n] for n in self.space.names], dtype=float)
        u0 = self.space.to_u(np.clip(x0, self.space.lo, self.space.hi))
        return np.clip(u0, self.space.lo_u, self.space.hi_u)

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
            r = self.residuals_at(self.params(self.space.to_x(u[rows])))
            out[rows] = np.broadcast_to(r, out[rows].shape)

    def residuals_at(self, params: Mapping) -> np.ndarray:
        """Return the weighted residuals at parameter values, shape ``batch + (m,)``.

        Parameters
        ----------
        params : mapping
            Values over `base` (any parameter, free or fixed); ``(P, 1)`` arrays give a batch.
        """
        p = dict(self.base, **params)
        parts = [
            np.sqrt(b.weight)
            * self.objective.residuals(
                b.quantity,
                b.as_measured(PREDICTORS[b.quantity](self.model, b.freq_hz, p)),
                b.measured,
                b.scale,
            )
            for b in self.blocks
        ]
        batch = np.broadcast_shapes(*(r.shape[:-1] for r in parts))
        return np.concatenate([np.broadcast_to(r, batch + r.shape[-1:]) for r in parts], axis=-1)

    def cost_at(self, params: Mapping) -> np.ndarray:
        """Return the sum of squared residuals at parameter values (`residuals_at`)."""
        with np.errstate(all="ignore"):
            r = self.residuals_at(params)
        return np.einsum("...m,...m->...", r, r)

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


def batched_lm(problem: Problem, u: np.ndarray, iterations: int) -> tuple[np.ndarray, np.ndarray]:
    """Improve many starts at once by Levenberg-Marquardt steps clipped to the bounds.

    Every iteration costs two batched model calls (the Jacobians of all starts, then the trial
    points), whatever the number of starts: a cheap way to carry a whole population of
    candidates into their basins before the exact local solver polishes the best of them.

    Parameters
    ----------
    problem : Problem
        The calibration problem.
    u : ndarray
        Starts in the fit space, shape ``(K, n)``.
    iterations : int
        Number of LM iterations.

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
    damping = np.full(k, 1.0)
    eye = np.eye(n)
    cost = None
    for _ in range(iterations):
        h = _STEP * np.maximum(1.0, np.abs(u))
        h = np.where(u + h > hi, -h, h)
        stacked = np.concatenate([u[:, None, :], u[:, None, :] + h[:, :, None] * eye], axis=1)
        r = problem.residuals(stacked.reshape(-1, n)).reshape(k, n + 1, -1)
        r0 = r[:, 0]
        cost = np.einsum("km,km->k", r0, r0)
        jac = (r[:, 1:] - r0[:, None]) / h[:, :, None]  # (K, n, m)
        a = jac @ jac.transpose(0, 2, 1)
        g = jac @ r0[:, :, None]
        diag = np.einsum("kii->ki", a)
        lhs = a + (damping[:, None] * np.maximum(diag, 1e-12))[:, :, None] * eye
        step = -np.linalg.solve(lhs, g)[..., 0]
        # at most one e-fold per coordinate and iteration: no leaps between basins (clipped
        # per coordinate, so that a flat direction cannot shrink the others' steps)
        step = np.clip(step, -_MAX_STEP, _MAX_STEP)
        trial = np.clip(u + step, lo, hi)
        trial_cost = problem.costs(trial)
        better = trial_cost < cost
        u[better] = trial[better]
        cost = np.where(better, trial_cost, cost)
        damping = np.where(better, np.maximum(damping / 3, 1e-7), np.minimum(damping * 4, 1e7))
    if cost is None:
        cost = problem.costs(u)
    return u, cost


def _check_band(band, label: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ValueError(f"band {label}{band!r} must be two frequencies (lo, hi) in Hz") from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
        raise ValueError(f"band {label}{lo:g}-{hi:g} Hz is empty: need finite lo < hi")
    return lo, hi


def _bands(band_hz, data: Mapping[str, Spectrum]) -> dict[str, tuple[float, float]]:
    if band_hz is None:
        return {q: (float(s.freq_hz[0]), float(s.freq_hz[-1])) for q, s in data.items()}
    if isinstance(band_hz, Mapping):
        unknown = set(band_hz) - set(data)
        if unknown:
            raise ValueError(
                f"band_hz names {', '.join(sorted(unknown))}, which is not among the data "
                f"({', '.join(data)})"
            )
        return {q: _check_band(band_hz.get(q, DEFAULT_BAND_HZ), f"of {q} ") for q in data}
    band = _check_band(band_hz, "")
    return dict.fromkeys(data, band)


def check_spectra(
    data, empty: str = "no data: give at least one measured spectrum {quantity: Spectrum}"
) -> dict[str, Spectrum]:
    """Return ``{quantity: Spectrum}`` checked: a non-empty mapping of known quantities, each
    a `Spectrum` of that quantity.

    Raises
    ------
    ValueError
        Naming the entry at fault; `empty` when there is none.
    """
    if not isinstance(data, Mapping) or not data:
        raise ValueError(empty)
    for q, s in data.items():
        if q not in QUANTITIES:
            raise ValueError(f"data quantity {q!r} is not one of {', '.join(QUANTITIES)}")
        if not isinstance(s, Spectrum):
            raise ValueError(f"data[{q!r}] is a {type(s).__name__}, expected a Spectrum")
        if s.quantity != q:
            raise ValueError(f"data[{q!r}] holds a {s.quantity} spectrum ({s.name or 'unnamed'})")
    return dict(data)


def _check_free(model: Model, free) -> tuple[str, ...]:
    names = (free,) if isinstance(free, str) else tuple(free)
    if not names:
        raise ValueError("all parameters are fixed: give at least one free parameter to fit")
    for name in names:
        if name not in model.params:
            raise ValueError(
                f"unknown parameter {name!r}; known parameters: {', '.join(model.params)}"
            )
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ValueError(f"parameter {', '.join(sorted(dup))} is listed twice in free")
    return names


def _space(model: Model, free, bounds, paper_caps: bool) -> Space:
    bounds = dict(bounds or {})
    for name in bounds:
        if name not in model.params:
            raise ValueError(
                f"bounds: unknown parameter {name!r}; known parameters: {', '.join(model.params)}"
            )
    lo, hi, log = [], [], []
    for name in free:
        p = model.params[name]
        try:
            b_lo, b_hi = (float(v) for v in bounds.get(name, p.bounds))
        except (TypeError, ValueError):
            raise ValueError(f"bounds of {name} must be two numbers (lo, hi) [{p.unit}]") from None
        if paper_caps and name in PAPER_CAPS:
            b_hi = min(b_hi, PAPER_CAPS[name])
        if not (np.isfinite(b_lo) and np.isfinite(b_hi)):
            raise ValueError(f"bounds of {name} = ({b_lo:g}, {b_hi:g}) {p.unit} must be finite")
        if b_lo >= b_hi:
            raise ValueError(
                f"bounds of {name} are inverted or empty: lo = {b_lo:g} >= hi = {b_hi:g} {p.unit}"
            )
        p.check(b_lo)
        lo.append(b_lo)
        hi.append(b_hi)
        log.append(p.log and b_lo > 0)
    return Space(free, np.array(lo), np.array(hi), np.array(log, dtype=bool))


def _mask(masks: Mapping, q: str, s: Spectrum) -> np.ndarray:
    if q not in masks:
        return np.ones(s.freq_hz.size, dtype=bool)
    m = np.asarray(masks[q])
    if m.dtype != bool or m.shape != s.freq_hz.shape:
        raise ValueError(
            f"mask of {q} must be a boolean array of its {s.freq_hz.size} frequencies, "
            f"not {m.dtype} of shape {m.shape}"
        )
    return m


def _blocks(data, bands, weights, masks, objective: Objective) -> tuple[Block, ...]:
    weights, masks = dict(weights or {}), dict(masks or {})
    for label, given in (("weights", weights), ("masks", masks)):
        unknown = set(given) - set(data)
        if unknown:
            raise ValueError(
                f"{label} name {', '.join(sorted(unknown))}, which is not among the data "
                f"({', '.join(data)})"
            )
    blocks = []
    for q, s in data.items():
        w = weights.get(q, 1.0)
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not np.isfinite(w) or w <= 0:
            raise ValueError(f"weight of {q} = {w!r} must be a positive number")
        lo, hi = bands[q]
        if hi < s.freq_hz[0] or lo > s.freq_hz[-1]:
            raise ValueError(
                f"band {lo:g}-{hi:g} Hz lies outside the {q} data "
                f"({s.name or q}: {s.freq_hz[0]:g}-{s.freq_hz[-1]:g} Hz)"
            )
        keep = (s.freq_hz >= lo) & (s.freq_hz <= hi) & _mask(masks, q, s)
        index = np.flatnonzero(keep)
        if index.size == 0:
            continue  # a fold that holds none of this quantity
        scale = objective.scale(q, s, index)
        blocks.append(
            Block(q, s.freq_hz[index], s.values[index], scale, float(w), index, s.phase_known)
        )
    return tuple(blocks)


def prepare(
    model: Model,
    data: Mapping[str, Spectrum],
    free: Sequence[str],
    params: Mapping[str, float] | None = None,
    objective: str | Objective = "default",
    band_hz=DEFAULT_BAND_HZ,
    masks: Mapping[str, np.ndarray] | None = None,
    weights: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    paper_caps: bool = False,
) -> Problem:
    """Return the calibration problem: checked data, fit space, residual blocks.

    Parameters
    ----------
    model : Model
        The model (`app.physics.paper_model` or an extension of it).
    data : mapping
        {quantity: measured Spectrum}; any of ``apparent_mass``, ``dynamic_stiffness``,
        ``transmissibility`` (several: joint calibration).
    free : sequence of str
        Parameters to fit; every other one stays at its value in `params` (or its default).
    params : mapping, optional
        Start values of free parameters and values of fixed ones {name: value} (a body mass
        ``Mt`` [kg] sets m1 and m2); a start outside the bounds is refused.
    objective : str or Objective
        ``default``, ``paper`` or ``noise`` (`app.calibrate.objectives`).
    band_hz : (float, float), mapping or None
        Fitting band (lo, hi) [Hz], for every quantity or {quantity: (lo, hi)}; None: each
        quantity's whole range.
    masks : mapping, optional
        {quantity: boolean array on its full grid}: only these points (and in the band) are
        fitted, e.g. the training bands of a cross-validation fold.
    weights : mapping, optional
        {quantity: relative weight} multiplying each quantity's squared residuals (default 1).
    bounds : mapping, optional
        {name: (lo, hi)} overriding the parameter table's bounds [parameter units].
    paper_caps : bool
        Cap k2 and c2 as the paper did (`PAPER_CAPS`).
    """
    objective = objective if isinstance(objective, Objective) else Objective(objective)
    data = check_spectra(data)
    free = _check_free(model, free)
    explicit = dict(params or {})
    base = model.resolve(explicit)
    for name, value in base.items():
        if np.ndim(value):
            raise ValueError(f"parameter {name} must be a single number, not an array")
    space = _space(model, free, bounds, paper_caps)
    for j, name in enumerate(space.names):
        if name in explicit and not space.lo[j] <= base[name] <= space.hi[j]:
            raise ValueError(
                f"start {name} = {base[name]:g} {model.params[name].unit} is outside its bounds "
                f"({space.lo[j]:g}, {space.hi[j]:g})"
            )
    bands = _bands(band_hz, data)
    blocks = _blocks(data, bands, weights, masks, objective)
    n_points = sum(b.freq_hz.size for b in blocks)
    if n_points < len(free):
        raise ValueError(
            f"the band(s) hold {n_points} data points but {len(free)} parameters are free "
            f"({', '.join(free)}): widen the band or fix parameters"
        )
    return Problem(model, base, space, blocks, objective, data, bands)

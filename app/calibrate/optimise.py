"""The search for the best fit: closed form, multi-start or warm-started bounded least squares."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from app.physics import kelvin_voigt

from .problem import Problem, batched_lm

__all__ = ["Search", "local", "search"]

#: Relative tolerance within which two starts reached the same (best) cost.
_SAME_COST = 1e-6
#: Candidate starts screened per local optimisation allowed.
_SCREEN_PER_START = 32
#: One-parameter scans ``(values, how many refined)``: across the start region, then across
#: the parameter's whole bounds.
_SCANS = ((9, 1), (13, 1))
#: Batched Levenberg-Marquardt iterations before the exact local solver.
_REFINE_ITERATIONS = 6
#: Local-solver tolerances (ftol, xtol, gtol of least_squares).
_TOL = 1e-8
#: Default step budget of one local solve: model evaluations per free parameter and one.
_NFEV_PER_PARAMETER = 30


@dataclass(frozen=True)
class Search:
    """Outcome of `search`: the best point found and how it was found.

    Attributes
    ----------
    u : ndarray
        Best fit coordinates (`Problem.space`).
    cost : float
        Sum of squared residuals there.
    method : str
        ``closed_form``, ``multi_start`` or ``warm_start``.
    n_starts : int
        Local optimisations run (1 for the closed form).
    n_best : int
        How many of them reached the best cost.
    warnings : tuple of str
        About the search (an optimum that may not be global, a closed form out of bounds).
    """

    u: np.ndarray
    cost: float
    method: str
    n_starts: int
    n_best: int
    warnings: tuple[str, ...] = ()


def _start_region(problem: Problem, u0: np.ndarray, spread: float):
    """Return the fit-space box of candidate starts: `spread` decades around the start."""
    space = problem.space
    width = np.where(space.log, spread * np.log(10.0), spread / 2)
    return np.maximum(space.lo_u, u0 - width), np.minimum(space.hi_u, u0 + width)


def _candidates(problem: Problem, u0: np.ndarray, starts: int, seed: int, spread: float):
    """Return candidate starts for the batched refinement (the start itself first).

    Two kinds, each costed in batched model calls and kept by cost:

    - one-parameter scans (`_SCANS`): each free parameter on 9 values across the start region
      and on 13 across its whole bounds, the others at the start, the best of each kept. They
      catch a single parameter far off, such as a finger stiffness kr3 whose resonance sits
      elsewhere;
    - Latin-hypercube samples, ``16 * starts`` within `spread` decades of the start and as many
      over the whole bounds (where a basin far from it may hide, such as a large c2 standing in
      for missing arm mass); the best ``starts - 1`` of them, split between the two.
    """
    space = problem.space
    lo, hi = _start_region(problem, u0, spread)
    picked = [u0[None, :]]
    scans, kept = [], []
    for j in range(u0.size):
        for (a, b), (points, keep) in zip(
            ((lo, hi), (space.lo_u, space.hi_u)), _SCANS, strict=True
        ):
            scan = np.repeat(u0[None, :], points, axis=0)
            scan[:, j] = np.linspace(a[j], b[j], points)
            scans.append(scan)
            kept.append(keep)
    costs = problem.costs(np.vstack(scans)).reshape(-1)
    at = 0
    for scan, keep in zip(scans, kept, strict=True):
        order = np.argsort(costs[at : at + len(scan)], kind="stable")
        picked.append(scan[order[:keep]])
        at += len(scan)
    rng = np.random.default_rng(seed)
    keep = starts - 1
    regions = ((lo, hi), (space.lo_u, space.hi_u))
    for (r_lo, r_hi), share in zip(regions, (keep - keep // 2, keep // 2), strict=True):
        sampler = qmc.LatinHypercube(d=u0.size, seed=rng)
        sample = r_lo + sampler.random(_SCREEN_PER_START * starts // 2) * (r_hi - r_lo)
        picked.append(sample[np.argsort(problem.costs(sample), kind="stable")[:share]])
    return np.vstack(picked)


def local(
    problem: Problem, u0: np.ndarray, max_nfev: int | None = None, radius: float | None = None
):
    """Return ``(u, cost)`` of one bounded trust-region least-squares solve from `u0`.

    Parameters
    ----------
    problem : Problem
        The calibration problem.
    u0 : ndarray
        Start in the fit space (clipped to the bounds).
    max_nfev : int, optional
        Step budget (residual evaluations); default ``30 (n + 1)`` for ``n`` free parameters.
    radius : float, optional
        Confine the solve to ``u0 +- radius (hi - lo)`` in the fit space (a share of each
        parameter's range): a refinement that must stay near its start.
    """
    lo, hi = problem.space.lo_u, problem.space.hi_u
    u0 = np.clip(u0, lo, hi)
    if radius is not None:
        reach = radius * (hi - lo)
        lo, hi = np.maximum(lo, u0 - reach), np.minimum(hi, u0 + reach)
    sol = least_squares(
        problem.fun,
        np.clip(u0, lo, hi),
        jac=problem.jac,
        bounds=(lo, hi),
        method="trf",
        ftol=_TOL,
        xtol=_TOL,
        gtol=_TOL,
        max_nfev=max_nfev or _NFEV_PER_PARAMETER * (u0.size + 1),
    )
    return sol.x, 2.0 * float(sol.cost)


def _closed_form_applies(problem: Problem) -> bool:
    return (
        problem.model.glove is kelvin_voigt
        and not problem.model.variants
        and {b.quantity for b in problem.blocks} == {"dynamic_stiffness"}
        and set(problem.space.names) <= {"k4", "c4"}
        and problem.objective.name in ("default", "paper")
    )


def _kelvin_voigt_lstsq(problem: Problem) -> np.ndarray | None:
    """Return the fit coordinates of the linear least-squares Kelvin-Voigt glove, or None.

    ``K = k4 + i omega c4`` is linear in ``(k4, c4)`` and both objectives' dynamic-stiffness
    residuals are linear in ``K`` (eq. 8; default: divided by a fixed scale), so the optimum is
    one `numpy.linalg.lstsq` on the stacked real and imaginary parts. None when it falls
    outside the bounds (the bounded nonlinear fit then takes over).
    """
    (b,) = problem.blocks
    omega = 2 * np.pi * b.freq_hz
    columns = {"k4": np.ones_like(omega, dtype=complex), "c4": 1j * omega}
    fixed = sum(
        (columns[n] * problem.base[n] for n in ("k4", "c4") if n not in problem.space.names),
        np.zeros_like(omega, dtype=complex),
    )
    row = np.sqrt(b.weight) / (np.ones_like(omega) if b.scale is None else b.scale)
    a = np.column_stack([columns[n] for n in problem.space.names]) * row[:, None]
    rhs = (b.measured - fixed) * row
    x, *_ = np.linalg.lstsq(np.vstack([a.real, a.imag]), np.concatenate([rhs.real, rhs.imag]))
    if np.all((x > problem.space.lo) & (x < problem.space.hi)):
        return problem.space.to_u(x)
    return None


def _warm(problem: Problem, warm_starts) -> np.ndarray:
    """Return the fit coordinates of warm starts given as {name: value} for every free one."""
    rows = []
    for i, start in enumerate(warm_starts):
        missing = [n for n in problem.space.names if n not in start]
        if missing:
            raise ValueError(f"warm start {i} lacks the free parameter(s) {', '.join(missing)}")
        x = np.array([float(start[n]) for n in problem.space.names])
        if not np.all(np.isfinite(x)):
            raise ValueError(f"warm start {i} has a value that is not finite")
        rows.append(problem.space.to_u(np.clip(x, problem.space.lo, problem.space.hi)))
    if not rows:
        raise ValueError("warm_starts is empty: give at least one start or leave it None")
    return np.clip(np.array(rows), problem.space.lo_u, problem.space.hi_u)


def search(
    problem: Problem,
    starts: int = 8,
    seed: int = 0,
    agree: int | None = 3,
    spread: float = 1.0,
    warm_starts: Sequence[Mapping[str, float]] | None = None,
    max_nfev: int | None = None,
    closed_form: bool = True,
    progress: Callable[[float, str], None] | None = None,
) -> Search:
    """Find the best fit of `problem`.

    Without `warm_starts`: the start values (`Problem.base`) as they are, then the best of many
    candidates (one-parameter scans and Latin-hypercube samples near the start and over the
    whole bounds, screened in batched model calls), carried into their basins together by
    batched Levenberg-Marquardt steps, each polished by bounded least squares (`local`), best
    first; the search stops once `agree` starts reached the same best cost. A Kelvin-Voigt
    glove fitted to its dynamic stiffness alone is solved in closed form. With `warm_starts`:
    one local solve from each of them (at most `starts`), no screening.

    Parameters
    ----------
    problem : Problem
        From `prepare`.
    starts : int
        Maximum number of local optimisations.
    seed : int
        Seed of the candidate starts (results are deterministic).
    agree : int or None
        Stop once this many starts reached the best cost (None: run all `starts`).
    spread : float
        Half-width of the region of candidate starts around the start, in decades for
        logarithmic parameters (fraction of the bound range for the others); ``inf`` spreads
        them over the whole bounds.
    warm_starts : sequence of mapping, optional
        Start values ``{name: value}`` of every free parameter, one mapping per start.
    max_nfev : int, optional
        Step budget of each local solve (residual evaluations); default ``30 (n + 1)``.
    closed_form : bool
        Use the closed form for a Kelvin-Voigt glove when it applies.
    progress : callable, optional
        ``progress(fraction, stage)`` with fraction in 0..0.8.
    """
    report = progress or (lambda fraction, stage: None)
    if not spread > 0:
        raise ValueError(f"spread = {spread!r} must be > 0 (decades around the start)")
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise ValueError(f"starts = {starts!r} must be a positive integer")
    if max_nfev is not None and (isinstance(max_nfev, bool) or max_nfev < 1):
        raise ValueError(f"max_nfev = {max_nfev!r} must be a positive integer")
    warnings: list[str] = []
    if warm_starts is None and closed_form and _closed_form_applies(problem):
        u = _kelvin_voigt_lstsq(problem)
        if u is not None:
            report(0.0, "closed form (Kelvin-Voigt linear least squares)")
            return Search(u, float(problem.costs(u[None, :])[0]), "closed_form", 1, 1)
        warnings.append("Kelvin-Voigt closed form fell outside the bounds; fitted nonlinearly")
    if warm_starts is not None:
        method, queue = "warm_start", _warm(problem, warm_starts)[:starts]
    else:
        method = "multi_start"
        report(0.0, "screening starts")
        u0 = problem.start()
        queue = u0[None, :]
        if starts > 1:
            candidates = _candidates(problem, u0, starts, seed, spread)
            report(0.05, f"refining {len(candidates)} candidates")
            refined, refined_cost = batched_lm(problem, candidates, _REFINE_ITERATIONS)
            order = np.argsort(refined_cost, kind="stable")[: starts - 1]
            queue = np.vstack([queue, refined[order]])
    found = []
    need = min(agree or starts, starts)
    for i, u_start in enumerate(queue):
        found.append(local(problem, u_start, max_nfev))
        best = min(c for _, c in found)
        n_best = sum(c <= best * (1 + _SAME_COST) + 1e-300 for _, c in found)
        report(0.2 + 0.6 * (i + 1) / len(queue), f"start {i + 1}/{len(queue)}")
        if n_best >= need:
            break
    u, cost = min(found, key=lambda item: item[1])
    if method == "multi_start" and len(found) > 1 and n_best == 1:
        warnings.append(
            f"only 1 of {len(found)} starts reached the best cost; the optimum may not be "
            "global (try more starts)"
        )
    return Search(u, cost, method, len(found), n_best, tuple(warnings))

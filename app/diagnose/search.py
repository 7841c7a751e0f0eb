"""The model search: which set of candidate effects the data support, and how strongly.

Every set of effects is fitted as a nested extension of the base: the base parameters that the
supplied data can see are free (the hand's when an apparent mass or a transmissibility is
supplied, the glove's when a dynamic stiffness or a transmissibility is), together with the
identifiable parameters of the effects, jointly to every supplied quantity over its whole range
(at most `FIT_POINTS` log-spaced frequencies each, outlying points left out). The residuals are
the noise-normalised log-domain residuals of `app.diagnose.evidence`, so that the sum of
squares is a chi-square.

**Identifiability.** An effect parameter that the supplied quantities cannot tell from the base
(its extension's ``requires``: a delay in a channel that was not measured, a fixture mass in the
apparent mass without a transmissibility to separate it from the tissue mass) is fixed at its
null value and not counted; an effect with no identifiable parameter, or whose signature
touches no supplied quantity, is not tested.

**Score.** ``BIC = sum_q chi2_q / c_q + k ln n`` with ``n`` fitted real residuals, ``k`` free
parameters, and ``c_q = max(1, chi2_q / (n_q (1 - k / n))) (1 + rho_q) / (1 - rho_q)`` the
dispersion of each measured quantity ``q`` in the larger model of each comparison (a
quasi-likelihood correction: where even the best model misses a measurement by more than its
noise, chi-square differences there are worth less; Burnham & Anderson 2002, section 6.2),
inflated by the lag-1 autocorrelation ``rho_q`` of its residuals in frequency
(`correlation_inflation`: a smooth leftover is not independent evidence at every frequency).

**Search** (forward selection with backward elimination): from the null (the base refitted),
among the effects whose signature names a quantity the current set still misses (in a band of
the calibrated base), or whose ``requires`` names it as the quantity that tells the effect
from the base (a fixture mass in the apparent mass, seen in the transmissibility), add the
effect whose set lowers the BIC most, by more than `BIC_MARGIN`, provided the set is plausible
(`_implausible`) and explains at least one mismatch band the current set still has; after
each addition, drop any effect whose removal costs less than `BIC_MARGIN`. Each new set
starts from the current set's fit (warm start) with the new effect's parameters at the best
points of its screening grid (`_screen`). Up to `MAX_EFFECTS` effects, in up to `MAX_STEPS`
forward steps: a step whose addition the acceptance below refuses does not use up an effect.

**Acceptance** of every effect ``e`` of the chosen set ``S`` (`_reject`), against ``S`` without
``e``:

a. *signature*: the mismatch bands of the calibrated base that ``e`` removes (bands of the set
   without it whose chi-square it reduces, weighted by the reduction; see `REDUCED_SHARE`) must
   be of the parts (magnitude, phase) its declared signature names, in the quantities it names
   (at most `OFF_SIGNATURE_SHARE` otherwise); bands of other quantities or outside its
   ``band_hz``, which the refitted base carries the effect into, may not outweigh them
   (`FOREIGN_RATIO`); what the refitted base carries counts only in quantities the set still
   misses (explaining a quantity within noise with the base refitted is allowed: a delay whose
   phase error bent the calibrated glove explains its magnitude too); and a phase-only effect is
   refused where a magnitude mismatch of the same quantity remains in the same band (a delay
   cannot stand in for a mass or a stiffness); a delay must be the phase slope of its own
   channel, the same fitted to the lower or the upper half of its band
   (`_Searcher.slope_reason`);
b. *identifiability*: it has at least one identifiable parameter (above);
c. *held-out evidence*: two-fold cross-validation over interleaved 1/6-octave bands (each fold
   refined from the full fit for `CV_STEPS` steps, within `CV_RADIUS` of it; the lowest and
   highest band of each quantity train both folds and are never held out, so that a held-out
   band is predicted between fitted ones, not extrapolated beyond the data) must not be
   against it: the held-out chi-square may not rise by more than `CV_TOLERANCE` noise standard
   deviations (not made where a fold holds fewer frequencies than the set's free
   parameters: a third-octave transmissibility alone);
d. *no quantity worse*: the set may not fit a supplied quantity worse than the calibrated base
   beyond noise (more than ``3 sqrt(2 n_q)`` in chi-square) where the null does not; nor may
   a hand or glove effect fit the measurement of its part (`THROUGH`) worse than the set
   without it by more than ``k + 3 sqrt(2 k)`` for its ``k`` parameters;
e. *through its part*: a transmissibility band counts for ``e`` (in a) only as far as its
   place in the chain can cause it (`_Searcher.through_share`): for a hand or glove effect the
   Shapley share of its part in what the measured hand and glove, substituted in the set
   without ``e``, remove; for a coupling, fixture or sensor effect the share left with both
   substituted (the mechanical-impedance model); the rest counts as carried by the refitted
   base.

A refused effect is removed, the set refitted and checked again; it is tried again once the
set it was refused from has changed (what it was refused for may have belonged to an effect
the set did not yet hold). Of two sets, one holding every effect of the other and more is the
larger model in a BIC difference, and its dispersions score it, whatever channels the data
left idle in it (`bic_difference`).

**Probabilities**: BIC weights ``exp(-BIC / 2)`` over two hypotheses per admissible set fitted
(the null included; sets holding a refused effect, or ruled out by a rule when tried,
excluded; a set whose effect has a secondary element, a palm adapter's contact, is weighed
with it at its null too, the nested submodel, and the two weights summed): the set is the
whole explanation, or the set plus physics outside the candidates whose remaining mismatches a
description absorbs (`_weights`); an effect's probability is the summed weight of the
hypotheses whose set contains it. A set refused only because an effect of it came out weaker
than plausible is weighed too, as physics outside the candidates: that physics, too weak to
name, may be what the data hold. The explanation keeps only effects of
probability at least `NAMED_INCLUSION` (2/3): the median-probability model (1/2, optimal for
prediction among the sets weighed: Barbieri & Berger 2004) with a wrong name costing twice a
missed one; one below is removed and the set refitted without it.
Where the chosen set leaves features unexplained, each effect's probability is at most what the
data away from them give it, and at most 1/2 where they do not speak for it (`_support`).

**Rivals**: an effect whose extension names rivals (physics outside the candidates that can
stand in for it: a glove compressed harder in the transmissibility test, and a hand gripping
harder there) is weighed against the best plausible one fitted in its place (`_rival`): its
probability is at most ``1 / (1 + exp(delta_BIC / 2))``, at least 1/2, and a rival better by
more than `BIC_MARGIN` removes it (what it explained then stays unexplained: no candidate
names the rival); a rival that ``replaces`` some of the effect's parameters only (one channel)
is fitted in their place with the rest kept, and one better by the margin fixes those at their
null instead; what the effect keeps then faces its other rivals and the acceptance rules again.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property, partial
from types import ModuleType

import numpy as np
from scipy.special import expit

from app.calibrate import (
    AT_BOUND,
    GLOVE_FREE,
    HAND_FREE,
    Objective,
    Problem,
    batched_lm,
    local,
    prepare,
    summarise,
)
from app.calibrate import Search as Found
from app.physics import Model, interpolate

from . import extensions
from .attribute import log_noise, phased_parts
from .evidence import MODEL_FUNCTIONS, Evidence, evaluate, normalised_residuals
from .locate import Mismatch, bands, locate
from .noise import FLOOR_MAGNITUDE, FLOOR_PHASE
from .shapes import MARGIN, best_shape_reduction, features

__all__ = [
    "BIC_MARGIN",
    "CV_RADIUS",
    "CV_STEPS",
    "CV_TOLERANCE",
    "FIT_POINTS",
    "MAX_EFFECTS",
    "MAX_STEPS",
    "RivalFit",
    "Search",
    "SetFit",
    "polish_on",
    "search",
    "signature",
]

#: An effect must lower the BIC by more than this ("very strong" evidence, Kass & Raftery).
BIC_MARGIN = 10.0
#: Least posterior inclusion probability of a named effect: the Bayes decision with a wrong
#: name costing twice a missed one (a wrong name is acted on; a missed one stays described in
#: ``unexplained``), ``p / (1 - p) > 2``; the median-probability model's 1/2 is the symmetric
#: loss.
NAMED_INCLUSION = 2 / 3
#: The measurement of the part through which an effect of a stage changes the
#: transmissibility (`_Searcher.through_share`).
THROUGH = {"hand": "apparent_mass", "glove": "dynamic_stiffness"}
#: Frequencies per quantity (log-spaced) in the fits.
FIT_POINTS = 100
#: Most effects in one explanation.
MAX_EFFECTS = 3
#: Most forward steps, those that end in refusing what they added included.
MAX_STEPS = 2 * MAX_EFFECTS
#: Local-solver steps from each screened start, and of the final polish of a set.
START_STEPS = 12
POLISH_STEPS = 60
#: Sets polished fully in each forward step (the rest stay at their short fits).
POLISH_BEST = 2
#: Screened starts per effect and base start.
STARTS = 2
#: Batched Levenberg-Marquardt iterations over all starts of a fit before the local solve.
BATCH_STEPS = 4
#: Trust-region steps of each cross-validation refit.
CV_STEPS = 8
#: Reach of each cross-validation refit: a share of each parameter's range in the fit space
#: (a tenth of 1e-3-1e5 N/m is a factor 6), so that a fold refines the full fit in its basin.
CV_RADIUS = 0.1
#: Rise of the held-out chi-square, in its noise standard deviations, that counts as against.
CV_TOLERANCE = 3.0
#: A band counts as explained when its chi-square falls by at least this share.
REDUCED_SHARE = 0.3
#: Largest share of an effect's explained chi-square, in the quantities of its signature,
#: allowed in parts (magnitude, phase) or bands its signature does not name.
OFF_SIGNATURE_SHARE = 0.25
#: Largest ratio of the explained chi-square in quantities outside its signature (carried
#: there by the refitted base) to that inside.
FOREIGN_RATIO = 2.0

#: Largest lag-1 autocorrelation of the residuals counted (`correlation_inflation`).
RHO_MAX = 0.9

#: Largest ratio of two delay estimates of one channel that still agree beyond noise.
SLOPE_RATIO = 2.0

Progress = Callable[[float, str], None]


def signature(module: ModuleType, free=None) -> dict[str, tuple[str, ...]]:
    """Return ``{quantity: parts}``: what the effect can change (its declared ``signature``);
    with `free` (the parameters a fit has free), a channel-wise effect's on those channels only
    (a delay in the apparent mass alone changes the apparent mass's phase alone)."""
    sig = dict(module.signature)
    channel = getattr(module, "channel", {})
    if free is not None and channel:
        active = {channel[n] for n in free if n in channel}
        sig = {q: parts for q, parts in sig.items() if q in active}
    return sig


@dataclass(frozen=True)
class _Fit:
    """One fit by `app.calibrate`: values, chi-square, the problem and its optimum."""

    values: dict
    chi2: float
    n_points: int
    at_bound: tuple[str, ...]
    problem: Problem
    u: np.ndarray

    @cached_property
    def summary(self):
        """`app.calibrate.summarise` of the fit at its optimum (covariance intervals)."""
        return summarise(self.problem, Found(self.u, self.chi2, "warm_start", 1, 1), profile="none")


@dataclass(frozen=True)
class SetFit:
    """One set of effects fitted as a nested extension of the base.

    Attributes
    ----------
    effects : tuple of str
        Effect ids, sorted.
    model : Model
        The extended model.
    values : dict
        Every parameter of the fit.
    free : tuple of str
        The fitted parameters.
    fixed : tuple of str
        Effect parameters fixed at their null (not identifiable from the data).
    chi2 : float
        Chi-square of the fit; ``n`` fitted real residuals.
    chi2_by_quantity : dict
        ``{quantity: chi-square}`` over the same frequencies.
    remaining : tuple of Mismatch
        Significant mismatch bands of the fit over all supplied data.
    reason : str
        Why the set is implausible (empty when it is plausible).
    """

    effects: tuple[str, ...]
    model: Model
    values: dict
    free: tuple[str, ...]
    fixed: tuple[str, ...]
    chi2: float
    n: int
    chi2_by_quantity: dict
    remaining: tuple[Mismatch, ...]
    reason: str = ""
    fitted: _Fit | None = field(default=None, repr=False, compare=False)
    n_by_quantity: dict = field(default_factory=dict)
    inflation: dict = field(default_factory=dict)

    def ci95(self) -> dict:
        """Return the 95 % intervals of the free parameters (`app.calibrate.summarise`)."""
        return dict(self.fitted.summary.ci95)

    @property
    def k(self) -> int:
        """Number of free parameters."""
        return len(self.free)

    @property
    def dispersion(self) -> dict[str, float]:
        """``{quantity: max(1, chi2_q / (n_q (1 - k / n)))}`` times the quantity's residual
        `correlation_inflation`: each measured quantity (its own test, noise and misfit) has
        its own."""
        return dispersions(
            self.chi2_by_quantity, self.n_by_quantity, self.inflation, self.k, self.n
        )

    def scaled_chi2(self, c: dict) -> float:
        """Return ``sum_q chi2_q / c_q``: the chi-square in units of the dispersions `c`."""
        return float(sum(chi2 / c[q] for q, chi2 in self.chi2_by_quantity.items()))


@dataclass(frozen=True)
class RivalFit:
    """The best plausible rival of an effect (`app.diagnose.extensions.Rival`), fitted in its
    place.

    Attributes
    ----------
    rival : Rival
        The rival.
    values : dict
        Its fitted parameters.
    delta_bic : float
        BIC of the set with the effect minus that of the set with the rival instead.
    probability : float
        The effect's probability against the rival, ``1 / (1 + exp(delta_bic / 2))``.
    cap : float
        The largest probability the effect may state: `probability`, at least 1/2.
    replaced : tuple of str
        The effect's parameters the rival took the place of, when not the whole effect (its
        ``replaces``, while other parameters of the effect stay free).
    """

    rival: extensions.Rival
    values: dict
    delta_bic: float
    replaced: tuple[str, ...] = ()

    @property
    def probability(self) -> float:
        return float(expit(-self.delta_bic / 2))

    @property
    def cap(self) -> float:
        return max(self.probability, 0.5)


def dispersions(chi2_by_quantity: dict, n_by_quantity: dict, inflation: dict, k: int, n: int):
    """Return ``{quantity: max(1, chi2_q / (n_q (1 - k / n))) * inflation_q}`` of a fit with
    `k` free parameters and `n` fitted real residuals (`SetFit.dispersion`)."""
    share = 1.0 - k / max(n, 1)
    return {
        q: max(1.0, chi2 / max(n_by_quantity[q] * share, 1.0)) * inflation.get(q, 1.0)
        for q, chi2 in chi2_by_quantity.items()
    }


def _compared(c_large: dict, k_large: int, small: SetFit) -> dict:
    """Return the dispersions of a comparison of `small` with a model of `k_large` free
    parameters and dispersions `c_large`: those, raised to `small`'s where that has more."""
    if k_large < small.k:
        return {q: max(v, small.dispersion[q]) for q, v in c_large.items()}
    return c_large


def bic_difference(small: SetFit, large: SetFit) -> float:
    """Return ``BIC(large) - BIC(small)`` with the larger model's dispersions: of the set that
    holds the other's effects and more, when one does, whatever channels the data left idle
    in it (fewer free parameters)."""
    nested = set(small.effects) < set(large.effects)
    c = large.dispersion if nested else _compared(large.dispersion, large.k, small)
    return large.scaled_chi2(c) - small.scaled_chi2(c) + (large.k - small.k) * np.log(large.n)


@dataclass(frozen=True)
class Search:
    """Outcome of the model search.

    Attributes
    ----------
    null : SetFit
        The base refitted (no effect).
    chosen : SetFit
        The accepted set (the null when nothing is supported).
    fits : dict
        ``{effects: SetFit}`` of every set fitted.
    order : tuple of str
        The chosen effects, most important first.
    evidence : dict
        ``{effect: {...}}`` scores of each chosen effect against the set without it.
    explained : dict
        ``{effect: tuple of Mismatch}``: the bands that reappear without it.
    rejected : dict
        ``{effect: reason}`` of every effect tested and not chosen.
    probability : dict
        ``{effects: weight}`` of every admissible set as the whole explanation.
    unknown : dict
        ``{effects: weight}`` of physics outside the candidates: the admissible sets with
        their remaining mismatches described, and the sets refused only as weaker than
        plausible; the weights of both dicts sum to 1.
    implausible : dict
        ``{effects: weight}`` of the sets refused only as weaker than plausible (their share
        of `unknown`), those of weight above 0.001.
    untestable : tuple of str
        Effects that change no supplied quantity.
    worse : tuple of str
        Quantities the chosen set fits worse than the calibrated base beyond noise.
    dispersion : dict
        ``{quantity: c_q}`` of the weights.
    support : dict
        ``{effect: probability}`` of each chosen effect on the data away from the features
        the chosen set leaves unexplained (`_support`); empty when it leaves none.
    rivals : dict
        ``{effect: RivalFit}`` of each chosen effect whose extension names rivals (a rival
        better by more than `BIC_MARGIN` removed the effect instead, or, when it replaces
        some of the effect's parameters only, fixed those at their null).
    replaced : dict
        ``{effect: reason}`` of each chosen effect some of whose parameters a rival fixed at
        their null.
    """

    null: SetFit
    chosen: SetFit
    fits: dict
    order: tuple[str, ...]
    evidence: dict
    explained: dict
    rejected: dict
    probability: dict
    unknown: dict = field(default_factory=dict)
    implausible: dict = field(default_factory=dict)
    untestable: tuple[str, ...] = field(default=())
    worse: tuple[str, ...] = field(default=())
    dispersion: dict = field(default_factory=dict)
    support: dict = field(default_factory=dict)
    rivals: dict = field(default_factory=dict)
    replaced: dict = field(default_factory=dict)

    def delta_bic(self, effects: tuple[str, ...]) -> float:
        """Return the BIC of a fitted set minus the null's, with the weights' dispersions."""
        s, null = self.fits[effects], self.null
        d = self.dispersion
        return float(s.scaled_chi2(d) - null.scaled_chi2(d) + (s.k - null.k) * np.log(s.n))

    def effect_probability(self, effect: str) -> float:
        """Return the summed weight of the hypotheses whose set contains `effect` (complete
        or with physics outside the candidates), at most its `support` away from what the chosen
        set leaves unexplained, or 1/2 where those data do not speak for it: then it cannot be
        told from the physics that shapes the unexplained features (even odds, not evidence
        against it), and at most its `RivalFit.cap`."""
        both = (*self.probability.items(), *self.unknown.items())
        inclusion = float(sum(w for s, w in both if effect in s))
        away = max(self.support.get(effect, 1.0), 0.5)
        rival = self.rivals[effect].cap if effect in self.rivals else 1.0
        return min(1.0, inclusion, away, rival)  # 1.0: summed rounding

    @property
    def unknown_probability(self) -> float:
        """Return the weight of physics outside the candidates (any set plus it)."""
        return float(sum(self.unknown.values()))

    def set_weights(self) -> dict[tuple[str, ...], float]:
        """Return ``{effects: weight}`` of each set as the explanation, whole or with physics
        outside the candidates (the two summed); the implausible sets are left out: they name
        no physics, they are physics outside the candidates."""
        weights = dict(self.probability)
        for s, w in self.unknown.items():
            if s not in self.implausible:
                weights[s] = weights.get(s, 0.0) + w
        return weights

    def rival_probability(self) -> float:
        """Return the weight of the hypotheses naming an effect the chosen set does not."""
        chosen = set(self.chosen.effects)
        return float(sum(w for s, w in self.set_weights().items() if set(s) - chosen))


def _unit(unit: str) -> str:
    """Return `` unit`` for a message, empty for a dimensionless ``1``."""
    return "" if unit == "1" else f" {unit}"


def fitting_masks(evidence: Evidence) -> dict[str, np.ndarray]:
    """Return masks keeping at most `FIT_POINTS` kept frequencies per quantity, log-spaced."""
    masks = {}
    for q, s in evidence.spectra.items():
        kept = np.flatnonzero(evidence.keep[q])
        m = np.zeros(s.freq_hz.size, bool)
        if kept.size <= FIT_POINTS:
            m[kept] = True
        else:
            x = np.log(s.freq_hz[kept])
            targets = np.linspace(x[0], x[-1], FIT_POINTS)
            m[kept[np.unique(np.abs(x[:, None] - targets[None, :]).argmin(axis=0))]] = True
        masks[q] = m
    return masks


def subsample(evidence: Evidence, masks: dict) -> Evidence:
    """Return the evidence at the masked frequencies only (what the fits evaluate)."""
    spectra, noise, keep = {}, {}, {}
    for q, s in evidence.spectra.items():
        m = masks[q]
        spectra[q] = replace(
            s,
            freq_hz=s.freq_hz[m],
            values=s.values[m],
            std=None if s.std is None else s.std[m],
            coherence=None if s.coherence is None else s.coherence[m],
        )
        n = evidence.noise[q]
        noise[q] = replace(n, magnitude=n.magnitude[m], phase=n.phase[m])
        keep[q] = np.ones(int(m.sum()), bool)
    return Evidence(spectra, noise, keep, evidence.warnings)


def _folds(evidence: Evidence, masks: dict) -> list[tuple[dict, dict]]:
    """Return the two ``(train, test)`` folds (``{quantity: mask}`` each) of interleaved bands.

    The inner bands of each quantity alternate between the folds' tests; its lowest and
    highest band are never held out, and train both folds: a held-out band is then always
    framed by fitted ones. A fit predicting an edge band from the bands on one side of it
    extrapolates beyond the data, where what only that band pinned (a palm-arm stiffness
    below the lowest fitted frequency) is free: the held-out chi-square there measures the
    fold fit's extrapolation, not whether the set's shape predicts the data.
    """
    folds: list[tuple[dict, dict]] = [({}, {}), ({}, {})]
    for q, s in evidence.spectra.items():
        label = np.full(s.freq_hz.size, -1)
        groups = bands(s.freq_hz)
        for k, idx in enumerate(groups[1:-1]):
            label[idx] = k % 2
        for k, (train, test) in enumerate(folds):
            test[q] = (label == k) & masks[q]
            train[q] = (label != k) & masks[q]
    return folds


def base_free(evidence: Evidence) -> tuple[str, ...]:
    """Return the base parameters the supplied data can see."""
    q = set(evidence.spectra)
    hand = HAND_FREE if q & {"apparent_mass", "transmissibility"} else ()
    glove = GLOVE_FREE if q & {"dynamic_stiffness", "transmissibility"} else ()
    return hand + glove


def _chi2_by_quantity(residuals: dict, masks: dict) -> dict[str, float]:
    return {q: float(np.sum(np.abs(r[masks[q]]) ** 2)) for q, r in residuals.items()}


def correlation_inflation(residuals: dict, masks: dict) -> dict[str, float]:
    """Return ``{quantity: (1 + rho) / (1 - rho)}``, rho the lag-1 autocorrelation of the
    quantity's residuals in frequency (pooled over its two parts, each in frequency order;
    clipped to ``[0, RHO_MAX]``).

    Noise at the fitted frequencies (log-spaced, apart by several analysis bins) is close to
    white; a smooth leftover of physics no fitted set holds is not. Where the residuals are
    correlated so, a smooth change of the model (what any effect is) removes chi-square that
    counts as if every frequency were independent evidence, and overstates it by the long-run
    variance factor of an AR(1) sequence, ``(1 + rho) / (1 - rho)`` (the Newey-West idea
    applied to a quasi-likelihood; Burnham & Anderson 2002, section 6.2.1). White residuals
    give 1.
    """
    out = {}
    for q, r in residuals.items():
        x = r[masks[q]]
        num = sum(float(np.sum(p[1:] * p[:-1])) for p in (x.real, x.imag))
        den = sum(float(np.sum(p**2)) for p in (x.real, x.imag))
        rho = float(np.clip(num / den, 0.0, RHO_MAX)) if den > 0 else 0.0
        out[q] = (1.0 + rho) / (1.0 - rho)
    return out


def _outside_plausible(
    module: ModuleType | extensions.Rival, f: _Fit, name: str, weak: bool = False
) -> str:
    """Return why the fitted `name` of `module` is outside its ``plausible`` range, or empty;
    with `weak`, empty also when it lies between its null and that range (the effect weaker
    than plausible, not bent to stand in for something else)."""
    lo, hi = getattr(module, "plausible", {}).get(name, (-np.inf, np.inf))
    v = f.values.get(name)
    if v is None or lo <= v <= hi:
        return ""
    null = extensions.null(module).get(name)
    if weak and null is not None and (null <= v < lo or hi < v <= null):
        return ""
    # within two standard errors of the range and beyond two of its null, the data show the
    # effect and do not put it outside the range (consistent with its null, it is too weak to
    # tell what it is: outside)
    stderr = f.summary.stderr.get(name, np.inf)
    if (
        np.isfinite(stderr)
        and min(abs(v - lo), abs(v - hi)) < 2 * stderr
        and (null is None or abs(v - null) > 2 * stderr or _element(module, name, null, lo, hi))
    ):
        return ""
    unit = _unit(module.PARAMETERS[name].unit)
    return f"{name} = {v:.4g}{unit} is outside the plausible {lo:g}-{hi:g}{unit}"


def _element_roots(module: ModuleType | extensions.Rival) -> list[str]:
    """Return the secondary elements of `module`: each parameter other than the size (the
    first of the extension's ``grid``) that others ``depends`` on (a palm adapter's contact
    compliance, with the contact damping acting through it). A channel or a term of a law is
    not an element (`_Searcher._idle_channels`)."""
    grid = getattr(module, "grid", None)
    if not grid or getattr(module, "channel", None) or getattr(module, "terms", None):
        return []
    return sorted(set(getattr(module, "depends", {}).values()) - {next(iter(grid))})


def _element(module: ModuleType | extensions.Rival, name: str, null, lo: float, hi: float) -> bool:
    """Return whether `name` is a secondary element of `module` (`_element_roots`) with a
    plausible null (a rigid contact). Within two standard errors of that null the data leave
    it open, and a value they allow is plausible: the element is undetermined, not bent to
    stand in for something else."""
    return name in _element_roots(module) and null is not None and lo <= null <= hi


def _at_bound(problem: Problem, u: np.ndarray) -> tuple[str, ...]:
    """Return the parameters of `problem` within `AT_BOUND` of a bound at `u` (fit space)."""
    space = problem.space
    width = space.hi_u - space.lo_u
    near = (u - space.lo_u < AT_BOUND * width) | (space.hi_u - u < AT_BOUND * width)
    return tuple(n for n, b in zip(space.names, near, strict=True) if b)


def polish_on(
    model: Model, evidence: Evidence, free, start: dict, scale: dict | None = None
) -> _Fit:
    """Return one local solve (`POLISH_STEPS`) of the `free` parameters of `model` from `start`
    on every kept frequency of `evidence`, with the noise objective (each quantity's noise
    times ``scale[q]``, default 1)."""
    scale = scale or {}
    objective = Objective(
        "noise",
        noise={
            q: (n.magnitude * scale.get(q, 1.0), n.phase * scale.get(q, 1.0))
            for q, n in evidence.noise.items()
        },
        floor=(FLOOR_MAGNITUDE, FLOOR_PHASE),
    )
    start = {n: v for n, v in start.items() if n in model.params}
    problem = prepare(
        model, evidence.spectra, free, start, band_hz=None, objective=objective,
        masks=evidence.keep,
    )  # fmt: skip
    space = problem.space
    u0 = space.to_u(np.clip([start[n] for n in space.names], space.lo, space.hi))
    u, chi2 = local(problem, u0, POLISH_STEPS)
    values = {n: float(v) for n, v in problem.params(space.to_x(u)).items()}
    return _Fit(values, chi2, problem.n_observations, _at_bound(problem, u), problem, u)


def _pinned(module: ModuleType | extensions.Rival, f: _Fit, name: str) -> str:
    """Return why the fitted `name` of `module` (a mass, delay or shape parameter: a
    stiffness or damping may run to a bound, a rigid or undamped limit is physical) is pinned
    at a bound away from its null, or empty."""
    parameter = module.PARAMETERS[name]
    if name not in f.at_bound or parameter.kind in ("stiffness", "damping"):
        return ""
    v = f.values[name]
    if min(parameter.bounds, key=lambda b: abs(v - b)) == extensions.null(module)[name]:
        return ""
    return f"{name} = {v:.4g}{_unit(parameter.unit)} at its bound"


class _Searcher:
    """State of one search: the data, the base, the fits made so far."""

    def __init__(self, model, evidence: Evidence, modules, base_values: dict, mismatches):
        self.model, self.full = model, evidence
        self.full_masks = fitting_masks(evidence)
        # the fits see the masked frequencies only
        self.evidence = subsample(evidence, self.full_masks)
        self.masks = self.evidence.keep
        #: Every supplied frequency [Hz], sorted (what an ``admissible`` check judges on).
        self.freq_hz = np.unique(np.concatenate([sp.freq_hz for sp in evidence.spectra.values()]))
        self.folds = _folds(self.evidence, self.masks)
        #: Frequencies in the smaller fold (a set with more free parameters is not
        #: cross-validated: `held_out`).
        self.fold_points = min(sum(int(m.sum()) for m in train.values()) for train, _ in self.folds)
        self.modules = {m.name: m for m in modules}
        self.free_base = base_free(evidence)
        self.base_values = base_values
        #: The bands of the data's features: the calibrated base's, and those the nested null
        #: moved within a quantity (`_moved`, added by `search`).
        self.base_mismatches = tuple(mismatches)
        self.objective = Objective(
            "noise",
            noise={q: (n.magnitude, n.phase) for q, n in self.evidence.noise.items()},
            floor=(FLOOR_MAGNITUDE, FLOOR_PHASE),
        )
        base = normalised_residuals(self.evidence, evaluate(model, self.evidence, base_values))
        self.base_chi2 = _chi2_by_quantity(base, self.masks)
        #: Fitted real residuals per quantity (two parts per kept frequency, one where the
        #: phase was not measured).
        self.n_by_quantity = {
            q: len(evidence.spectra[q].parts) * int(m.sum()) for q, m in self.masks.items()
        }
        self.fits: dict[tuple[str, ...], SetFit] = {}
        self.identifiable: dict[str, tuple[str, ...]] = {}
        #: Held-out chi-square by fit (effects, free parameters, chi-square): a set refitted
        #: with parameters fixed at their null (`at_null`) is another fit of the same effects.
        self._cv: dict[tuple, float] = {}

    # ------------------------------------------------------------------ building blocks

    def extended(self, effects: Sequence[str]) -> Model:
        model = self.model
        for e in effects:
            model = self.modules[e].apply(model)
        return model

    def screen(self, module: ModuleType, start: dict, model: Model) -> list[dict]:
        """Return `STARTS` diverse starts from the effect's grid (the rest at `start`).

        The whole grid is costed in one vectorised call; the best point for each value of
        the first grid parameter (the effect's size) is a candidate, and the `STARTS` best of
        those are returned.
        """
        names = [n for n in module.grid if n in self.identifiable[module.name]]
        if not names:
            return [dict(start)]
        points = np.array(list(itertools.product(*(module.grid[n] for n in names))), float)
        params = dict(start)
        for i, n in enumerate(names):
            params[n] = points[:, i : i + 1]
        problem = self.problem(model, start, names[:1], self.masks)
        cost = np.broadcast_to(problem.cost_at(params), points.shape[:1])
        best = []
        for value in module.grid[names[0]]:
            rows = np.flatnonzero(points[:, 0] == value)
            j = rows[np.argmin(cost[rows])]
            best.append((float(cost[j]), j))
        best.sort()
        return [
            dict(start, **{n: float(points[j, i]) for i, n in enumerate(names)})
            for _, j in best[:STARTS]
        ]

    def problem(self, model: Model, start: dict, free, masks) -> Problem:
        """Return the `app.calibrate` problem of `model` on the (subsampled) evidence."""
        table = model.params
        inside = {
            n: float(np.clip(v, *table[n].bounds)) if n in free else v
            for n, v in start.items()
            if n in table
        }
        return prepare(
            model, self.evidence.spectra, free, inside, band_hz=None, objective=self.objective,
            masks=masks,
        )  # fmt: skip

    def fit(
        self, model: Model, starts: Sequence[dict], free, masks, steps: int, groups=None,
        radius: float | None = None,
    ):  # fmt: skip
        """Fit `free` from the best of `starts` with `app.calibrate`: batched
        Levenberg-Marquardt steps for all of them, then a local solve of `steps` evaluations
        from the best of each group (`groups`: a group label per start; default one group),
        the best result kept; the local solve within `radius` of its start
        (`app.calibrate.local`). Returns a `_Fit`."""
        problem = self.problem(model, starts[0], free, masks)
        space = problem.space
        u = np.array(
            [space.to_u(np.clip([s[n] for n in space.names], space.lo, space.hi)) for s in starts]
        )
        u = np.clip(u, space.lo_u, space.hi_u)
        groups = np.zeros(len(u), int) if groups is None else np.asarray(groups)
        if len(u) > 1:
            u, cost = batched_lm(problem, u, BATCH_STEPS)
            u = np.array([u[groups == g][np.argmin(cost[groups == g])] for g in np.unique(groups)])
        u, chi2 = min((local(problem, x, steps, radius) for x in u), key=lambda r: r[1])
        values = {n: float(v) for n, v in problem.params(space.to_x(u)).items()}
        return _Fit(values, chi2, problem.n_observations, _at_bound(problem, u), problem, u)

    def _set_fit(self, effects, model, f: _Fit, free, fixed) -> SetFit:
        pred = evaluate(model, self.full, f.values)
        remaining = locate(self.full, normalised_residuals(self.full, pred))
        fitted = normalised_residuals(self.evidence, evaluate(model, self.evidence, f.values))
        return SetFit(
            effects=effects,
            model=model,
            values=f.values,
            free=tuple(free),
            fixed=tuple(fixed),
            chi2=f.chi2,
            n=f.n_points,
            chi2_by_quantity=_chi2_by_quantity(fitted, self.masks),
            remaining=remaining,
            reason=self._implausible(effects, model, f),
            fitted=f,
            n_by_quantity=self.n_by_quantity,
            inflation=correlation_inflation(fitted, self.masks),
        )

    def fit_null(self) -> SetFit:
        """Refit the base to every supplied quantity, from the calibrated base and the
        defaults (in case the calibration sits in a poor basin)."""
        defaults = dict(
            self.base_values, **{n: self.model.params[n].default for n in self.free_base}
        )
        best = self.fit(
            self.model, [self.base_values, defaults], self.free_base, self.masks, POLISH_STEPS
        )
        self.fits[()] = self._set_fit((), self.model, best, self.free_base, ())
        return self.fits[()]

    def fit_set(self, effects: tuple[str, ...], warm: SetFit, steps: int) -> SetFit:
        """Fit a set from the fit `warm` of a subset (its missing effects screened)."""
        effects = tuple(sorted(effects))
        if effects in self.fits and self.fits[effects].n:
            return self.fits[effects]
        model = self.extended(effects)
        free = list(self.free_base)
        fixed = []
        start = dict(warm.values)
        new = [e for e in effects if e not in warm.effects]
        for e in effects:
            module = self.modules[e]
            free += [n for n in self.identifiable[e]]
            fixed += [n for n in module.PARAMETERS if n not in self.identifiable[e]]
            if e in new:
                start.update(extensions.null(module))
        for n in [n for n in start if n not in model.params]:
            start.pop(n)  # parameters of effects dropped from the warm set
        # the warm start, and the base at its defaults (Table 2) with the warm effects: a
        # fitted base can sit where a new effect has no purchase (a palm grounded by a stiff
        # k2 and a large c2 hides an arm); each group is polished from its best start
        defaults = {n: self.model.params[n].default for n in self.free_base}
        starts = [start, dict(start, **defaults)]
        groups = [0, 1]
        for e in new:
            screened = [self.screen(self.modules[e], st, model)[:STARTS] for st in starts]
            groups = [g for g, group in zip(groups, screened, strict=True) for _ in group]
            starts = [s for group in screened for s in group]
        if not new:
            starts, groups = starts[:1], groups[:1]
        best = self.fit(model, starts, free, self.masks, steps, groups)
        result = self._settled(effects, model, best, free, fixed, steps)
        self.fits[effects] = result
        return result

    def _settled(self, effects, model: Model, best: _Fit, free, fixed, steps: int) -> SetFit:
        """Return the set fit of `best` with its unresolved shapes, idle channels and
        implausible channels fixed at their null, refitted after each rule that fixes any
        (and the shapes checked again after the channel rules' refits)."""
        nulls = {n: v for e in effects for n, v in extensions.null(self.modules[e]).items()}
        free, fixed = list(free), list(fixed)
        rules = (
            self._unresolved_shapes,
            self._idle_channels,
            self._implausible_channels,
            self._unresolved_shapes,
        )
        for rule in rules:
            idle = rule(effects, best)
            if idle:
                start = dict(best.values, **{n: nulls[n] for n in idle})
                free, fixed = [n for n in free if n not in idle], fixed + idle
                best = self.fit(model, [start], free, self.masks, steps)
        return self._set_fit(effects, model, best, free, fixed)

    def _channels(self, effect: str, names) -> dict[str, list[str]]:
        """Return ``{group: parameters}`` of `names` by the measurement channel they sit on (a
        channel-wise effect's ``channel``) or by the independent term of the law they belong
        to (an extension's ``terms``); other parameters left out. The groups act alone: the
        rules below treat a term as a channel."""
        module = self.modules[effect]
        group = {n: t for t, members in getattr(module, "terms", {}).items() for n in members}
        group.update(getattr(module, "channel", {}))
        groups: dict[str, list[str]] = {}
        for n in names:
            if n in group:
                groups.setdefault(group[n], []).append(n)
        return groups

    def _idle_channels(self, effects, f: _Fit) -> list[str]:
        """Return the parameters of the channels of channel-wise effects (one delay, resonance
        or fixture mass per measured quantity) that the fit does not support, to be fixed at
        their null and not counted: a channel whose size parameters are within their noise of
        the null (``z^2 < ln n`` per parameter, what the BIC asks of a parameter), while another
        channel of the same effect is not. A channel that shows nothing must not cost the set
        parameters, nor report a resonance or a delay that the data do not hold."""
        idle: list[str] = []
        for e in effects:
            module = self.modules[e]
            depends = getattr(module, "depends", {})
            null = extensions.null(module)
            groups = self._channels(e, self.identifiable[e])
            if len(groups) < 2:
                continue
            quiet = {}
            for q, names in groups.items():
                sizes = [n for n in names if n not in depends]
                z2 = sum(
                    ((f.values[n] - null[n]) / f.summary.stderr.get(n, np.inf)) ** 2 for n in sizes
                )
                quiet[q] = z2 < len(sizes) * np.log(f.n_points)
            if not all(quiet.values()):
                idle += [n for q, names in groups.items() if quiet[q] for n in names]
        return idle

    def _unresolved_shapes(self, effects, f: _Fit) -> list[str]:
        """Return the shape parameters (an extension's ``depends``: a resonance's Q) pinned at
        a bound away from their null, to be fixed at their null and not counted: a shape
        that the data drive to the end of its range is not resolved by them (a resonance
        beyond the measured band shows its flank, whatever its Q), and its size alone is
        tested."""
        return [
            n
            for e in effects
            for n in getattr(self.modules[e], "depends", {})
            if n in f.problem.space.names and _pinned(self.modules[e], f, n)
        ]

    def _implausible_channels(self, effects, f: _Fit) -> list[str]:
        """Return the parameters of the channels of channel-wise effects whose fitted values
        are implausible (outside the extension's ``plausible`` range, or a parameter other
        than a stiffness or damping pinned at a bound away from its null), to be fixed at their
        null, when another channel of the same effect is not: the channels are independent
        transducers, and one channel bent to something else must not veto the one that
        resonates, nor stand in the set."""
        out: list[str] = []
        fitted = set(f.problem.space.names)
        for e in effects:
            module = self.modules[e]
            groups = self._channels(e, [n for n in self.identifiable[e] if n in fitted])
            if len(groups) < 2:
                continue
            failing = {
                q: any(_outside_plausible(module, f, n) or _pinned(module, f, n) for n in names)
                for q, names in groups.items()
            }
            if not all(failing.values()):
                out += [n for q, names in groups.items() if failing[q] for n in names]
        return out

    def elements_at_null(self, s: SetFit) -> list[SetFit]:
        """Return the fits of set `s` with each effect's secondary element at its null (a
        parameter other than the size, the first of the extension's ``grid``, that others
        ``depends`` on, with those: a palm adapter's contact compliance and damping, the
        rigid contact), for the weights: the nested submodel is a hypothesis of its own, and
        where the data do not see the element it does not pay for it (`_weights`). Each is
        kept only when plausible; not cached."""
        out = []
        for e in s.effects:
            module = self.modules[e]
            depends, null = getattr(module, "depends", {}), extensions.null(module)
            for root in _element_roots(module):
                idle = [n for n in (root, *(d for d, m in depends.items() if m == root))
                        if n in s.free]  # fmt: skip
                if root not in idle:
                    continue
                free = [n for n in s.free if n not in idle]
                start = dict(s.values, **{n: null[n] for n in idle})
                f = self.fit(s.model, [start], free, self.masks, POLISH_STEPS)
                sub = self._set_fit(s.effects, s.model, f, free, [*s.fixed, *idle])
                if not sub.reason:
                    out.append(sub)
        return out

    def at_null(self, s: SetFit, effect: str, names) -> SetFit:
        """Return set `s` refitted with parameters `names` of `effect` fixed at their null
        (stored as the set's fit)."""
        null = extensions.null(self.modules[effect])
        start = dict(s.values, **{n: null[n] for n in names})
        free = [n for n in s.free if n not in names]
        f = self.fit(s.model, [start], free, self.masks, POLISH_STEPS)
        self.fits[s.effects] = self._set_fit(s.effects, s.model, f, free, [*s.fixed, *names])
        return self.fits[s.effects]

    def without(self, s: SetFit, effect: str) -> SetFit:
        """Return the fit of set `s` without `effect` (fitted from `s` when not yet fitted)."""
        return self.fit_set(tuple(e for e in s.effects if e != effect), s, POLISH_STEPS)

    def on_all(self, s: SetFit) -> SetFit:
        """Return the chosen set `s` polished on every kept frequency, where the fits saw a
        log-spaced subsample (`FIT_POINTS`), with its values, their intervals and what remains
        of all the data; the search's scores stay those of the subsample.

        A log-spaced subsample of a linear grid (0.25-0.5 Hz, a lab's FFT) holds few of the
        points at high frequencies, where the grid holds most: a fit to it leaves a misfit
        there within the parameters' errors that the full data show as a significant band
        (the base model's own data came back `unexplained` at 2 seeds of 3 on a 0.5 Hz grid).
        """
        if all(np.array_equal(self.full_masks[q], self.full.keep[q]) for q in self.masks):
            return s
        # each quantity keeps the weight it had in the search (its noise scaled by the root
        # of how many frequencies each fitted one stands for): spread over all its frequencies,
        # not moved between the quantities, whose compromise the search weighed
        scale = {
            q: float(np.sqrt(self.full.keep[q].sum() / max(self.full_masks[q].sum(), 1)))
            for q in self.masks
        }
        fitted = polish_on(s.model, self.full, s.free, s.values, scale)
        pred = evaluate(s.model, self.full, fitted.values)
        remaining = locate(self.full, normalised_residuals(self.full, pred))
        return replace(s, values=fitted.values, remaining=remaining, fitted=fitted)

    def polish(self, s: SetFit) -> SetFit:
        f = self.fit(s.model, [s.values], s.free, self.masks, POLISH_STEPS)
        if f.chi2 >= s.chi2:
            return s
        result = self._settled(s.effects, s.model, f, s.free, s.fixed, POLISH_STEPS)
        self.fits[s.effects] = result
        return result

    def held_out(self, s: SetFit) -> float | None:
        """Return the held-out chi-square of two-fold band cross-validation of set `s`, or
        None when a fold holds fewer frequencies than `s` has free parameters (sparse data: a
        third-octave transmissibility alone), where no fold can be fitted on its own.

        Each fold refines the full fit locally (a few steps, within `CV_RADIUS` of it), so
        that it stays in the same basin: the score measures how well the fitted shape
        predicts bands it was not fitted to, not whether a resonance can be hidden in a gap,
        nor where a parameter that only the held-out bands pinned (a palm-arm stiffness at
        its bound) can wander without them.
        """
        if self.fold_points < s.k:
            return None
        key = (s.effects, s.free, s.chi2)
        if key not in self._cv:
            total = 0.0
            for train, test in self.folds:
                f = self.fit(s.model, [s.values], s.free, train, CV_STEPS, radius=CV_RADIUS)
                r = normalised_residuals(self.evidence, evaluate(s.model, self.evidence, f.values))
                total += float(sum(np.sum(np.abs(r[q][test[q]]) ** 2) for q in r))
            self._cv[key] = total
        return self._cv[key]

    def held_out_change(self, small: SetFit, large: SetFit) -> float | None:
        """Return the held-out chi-square of `large` minus that of `small` (`held_out`), None
        when the data are too sparse for either to be cross-validated."""
        a, b = self.held_out(small), self.held_out(large)
        return None if a is None or b is None else b - a

    def _implausible(self, effects, model: Model, f: _Fit, weak: bool = False) -> str:
        """Return why a fit is implausible, empty when it is plausible.

        A fitted value outside the extension's ``plausible`` range (with `weak`, only beyond
        it on the side away from the null: `_outside_plausible`); a mass, delay or shape
        parameter pinned at a bound away from its null (a stiffness or damping may run to a
        bound: a rigid or undamped limit is physical); a fit the extension's ``admissible``
        refuses; a glove with negative storage or loss stiffness.
        """
        for e in effects:
            module = self.modules[e]
            null = extensions.null(module)
            # a parameter that acts only while its size is away from the null (a resonance's Q
            # without the resonance) says nothing when the size is at the null, or within two
            # standard errors of it (the data do not show that channel's effect at all)
            depends = getattr(module, "depends", {})
            idle = {
                n
                for n, size in depends.items()
                if np.isclose(f.values[size], null[size], rtol=0.0, atol=1e-12)
            }
            if set(depends) & set(f.at_bound) - idle:
                stderr = f.summary.stderr
                idle |= {
                    n
                    for n, size in depends.items()
                    if abs(f.values[size] - null[size]) < 2 * stderr.get(size, np.inf)
                }
            for rule, names in (
                (partial(_outside_plausible, weak=weak), getattr(module, "plausible", {})),
                (_pinned, module.PARAMETERS),
            ):
                for name in names:
                    reason = "" if name in idle else rule(module, f, name)
                    if reason:
                        return f"{e}: {reason}"
            admissible = getattr(module, "admissible", None)
            if admissible is not None:
                reason = admissible(model, self.freq_hz, f.values)
                if reason:
                    return f"{e}: {reason}"
            if module.applies_to == "glove":
                s = self.evidence.spectra.get("dynamic_stiffness")
                grid = s.freq_hz if s is not None else np.geomspace(10.0, 1000.0, 50)
                k = MODEL_FUNCTIONS["dynamic_stiffness"](model, grid, f.values)
                if np.any(k.real <= 0) or np.any(k.imag < 0):
                    return f"{e}: the fitted glove has a negative storage or loss stiffness"
        return ""

    # ------------------------------------------------------------------ rules

    def reductions(self, before: SetFit, after: SetFit) -> list[tuple[Mismatch, float]]:
        """Return ``(band, share of its chi-square removed)`` for the bands of `before`.

        Only bands of the calibrated base count, with those the refit moved within a
        quantity (`_moved`): a band the refitted base creates while it bends to another
        mismatch is no evidence. What remains of a band in `after` is the
        summed significance of its overlapping bands of the same quantity and kind.
        """
        out = []
        for m in before.remaining:
            if not any(m.overlaps(b) for b in self.base_mismatches):
                continue
            kept = sum(r.significance for r in after.remaining if m.overlaps(r))
            out.append((m, 1.0 - min(kept / m.significance, 1.0) ** 2))
        return out

    def explained(self, before: SetFit, after: SetFit) -> tuple[Mismatch, ...]:
        """Return the bands of `before` whose chi-square `after` reduces by `REDUCED_SHARE`."""
        return tuple(m for m, r in self.reductions(before, after) if r >= REDUCED_SHARE)

    def explained_by(self, effect: str, s: SetFit) -> tuple[Mismatch, ...]:
        """Return the bands of the set without `effect` that the set `s` removes."""
        return self.explained(self.without(s, effect), s)

    def worse(self, s: SetFit) -> list[str]:
        """Return the quantities `s` fits worse than the calibrated base beyond noise."""
        out = []
        for q, chi2 in s.chi2_by_quantity.items():
            n_q = self.n_by_quantity[q]
            if chi2 - self.base_chi2[q] > 3 * np.sqrt(2 * n_q):
                out.append(q)
        return out

    def slope_reason(self, effect: str, s: SetFit) -> str:
        """Return why a channel delay of `effect` is not a delay in the data, or empty.

        For an effect with a ``channel`` per parameter and a phase-only signature (a delay
        ``tau``: the phase of its quantity changes by ``-omega tau`` at every frequency, the
        modulus not at all), the delay must be the same over the whole band of its channel: the
        delays fitted to the lower and to the upper half of that band alone (halves of equal
        information about ``tau``; everything else refitted) must agree (`_slopes_agree`). A
        phase growing faster than linearly (a contact or mount resonance above the band, a
        mode) is not a delay, however well one fits its top; nor are delays of opposite sign
        in two quantities that cancel through the refitted hand, each bending it for the
        other (the known failure on a tissue layer: their halves disagree). A fitted delay
        within 3 sd of 0 is noise and not judged.
        """
        module = self.modules[effect]
        channels = getattr(module, "channel", None)
        if not channels or any(p != ("phase",) for p in signature(module).values()):
            return ""
        lo_hz = getattr(module, "band_hz", (0.0, np.inf))[0]
        for name in self.identifiable[effect]:
            tau = s.values[name]
            q = channels[name]
            if tau == 0.0 or q not in self.evidence.spectra:
                continue
            f = self.evidence.spectra[q].freq_hz
            inside = f >= lo_hz
            if inside.sum() < 8:
                continue
            a = 2 * np.pi * f[inside] / self.evidence.noise[q].phase[inside]
            info = np.cumsum(a**2)
            low = info <= info[-1] / 2
            if abs(tau) <= 3 / np.sqrt(info[-1]):
                continue  # a delay within the noise of its channel: nothing to judge
            label = q.replace("_", " ")
            halves = []
            for half in (low, ~low):
                # the delay fitted to this half of its channel's band, everything else refitted
                keep = self.masks[q].copy()
                keep[np.flatnonzero(inside)[~half]] = False
                masks = dict(self.masks, **{q: keep})
                fh = self.fit(s.model, [s.values], s.free, masks, CV_STEPS)
                halves.append((fh.values[name], float(1 / np.sqrt(np.sum(a[half] ** 2)))))
            lower, upper = halves
            if not _slopes_agree(lower, upper):
                return (
                    f"the {label} phase it removes is not linear in frequency ({name} fits "
                    f"{lower[0] * 1e6:.3g} us in the lower half of the band, "
                    f"{upper[0] * 1e6:.3g} us in the upper): not a delay"
                )
        return ""

    def through_share(self, effect: str, without: SetFit, m: Mismatch) -> float:
        """Return the share of transmissibility band `m`'s excess chi-square in `without` that
        the effect's place in the chain can explain; 1 when that cannot be told.

        ``TR = K_g / (K_g + S_hand)`` (the mechanical-impedance form): a hand effect changes
        the transmissibility only through the hand's driving-point stiffness ``S_hand``, which
        the apparent mass measures, and a glove effect only through the glove law, which the
        dynamic stiffness measures (`THROUGH`); a coupling, fixture or sensor effect acts
        between the tests, where neither measurement reaches. The band's excess is
        recomputed with the measured part(s) in place of the modelled ones in `without`
        (``S_hand / K_g = 1/TR - 1`` scaled by ``rho``, the measured over the modelled
        apparent mass, and by ``1/rho`` of the stiffness). With both measured, what is left
        with both in place is the coupling's share, and the rest is split between hand and
        glove by their Shapley values (the mean of what each part's substitution removes with
        the other part modelled and with it measured: a refitted base spreads one part's
        misfit over both); with one measured, that part's share is what its substitution
        removes. An effect that removes more of a band than its share bends its part, within
        the noise of its own measurement, to stand in for other physics. Chi-square in the
        band with the transmissibility's noise plus the substituted measurements' propagated
        (``|1 - TR|``), each prediction's excess over what its noise alone gives.
        """
        ev = self.evidence
        if m.quantity != "transmissibility":
            return 1.0
        direct = THROUGH.get(self.modules[effect].stage)
        parts = phased_parts(ev)
        if direct not in parts and (direct or len(parts) < 2):
            return 1.0
        tr = ev.spectra["transmissibility"]
        f = tr.freq_hz
        sel = self.masks["transmissibility"] & (f >= m.f_low_hz) & (f <= m.f_high_hz)
        for q in parts:
            sel &= (f >= ev.spectra[q].freq_hz[0]) & (f <= ev.spectra[q].freq_hz[-1])
        if sel.sum() < 2:
            return 1.0
        f = f[sel]
        modelled = MODEL_FUNCTIONS["transmissibility"](without.model, f, without.values)
        scale = {}
        for q in parts:
            rho = interpolate(ev.spectra[q], f).values / MODEL_FUNCTIONS[q](
                without.model, f, without.values
            )
            scale[q] = rho if q == "apparent_mass" else 1 / rho
        var_tr = log_noise(ev, "transmissibility", f)
        var_part = {q: log_noise(ev, q, f) for q in parts}
        measured = tr.values[sel]

        def predicted(substituted) -> np.ndarray:
            ratio = (1 / modelled - 1) * np.prod([scale[q] for q in substituted], axis=0)
            return 1 / (1 + ratio)

        def noise(substituted) -> np.ndarray:
            tr_sub = predicted(substituted)
            return var_tr + np.abs(1 - tr_sub) ** 2 * sum(var_part[q] for q in substituted)

        # one variance for every prediction (that of the most substituted), so they compare
        var = noise(parts)

        def excess(substituted) -> float:
            """Chi-square of the prediction with `substituted` measured, minus its noise's."""
            r2 = np.abs(np.log(tr.as_measured(predicted(substituted)) / measured)) ** 2
            return float(np.sum((r2 - noise(substituted)) / var))

        e0 = excess(())
        if e0 <= 0:
            return 1.0
        if len(parts) == 1:  # then it is the effect's own part (a coupling needs both)
            return 1.0 - float(np.clip(excess(parts) / e0, 0.0, 1.0))
        hand, glove = ("apparent_mass",), ("dynamic_stiffness",)
        e_h, e_g, e_both = excess(hand), excess(glove), max(excess(parts), 0.0)
        coupling = min(e_both / e0, 1.0)
        if not direct:
            return coupling
        e_own, e_other = (e_h, e_g) if direct == "apparent_mass" else (e_g, e_h)
        shapley = 0.5 * ((e0 - e_own) + (e_other - e_both))
        return float(np.clip(shapley / e0, 0.0, 1.0 - coupling))

    def _beyond_noise(self, s: SetFit, quantity: str) -> bool:
        """Return whether `s` misses `quantity` beyond its noise (its chi-square above
        ``n_q + 3 sqrt(2 n_q)``, ``n_q`` its fitted real residuals)."""
        n_q = self.n_by_quantity[quantity]
        return s.chi2_by_quantity[quantity] > n_q + 3 * np.sqrt(2 * n_q)

    def told(self, effect: str, free) -> set[str]:
        """Return the supplied quantities that tell the `free` identifiable parameters of
        `effect` from the base (their ``requires``): a fixture mass in the apparent mass is
        the tissue mass there, and shows as the mismatch of the transmissibility with the
        hand that absorbed it."""
        supplied = set(self.evidence.spectra)
        requires = getattr(self.modules[effect], "requires", {})
        return {
            q
            for n in self.identifiable[effect]
            if n in free
            for alternative in requires.get(n, ())
            if set(alternative) <= supplied
            for q in alternative
        }

    def reject(self, effect: str, s: SetFit) -> str:
        """Return why `effect` of the chosen set `s` is refused (rules a, c, d), or empty.

        A channel-wise effect's signature is that of the channels it has free in `s` (a
        delay in the apparent mass alone changes the apparent mass's phase alone: what it
        removes from the transmissibility the refitted base carries there)."""
        module = self.modules[effect]
        sig = signature(module, s.free)
        band = getattr(module, "band_hz", None)

        def in_signature(m: Mismatch) -> bool:
            part = "phase" if m.kind == "phase" else "magnitude"
            return part in sig.get(m.quantity, ())

        def in_band(m: Mismatch) -> bool:
            return band is None or (m.f_low_hz <= band[1] and band[0] <= m.f_high_hz)

        without = self.without(s, effect)
        explained = self.explained(without, s)
        if not explained:
            return "it explains no mismatch band"
        inside = wrong_part = foreign = 0.0
        # what the refitted base carries counts against the effect only where the set still
        # misses the quantity beyond its noise: explaining it within noise with the base
        # refitted is allowed (a delay whose phase error bent the calibrated glove explains
        # its magnitude too; a fixture mass that bent the calibrated hand, the
        # transmissibility)
        missed = {r.quantity for r in s.remaining if self._beyond_noise(s, r.quantity)}
        # an effect told from the base only by a second quantity (a fixture mass in the
        # apparent mass is the tissue mass there, and shows as the transmissibility's
        # mismatch with the hand that absorbed it: its `requires`) explains that quantity's
        # bands itself, once the set fits every quantity within its noise
        told = self.told(effect, s.free) - set(sig) if not missed else set()
        for m, r in self.reductions(without, s):
            if m.quantity not in missed and not (m.quantity in sig and in_signature(m)):
                if m.quantity in told:
                    share = self.through_share(effect, without, m)
                    inside += share * r * m.significance**2
                continue
            weight = r * m.significance**2
            if m.quantity not in sig or (in_signature(m) and not in_band(m)):
                foreign += weight  # carried by the refitted base elsewhere
            elif in_signature(m):
                # a transmissibility band counts only as far as the effect's part causes it
                share = self.through_share(effect, without, m)
                inside += share * weight
                foreign += (1 - share) * weight
            else:
                wrong_part += weight
        if (
            inside == 0
            or wrong_part > OFF_SIGNATURE_SHARE * (inside + wrong_part)
            or foreign > FOREIGN_RATIO * inside
        ):
            return (
                "the mismatches it removes are not the kind it can cause (its signature: "
                + "; ".join(f"{q} {'/'.join(p)}" for q, p in sig.items())
                + "): it stands in for other physics through the refitted base"
            )
        for m in explained:
            if m.kind != "phase" or sig.get(m.quantity) != ("phase",):
                continue
            for r in s.remaining:
                if r.quantity == m.quantity and r.kind != "phase" and r.overlaps_band(m):
                    return (
                        f"it removes the {m.quantity.replace('_', ' ')} phase mismatch at "
                        f"{m.f_low_hz:.4g}-{m.f_high_hz:.4g} Hz but the magnitude mismatch "
                        "there remains: a phase-only effect cannot stand in for a mass or a "
                        "stiffness"
                    )
        reason = self.slope_reason(effect, s)
        if reason:
            return reason
        direct = THROUGH.get(module.stage)
        if direct in s.chi2_by_quantity:
            # the measurement of the part it changes: the part made truer fits it no worse, but
            # for what fitting k more parameters moves (chi-square k, 3 sd above)
            k = s.k - without.k
            worse = s.chi2_by_quantity[direct] - without.chi2_by_quantity[direct]
            if worse > k + 3 * np.sqrt(2 * k):
                return (
                    f"with it the {direct.replace('_', ' ')}, the measurement of the part it "
                    f"changes, is fitted worse than without it (chi-square up by {worse:.0f}): "
                    "it bends that part away from its measurement to absorb mismatches elsewhere"
                )
        rise = self.held_out_change(without, s)
        n_test = sum(self.n_by_quantity.values())
        if rise is not None and rise > CV_TOLERANCE * np.sqrt(2 * n_test):
            return f"its held-out evidence is against it (held-out chi-square rises by {rise:.0f})"
        return ""


def _slopes_agree(one: tuple[float, float], other: tuple[float, float]) -> bool:
    """Return whether two delay estimates ``(tau, sd)`` agree: within 3 sd of their
    difference (noise), or of one sign and within a factor `SLOPE_RATIO` (what the refitted
    base and a slight misfit may bend a true delay by)."""
    (t1, s1), (t2, s2) = one, other
    if abs(t1 - t2) <= 3 * np.hypot(s1, s2):
        return True
    return t1 * t2 > 0 and 1 / SLOPE_RATIO <= t1 / t2 <= SLOPE_RATIO


def search(
    model: Model,
    evidence: Evidence,
    base_values: dict,
    mismatches: Sequence[Mismatch],
    modules: Sequence[ModuleType],
    progress: Progress | None = None,
) -> Search:
    """Search the sets of candidate effects the data support (see the module).

    Parameters
    ----------
    model : Model
        The base model.
    evidence : Evidence
        The measurements.
    base_values : dict
        The calibrated base parameters.
    mismatches : sequence of Mismatch
        The calibrated base's mismatch bands.
    modules : sequence of module
        The candidate extensions.
    progress : callable, optional
        ``progress(fraction, message)``, fractions 0.1-0.95.
    """
    report = progress or (lambda fraction, message: None)
    sr = _Searcher(model, evidence, modules, base_values, mismatches)
    report(0.1, "refitting the base model to all measurements (nested null)")
    null = sr.fit_null()
    sr.base_mismatches += _moved(
        sr.base_mismatches,
        null.remaining,
        [q for q, chi2 in null.chi2_by_quantity.items() if chi2 >= sr.base_chi2[q]],
    )
    rejected: dict[str, str] = {}
    testable, untestable = [], []
    for m in modules:
        if not set(signature(m)) & extensions.at_hand(m, evidence.spectra):
            untestable.append(m.name)
            continue
        sr.identifiable[m.name] = extensions.identifiable(m, evidence.spectra)
        (testable if sr.identifiable[m.name] else untestable).append(m.name)
    current = null
    refused: set[str] = set()
    #: The set each effect was last refused from: it is tried again once the set differs, as
    #: what it was refused for (mismatches carried by the refitted base, a held-out rise) may
    #: belong to an effect the set did not yet hold.
    refused_from: dict[str, tuple[str, ...]] = {}
    ruled_out: set[tuple[str, ...]] = set()
    for step in range(MAX_STEPS):
        if len(current.effects) >= MAX_EFFECTS:
            break
        # an effect can only explain mismatches of the quantities its signature names, or of
        # those that tell it from the base (rule e)
        missed = {
            m.quantity for m in current.remaining if any(m.overlaps(b) for b in sr.base_mismatches)
        }
        pool = [
            e
            for e in testable
            if e not in current.effects
            and refused_from.get(e) != current.effects
            and (set(signature(sr.modules[e])) | sr.told(e, sr.identifiable[e])) & missed
        ]
        if not pool:
            break
        trials = []
        for i, e in enumerate(pool):
            report(0.15 + 0.6 * (step + i / len(pool)) / MAX_STEPS, f"testing {e}")
            trials.append(sr.fit_set((*current.effects, e), current, START_STEPS))
        trials.sort(key=lambda t: bic_difference(current, t))
        trials[:POLISH_BEST] = [sr.polish(t) for t in trials[:POLISH_BEST]]
        trials.sort(key=lambda t: bic_difference(current, t))
        best = None
        for t in trials:
            new = next(e for e in t.effects if e not in current.effects)
            reason = _forward_reason(sr, current, t)
            if reason and not reason.startswith("the information criterion"):
                ruled_out.add(t.effects)  # it fails a rule, not merely the margin
            if best is None and not reason:
                best = t
                continue
            rejected[new] = reason or f"{_added(current, best)} explains the data better"
        if best is None:
            break
        accepted = current
        current = _backward(sr, best)
        # acceptance of every effect of the set; a refused one is removed and the rest checked
        while current.effects:
            reasons = {e: sr.reject(e, current) for e in current.effects}
            bad = [e for e, r in reasons.items() if r]
            if not bad:
                break
            added = [e for e in current.effects if e not in accepted.effects]
            undone = [e for e in bad if e in accepted.effects]
            if added and undone:
                # a later, weaker addition that makes an accepted effect look redundant stands
                # in for what that effect explains: it is refused, not the effect
                for e in added:
                    rejected[e] = (
                        f"with it, {undone[0]} (accepted before it) no longer passes: "
                        f"{reasons[undone[0]]}; it stands in for what {undone[0]} explains"
                    )
                    refused.add(e)
                    refused_from[e] = accepted.effects
                current = accepted
                break
            rejected[bad[0]] = reasons[bad[0]]
            refused.add(bad[0])
            current = sr.without(current, bad[0])
            refused_from[bad[0]] = current.effects
        refused -= set(current.effects)  # refused from another set, accepted in this one
        rejected = {e: r for e, r in rejected.items() if e not in current.effects}
    report(0.88, "fitting the rivals of the chosen effects")
    rivals, replaced = {}, {}
    for e in current.effects:
        notes = []  # the channels rivals took, one at a time: what is left faces its rivals
        while e in current.effects:
            fit = _rival(sr, current, e)
            if fit is None:
                break
            if fit.delta_bic > BIC_MARGIN and fit.replaced:
                # the rival, not those parameters: they are fixed at their null, the rest kept
                notes.append(
                    f"{', '.join(fit.replaced)} fixed at the null: "
                    f"{fit.rival.describe(fit.values)} describes the data better (BIC lower by "
                    f"{fit.delta_bic:.0f}); no candidate describes {fit.rival.title}"
                )
                current = sr.at_null(current, e, fit.replaced)
                reason = sr.reject(e, current)  # what it keeps must stand on its own
                if reason:
                    rejected[e] = f"{'; '.join(notes)}; with them at the null, {reason}"
                    refused.add(e)
                    current = sr.without(current, e)
                continue
            if fit.delta_bic > BIC_MARGIN:  # the rival, not the effect: no set holding it counts
                rejected[e] = (
                    f"{fit.rival.describe(fit.values)} describes the data better (BIC lower by "
                    f"{fit.delta_bic:.0f}): no candidate describes {fit.rival.title}, and {e} "
                    "stood in for it"
                )
                refused.add(e)
                current = sr.without(current, e)
            else:
                rivals[e] = fit
            break
        if notes and e in current.effects:
            replaced[e] = "; ".join(notes)
    report(0.9, "weighing the explanations")
    weights, unknown, implausible, dispersion = _weights(sr, refused, ruled_out)

    def inclusion(e: str) -> float:
        return sum(w for d in (weights, unknown) for s, w in d.items() if e in s)

    # only effects of posterior inclusion probability >= NAMED_INCLUSION
    while current.effects and min(inclusion(e) for e in current.effects) < NAMED_INCLUSION:
        e = min(current.effects, key=inclusion)
        rejected[e] = (
            f"its probability is {inclusion(e):.2f}, below the {NAMED_INCLUSION:.2f} a name "
            "needs: physics outside the candidates, or another set, describes what it removes "
            "about as well"
        )
        current = sr.without(current, e)
    order, ev, explained = _rank(sr, current)
    report(0.93, "weighing the effects away from what stays unexplained")
    support = _support(sr, current, dispersion)
    report(0.94, "polishing the chosen set on every frequency")
    chosen = sr.on_all(current)
    return Search(
        null=null,
        chosen=chosen,
        fits=dict(sr.fits),
        order=order,
        evidence=ev,
        explained=explained,
        rejected={e: r for e, r in rejected.items() if e not in current.effects},
        probability=weights,
        unknown=unknown,
        implausible={e: w for e, w in implausible.items() if w > 1e-3},
        untestable=tuple(untestable),
        worse=tuple(sr.worse(current)),
        dispersion=dispersion,
        support=support,
        rivals={e: f for e, f in rivals.items() if e in current.effects},
        replaced={e: r for e, r in replaced.items() if e in current.effects},
    )


def _moved(
    base: Sequence[Mismatch], remaining: Sequence[Mismatch], bent: Collection[str] = ()
) -> tuple[Mismatch, ...]:
    """Return the bands of the nested null (`remaining`) that are features of the data though
    they overlap no band of the calibrated base (`base`): those of each quantity the base
    misses where the refit to all the data removed every band of the base and left others in
    that same quantity, and fits it better than the base did (not in `bent`). The misfit moved
    within the measurement, it did not go: the refit bent the base over the features it hides,
    and the bands it leaves are what it cannot bend away (a distributed arm: the base's
    apparent-mass phase band at 10-17 Hz refitted away, bands at 20-28 and 40-50 Hz left, the
    apparent mass's chi-square down from the base's). A band of a quantity the base fits, or
    of one the refit fits worse than the base (bent there to absorb another quantity's
    mismatch: a transmissibility of the other sign convention, or a palm adapter in the
    transmissibility test, bends the hand), stays the refit's, as do bands beside one that
    overlaps.
    """
    out: list[Mismatch] = []
    for q in sorted({b.quantity for b in base} - set(bent)):
        left = [m for m in remaining if m.quantity == q]
        if not any(m.overlaps_band(b) for m in left for b in base):
            out += left
    return tuple(out)


def _added(small: SetFit, large: SetFit) -> str:
    return next(e for e in large.effects if e not in small.effects)


def _forward_reason(sr: _Searcher, current: SetFit, t: SetFit) -> str:
    """Return why adding the new effect of `t` to `current` is not supported, or empty."""
    if t.reason:
        return t.reason
    d_bic = bic_difference(current, t)
    if d_bic >= -BIC_MARGIN:
        return f"the information criterion does not support it (delta BIC {d_bic:.1f})"
    if not sr.explained(current, t):
        return f"it explains no mismatch band (although the BIC falls by {-d_bic:.0f})"
    worse = set(sr.worse(t)) - set(sr.worse(sr.fits[()]))
    if worse:
        return f"it fits the {', '.join(sorted(worse))} worse than the calibrated base"
    return ""


def _backward(sr: _Searcher, s: SetFit) -> SetFit:
    """Drop effects of `s` whose removal costs less than `BIC_MARGIN` (one at a time), to a
    plausible smaller set only."""
    while len(s.effects) > 1:
        subs = [sub for sub in (sr.without(s, e) for e in s.effects) if not sub.reason]
        if not subs:
            return s
        cheapest = min(subs, key=lambda sub: -bic_difference(sub, s))
        if -bic_difference(cheapest, s) > BIC_MARGIN:
            return s
        s = cheapest
    return s


def _rank(sr: _Searcher, s: SetFit):
    """Return the chosen effects by importance, their evidence and explained bands."""
    scores, explained = {}, {}
    for e in s.effects:
        without = sr.without(s, e)
        d_bic = bic_difference(without, s)
        k = s.k - without.k
        rise = sr.held_out_change(without, s)
        scores[e] = {
            "delta_bic": float(d_bic),
            "delta_aic": float(
                s.scaled_chi2(s.dispersion) - without.scaled_chi2(s.dispersion) + 2 * k
            ),
            "delta_chi2": float(s.chi2 - without.chi2),
            "held_out_chi2_reduction": None if rise is None else -float(rise),
            "parameters_fitted": k,
        }
        explained[e] = sr.explained_by(e, s)
    order = tuple(sorted(s.effects, key=lambda e: scores[e]["delta_bic"]))
    return order, scores, explained


def _support(sr: _Searcher, s: SetFit, c: dict) -> dict[str, float]:
    """Return ``{effect: probability}`` of each effect of `s` judged on the data away from the
    features `s` leaves unexplained; ``{}`` when it leaves none.

    Physics outside the candidates distorts every fit near its features, and a candidate can
    earn its weight by reshaping them (a resonance or a glove law bent to the flank of a
    feature it does not hold): the weights of `_weights` compare descriptions of the whole
    data, and an effect that removes most of a feature's chi-square wins them although the
    feature is something else. What an effect explains apart from those features is evidence
    that does not depend on what they are: the set and the set without the effect are both
    refitted with the frequencies of every remaining feature left out (each widened by
    `app.diagnose.shapes.MARGIN`, as the shape descriptions are; from the transmissibility,
    those of every quantity, as it combines the hand and the glove frequency by frequency),
    and the effect's probability there is ``1 / (1 + exp(delta_BIC / 2))`` (the two
    hypotheses at even prior odds, chi-square in units of the weights' dispersions `c`). With
    too few frequencies left to refit the set (no more than its free parameters), the data
    cannot speak for it apart from the features: 1/2.
    """
    if not s.effects or not s.remaining:
        return {}
    masks = {}
    for q, spectrum in sr.evidence.spectra.items():
        away, f = sr.masks[q].copy(), spectrum.freq_hz
        # TR = K_g / (K_g + S_hand) at each frequency: a feature of the hand's or the glove's
        # test is in the transmissibility at the same frequencies
        seen = [m for m in s.remaining if m.quantity == q or q == "transmissibility"]
        for union, _ in features(seen):
            away &= (f < union.f_low_hz / MARGIN) | (f > union.f_high_hz * MARGIN)
        masks[q] = away
    points = int(sum(m.sum() for m in masks.values()))
    if points <= s.k:  # too few frequencies left to refit the set there
        return dict.fromkeys(s.effects, 0.5)
    n = sum(len(sr.evidence.spectra[q].parts) * int(m.sum()) for q, m in masks.items())

    def chi2(t: SetFit) -> float:
        f = sr.fit(t.model, [t.values], t.free, masks, POLISH_STEPS)
        r = normalised_residuals(sr.evidence, evaluate(t.model, sr.evidence, f.values))
        return sum(v / c[q] for q, v in _chi2_by_quantity(r, masks).items())

    full = chi2(s)
    out = {}
    for e in s.effects:
        without = sr.without(s, e)
        d_bic = full - chi2(without) + (s.k - without.k) * np.log(n)
        out[e] = float(expit(-d_bic / 2))
    return out


def _rival(sr: _Searcher, s: SetFit, effect: str) -> RivalFit | None:
    """Return the best plausible rival of `effect` fitted in its place in `s`, or None.

    Each rival of the effect's extension is added to the set without the effect (or, for a
    rival that ``replaces`` some of its parameters while others stay free, to the set with
    those at their null) and fitted (that set's free parameters and the rival's) from its fit
    with the rival's grid, and from `s`'s own fit with the rival at its null; BIC with the
    dispersions of the model with more parameters (`bic_difference`, the rival as ``large``).
    A rival with ``optional`` parameters is fitted with them at their null too, and the better
    form counts. A rival fitted outside its plausible range, pinned at a bound, or not physical
    (its ``admissible``), does not count; nor does one whose parameters to replace are not free
    in `s`.
    """
    held = set(s.effects) - {effect}
    rivals = [r for r in getattr(sr.modules[effect], "rivals", ()) if set(r.needs) <= held]
    if not rivals:
        return None
    others = sr.without(s, effect)
    own = set(sr.modules[effect].PARAMETERS)
    best = None
    for rival in rivals:
        replaced = tuple(n for n in rival.replaces if n in s.free)
        if rival.replaces and not replaced:
            continue
        rest = [n for n in s.free if n not in replaced]
        if replaced and own & set(rest):  # in place of those parameters, the rest kept
            null_part = {n: extensions.null(sr.modules[effect])[n] for n in replaced}
            model = rival.apply(s.model)
            values, free = dict(s.values, **null_part), rest
        else:
            replaced, null_part = (), {}
            model = rival.apply(others.model)
            values, free = others.values, list(others.free)
        null = rival.PARAMETERS.defaults()
        base = {n: v for n, v in s.values.items() if n in model.params}
        forms = [list(rival.PARAMETERS)]
        if rival.optional:  # the nested form, the element the data may not see at its null
            forms.append([n for n in rival.PARAMETERS if n not in rival.optional])
        for names in forms:
            grid = {n: v for n, v in rival.grid.items() if n in names}
            starts = [dict(base, **null_part, **null)] + [
                {**values, **null, **dict(zip(grid, point, strict=True))}
                for point in itertools.product(*grid.values())
            ]
            fit = _rival_fit(sr, s, rival, model, starts, [*free, *names], names, replaced)
            if fit is not None and (best is None or fit.delta_bic > best.delta_bic):
                best = fit
    return best


def _rival_fit(
    sr: _Searcher, s: SetFit, rival: extensions.Rival, model: Model, starts, free, names,
    replaced,
) -> RivalFit | None:  # fmt: skip
    """Return the rival fitted from `starts` (`free` parameters, its own `names`) against set
    `s`, or None when it does not count (implausible, pinned, not admissible)."""
    f = sr.fit(model, starts, free, sr.masks, POLISH_STEPS)
    if any(_outside_plausible(rival, f, n) or _pinned(rival, f, n) for n in names):
        return None
    if rival.admissible is not None and rival.admissible(model, sr.freq_hz, f.values):
        return None
    r = normalised_residuals(sr.evidence, evaluate(model, sr.evidence, f.values))
    chi2 = _chi2_by_quantity(r, sr.masks)
    # the dispersions of the model with more parameters, as in `bic_difference` (the rival in
    # the place of `large`): a rival that fits exactly where `s` leaves a smooth misfit is not
    # judged by the dispersions of that misfit
    inflation = correlation_inflation(r, sr.masks)
    own = dispersions(chi2, sr.n_by_quantity, inflation, len(free), f.n_points)
    c = _compared(own, len(free), s)
    ln_n = np.log(s.n)
    score = sum(v / c[q] for q, v in chi2.items())
    return RivalFit(
        rival,
        {n: f.values[n] for n in rival.PARAMETERS},
        s.scaled_chi2(c) + s.k * ln_n - score - len(free) * ln_n,
        replaced,
    )


def _unknown_chi2(sr: _Searcher, s: SetFit) -> tuple[dict, float]:
    """Return ``{quantity: chi-square}`` a description of the remaining mismatches of `s` would
    remove, and its penalty (in BIC units); ``({}, 0)`` when it leaves none on the fitted
    frequencies.

    The mismatch bands are located on the fitted frequencies (where the chi-square is
    counted) and grouped into features (overlapping bands of one quantity,
    `app.diagnose.shapes.features`). Each feature is described the better way by the BIC:
    an offset per band (a band's ``significance`` is ``|z|`` of its mean clipped residual, so
    an offset of that part removes at least ``z**2``, one parameter each), or the simple shape
    that fits it best (a resonance, a gain, a phase slope:
    `app.diagnose.shapes.best_shape_reduction`, its parameters). Each feature pays for its
    parameters (``ln n`` each) and for its selection: it was picked, because it is
    significant, from every band and part of every supplied quantity, so it pays the
    risk-inflation penalty ``2 ln N`` of choosing one of ``N`` candidate regressors (Foster &
    George 1994). What a quantity's description removes is at most its excess over the noise,
    ``chi2_q - n_q``.
    """
    if not s.remaining:
        return {}, 0.0
    ev = sr.evidence
    predicted = evaluate(s.model, ev, s.values)
    found = locate(ev, normalised_residuals(ev, predicted))
    candidates = sum(2 * len(bands(sp.freq_hz)) for sp in ev.spectra.values())
    ln_n, select = np.log(s.n), 2 * np.log(max(candidates, 1))
    described: dict[str, float] = {}
    penalty = 0.0
    for union, group in features(found):
        q = union.quantity
        offsets = sum(float(m.significance**2) for m in group)
        shaped, k_shape = best_shape_reduction(ev, predicted[q], union)
        if k_shape and shaped - k_shape * ln_n > offsets - len(group) * ln_n:
            removed, k = shaped, k_shape
        else:
            removed, k = offsets, len(group)
        described[q] = described.get(q, 0.0) + removed
        penalty += k * ln_n + select
    for q, v in described.items():
        described[q] = min(v, max(s.chi2_by_quantity[q] - s.n_by_quantity[q], 0.0))
    return described, penalty


def _weights(sr: _Searcher, refused: set[str], ruled_out: set) -> tuple[dict, dict, dict, dict]:
    """Return the weights of the hypotheses (see the module) and the dispersions used (of each
    quantity, the smallest of the admissible sets).

    Two hypotheses per admissible set ``S`` (plausible, holding no refused effect, not ruled
    out when it was tried: it explained no band, or fitted a quantity worse than the
    calibrated base): ``S`` is the whole explanation (score ``sum_q chi2_q / c_q + k ln n``),
    and ``S`` with physics outside the candidates, whose mismatches a description absorbs
    (`_unknown_chi2`: ``sum_q (chi2_q - described_q) / c_q + k ln n + penalty``; only when
    ``S`` leaves mismatches).
    The second is what keeps the probabilities honest when the truth is not among the
    candidates: an effect earns its weight only by explaining more, per parameter, than a
    mere description of the mismatches it removes (an offset per band or a simple shape per
    feature, each paying for its selection) would; a candidate that mops up a leftover band
    with one parameter is no likelier than the band being something else. Both are
    quasi-likelihood scores with, for each quantity, the smallest dispersion ``c_q`` of the
    admissible sets (QAIC-style tempering, Burnham & Anderson 2002, section 6.2, per
    quantity: where even the best set misses one measurement, chi-square changes in that
    measurement are worth less, and an effect that only reshapes what stays misfit there earns
    little weight).

    A set refused as implausible only because an effect of it is weaker than plausible (a
    value between its null and its plausible range; holding no refused effect) is no
    explanation, but it measures how well that physics, too weak to be credible, describes
    the data: it is weighed as physics outside the candidates (score
    ``sum_q chi2_q / c_q + k ln n``), whatever rule it had failed when it was tried. A
    candidate that fits as a delay what a tissue layer below its plausible mass fits better
    is then not more likely than physics it cannot name. A set bent to stand in for
    something else (a value beyond its range away from the null, pinned at a bound, refused
    by its extension's ``admissible`` or as an active glove) says nothing of its physics and
    is not weighed.

    Returns
    -------
    complete, unknown : dict
        ``{effects: weight}`` of the two hypotheses (physics outside the candidates
        including the implausible sets); the weights of both sum to 1.
    implausible : dict
        ``{effects: weight}`` of the implausible sets (their share of `unknown`).
    dispersion : dict
        ``{quantity: c_q}``.
    """
    sets = [
        s
        for s in sr.fits.values()
        if not s.reason and not set(s.effects) & refused and s.effects not in ruled_out
    ]
    sets += [sub for s in list(sets) for sub in sr.elements_at_null(s)]
    c = {q: max(min(s.dispersion[q] for s in sets), 1.0) for q in sets[0].chi2_by_quantity}
    scores, keys = [], []
    for s in sets:
        scores.append(s.scaled_chi2(c) + s.k * np.log(s.n))
        keys.append((s.effects, "complete"))
        described, penalty = _unknown_chi2(sr, s)
        if penalty:
            removed = sum(v / c[q] for q, v in described.items())
            scores.append(s.scaled_chi2(c) - removed + s.k * np.log(s.n) + penalty)
            keys.append((s.effects, "outside"))
    for s in sr.fits.values():
        if not s.reason or set(s.effects) & refused:
            continue
        if sr._implausible(s.effects, s.model, s.fitted, weak=True):
            continue  # bent to stand in for something else: it says nothing of that physics
        # weaker than plausible, it is no explanation, but it shows how well physics of that
        # form, too weak to be credible, describes the data: physics outside the candidates
        scores.append(s.scaled_chi2(c) + s.k * np.log(s.n))
        keys.append((s.effects, "implausible"))
    scores = np.array(scores)
    w = np.exp(-(scores - scores.min()) / 2)
    w /= w.sum()
    by_kind: dict[str, dict[tuple[str, ...], float]] = {
        "complete": {},
        "outside": {},
        "implausible": {},
    }
    for (e, kind), x in zip(keys, w, strict=True):  # a set and its submodels: one weight
        by_kind[kind][e] = by_kind[kind].get(e, 0.0) + float(x)
    # an implausible set is a refused fit, an outside one an admissible set's: their keys differ
    unknown = {**by_kind["outside"], **by_kind["implausible"]}
    return by_kind["complete"], unknown, by_kind["implausible"], c

"""The diagnosis: calibrate the base, locate, attribute, search the effects, describe the rest.

Procedure (`diagnose`):

1. **Evidence**: any non-empty subset of apparent mass, dynamic stiffness and transmissibility,
   with noise levels (std, coherence or scatter; a floor for noise-free input) and outliers
   (`app.diagnose.evidence`), and the sanity checks of `app.measure.sanity`: data that fail
   passivity (an impedance given as an apparent mass, the other time convention) get no
   physics named, only their mismatches described.
2. **Calibrate** the base model as the paper does, always from the parameter defaults (or,
   with ``start="current"``, from the given values): the hand to the apparent mass, the glove
   to the dynamic stiffness, each within `band_hz`; what has no measurement of its own (the
   glove without a dynamic stiffness, the hand without an apparent mass) is calibrated to the
   transmissibility in the same band.
3. **Locate** the calibrated base's significant mismatches over the whole supplied range of
   every quantity (`app.diagnose.locate`).
4. **Attribute** a transmissibility error to hand, glove or coupling as far as the supplied
   measurements allow (`app.diagnose.attribute`).
5. **Search** the sets of candidate effects the data support (`app.diagnose.search`: forward
   selection with backward elimination over nested fits, acceptance by signature,
   identifiability, held-out evidence and no quantity worse; BIC-weight probabilities).
6. **Describe** each mismatch that remains with the shape that fits it (`app.diagnose.shapes`),
   and give the verdict (`VERDICTS`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from app.calibrate import DEFAULT_BAND_HZ, calibrate, rms_relative_error
from app.calibrate import GLOVE_FREE as CAL_GLOVE_FREE
from app.calibrate import HAND_FREE as CAL_HAND_FREE
from app.measure.sanity import check as sanity_check
from app.physics import Model, Spectrum, paper_model

from . import extensions
from .attribute import Attribution, attribute
from .evidence import LABELS, MODEL_FUNCTIONS, Evidence, evaluate, gather, normalised_residuals
from .locate import Mismatch, locate
from .noise import NoiseLevel
from .report import explain, to_json
from .search import NAMED_INCLUSION, Search, polish_on, search, signature
from .shapes import Shape, describe_shape, features

__all__ = [
    "GLOVE_FREE",
    "HAND_FREE",
    "STARTS",
    "EXPLAINED_PROBABILITY",
    "PLATEAU_POINTS",
    "VERDICTS",
    "Diagnosis",
    "Effect",
    "Remaining",
    "check_data",
    "diagnose",
    "own_part_mismatches",
    "start_parameters",
    "rms_relative_error",  # the core's one definition (app.calibrate), re-exported
]

#: Hand parameters calibrated to the apparent mass (`app.calibrate.HAND_FREE`: palm and finger
#: masses come from the body mass, as in the paper; freeing them lets the fingers pose as an
#: arm and hides the very effects the diagnosis looks for).
HAND_FREE = CAL_HAND_FREE
#: Glove parameters calibrated to the dynamic stiffness.
GLOVE_FREE = CAL_GLOVE_FREE
#: Multi-start count of the base calibration (`app.calibrate`, fixed seed 0).
CALIBRATION_STARTS = 8
#: Where the base calibration starts: the parameter defaults, or the values given.
STARTS = ("defaults", "current")
#: The verdicts, as docs/diagnosis.md defines them.
VERDICTS = ("no_mismatch", "explained", "partly_explained", "unexplained")
#: Kept apparent-mass frequencies below the wrist resonance that show the low-frequency
#: plateau an arm raises (`_arm_or_tissue`).
PLATEAU_POINTS = 4
#: ``explained`` needs every named effect at least this probable, and at most
#: ``1 - EXPLAINED_PROBABILITY`` of weight on physics outside the candidates or on sets naming
#: an effect the explanation does not (a rival of comparable weight means the data do not
#: decide between different physics: the answer is then partly explained, with its rivals).
EXPLAINED_PROBABILITY = 0.9
#: The description of a mismatch of data that fail the sanity checks (`app.measure.sanity`).
_UNREAD = "not described: the {} fails the sanity checks, so its shape says nothing of the physics"

Progress = Callable[[float, str], None]


@dataclass(frozen=True)
class Effect:
    """One effect of the explanation (an entry of ``left_out``).

    Attributes
    ----------
    effect, title, applies_to : str
        From the extension module.
    explanation : str
        In plain language.
    parameters : dict
        Fitted values of the effect's identifiable parameters.
    fixed : dict
        Parameters not identifiable from the supplied data, at their null.
    ci95 : dict
        95 % intervals ``(low, high)`` of the fitted parameters.
    probability : float
        Posterior probability that the effect belongs to the explanation.
    scores : dict
        ``delta_bic``, ``delta_aic``, ``delta_chi2``, ``held_out_chi2_reduction`` against the
        explanation without it.
    explained : tuple of Mismatch
        The bands that reappear without it.
    """

    effect: str
    title: str
    applies_to: str
    explanation: str
    parameters: dict
    fixed: dict
    ci95: dict
    probability: float
    scores: dict
    explained: tuple[Mismatch, ...]


@dataclass(frozen=True)
class Remaining:
    """A significant mismatch left after the explanation, with its shape."""

    mismatch: Mismatch
    shape: Shape


@dataclass(frozen=True)
class Diagnosis:
    """Everything the diagnosis found, for the JSON object and for plotting.

    Attributes
    ----------
    verdict : str
        One of `VERDICTS`.
    mismatches : tuple of Mismatch
        Significant bands of the calibrated base model, strongest first.
    attribution : Attribution or None
        Transmissibility attribution (None when no transmissibility was supplied).
    left_out : tuple of Effect
        The explanation, most important first; empty when nothing is supported.
    unexplained : tuple of Remaining
        Significant mismatches the improved model still has.
    alternatives : tuple of dict
        ``{"effects", "delta_bic", "probability"}`` of rival explanations.
    rejected : dict
        ``{effect: reason}`` of the effects tested and not in the explanation.
    limitations : tuple of str
        What the supplied measurements cannot tell apart; effects not tested.
    warnings : tuple of str
        About the data (noise floor, outliers).
    improvement : dict
        ``{quantity: (before, after)}`` RMS relative complex error of the calibrated base and
        of the improved model (every effect of `left_out`, refitted together; the base
        refitted when `left_out` is empty).
    measured, base, improved : dict
        ``{quantity: Spectrum}``: as supplied, the calibrated base, the improved model.
    base_params, improved_params : dict
        Parameter values of the two models.
    improved_extensions : tuple of str
        Effect ids of the improved model.
    noise : dict
        ``{quantity: NoiseLevel}`` used to normalise the residuals.
    seconds : float
        Wall time of the diagnosis [s].
    """

    verdict: str
    mismatches: tuple[Mismatch, ...]
    attribution: Attribution | None
    left_out: tuple[Effect, ...]
    unexplained: tuple[Remaining, ...]
    alternatives: tuple[dict, ...]
    rejected: dict
    limitations: tuple[str, ...]
    warnings: tuple[str, ...]
    improvement: dict
    measured: dict
    base: dict
    improved: dict
    base_params: dict
    improved_params: dict
    improved_extensions: tuple[str, ...]
    noise: dict[str, NoiseLevel] = field(repr=False)
    seconds: float = 0.0

    @property
    def measurements(self) -> tuple[str, ...]:
        """The supplied quantities."""
        return tuple(self.measured)

    @property
    def top(self) -> str:
        """Effect id of the most important effect, ``none`` when nothing was left out."""
        return self.left_out[0].effect if self.left_out else "none"

    def to_dict(self) -> dict:
        """Return exactly the diagnosis JSON object, version 2 (`app.diagnose.report.to_json`)."""
        return to_json(self)


def _spectra(model: Model, evidence: Evidence, params: dict) -> dict:
    return {
        q: Spectrum(s.freq_hz, MODEL_FUNCTIONS[q](model, s.freq_hz, params), q, name=model.name)
        for q, s in evidence.spectra.items()
    }


def _check_band(evidence: Evidence, quantity: str, band_hz, free) -> None:
    """Refuse a calibration band holding fewer frequencies of a quantity than the parameters
    calibrated to it (and fewer than 4), naming the quantity, the band and the parameters."""
    lo, hi = band_hz
    s = evidence.spectra[quantity]
    n = int(((s.freq_hz >= lo) & (s.freq_hz <= hi)).sum())
    if n < max(4, len(free)):
        raise ValueError(
            f"{quantity}: {n} frequenc{'y' if n == 1 else 'ies'} in the calibration band "
            f"{lo:g}-{hi:g} Hz (data cover {s.freq_hz[0]:g}-{s.freq_hz[-1]:g} Hz), too few to "
            f"calibrate the {len(free)} "
            f"parameters fitted to it ({', '.join(free)}): supply at least {max(4, len(free))} "
            "frequencies in that band, or choose a band the data cover"
        )


def _calibration_steps(supplied) -> list[tuple[str, tuple[str, ...]]]:
    """Return ``(quantity, parameters calibrated to it)`` in order (module step 2): the hand
    to its apparent mass, the glove to its stiffness, what has no measurement of its own to
    the transmissibility."""
    parts = (("apparent_mass", HAND_FREE), ("dynamic_stiffness", GLOVE_FREE))
    steps = [(q, free) for q, free in parts if q in supplied]
    rest = tuple(n for q, free in parts if q not in supplied for n in free)
    if rest and "transmissibility" in supplied:
        steps.append(("transmissibility", rest))
    return steps


def _check_bands(evidence: Evidence, band_hz) -> None:
    """Refuse, before any fit, a calibration band too sparse for any step (`_check_band`)."""
    for quantity, free in _calibration_steps(evidence.spectra):
        _check_band(evidence, quantity, band_hz, free)


def check_data(
    data: Mapping[str, Spectrum], band_hz: tuple[float, float] = DEFAULT_BAND_HZ
) -> None:
    """Raise ValueError naming what makes `data` undiagnosable before any fit is made: no
    measurement, too few frequencies to estimate a quantity's noise, or a calibration band
    holding too few frequencies for the parameters calibrated to it (a server checks this
    before it starts a job)."""
    _check_bands(gather(data), band_hz)


def _calibrate_base(model: Model, evidence: Evidence, band_hz, params: dict) -> dict:
    """Calibrate the base as the paper does (module step 2), with `app.calibrate`."""
    values = model.resolve(params)
    common = {"band_hz": band_hz, "starts": CALIBRATION_STARTS, "seed": 0, "profile": "none"}
    _check_bands(evidence, band_hz)
    # the hand starts near the defaults; the glove's two starts must agree
    options = {"apparent_mass": {"spread": 0.5}, "dynamic_stiffness": {"agree": 2}}
    for quantity, free in _calibration_steps(evidence.spectra):
        data = {quantity: evidence.spectra[quantity]}
        values = calibrate(
            model, data, free, params=values, **options.get(quantity, {}), **common
        ).values
    return dict(values)


def start_parameters(model: Model, params: Mapping | None, start: str) -> dict:
    """Return the parameters the calibration starts from (module step 2); raise ValueError
    naming a bad `start`, an unknown or bad parameter, or a start outside its bounds."""
    if start not in STARTS:
        raise ValueError(f"start {start!r} is not one of {', '.join(STARTS)}")
    given = dict(params or {})
    model.resolve(given)  # refuse unknown or bad parameters, naming them
    if start == "current":
        # the calibration starts inside its bounds: a start outside them is refused here,
        # naming the parameter, rather than failing inside the fit
        for name in HAND_FREE + GLOVE_FREE:
            if name in given:
                lo, hi = model.params[name].bounds
                if not lo <= given[name] <= hi:
                    raise ValueError(
                        f"parameter {name} = {given[name]:g}: outside its bounds {lo:g}-{hi:g} "
                        "(start 'current' starts the calibration from it)"
                    )
        return given
    return {k: v for k, v in given.items() if k not in HAND_FREE + GLOVE_FREE}


def _limitations(supplied: set[str]) -> list[str]:
    """Return what the supplied measurements cannot tell apart, in words."""
    out = []
    if "transmissibility" not in supplied:
        out.append(
            "No transmissibility: effects of the coupling between glove and hand (a mass between "
            "them, a glove compressed differently in the transmissibility test) and of the "
            "transmissibility channel are invisible, and no error can be attributed to hand, "
            "glove or coupling."
        )
    if "dynamic_stiffness" not in supplied:
        out.append(
            "No dynamic stiffness: the glove cannot be calibrated on its own"
            + (
                "; it is calibrated to the transmissibility, which therefore cannot separate the "
                "hand from the glove, nor glove effects from coupling effects."
                if "transmissibility" in supplied
                else ", and glove effects are invisible."
            )
        )
    if "apparent_mass" not in supplied:
        out.append(
            "No apparent mass: the hand cannot be calibrated on its own"
            + (
                "; it is calibrated to the transmissibility, so hand effects are seen only "
                "through it and cannot be told apart from glove effects there."
                if "transmissibility" in supplied
                else ", and hand effects are invisible."
            )
        )
    return out


def _shapes(evidence: Evidence, predicted: dict, remaining) -> list[tuple[Mismatch, Shape]]:
    """Return each remaining band with its shape; overlapping bands of one quantity (the
    magnitude and phase of one feature) are described together, over their union."""
    shapes = {}
    for union, g in features(remaining):
        shape = describe_shape(evidence, predicted[union.quantity], union)
        shapes.update({m: shape for m in g})
    return [(m, shapes[m]) for m in remaining]


def own_part_mismatches(
    model: Model, evidence: Evidence, base_params: dict
) -> tuple[Mismatch, ...]:
    """Return the mismatches of each part's own measurement (the hand's apparent mass, the
    glove's dynamic stiffness) with that part refitted to it alone over its whole range, from
    the calibrated base (`base_params`): what a measurement holds that its own part cannot fit.

    The calibrated base is fitted in the calibration band: outside it, where the hand's
    grounding (k2, c2) is not identified in band, it misses its own measurement although the
    part refitted over the whole range fits it (a band below 20 Hz of the model's own apparent
    mass).
    """
    out: list[Mismatch] = []
    for quantity, free in (("apparent_mass", HAND_FREE), ("dynamic_stiffness", GLOVE_FREE)):
        if quantity not in evidence.spectra:
            continue
        alone = Evidence(
            {quantity: evidence.spectra[quantity]},
            {quantity: evidence.noise[quantity]},
            {quantity: evidence.keep[quantity]},
        )
        values = polish_on(model, alone, free, base_params).values
        out += locate(alone, normalised_residuals(alone, evaluate(model, alone, values)))
    return tuple(out)


def _of_the_data(remaining, mismatches, limitations: list[str]) -> tuple[Mismatch, ...]:
    """Return the remaining bands that are features of the data, saying what the rest are.

    The base refitted to every quantity at once (and a set refitted with it) may bend one part
    to absorb another quantity's mismatch: the hand, to make up for a misread
    transmissibility, then misses an apparent mass that its own refit fits. A remaining band
    that overlaps no band of `mismatches` (the calibrated base's in the transmissibility, and
    in a part's own measurement those of that part refitted to it alone,
    `own_part_mismatches`) is that refit's, not the data's, and is not described as an
    unexplained feature of that quantity, unless no other band remains (then the tension
    between the quantities is itself what is unexplained).
    """
    kept = tuple(m for m in remaining if any(m.overlaps_band(b) for b in mismatches))
    if not kept:
        return tuple(remaining)
    bent = sorted({m.quantity for m in remaining if m not in kept})
    if bent:
        limitations.append(
            "Refitted to all the data, the model also misses the "
            + ", ".join(LABELS[q] for q in bent)
            + " in bands where the calibrated base fits them: the refit bends the model there "
            "to absorb the other mismatches, so those bands are not described as features of "
            "the data."
        )
    return kept


def _alternatives(result: Search, sets: Sequence[tuple[str, ...]] | None = None) -> list[dict]:
    """Return up to three rival sets, most probable first (or the given `sets`), with their BIC
    change against the null (the dispersion of the probabilities)."""
    if sets is None:
        sets = sorted(
            (s for s in result.probability if s != result.chosen.effects and s),
            key=lambda s: (-result.probability[s], s),
        )[:3]
    return [
        {"effects": list(s), "delta_bic": result.delta_bic(s), "probability": result.probability[s]}
        for s in sets
    ]


def _undecided(result: Search, limitations: list[str]) -> bool:
    """Return whether the probabilities leave the explanation in doubt (`EXPLAINED_PROBABILITY`),
    saying why in `limitations`."""
    doubt = 1.0 - EXPLAINED_PROBABILITY
    weak = [e for e in result.order if result.effect_probability(e) < EXPLAINED_PROBABILITY]
    unknown, rivals = result.unknown_probability, result.rival_probability()
    if weak:
        limitations.append(
            "The data do not decide on "
            + ", ".join(f"{e} (probability {result.effect_probability(e):.2f})" for e in weak)
            + "."
        )
    inside = [e for e in result.order if result.support.get(e, 1.0) < 0.5]
    if inside:
        limitations.append(
            "What "
            + ", ".join(inside)
            + " explains lies within the features that stay unexplained: the data away from "
            "them do not speak for it, so it cannot be told from the physics that shapes them "
            "(at best even odds)."
        )
    if unknown > doubt:
        limitations.append(
            f"With probability {unknown:.2f} the data hold physics outside the candidates "
            "(the mismatches are as well described without the effects that would remove them)."
        )
    implausible = sorted(result.implausible.items(), key=lambda item: -item[1])
    if sum(w for _, w in implausible) > doubt:
        limitations.append(
            "Fits refused only as weaker than plausible describe the data better: "
            + "; ".join(
                f"{' + '.join(e)} (weight {w:.2f}; {result.fits[e].reason})"
                for e, w in implausible[:3]
            )
            + ". That physics may be present, too weak to be named."
        )
    if rivals > doubt and not result.order:
        limitations.append(_split(result))
    elif rivals > doubt:
        limitations.append(
            f"Explanations naming other physics weigh {rivals:.2f} in all (see the alternatives)."
        )
    return bool(weak) or unknown > doubt or rivals > doubt


def _split(result: Search) -> str:
    """Say which candidate sets carry the weight when none is named, and why none is."""
    weight = {s: w for s, w in result.set_weights().items() if s}
    best = sorted(weight.items(), key=lambda item: -item[1])[:3]
    listed = "; ".join(f"{' + '.join(s)} (probability {w:.2f})" for s, w in best if w >= 0.01)
    if all(w < NAMED_INCLUSION for _, w in best):
        return (
            "Candidates describe what the base misses, but the data do not decide between them: "
            f"{listed}. None reaches the {NAMED_INCLUSION:.2f} a name needs, so none is named "
            "(see the alternatives)."
        )
    return (
        f"Sets of candidates weigh {sum(weight.values()):.2f} against the base alone: {listed}; "
        "each failed an acceptance rule (see rejected), so none is named."
    )


def _arm_or_tissue(result: Search, evidence: Evidence, limitations: list[str]) -> bool:
    """Return whether an arm and a tissue layer cannot be told apart by the data, saying so.

    An arm (a mass behind the wrist spring) moves with the palm below the wrist resonance
    ``f_w = sqrt(k_arm / m_arm) / (2 pi)`` and raises the low-frequency plateau of the apparent
    mass (``M_ap -> m_ts + m1 + m2 + m_arm`` as ``f -> 0`` in the grounded limit); a tissue layer
    adds a resonance at high frequency and leaves that plateau unchanged. Only an apparent mass
    supplied below the wrist resonance (at least `PLATEAU_POINTS` kept frequencies below
    ``f_w``, where the arm moves with the palm and adds ``m_arm / (1 - (f / f_w)^2)``) shows
    the plateau; without it both fit the band above through the refitted hand, and the choice
    rests on the shape of that band alone (the stated probabilities), which an arm or a tissue
    built unlike the candidates reshapes: the probabilities are kept (that shape does speak,
    docs/diagnosis.md), and the verdict says the plateau is missing.
    Applies when one of them is named and the other was fitted (``f_w`` from the best plausible
    fit that holds the arm; with none, the arm was ruled out and there is nothing to confuse).
    """
    named = set(result.order) & {"arm_inertia", "tissue_layer"}
    arms = [f for e, f in result.fits.items() if "arm_inertia" in e and f.n and not f.reason]
    if len(named) != 1 or not arms or not any("tissue_layer" in e for e in result.fits):
        return False
    arm = min(arms, key=lambda f: f.chi2).values
    if arm["m_arm"] <= 0:
        return False
    f_w = float(np.sqrt(arm["k_arm"] / arm["m_arm"]) / (2 * np.pi))
    am = evidence.spectra.get("apparent_mass")
    below = 0 if am is None else int(np.sum(am.freq_hz[evidence.keep["apparent_mass"]] < f_w))
    if below >= PLATEAU_POINTS:
        return False
    limitations.append(
        ("No apparent mass was supplied" if am is None else "The apparent mass is not supplied")
        + f" below the wrist resonance (about {f_w:.3g} Hz), where an arm raises the "
        "low-frequency mass and a tissue layer does not: which of an arm and a tissue layer it "
        "is rests on the shape above that frequency alone (see the alternatives); measure the "
        "apparent mass down to a few hertz to tell them apart."
    )
    return True


def _heaviest(result: Search, keep) -> tuple[float, tuple[str, ...]]:
    """Return ``(weight, effects)`` of the heaviest weighed set for which `keep` is true, or
    ``(0.0, ())`` when there is none."""
    sets = [(w, s) for s, w in result.probability.items() if keep(s)]
    return max(sets) if sets else (0.0, ())


def _delay_or_fixture_mass(result: Search, limitations: list[str]) -> None:
    """Say why a delay in the stiffness channel and fixture mass in its rig are not told apart.

    A Kelvin-Voigt glove measured through a channel delayed by ``tau`` reads ``K e^{-i omega
    tau} = k4 + omega^2 c4 tau + i omega (c4 - k4 tau) + O((omega tau)^2)``: to first order in
    ``omega tau`` a fixture mass ``m_uk = -c4 tau`` (``K - omega^2 m_uk``) with the glove's
    damping shifted by ``-k4 tau``, which the refitted ``c4`` takes up. Where the data hold both
    at real weight (each set at least ``1 - EXPLAINED_PROBABILITY``, the same other effects),
    the choice rests on the higher-order terms, which grow where ``omega tau`` nears 1.
    """
    doubt = 1.0 - EXPLAINED_PROBABILITY
    w_d, delay = _heaviest(result, lambda s: "tau_ks" in result.fits[s].free)
    w_m, mass = _heaviest(result, lambda s: "m_uk" in result.fits[s].free)
    if min(w_d, w_m) < doubt or set(delay) - {"sensor_delay"} != set(mass) - {"uncancelled_mass"}:
        return
    d = result.fits[delay].values
    tau, c4 = d["tau_ks"], d["c4"]
    if tau == 0:
        return
    f_half = 0.5 / (2 * np.pi * abs(tau))
    limitations.append(
        "A delay in the glove dynamic-stiffness channel and fixture mass left in its rig change "
        "a Kelvin-Voigt glove alike: K e^(-i omega tau) = k4 + omega^2 c4 tau + i omega (c4 - "
        "k4 tau) to first order in omega tau, a fixture mass of -c4 tau with the glove's damping "
        f"shifted (here tau_ks = {tau * 1e6:.3g} us with c4 = {c4:.3g} N*s/m gives "
        f"{-c4 * tau * 1e3:.3g} g; the fitted m_uk is {result.fits[mass].values['m_uk'] * 1e3:.3g} "
        f"g). They part only where omega tau is no longer small (0.5 at {f_half:.3g} Hz): "
        "measure the stiffness to higher frequency, or a rigid calibration mass in the same "
        "rig, to tell them apart."
    )


def _delay_or_seismic_resonance(result: Search, limitations: list[str]) -> dict[str, float]:
    """Say when a named delay is the low-frequency lag of a named resonance's seismic form;
    return ``{effect: largest probability}`` for the delay then (1/2: the data do not decide).

    ``sensor_resonance`` is a mounted transducer, ``(1 + i f / (Q f_r)) / (1 - (f / f_r)^2 + i
    f / (Q f_r))``. A seismic transducer's own response (its mass moving relative to its
    base), ``1 / (1 - (f / f_r)^2 + i f / (Q f_r))``, is that times ``1 / (1 + i f / (Q
    f_r))``, which below the resonance is the delay ``1 / (2 pi Q f_r)`` (magnitude within
    ``(f / (Q f_r))^2 / 2``). A delay named in the resonance's channel, of the sign of its side
    (a lag for a transducer in the ratio's numerator, a lead in its denominator) and of a size
    that a Q in the candidate's range gives (within a factor 2 of the fitted Q when that Q is
    fitted), is that form as well as a filter or a sampling skew.
    """
    if not {"sensor_delay", "sensor_resonance"} <= set(result.order):
        return {}
    delay, resonance = (extensions.get(e) for e in ("sensor_delay", "sensor_resonance"))
    chosen = result.chosen
    for quantity, tau_name in delay.CHANNELS.items():
        t_name, q_name = resonance.CHANNELS[quantity]
        if tau_name not in chosen.free or t_name not in chosen.free:
            continue
        tau, t_res = chosen.values[tau_name], chosen.values[t_name]
        if tau == 0 or np.sign(tau) != np.sign(t_res):
            continue
        q_implied = abs(t_res) / (2 * np.pi * abs(tau))
        lo, hi = resonance.PARAMETERS[q_name].bounds
        q_fit = chosen.values[q_name] if q_name in chosen.free else None
        if not lo <= q_implied <= hi or (q_fit is not None and not 0.5 <= q_implied / q_fit <= 2):
            continue
        fitted = f" (fitted Q {q_fit:.3g})" if q_fit is not None else " (its Q is not resolved)"
        limitations.append(
            f"The delay in the {LABELS[quantity]} channel ({tau_name} = {tau * 1e6:.3g} us) is "
            "also the lag of the resonance there in a seismic transducer's form, 1 / (1 - "
            f"(f/f_r)^2 + i f/(Q f_r)), at f_r = {1 / abs(t_res):.4g} Hz with Q = "
            f"{q_implied:.3g}{fitted}: the seismic mass moving relative to its base, not a "
            "filter. The candidate resonance is the mounted form, (1 + i f/(Q f_r)) / (1 - "
            "(f/f_r)^2 + i f/(Q f_r)), and below the resonance the two differ by that delay: "
            "the data do not tell them apart. The transducer's calibrated phase response, or a "
            "measurement above its resonance, would."
        )
        return {"sensor_delay": 0.5}
    return {}


def _relaxation_or_high_pass(result: Search, evidence: Evidence, limitations: list[str]) -> bool:
    """Return whether a named glove relaxation lies below every supplied glove frequency, saying
    that its tail is also a high-pass filter of the measurement chain.

    A Maxwell branch ``k_mx x / (1 + x)`` (``x = i f / f_mx``) seen only above ``f_mx`` is
    ``k_mx (1 - 1/x + 1/x^2 ...)``: the glove ``K = k4 + k_mx`` with a loss ``K f_c / f``
    falling with frequency, ``f_c = f_mx k_mx / K``. A first-order high-pass in a channel of the
    stiffness rig (an AC-coupled force or charge amplifier, corner ``f_c``) gives ``K x_c / (1
    + x_c) = K (1 - 1/x_c + ...)``, the same to first order: the data hold only the tail, and
    tell a foam that relaxes below the band from a measurement chain that cuts off there only
    through the higher-order terms.
    """
    if "glove_viscoelasticity" not in result.order or "k_mx" not in result.chosen.free:
        return False
    # named, the candidate was testable: one of the quantities of its signature is supplied
    glove = [q for q in ("dynamic_stiffness", "transmissibility") if q in evidence.spectra]
    lowest = min(float(evidence.spectra[q].freq_hz[evidence.keep[q]].min()) for q in glove)
    v = result.chosen.values
    if v["k_mx"] <= 0 or v["f_mx"] >= lowest:
        return False
    f_c = v["f_mx"] * v["k_mx"] / (v["k4"] + v["k_mx"])
    limitations.append(
        f"The glove relaxation named lies below the lowest frequency supplied (f_mx = "
        f"{v['f_mx']:.3g} Hz, data from {lowest:.3g} Hz): only its tail is measured, a loss "
        "falling as 1/f, which a first-order high-pass in the measurement chain (an AC-coupled "
        f"force or charge amplifier with a corner near {f_c:.2g} Hz) gives as well. Check the "
        "amplifiers' low cut-off, or measure the glove below that frequency, to tell them apart."
    )
    return True


def _phase_unseen(result: Search, evidence: Evidence, limitations: list[str]) -> bool:
    """Return whether a named effect changes a phase in every supplied quantity of its
    signature that came without one, saying so.

    An effect is told from other physics by all it changes, magnitude and phase (its
    ``signature``; a channel-wise effect's, on the channels it has free). Where every supplied
    quantity it changes lacks the phase that the effect also changes there, only its moduli are
    seen: physics outside the candidates, or another candidate, whose moduli agree but whose
    phases would not, is not ruled out (with all three quantities as moduli, the benchmark's
    stiffness dip was named a tissue layer, a weak tissue layer a palm adapter). The effect may
    be named, never confirmed: the verdict is at most ``partly_explained``.
    """
    unseen = []
    for e in result.order:
        sig = signature(extensions.get(e), result.chosen.free)
        seen = [q for q in sig if q in evidence.spectra]
        if seen and all(not set(sig[q]) <= set(evidence.spectra[q].parts) for q in seen):
            unseen.append((e, seen))
    for e, seen in unseen:
        limitations.append(
            f"{e} changes the phase of the {' and '.join(LABELS[q] for q in seen)} as well as "
            "the modulus, and no phase of it was supplied: the moduli it explains do not rule "
            "out other physics with the same moduli. A measurement with its phase would confirm "
            "it."
        )
    return bool(unseen)


def _preload_or_stiffness_gain(result: Search, limitations: list[str]) -> None:
    """Say that a named glove preload with equal factors is also a gain error of the stiffness.

    ``glove_preload`` with ``preload_k = preload_c = s`` scales the whole glove law of the
    transmissibility test by ``s``; a dynamic stiffness measured ``g = 1 / s`` times the glove's
    (a force or motion transducer's sensitivity, or the specimen's contact area in the
    mechanical-impedance method, off by that factor) gives the same data exactly: the glove
    calibrated to it is ``g K``, and the transmissibility test sees ``K``. Where the glove is
    much softer than the hand, ``TR = s K / (s K + S) ~ s K / S``: nearly a transmissibility
    read ``s`` times (an accelerometer's sensitivity). The two factors count as equal when
    their 95 % intervals overlap.
    """
    if "glove_preload" not in result.order:
        return
    chosen = result.chosen
    ci = chosen.ci95()
    k, c = chosen.values["preload_k"], chosen.values["preload_c"]
    (k_lo, k_hi), (c_lo, c_hi) = ci.get("preload_k", (k, k)), ci.get("preload_c", (c, c))
    if k_lo > c_hi or c_lo > k_hi:
        return
    s = 0.5 * (k + c)
    limitations.append(
        f"glove_preload scales the glove's storage and loss stiffness alike here (preload_k = "
        f"{k:.3g} [{k_lo:.3g}, {k_hi:.3g}], preload_c = {c:.3g} [{c_lo:.3g}, {c_hi:.3g}]): that "
        f"is also exactly a dynamic stiffness measured x{1 / s:.3g} of the glove's, as a force or "
        "motion transducer sensitivity, or the specimen's contact area, off by that factor would "
        "give; and, above the glove-on-hand resonance, where the glove is much softer than the "
        f"hand (TR = s K / (s K + S) ~ s K / S), nearly a transmissibility read x{s:.3g} (a "
        "palm-adapter or handle accelerometer's sensitivity off by that factor). Check both "
        "rigs' calibration (a rigid mass of known weight in the stiffness rig, the two "
        "accelerometers side by side) before reading this as the glove compressed differently."
    )


def _rivalled(result: Search, limitations: list[str]) -> bool:
    """Return whether a rival of a chosen effect leaves it in doubt (its capped probability
    below `EXPLAINED_PROBABILITY`), saying what the rival is (`app.diagnose.search._rival`)."""
    doubtful = False
    for e, fit in result.rivals.items():
        p = fit.cap
        if p >= EXPLAINED_PROBABILITY:
            continue
        doubtful = True
        limitations.append(
            f"The data cannot tell {e} from {fit.rival.title}: {fit.rival.describe(fit.values)} "
            f"fits them about as well (probability of {e} against it {p:.2f}). No candidate "
            f"describes it. {fit.rival.advice}"
        )
    return doubtful


def diagnose(
    data: Mapping[str, Spectrum],
    model: Model | None = None,
    progress: Progress | None = None,
    band_hz: tuple[float, float] = (20.0, 200.0),
    params: Mapping[str, float] | None = None,
    effects: Sequence[str] | None = None,
    start: str = "defaults",
) -> Diagnosis:
    """Find what the base model leaves out of the measured spectra, add it and refit.

    Parameters
    ----------
    data : mapping
        ``{quantity: Spectrum}``: any non-empty subset of ``apparent_mass``,
        ``dynamic_stiffness`` and ``transmissibility``.
    model : Model, optional
        The base model; default the paper's (`app.physics.paper_model`).
    progress : callable, optional
        ``progress(fraction, message)`` called as the work proceeds.
    band_hz : (float, float)
        Calibration band of the base model [Hz] (the paper's 20-200 Hz).
    params : mapping, optional
        Values of the fixed parameters (``Mt`` [kg], the body mass, sets the palm and finger
        masses ``m1``, ``m2`` by the paper's rule); with ``start="current"`` also the start of
        the calibrated ones.
    effects : sequence of str, optional
        Candidate effect ids to test; default every extension.
    start : str
        ``defaults`` (the calibration starts from the parameter defaults, whatever `params`
        gives for the calibrated parameters: the same data give the same diagnosis) or
        ``current`` (it starts from `params`).

    Returns
    -------
    Diagnosis
    """
    t0 = time.perf_counter()
    report = progress or (lambda fraction, message: None)
    model = model or paper_model()
    evidence = gather(data)
    start_params = start_parameters(model, params, start)
    modules = (
        extensions.discover() if effects is None else tuple(extensions.get(e) for e in effects)
    )
    findings = [f for q, sp in evidence.spectra.items() for f in sanity_check(q, sp)]
    insane = [f for f in findings if not f.passed and f.check != "coherence"]
    warnings = list(evidence.warnings) + [f.message for f in findings if not f.passed]
    report(0.0, "calibrating the base model")
    base_params = _calibrate_base(model, evidence, band_hz, start_params)
    base_pred = evaluate(model, evidence, base_params)
    mismatches = locate(evidence, normalised_residuals(evidence, base_pred))
    tr_mismatch = any(m.quantity == "transmissibility" for m in mismatches)
    attribution = attribute(evidence, model, base_params, tr_mismatch)
    limitations = _limitations(set(evidence.spectra))
    before = {q: rms_relative_error(evidence.spectra[q], v) for q, v in base_pred.items()}
    left_out: list[Effect] = []
    remaining: tuple[Mismatch, ...] = ()
    alternatives: list[dict] = []
    rejected: dict = {}
    worse: tuple[str, ...] = ()
    undecided = False
    improved_model, improved_params = model, base_params
    if mismatches and insane:
        remaining = mismatches
        limitations.append(
            "The data fail the sanity checks ("
            + "; ".join(f.message for f in insane)
            + "): no physics is named for them until that is resolved."
        )
    elif mismatches:
        result = search(model, evidence, base_params, mismatches, modules, report)
        chosen = result.chosen
        improved_model, improved_params = chosen.model, chosen.values
        remaining = chosen.remaining
        rejected = dict(result.rejected)
        worse = result.worse
        if worse:
            limitations.append(
                "The improved model fits the "
                + ", ".join(LABELS[q] for q in worse)
                + " worse than the calibrated base beyond the noise."
            )
        alternatives = _alternatives(result)
        undecided = _undecided(result, limitations)
        if _arm_or_tissue(result, evidence, limitations):
            undecided = True
            rival = ({"arm_inertia", "tissue_layer"} - set(result.order)).pop()
            if not any(rival in a["effects"] for a in alternatives):
                _, heaviest = _heaviest(result, lambda s: rival in s)
                alternatives += _alternatives(result, [heaviest] if heaviest else [])
        _delay_or_fixture_mass(result, limitations)
        undecided = _rivalled(result, limitations) or undecided
        caps = _delay_or_seismic_resonance(result, limitations)
        undecided = undecided or bool(caps)
        _preload_or_stiffness_gain(result, limitations)
        undecided = _relaxation_or_high_pass(result, evidence, limitations) or undecided
        undecided = _phase_unseen(result, evidence, limitations) or undecided
        for e, reason in result.replaced.items():
            limitations.append(f"{e}: {reason}.")
        ci95 = chosen.ci95() if result.order else {}
        for e in result.order:
            module = extensions.get(e)
            left_out.append(
                Effect(
                    effect=e,
                    title=module.title,
                    applies_to=module.applies_to,
                    explanation="",
                    parameters={n: chosen.values[n] for n in module.PARAMETERS if n in chosen.free},
                    fixed={n: chosen.values[n] for n in module.PARAMETERS if n in chosen.fixed},
                    ci95={n: ci95[n] for n in module.PARAMETERS if n in chosen.free},
                    probability=min(result.effect_probability(e), caps.get(e, 1.0)),
                    scores=result.evidence[e],
                    explained=result.explained[e],
                )
            )
        left_out = [
            Effect(**{**vars(x), "explanation": explain(x, extensions.get(x.effect))})
            for x in left_out
        ]
        if any(x.scores["held_out_chi2_reduction"] is None for x in left_out):
            limitations.append(
                "Too few frequencies for the held-out check (two-fold cross-validation over "
                "interleaved bands needs each half to hold as many frequencies as the model has "
                "free parameters): the effects named rest on the information criterion and the "
                "other acceptance rules alone."
            )
        if result.untestable:
            limitations.append(
                "Not tested, as they change none of the supplied measurements: "
                + ", ".join(result.untestable)
                + "."
            )
    improved_pred = evaluate(improved_model, evidence, improved_params)
    if remaining:
        own = own_part_mismatches(model, evidence, base_params)
        reference = [*(m for m in mismatches if m.quantity == "transmissibility"), *own]
        remaining = _of_the_data(remaining, reference, limitations)
    unread = {f.quantity for f in insane}  # a shape read off misread data says nothing
    unexplained = tuple(
        Remaining(m, Shape("other", _UNREAD.format(LABELS[m.quantity]), {}))
        if m.quantity in unread
        else Remaining(m, shape)
        for m, shape in _shapes(evidence, improved_pred, remaining)
    )
    if not mismatches:
        verdict = "no_mismatch"
    elif left_out:
        decided = not unexplained and not worse and not undecided
        verdict = "explained" if decided else "partly_explained"
    elif not unexplained:
        verdict = "no_mismatch"
        limitations.append(
            f"The base calibrated in {band_hz[0]:g}-{band_hz[1]:g} Hz misses the data outside "
            "that band, but refitted over the whole supplied range it fits every measurement "
            "within its noise: no physics is missing."
        )
    else:
        verdict = "unexplained"
    report(1.0, "done")
    return Diagnosis(
        verdict=verdict,
        mismatches=mismatches,
        attribution=attribution,
        left_out=tuple(left_out),
        unexplained=unexplained,
        alternatives=tuple(alternatives),
        rejected=rejected,
        limitations=tuple(limitations),
        warnings=tuple(warnings),
        improvement={
            q: (before[q], rms_relative_error(evidence.spectra[q], improved_pred[q]))
            for q in before
        },
        measured=dict(evidence.spectra),
        base=_spectra(model, evidence, base_params),
        improved=_spectra(improved_model, evidence, improved_params),
        base_params=base_params,
        improved_params=dict(improved_params),
        improved_extensions=improved_model.extensions,
        noise=dict(evidence.noise),
        seconds=time.perf_counter() - t0,
    )

"""Attribute a transmissibility error to the hand model, the glove model or their coupling.

The modelled transmissibility is ``TR = K_g / (K_g - omega^2 M_ap)`` with the model's apparent
mass ``M_ap`` and glove stiffness ``K_g``. Substituting measured for modelled parts gives three
more predictions of the measured transmissibility:

- measured apparent mass with the modelled glove (a correct hand removes a hand error),
- the modelled hand with the measured glove stiffness (removes a glove error),
- both measured: the mechanical-impedance model (removes both; what is left is the coupling
  itself, e.g. a mass between glove and palm, or the transmissibility measurement chain).

Only the substitutions the supplied data allow are made (without a measured apparent mass there
is no ``measured_hand`` prediction, without a dynamic stiffness no ``measured_glove``, and the
impedance prediction needs both). Each is scored by its mean squared normalised residual
against the measured transmissibility,
normalised by the noise of the measured transmissibility plus that of the measured apparent
mass and stiffness propagated through the impedance form (``d ln TR = (1 - TR)(d ln K_g -
d ln M_ap)``), the same for all four so that the scores compare. The verdict is ``none`` when
the model's transmissibility has no significant mismatch, ``coupling`` when the mechanical-impedance
prediction keeps more than half of the model's excess error, otherwise ``hand`` or ``glove``,
whichever substitution removes more of it. With only one substitution possible, its part is
named when it removes more than half of the excess error, and ``none`` (not attributable from
these data) otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.physics import Model, common_grid, interpolate

from .evidence import MODEL_FUNCTIONS, Evidence

__all__ = ["Attribution", "attribute", "log_noise", "phased_parts"]


@dataclass(frozen=True)
class Attribution:
    """Verdict and the scores behind it.

    Attributes
    ----------
    verdict : str
        ``hand``, ``glove``, ``coupling`` or ``none``.
    excess : dict
        Mean squared normalised residual minus 1 (0 or less = within noise) of the transmissibility
        predicted by ``model`` (modelled hand and glove), ``measured_hand``,
        ``measured_glove`` and ``impedance`` (both measured).
    f_low_hz, f_high_hz : float
        The frequency range compared [Hz] (where all three measurements overlap).
    """

    verdict: str
    excess: dict
    f_low_hz: float
    f_high_hz: float


def log_noise(evidence: Evidence, q: str, f: np.ndarray) -> np.ndarray:
    """Return the complex log-noise variance of quantity `q` (``sd(ln|.|)^2 + sd(phase)^2``)
    interpolated onto `f` [Hz] in log frequency."""
    s, n = evidence.spectra[q], evidence.noise[q]
    x = np.log(s.freq_hz)
    phase = n.phase**2 if s.phase_known else 0.0  # a modulus alone carries no phase noise
    return np.interp(np.log(f), x, n.magnitude**2 + phase)


def phased_parts(evidence: Evidence) -> list[str]:
    """Return the supplied parts' measurements (apparent mass, dynamic stiffness) that carry
    their phase: only those can stand in for the model's part in ``TR = K / (K - w^2 M)``."""
    return [
        q
        for q in ("apparent_mass", "dynamic_stiffness")
        if q in evidence.spectra and evidence.spectra[q].phase_known
    ]


def attribute(
    evidence: Evidence, model: Model, params: dict, mismatched: bool
) -> Attribution | None:
    """Return the attribution of the transmissibility error, None without a measured TR.

    Parameters
    ----------
    evidence : Evidence
        Measurements (apparent mass, dynamic stiffness, transmissibility) and noise.
    model : Model
        The calibrated base model.
    params : dict
        Its parameters.
    mismatched : bool
        Whether the model's transmissibility has significant mismatches (else ``none``).
    """
    if "transmissibility" not in evidence.spectra:
        return None
    tr = evidence.spectra["transmissibility"]
    parts = phased_parts(evidence)
    others = [evidence.spectra[q] for q in parts]
    try:
        f = common_grid(tr, *others)
    except ValueError:
        return Attribution("none", {}, np.nan, np.nan)
    w2 = (2 * np.pi * f) ** 2
    m_mod = MODEL_FUNCTIONS["apparent_mass"](model, f, params)
    k_mod = MODEL_FUNCTIONS["dynamic_stiffness"](model, f, params)
    m_meas = k_meas = None
    variance = log_noise(evidence, "transmissibility", f)
    predictions = {"model": MODEL_FUNCTIONS["transmissibility"](model, f, params)}
    if "apparent_mass" in parts:
        m_meas = interpolate(evidence.spectra["apparent_mass"], f).values
        predictions["measured_hand"] = k_mod / (k_mod - w2 * m_meas)
    if "dynamic_stiffness" in parts:
        k_meas = interpolate(evidence.spectra["dynamic_stiffness"], f).values
        predictions["measured_glove"] = k_meas / (k_meas - w2 * m_mod)
    if m_meas is not None and k_meas is not None:
        predictions["impedance"] = k_meas / (k_meas - w2 * m_meas)
    # one variance for all (that of the most measured prediction), so the scores compare
    last = list(predictions.values())[-1]
    for q in parts:
        variance = variance + np.abs(1 - last) ** 2 * log_noise(evidence, q, f)
    tr_meas = interpolate(tr, f).values
    excess = {}
    for key, pred in predictions.items():
        r2 = np.abs(np.log(tr.as_measured(pred) / tr_meas)) ** 2 / variance
        excess[key] = float(np.mean(r2)) - 1
    e = excess["model"]
    if not mismatched or len(predictions) == 1:
        verdict = "none"
    elif "impedance" in excess:
        if e > 0 and excess["impedance"] > 0.5 * e:
            verdict = "coupling"
        elif excess["measured_hand"] <= excess["measured_glove"]:
            verdict = "hand"
        else:
            verdict = "glove"
    else:
        key = "measured_hand" if "measured_hand" in excess else "measured_glove"
        verdict = (
            ("hand" if key == "measured_hand" else "glove") if excess[key] < 0.5 * e else "none"
        )
    return Attribution(verdict, excess, float(f[0]), float(f[-1]))

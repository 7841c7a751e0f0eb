"""Sanity checks of measured spectra before any model is blamed: passivity, coherence, causes.

Passivity under GloveLab's time convention e^(+i omega t). A driving point absorbs the mean
power P = 1/2 Re(F conj(v)) >= 0. With x the displacement, v = i omega x, F = K x:
P = 1/2 omega Im(K) |x|^2, so a passive dynamic stiffness has Im K >= 0 (the loss stiffness;
for a Kelvin-Voigt glove Im K = omega c4). The apparent mass M = F / a with a = -omega^2 x is
M = -K / omega^2, so Im M = -Im K / omega^2 <= 0: its phase lies in [-180 deg, 0 deg]. Checked
numerically on the paper's model (Table 2): the phase of M_ap runs from -0.1 deg at 2 Hz to
-112 deg, never above 0 (``tests/measure/test_sanity.py``).

What breaking it in most points usually means, and the signature used to tell the causes apart:

- impedance given as apparent mass: Z = i omega M, so the phase is shifted by +90 deg into
  [-90 deg, 90 deg] (Re Z >= 0) and the magnitude grows by omega relative to the mass;
  Z / (i omega) is then a passive mass of plausible size.
- mobility given as apparent mass: Y = 1 / (i omega M), phase -90 deg - phase(M), also in
  [-90 deg, 90 deg]; 1 / (i omega Y) is the plausible mass.
- the other time convention (e^(-i omega t)): the conjugate, phase in [0, 180 deg]. Conjugation
  breaks causality: the phase then runs against the Bode gain-phase relation of the magnitude
  (driving-point functions are minimum phase), which tells it from
- channels swapped (a / F given for F / a): 1 / M, phase also in [0, 180 deg], but causal: the
  phase follows the Bode relation.

A coherence below the threshold marks its bins unreliable. The findings warn; they never refuse.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import spence

from app.physics import Spectrum

from .frf import low_coherence_bands

__all__ = ["COHERENCE_THRESHOLD", "MOST", "PHASE_TOLERANCE_DEG", "SanityFinding", "check"]

#: Coherence below which a bin is unreliable.
COHERENCE_THRESHOLD = 0.9
#: Fraction of points failing above which a likely cause is named.
MOST = 0.5
#: Phase past the passive range tolerated as noise [deg] (besides 2 std of the value).
PHASE_TOLERANCE_DEG = 5.0
#: Fraction failing tolerated as noise before a check fails.
_NOISE_FRACTION = 0.1
#: Width of the log-frequency bins the Bode relation is evaluated on [1] (about 9 per octave).
_BIN = 0.08
#: Plausible size of a measured apparent mass (hand, arm, fixture) [kg].
_PLAUSIBLE_KG = (1e-3, 1e2)


@dataclass(frozen=True)
class SanityFinding:
    """The outcome of one sanity check on one spectrum.

    Attributes
    ----------
    check : str
        ``passive_phase`` (apparent mass phase in [-180, 0] deg), ``loss_stiffness``
        (Im K >= 0) or ``coherence``.
    quantity : str
        The quantity checked.
    passed : bool
        True when at most 10 % of the points fail (noise); for coherence, when no bin is
        below the threshold.
    fraction_failing : float
        Fraction of the points that fail [1].
    likely_cause : str or None
        When most points fail: ``impedance``, ``mobility``, ``convention``,
        ``swapped_channels``, ``low_coherence`` or ``unknown``; else None.
    message : str
        One sentence for a person: what failed, where, and what it likely means.
    bands_hz : tuple of (float, float)
        Contiguous frequency runs that fail ``(f_first, f_last)`` [Hz].
    """

    check: str
    quantity: str
    passed: bool
    fraction_failing: float
    likely_cause: str | None
    message: str
    bands_hz: tuple[tuple[float, float], ...] = ()


def _runs(freq_hz: np.ndarray, bad: np.ndarray) -> tuple[tuple[float, float], ...]:
    """Return the contiguous runs of `bad` as ``(f_first, f_last)`` [Hz]."""
    edges = np.diff(np.concatenate([[0], bad.astype(int), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return tuple((float(freq_hz[a]), float(freq_hz[b])) for a, b in zip(starts, stops, strict=True))


def _chi2(x: np.ndarray) -> np.ndarray:
    """Return ``int_a^inf ln coth(u/2) du`` at ``a = -ln x``: Li2(x) - Li2(-x) (Legendre chi)."""
    return spence(1 - x) - spence(1 + x)


def bode_phase_deg(freq_hz: np.ndarray, magnitude: np.ndarray) -> np.ndarray:
    """Return the minimum-phase phase implied by a magnitude (Bode gain-phase relation) [deg].

    phi(w0) = (1/pi) int (d ln|H| / du) ln coth(|u|/2) du, u = ln(w / w0), integrated cell by
    cell exactly for a piecewise-constant slope, with the end slopes extended to 0 and infinity.
    A truncated band makes it approximate (tens of degrees near the ends); it serves to tell a
    causal response from a conjugated one, whose phase runs the other way.
    """
    u_all = np.log(freq_hz)
    log_mag = np.log(np.maximum(magnitude, np.finfo(float).tiny))
    # average ln|H| in bins of 1/20 of a natural-log unit: noise must not enter as a slope
    index = np.floor((u_all - u_all[0]) / _BIN).astype(int)
    counts = np.bincount(index)
    keep = counts > 0
    u = np.bincount(index, u_all)[keep] / counts[keep]
    if u.size < 3:
        return np.zeros_like(u_all)
    slope = np.gradient(np.bincount(index, log_mag)[keep] / counts[keep], u)
    edges = np.concatenate([[u[0]], (u[1:] + u[:-1]) / 2, [u[-1]]])
    a = edges[None, :] - u[:, None]
    antiderivative = np.sign(a) * (np.pi**2 / 4 - _chi2(np.exp(-np.abs(a))))
    cells = np.diff(antiderivative, axis=1)
    tails = slope[0] * _chi2(np.exp(-(u - u[0]))) + slope[-1] * _chi2(np.exp(-(u[-1] - u)))
    return np.interp(u_all, u, np.rad2deg((cells @ slope + tails) / np.pi))


def _causal_misfit(freq_hz: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """Return the median misfit [deg] of the phase to the Bode phase and to its negative."""
    pred = bode_phase_deg(freq_hz, np.abs(values))
    phase = np.angle(values, deg=True)

    def wrap(x):
        return np.abs((x + 180.0) % 360.0 - 180.0)

    return float(np.median(wrap(phase - pred))), float(np.median(wrap(phase + pred)))


def _tolerance(spectrum: Spectrum) -> np.ndarray:
    tol = np.sin(np.deg2rad(PHASE_TOLERANCE_DEG)) * np.abs(spectrum.values)
    return tol if spectrum.std is None else np.maximum(tol, 2 * spectrum.std)


def _plausible(mass: np.ndarray) -> bool:
    med = float(np.median(np.abs(mass)))
    return _PLAUSIBLE_KG[0] <= med <= _PLAUSIBLE_KG[1]


def _mass_cause(spectrum: Spectrum) -> tuple[str, str]:
    """Return the likely cause of an apparent mass that is mostly not passive, and why.

    Each reading of the values (as an impedance, a mobility, the inverse 1/M) is scored by the
    fraction of points it makes passive, then by a plausible size (1 g to 100 kg), then by a
    phase near 0 at the lowest frequency (the static limit of an apparent mass is a positive
    mass). The conjugate (the other time convention) makes exactly the points passive that the
    inverse does; the Bode relation decides between them.
    """
    f, v = spectrum.freq_hz, spectrum.values
    iw = 2j * np.pi * f
    tol_rel = np.sin(np.deg2rad(PHASE_TOLERANCE_DEG))
    candidates = {"impedance": v / iw, "mobility": 1 / (iw * v), "swapped_channels": 1 / v}

    def score(key):
        m = candidates[key]
        passing = float(np.mean(m.imag <= tol_rel * np.abs(m)))
        return round(passing, 2), _plausible(m), -abs(float(np.angle(m[0])))

    cause = max(candidates, key=score)
    passing = score(cause)[0]
    misfit, conj_misfit = _causal_misfit(f, v)
    if (cause == "swapped_channels" and conj_misfit < misfit) or conj_misfit < 0.5 * misfit:
        return "convention", (
            "the phase runs against the Bode gain-phase relation of the magnitude (misfit "
            f"{conj_misfit:.0f} deg conjugated, {misfit:.0f} deg as given): the values look "
            "conjugated, i.e. given under exp(-iwt) (--convention minus or a "
            "'# convention: exp(-iwt)' line)"
        )
    if passing < 0.9:
        return "unknown", (
            "neither an impedance, a mobility, the inverse nor the conjugate reading makes it "
            f"passive (best: {cause.replace('_', ' ')}, {passing:.0%} of the points)"
        )
    if cause == "swapped_channels":
        return cause, (
            "the phase lies in [0, 180] deg but follows the Bode relation of the magnitude "
            "(causal), as the inverse 1/M (acceleration over force: input and output channels "
            "swapped) does"
        )
    mass = candidates[cause]
    formula = "Z/(i omega)" if cause == "impedance" else "1/(i omega Y)"
    unit = "N*s/m" if cause == "impedance" else "m/(N*s)"
    article = "an" if cause == "impedance" else "a"
    return cause, (
        f"read as {article} {cause} (--from {cause} or a column unit ({unit})) it converts with "
        f"M = {formula} to an apparent mass passive at {passing:.0%} of the points, of median "
        f"{np.median(np.abs(mass)):.3g} kg"
    )


def _stiffness_cause(spectrum: Spectrum) -> tuple[str, str]:
    misfit, conj_misfit = _causal_misfit(spectrum.freq_hz, spectrum.values)
    if conj_misfit < misfit:
        return "convention", (
            "the phase runs against the Bode gain-phase relation of the magnitude: the values "
            "look conjugated, i.e. given under exp(-iwt) (--convention minus)"
        )
    return "swapped_channels", (
        "the response is causal but its loss is negative, as the compliance 1/K (displacement "
        "over force: channels swapped) shows"
    )


def _passivity(spectrum: Spectrum) -> SanityFinding:
    f, v = spectrum.freq_hz, spectrum.values
    tol = _tolerance(spectrum)
    if spectrum.quantity == "apparent_mass":
        check, bad = "passive_phase", v.imag > tol
        what = (
            "the phase is above 0 deg (outside [-180, 0] deg, where a passive apparent mass lies)"
        )
    else:
        check, bad = "loss_stiffness", v.imag < -tol
        what = "the loss stiffness Im K is negative (a passive material has Im K >= 0)"
    fraction = float(np.mean(bad))
    bands = _runs(f, bad)
    passed = fraction <= _NOISE_FRACTION
    cause = None
    name = spectrum.name or spectrum.quantity
    if passed:
        message = f"{name}: passive under exp(+iwt) ({fraction:.0%} of the points outside, noise)"
    else:
        message = f"{name}: {what} at {fraction:.0%} of the points"
        if fraction > MOST:
            cause, why = (
                _mass_cause(spectrum)
                if spectrum.quantity == "apparent_mass"
                else _stiffness_cause(spectrum)
            )
            message += f"; likely cause: {cause.replace('_', ' ')}: {why}"
        else:
            spans = ", ".join(f"{a:g}-{b:g} Hz" for a, b in bands[:4])
            message += f" ({spans}): noise, a fixture resonance or bad mass cancellation there"
    return SanityFinding(check, spectrum.quantity, passed, fraction, cause, message, bands)


def _coherence(spectrum: Spectrum, threshold: float) -> SanityFinding:
    f, coh = spectrum.freq_hz, spectrum.coherence
    bad = coh < threshold
    fraction = float(np.mean(bad))
    bands = low_coherence_bands(f, coh, threshold)
    name = spectrum.name or spectrum.quantity
    if not bands:
        message = f"{name}: coherence at least {threshold:g} at every frequency"
    else:
        spans = ", ".join(f"{a:g}-{b:g} Hz" for a, b in bands[:6])
        more = f" and {len(bands) - 6} more" if len(bands) > 6 else ""
        message = (
            f"{name}: coherence below {threshold:g} at {fraction:.0%} of the points "
            f"({spans}{more}): those bands are unreliable"
        )
    cause = "low_coherence" if fraction > MOST else None
    if cause:
        message += (
            "; likely cause: little excitation or a noisy channel over most of the band, "
            "or a non-linear response"
        )
    return SanityFinding("coherence", spectrum.quantity, not bands, fraction, cause, message, bands)


def check(
    quantity: str, spectrum: Spectrum, *, coherence_threshold: float = COHERENCE_THRESHOLD
) -> tuple[SanityFinding, ...]:
    """Check a measured spectrum for passivity and coherence; return the findings.

    Parameters
    ----------
    quantity : str
        ``apparent_mass`` (phase in [-180, 0] deg), ``dynamic_stiffness`` (Im K >= 0) or
        ``transmissibility`` (no passivity bound on its phase; coherence only).
    spectrum : Spectrum
        The measured values under e^(+i omega t).
    coherence_threshold : float
        Coherence below which a bin is unreliable.

    Returns
    -------
    tuple of SanityFinding
        One finding per check that applies (passivity, when the spectrum has a phase;
        coherence when it has one).
        A finding with ``passed`` False should be shown as a warning; ``likely_cause`` is set
        when most points fail.
    """
    if quantity != spectrum.quantity:
        raise ValueError(f"spectrum holds {spectrum.quantity}, not {quantity}")
    findings = []
    if quantity in ("apparent_mass", "dynamic_stiffness") and spectrum.phase_known:
        findings.append(_passivity(spectrum))  # (a magnitude-only spectrum has no phase to check)
    if spectrum.coherence is not None:
        findings.append(_coherence(spectrum, coherence_threshold))
    return tuple(findings)

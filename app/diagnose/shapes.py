"""Describe the shape of a mismatch nothing known explains: a resonance, a gain, a phase slope.

The ratio ``y = measured / model`` over the band (widened by `MARGIN` on each side, outlying
points left out) is fitted with three simple shapes, each by weighted least squares on the
log-domain residual normalised by the noise (magnitude and phase separately):

``gain``
    ``ln y = a + i b``: a constant gain (and phase) offset, 2 parameters.
``phase_slope``
    ``ln y = a + i (b - omega tau)``: a phase growing linearly with frequency, the signature of a
    time delay ``tau``, 3 parameters.
``resonance``
    ``y = c0 + c1 f^2 / (f_r^2 - f^2 + i f f_r / Q)``: a second-order resonance at ``f_r`` with
    quality factor ``Q`` (a transducer mounting resonance has ``c0 = c1 = 1``; a mode the model
    lacks adds to it), 6 parameters; ``(f_r, Q)`` on a grid, ``c0, c1`` linear for each, the
    whole grid solved in one batched call.

The shape with the lowest BIC is reported when it removes at least `EXPLAINED_SHARE` of the
band's excess chi-square (over its expectation under noise); otherwise the shape is ``other``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .evidence import LABELS, Evidence
from .locate import Mismatch

__all__ = [
    "EXPLAINED_SHARE",
    "MARGIN",
    "Shape",
    "best_shape_reduction",
    "describe_shape",
    "features",
]

#: Factor by which the band is widened on each side for the shape fit.
MARGIN = 2 ** (1 / 6)
#: Share of the excess chi-square a shape must remove to be named.
EXPLAINED_SHARE = 0.6
#: Grids of the resonance's frequency (relative to the band) and quality factor.
_FR_POINTS = 32
_Q_VALUES = np.geomspace(0.5, 50.0, 12)


@dataclass(frozen=True)
class Shape:
    """The shape of one remaining mismatch.

    Attributes
    ----------
    shape : str
        ``resonance``, ``gain``, ``phase_slope`` or ``other``.
    description : str
        In words, with the fitted numbers.
    values : dict
        The fitted numbers (``f_r_hz``, ``q``; ``gain``, ``phase_deg``; ``delay_s``).
    """

    shape: str
    description: str
    values: dict


def _chi2(log_ratio: np.ndarray, sm: np.ndarray, sp: np.ndarray) -> np.ndarray:
    return np.sum((log_ratio.real / sm) ** 2 + (log_ratio.imag / sp) ** 2, axis=-1)


def _gain(r, omega, sm, sp):
    """Return the fitted ``ln y`` of a constant offset, and its numbers."""
    wm, wp = 1 / sm**2, 1 / sp**2
    a = np.sum(wm * r.real) / np.sum(wm)
    b = np.sum(wp * r.imag) / np.sum(wp) if np.any(wp) else 0.0  # no phase: none fitted
    return np.full(r.shape, a + 1j * b), {"gain": float(np.expm1(a)), "phase_deg": np.rad2deg(b)}


def _slope(r, omega, sm, sp):
    """Return the fitted ``ln y`` of a constant gain and a linear phase, and the delay."""
    wm = 1 / sm**2
    a = np.sum(wm * r.real) / np.sum(wm)
    design = np.column_stack([np.ones_like(omega), -omega]) / sp[:, None]
    (b, tau), *_ = np.linalg.lstsq(design, r.imag / sp, rcond=None)
    return a + 1j * (b - omega * tau), {"delay_s": float(tau)}


def _resonance(y, f, lo, hi, sm, sp):
    """Return the fitted ``ln y`` of the best resonance on the ``(f_r, Q)`` grid, its numbers."""
    fr = np.geomspace(lo / MARGIN**2, hi * MARGIN**3, _FR_POINTS)
    fr, q = (a.reshape(-1) for a in np.meshgrid(fr, _Q_VALUES, indexing="ij"))
    g = f**2 / (fr[:, None] ** 2 - f**2 + 1j * f * fr[:, None] / q[:, None])  # (G, n)
    # (c0 + c1 g - y) / y ~ ln(yhat / y): linear in (c0, c1), rows weighted by the noise
    cols = np.stack([np.broadcast_to(1 / y, g.shape), g / y], axis=-1)  # (G, n, 2)
    rows = np.concatenate(
        [
            np.concatenate([cols.real, -cols.imag], axis=-1) / sm[:, None],
            np.concatenate([cols.imag, cols.real], axis=-1) / sp[:, None],
        ],
        axis=1,
    )  # (G, 2n, 4): real unknowns (Re c0, Re c1, Im c0, Im c1)
    rhs = np.concatenate([1 / sm, np.zeros_like(sp)])
    lhs = np.einsum("gki,gkj->gij", rows, rows) + 1e-12 * np.eye(4)
    c = np.linalg.solve(lhs, np.einsum("gki,k->gi", rows, rhs)[..., None])[..., 0]
    c0, c1 = c[:, 0] + 1j * c[:, 2], c[:, 1] + 1j * c[:, 3]
    yhat = c0[:, None] + c1[:, None] * g
    with np.errstate(divide="ignore", invalid="ignore"):
        log_ratio = np.log(yhat / y)  # fitted minus measured, in the log domain
    cost = np.where(np.all(np.isfinite(log_ratio), axis=-1), _chi2(log_ratio, sm, sp), np.inf)
    k = int(np.argmin(cost))
    return np.log(y) + log_ratio[k], {"f_r_hz": float(fr[k]), "q": float(q[k])}


def features(mismatches) -> list[tuple[Mismatch, list[Mismatch]]]:
    """Return ``(union, bands)`` per feature: overlapping bands of one quantity (the magnitude
    and phase of one feature) together, the union spanning them with the most significant
    band's other fields."""
    groups: list[list[Mismatch]] = []
    for m in sorted(mismatches, key=lambda m: (m.quantity, m.f_low_hz)):
        g = groups[-1] if groups else None
        if g and g[0].quantity == m.quantity and m.f_low_hz <= max(x.f_high_hz for x in g):
            g.append(m)
        else:
            groups.append([m])
    return [
        (
            replace(
                max(g, key=lambda m: m.significance),
                f_low_hz=min(m.f_low_hz for m in g),
                f_high_hz=max(m.f_high_hz for m in g),
            ),
            g,
        )
        for g in groups
    ]


def _band(evidence: Evidence, predicted: np.ndarray, mismatch: Mismatch):
    """Return the band's frequencies, ratio measured / model and noise (outliers left out); a
    magnitude-only spectrum's ratio of moduli, with an infinite phase noise (no phase to fit)."""
    q = mismatch.quantity
    s, noise = evidence.spectra[q], evidence.noise[q]
    lo, hi = mismatch.f_low_hz, mismatch.f_high_hz
    inside = (s.freq_hz >= lo / MARGIN) & (s.freq_hz <= hi * MARGIN) & evidence.keep[q]
    f, y = s.freq_hz[inside], s.values[inside] / s.as_measured(predicted[inside])
    sp = noise.phase[inside] if s.phase_known else np.full(f.size, np.inf)
    return f, y, noise.magnitude[inside], sp


def _observations(evidence: Evidence, mismatch: Mismatch, f: np.ndarray) -> int:
    """Return the real observations of the band's frequencies `f` (one each without phase)."""
    return len(evidence.spectra[mismatch.quantity].parts) * f.size


def _fits(f, y, lo, hi, sm, sp) -> tuple[float, dict]:
    """Return the band's chi-square and ``{shape: (fitted ln y, numbers, parameters)}``."""
    r = np.log(y)  # measured over model
    omega = 2 * np.pi * f
    fits = {
        "gain": (*_gain(r, omega, sm, sp), 2),
        "phase_slope": (*_slope(r, omega, sm, sp), 3),
        "resonance": (*_resonance(y, f, lo, hi, sm, sp), 6),
    }
    return float(_chi2(r, sm, sp)), fits


def best_shape_reduction(
    evidence: Evidence, predicted: np.ndarray, mismatch: Mismatch
) -> tuple[float, int]:
    """Return the chi-square that the BIC-best simple shape removes over the band (widened by
    `MARGIN`), and its number of parameters; ``(0, 0)`` for a band too short to fit.

    What physics outside the candidates, shaped like a resonance, a gain or a phase slope
    there, would explain of a remaining mismatch (`app.diagnose.search`)."""
    f, y, sm, sp = _band(evidence, predicted, mismatch)
    if f.size < 8:
        return 0.0, 0
    chi2_0, fits = _fits(f, y, mismatch.f_low_hz, mismatch.f_high_hz, sm, sp)
    r, n = np.log(y), _observations(evidence, mismatch, f)
    bic = {k: float(_chi2(fit - r, sm, sp)) + m * np.log(n) for k, (fit, _, m) in fits.items()}
    best = min(bic, key=bic.get)
    return max(chi2_0 - float(_chi2(fits[best][0] - r, sm, sp)), 0.0), fits[best][2]


def describe_shape(evidence: Evidence, predicted: np.ndarray, mismatch: Mismatch) -> Shape:
    """Return the shape of a remaining mismatch of a model's `predicted` values.

    Parameters
    ----------
    evidence : Evidence
        The measurements.
    predicted : ndarray
        The model's values on the grid of ``mismatch.quantity`` [its unit], complex.
    mismatch : Mismatch
        The band to describe.
    """
    lo, hi = mismatch.f_low_hz, mismatch.f_high_hz
    f, y, sm, sp = _band(evidence, predicted, mismatch)
    label, band = LABELS[mismatch.quantity], f"{lo:.4g}-{hi:.4g} Hz"
    r = np.log(y)  # measured over model
    other = Shape(
        "other",
        f"a {mismatch.kind.replace('_', ' ')} mismatch in the {label} at {band} that no simple "
        "shape (a resonance, a gain offset, a phase slope) describes",
        {},
    )
    if f.size < 8:
        return other
    n = _observations(evidence, mismatch, f)
    chi2_0, fits = _fits(f, y, lo, hi, sm, sp)
    bic = {k: float(_chi2(fit - r, sm, sp)) + m * np.log(n) for k, (fit, _, m) in fits.items()}
    best = min(bic, key=bic.get)
    reduction = chi2_0 - float(_chi2(fits[best][0] - r, sm, sp))
    if reduction < EXPLAINED_SHARE * max(chi2_0 - n, 0.0) or reduction <= 0:
        return other
    v = fits[best][1]
    if best == "resonance":
        text = f"a resonance near {v['f_r_hz']:.3g} Hz (Q about {v['q']:.2g}) in the {label}"
    elif best == "gain":
        phase = (
            f" (phase offset {v['phase_deg']:+.2g} deg)"
            if evidence.spectra[mismatch.quantity].phase_known
            else ""
        )
        text = (
            f"a gain offset in the {label} at {band}: the measurement is "
            f"{100 * abs(v['gain']):.2g} % {'above' if v['gain'] > 0 else 'below'} the model"
            + phase
        )
    else:
        lag = "lags" if v["delay_s"] > 0 else "leads"
        text = (
            f"a phase slope in the {label} at {band}: the measured phase {lag} the model's "
            f"as a time delay of {1e3 * abs(v['delay_s']):.2g} ms would"
        )
    return Shape(best, text, v)

"""Noise levels of measured spectra: from ``std``, from ``coherence``, or from the data's scatter.

Residuals are taken in the log domain, ``log(model / measured) = d ln|.| + i d phase``: the real
part is the relative magnitude error, the imaginary part the phase error [rad]. Each part is
normalised by its own noise level, per frequency. A magnitude-only spectrum (``phase_known``
false) has a magnitude level only: its ``std`` is the modulus's (``std / |measured|``, not shared
over two parts), its phase level is the floor's and says nothing (no phase residual is formed),
and neither the floor warning nor the rounding bound looks at a phase it does not have.

Sources, in order of preference:

``std``
    A ``std`` column (standard deviation of the complex value, circular noise): the relative
    noise of each part is ``std / (|measured| sqrt 2)``. A std taken from a few repeats scatters
    itself (from 3 repeats, one value in ten is below a third of the true one), and a point
    whose std is chance-low reads as a many-sigma mismatch: on a spectrum of more than
    `LOCAL_WINDOW` frequencies a level below `STD_CHANCE_LOW` of the running median of its
    `LOCAL_WINDOW` neighbours is raised to that median (a smooth std column, divided by a
    measured magnitude that carries 3-8 % noise, is unchanged; a high value is kept). The
    column is then checked against the data: when the scatter (below) with the std column's
    shape is more than `STD_UNDERSTATED` times the column, in either part, that part's level is
    scaled up to the scatter and a warning names the factor (a standard error given for a
    standard deviation, or a std of fewer repeats than the spectrum averages).
``coherence``
    A ``coherence`` column (ordinary coherence ``gamma^2``): Bendat & Piersol's random error
    (*Random Data*, 4th ed., eq. 9.90) ``eps = sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d))`` is
    both the relative magnitude noise and the phase noise [rad]. With ``meta["n_averages"]``
    (``n_d``) it is checked as a std column is (a coherence estimate scatters too, and
    overlapping segments are not independent averages); without, the shape
    ``sqrt(1 - gamma^2) / |gamma|`` sets how the noise varies with frequency and its scale is
    estimated from the scatter (below).
``estimated``
    The scatter of the data about a smooth curve: the fourth divided difference of
    ``log(values)`` (log modulus and unwrapped phase, separately) over five neighbouring
    frequencies annihilates any cubic, so on a grid fine enough to resolve the resonances it is
    pure noise, with variance ``sum(w^2 sigma^2)`` for the difference weights ``w``. The scale
    is the median absolute difference (times 1.4826), robust to the few differences that
    straddle a sharp resonance or an outlier. It is taken locally (running median over
    `LOCAL_WINDOW` differences) so that noise growing with frequency is followed, and never
    below `GLOBAL_SHARE` of the whole-spectrum level (a local dip in the scatter is more often
    chance than quiet data).

A **noise floor** (`FLOOR_MAGNITUDE`, `FLOOR_PHASE`) bounds every level from below: noise-free
input (a curve computed from a published model, or digitised from a figure, whose scatter is the
digitising precision) would otherwise give residuals of thousands of standard deviations for
differences nobody could measure. When the floor governs most of a spectrum a warning names it.

**Rounding** (`rounding`): values copied from a table or written with few digits are quantised,
and their error is the rounding's, not the scatter's: on a smooth curve neighbouring points
round alike, so the fourth differences see less than the rounding puts in each point. Where
(nearly) every value of a representation is a whole number of one step (the magnitude to
``N`` significant digits or to fixed decimals, the real and imaginary parts to fixed decimals,
the phase to a step in degrees), the rounding error, uniform over the step, has the standard
deviation ``step / sqrt(12)`` (relative to the magnitude for the magnitude, the real and
imaginary parts; in radians for the phase), and it bounds that part's level from below like the
floor. Where it governs a share of the spectrum a warning names it.

**Outliers**: a point whose value departs from the smooth curve through its six neighbours
(a least-squares cubic in log frequency, the point itself left out) by more than
`OUTLIER_SD` noise standard deviations, in magnitude or phase, and more than any point within
three of it, is flagged; at most
`OUTLIER_SHARE` of the points are (the largest departures), so that a sharp feature is never
dropped wholesale. Flagged points take no part in the location of mismatches or in any fit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter

from app.calibrate import NOISE_FLOOR_MAGNITUDE, NOISE_FLOOR_PHASE_RAD
from app.physics import Spectrum

__all__ = [
    "FLOOR_MAGNITUDE",
    "FLOOR_PHASE",
    "NoiseLevel",
    "estimate_noise",
    "noise_level",
    "outliers",
    "rounding",
]

#: Floor of the relative magnitude noise [1] (0.5 %: the precision of a careful digitisation;
#: the calibration's noise objective uses the same).
FLOOR_MAGNITUDE = NOISE_FLOOR_MAGNITUDE
#: Floor of the phase noise [rad] (0.3 deg).
FLOOR_PHASE = NOISE_FLOOR_PHASE_RAD
#: Differences in the running median of the local noise estimate.
LOCAL_WINDOW = 41
#: The local estimate is never below this share of the whole-spectrum estimate.
GLOBAL_SHARE = 0.8
#: Departure [noise sd] from the leave-one-out local cubic that flags an outlier.
OUTLIER_SD = 8.0
#: Largest share of a spectrum's points flagged as outliers.
OUTLIER_SHARE = 0.03
#: A std value below this share of its neighbours' median is chance-low: raised to it.
STD_CHANCE_LOW = 0.6
#: A std column this many times below the data's scatter is scaled up to it (above the
#: sqrt(2) by which a circular std understates a part that carries all the noise).
STD_UNDERSTATED = 2.0
#: What stated the noise, and why it may be below the scatter (the warning's words).
_UNDERSTATED = {
    "std": (
        "the std column",
        "a standard error given for a standard deviation, or a std of fewer repeats than the "
        "spectrum averages",
    ),
    "coherence": (
        "the noise its coherence and number of averages give",
        "overlapping segments counted as independent averages, or fewer averages than stated",
    ),
}
#: A spectrum whose level is at the floor on more than this share of points gets a warning.
_FLOOR_WARN_SHARE = 0.5
#: Share of a representation's values that must be whole numbers of one step for it to count
#: as rounded (a few hand-edited or unrounded values allowed).
ROUNDED_SHARE = 0.95
#: A spectrum whose level is its rounding's on more than this share of points gets a warning.
_ROUNDING_WARN_SHARE = 0.1
#: Significant digits and step exponents tried (steps 1, 2 and 5 times a power of ten).
_DIGITS = range(1, 9)
_STEPS = np.array([m * 10.0**e for e in range(-9, 4) for m in (1.0, 2.0, 5.0)])


@dataclass(frozen=True)
class NoiseLevel:
    """Relative noise of one spectrum, per frequency.

    Attributes
    ----------
    magnitude : ndarray
        Standard deviation of ``ln|values|`` [1] (relative magnitude noise).
    phase : ndarray
        Standard deviation of the phase [rad].
    source : str
        ``std``, ``coherence`` or ``estimated``.
    floored : float
        Share of the points whose level is the noise floor (in either part) [1].
    understated : float
        Factor by which the stated noise (a ``std`` column, or a coherence with its number of
        averages) was below the data's scatter and scaled up (1: not).
    rounding : str
        How the values are rounded (`rounding`), where the rounding error sets the level at
        more than a tenth of the points; empty otherwise.
    """

    magnitude: np.ndarray
    phase: np.ndarray
    source: str
    floored: float = 0.0
    understated: float = 1.0
    rounding: str = ""

    def warning(self, label: str) -> str:
        """Return the warning for spectrum `label` (the std column scaled up, the floor acting
        on most of it), empty when neither applies."""
        if self.understated > 1.0:
            stated, why = _UNDERSTATED[self.source]
            return (
                f"{label}: {stated} is {self.understated:.2g} times smaller than the scatter of "
                f"the data ({why}?); the noise is scaled up by that factor"
            )
        if self.rounding:
            return (
                f"{label}: {self.rounding}; the rounding error (uniform over the step) bounds "
                "the noise from below there, so a mismatch smaller than the rounding is not "
                "read as physics"
            )
        if self.floored <= _FLOOR_WARN_SHARE:
            return ""
        return (
            f"{label}: the noise is below the noise floor ({100 * FLOOR_MAGNITUDE:g} % in "
            f"magnitude, {np.rad2deg(FLOOR_PHASE):.2g} deg in phase) at "
            f"{100 * self.floored:.0f} % of its frequencies (noise-free, computed or digitised "
            "data?); residuals there are scaled by the floor, so significances and BIC changes "
            "are those of data that precise, not of the data's own scatter"
        )


def _difference_weights(x: np.ndarray, order: int) -> np.ndarray:
    """Return the divided-difference weights of every window of ``order + 1`` points."""
    n = x.size - order
    windows = np.lib.stride_tricks.sliding_window_view(x, order + 1)
    w = np.empty((n, order + 1))
    for j in range(order + 1):
        others = np.delete(windows, j, axis=1)
        w[:, j] = 1.0 / np.prod(windows[:, [j]] - others, axis=1)
    return w


def _parts(spectrum: Spectrum) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(ln|values|, unwrapped phase [rad])``."""
    z = np.log(np.maximum(spectrum.magnitude, np.finfo(float).tiny))
    return z, np.unwrap(np.angle(spectrum.values))


def _scatter(x: np.ndarray, part: np.ndarray, shape: np.ndarray, local: bool) -> np.ndarray:
    """Return the noise sd per point of `part` whose sd is proportional to `shape`.

    The fourth divided differences ``d_j`` have sd ``c sqrt(sum_k w_jk^2 shape_k^2)``; ``c`` is
    1.4826 times the median of the normalised ``|d_j|``, running over `LOCAL_WINDOW`
    differences when `local`, else over all of them.
    """
    w = _difference_weights(x, 4)
    win = np.lib.stride_tricks.sliding_window_view
    d = np.sum(w * win(part, 5), axis=1) / np.sqrt(np.sum(w**2 * win(shape, 5) ** 2, axis=1))
    a = np.abs(d - np.median(d))
    c_global = 1.4826 * float(np.median(a))
    if not local or a.size <= LOCAL_WINDOW:
        return np.full(x.size, c_global) * shape
    c = 1.4826 * median_filter(a, size=LOCAL_WINDOW, mode="nearest")
    c = np.concatenate([np.full(2, c[0]), c, np.full(2, c[-1])])  # difference j centres on j+2
    return np.maximum(c, GLOBAL_SHARE * c_global) * shape


def _check_points(spectrum: Spectrum) -> None:
    n = spectrum.freq_hz.size
    if n < 8:
        raise ValueError(
            f"{spectrum.name or spectrum.quantity}: {n} frequencies are too few to estimate the "
            "noise; give a std column"
        )


def estimate_noise(spectrum: Spectrum) -> tuple[float, float]:
    """Return ``(sigma_magnitude, sigma_phase_rad)`` of the whole spectrum from its scatter.

    Parameters
    ----------
    spectrum : Spectrum
        Measured spectrum, at least 8 frequencies.
    """
    _check_points(spectrum)
    x = np.log(spectrum.freq_hz)
    ones = np.ones_like(x)
    return tuple(float(_scatter(x, part, ones, local=False)[0]) for part in _parts(spectrum))


def _whole(x: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Return where `x` is a whole number of `step` (to the precision of a parsed decimal)."""
    n = x / step
    return np.abs(n - np.round(n)) <= 1e-6 * np.maximum(1.0, np.abs(n))


def _step(x: np.ndarray) -> float:
    """Return the coarsest of `_STEPS` of which at least `ROUNDED_SHARE` of the non-zero
    values `x` are whole numbers, or 0 (not rounded, or too few values to tell)."""
    x = x[x != 0]
    if x.size < 8:
        return 0.0
    share = np.mean(_whole(x[:, None], _STEPS[None, :]), axis=0)
    rounded = np.flatnonzero(share >= ROUNDED_SHARE)
    return float(_STEPS[rounded[-1]]) if rounded.size else 0.0


def rounding(spectrum: Spectrum) -> tuple[np.ndarray, np.ndarray, str]:
    """Return the standard deviations that the rounding of `spectrum`'s values puts in each
    part, ``(relative magnitude [1], phase [rad])`` per point (zeros where not rounded), and a
    description of the rounding found (empty when none).

    The representations tried are those a file holds: the magnitude to significant digits or
    to a fixed step, the real and imaginary parts to a fixed step (each spreading a complex
    error of sd ``step / sqrt(12)`` over both parts), the phase to a step in degrees.
    """
    v = spectrum.values
    m = np.abs(v)
    zero = np.zeros(m.size)
    if m.size < 8 or not np.all(m > 0):
        return zero, zero, ""
    sd_m, sd_p, found = zero.copy(), zero.copy(), []
    exponent = np.floor(np.log10(m))
    mantissa = m / 10.0**exponent
    for digits in _DIGITS:
        if np.mean(_whole(mantissa, np.full(m.size, 10.0 ** (1 - digits)))) >= ROUNDED_SHARE:
            sd_m = np.maximum(sd_m, 10.0 ** (exponent + 1 - digits) / np.sqrt(12) / m)
            found.append(f"magnitudes to {digits} significant digit{'s' * (digits > 1)}")
            break
    step = _step(m)
    if step and np.any(step / np.sqrt(12) / m > sd_m):  # not implied by the digits found
        sd_m = np.maximum(sd_m, step / np.sqrt(12) / m)
        found.append(f"magnitudes to steps of {step:g}")
    if not spectrum.phase_known:  # moduli alone: no other representation was rounded
        return sd_m, sd_p, ", ".join(found)
    for part, x in (("real", v.real), ("imaginary", v.imag)):
        step = _step(x)
        if step:
            sd = step / np.sqrt(12) / m
            sd_m, sd_p = np.maximum(sd_m, sd), np.maximum(sd_p, sd)
            found.append(f"{part} parts to steps of {step:g}")
    step = _step(np.angle(v, deg=True))
    if step:
        sd_p = np.maximum(sd_p, np.deg2rad(step) / np.sqrt(12))
        found.append(f"phases to steps of {step:g} deg")
    return sd_m, sd_p, ", ".join(found)


def _floored(
    magnitude: np.ndarray,
    phase: np.ndarray,
    source: str,
    understated: float = 1.0,
    spectrum: Spectrum | None = None,
) -> NoiseLevel:
    """Return the level bounded from below by the floor and by the rounding of `spectrum`'s
    values (when given); a magnitude-only spectrum's phase level is the floor's, and says
    nothing about the data."""
    low = magnitude < FLOOR_MAGNITUDE
    if spectrum is None or spectrum.phase_known:
        low |= phase < FLOOR_PHASE
    magnitude = np.maximum(magnitude, FLOOR_MAGNITUDE)
    phase = np.maximum(phase, FLOOR_PHASE)
    text = ""
    if spectrum is not None:
        sd_m, sd_p, found = rounding(spectrum)
        governs = (sd_m > magnitude) | ((sd_p > phase) & spectrum.phase_known)
        if np.mean(governs) > _ROUNDING_WARN_SHARE:
            text = f"values rounded ({found}): the rounding sets the noise at " + (
                f"{100 * np.mean(governs):.0f} % of its frequencies"
            )
        low &= ~governs
        magnitude, phase = np.maximum(magnitude, sd_m), np.maximum(phase, sd_p)
    return NoiseLevel(magnitude, phase, source, float(np.mean(low)), understated, text)


def _checked(spectrum: Spectrum, rel: np.ndarray, source: str) -> NoiseLevel:
    """Return a stated noise `rel` (from ``std``, or ``coherence`` with its number of
    averages), raised where chance-low and scaled up where below the data's scatter."""
    if rel.size <= LOCAL_WINDOW:
        return _floored(rel, rel, source, spectrum=spectrum)
    local = median_filter(rel, size=LOCAL_WINDOW, mode="nearest")
    rel = np.where(rel < STD_CHANCE_LOW * local, local, rel)
    if np.any(rel <= 0):  # mostly zero: no shape to check the scatter with
        return _floored(rel, rel, source, spectrum=spectrum)
    x = np.log(spectrum.freq_hz)
    # the scatter with the shape `rel` is ``c * rel``: c is how far the statement is too low
    scale = [float(_scatter(x, part, rel, local=False)[0] / rel[0]) for part in _parts(spectrum)]
    m, p = (rel * c if c > STD_UNDERSTATED else rel for c in scale)
    understated = max(scale) if max(scale) > STD_UNDERSTATED else 1.0
    return _floored(m, p, source, understated, spectrum)


def noise_level(spectrum: Spectrum) -> NoiseLevel:
    """Return the relative noise of `spectrum` per frequency (see the module for the rules)."""
    if spectrum.std is not None:
        rel = spectrum.part_std / np.maximum(spectrum.magnitude, np.finfo(float).tiny)
        return _checked(spectrum, rel, "std")
    _check_points(spectrum)
    x = np.log(spectrum.freq_hz)
    if spectrum.coherence is not None:
        g2 = np.clip(spectrum.coherence, 1e-6, 1.0)
        shape = np.maximum(np.sqrt((1 - g2) / g2), 1e-3)
        n_d = spectrum.meta.get("n_averages")
        if n_d:
            return _checked(spectrum, shape / np.sqrt(2.0 * float(n_d)), "coherence")
        sm, sp = (_scatter(x, part, shape, local=False) for part in _parts(spectrum))
        return _floored(sm, sp, "coherence", spectrum=spectrum)
    ones = np.ones_like(x)
    sm, sp = (_scatter(x, part, ones, local=True) for part in _parts(spectrum))
    return _floored(sm, sp, "estimated", spectrum=spectrum)


def _leave_one_out(x: np.ndarray, part: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the departure of each interior point from the cubic through its six neighbours,
    and the factor ``sqrt(1 + sum a^2)`` by which noise grows in it (``a``: prediction weights).
    """
    idx = np.arange(3, x.size - 3)[:, None] + np.array([-3, -2, -1, 1, 2, 3])[None, :]
    dx = x[idx] - x[3:-3, None]
    scale = np.max(np.abs(dx), axis=1, keepdims=True)
    design = (dx / scale)[..., None] ** np.arange(4)  # (n, 6, 4)
    # the prediction at dx = 0 is the intercept: the first row of pinv(design)
    a = np.linalg.pinv(design)[:, 0, :]
    pred = np.einsum("nk,nk->n", a, part[idx])
    return part[3:-3] - pred, np.sqrt(1 + np.sum(a**2, axis=1))


def outliers(spectrum: Spectrum, noise: NoiseLevel) -> np.ndarray:
    """Return the boolean mask of outlying points of `spectrum` (see the module).

    Parameters
    ----------
    spectrum : Spectrum
        Measured spectrum.
    noise : NoiseLevel
        Its noise levels.
    """
    n = spectrum.freq_hz.size
    flagged = np.zeros(n, dtype=bool)
    if n < 10:
        return flagged
    x = np.log(spectrum.freq_hz)
    score = np.zeros(n)
    for part, sigma in zip(_parts(spectrum), (noise.magnitude, noise.phase), strict=True):
        e, grow = _leave_one_out(x, part)
        score[3:-3] = np.maximum(score[3:-3], np.abs(e) / (sigma[3:-3] * grow))
    # an outlier also pulls its neighbours' cubics: only the largest departure within three
    # points of each other counts
    peak = score >= np.max(np.lib.stride_tricks.sliding_window_view(np.pad(score, 3), 7), axis=1)
    candidates = np.flatnonzero((score > OUTLIER_SD) & peak)
    keep = max(1, int(OUTLIER_SHARE * n))
    flagged[candidates[np.argsort(-score[candidates], kind="stable")[:keep]]] = True
    return flagged

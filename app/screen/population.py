"""A hand population: one calibrated hand per subject, with its parameter covariance."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.calibrate import CalibrationResult, calibrate_hand
from app.io import read_spectrum
from app.physics import Model, Spectrum, apparent_mass, paper_model
from app.resources import data_dir

from ._draws import FitSpace, fit_space

__all__ = [
    "ISO_RANGE_HZ",
    "Hand",
    "Population",
    "calibrate_population",
    "demo_subject_paths",
    "fit_band_hz",
    "subject_name",
]

#: The fitting band: the ISO 10819 bands' range (edges of the 25 and 1250 Hz bands) [Hz],
#: cut to what each measurement covers.
ISO_RANGE_HZ = (10**1.35, 10**3.15)


def subject_name(spectrum: Spectrum) -> str:
    """Return a subject's name: its ``subject`` field, else the file name without suffix.

    The ``subject`` field is the test condition a file states (``# subject: S7``), which
    `app.io.read_spectrum` puts in ``meta["conditions"]`` (`MeasurementConditions.subject`).
    """
    conditions = spectrum.meta.get("conditions")
    name = getattr(conditions, "subject", None)
    if name:
        return str(name)
    return Path(spectrum.name).stem if spectrum.name else "subject"


def demo_subject_paths() -> list[Path]:
    """Return the bundled demo subjects' apparent-mass files (``data/subjects``), sorted."""
    paths = sorted((data_dir() / "subjects").glob("subject_*.csv"))
    if not paths:
        raise ValueError(f"no demo subject files in {data_dir() / 'subjects'}")
    return paths


def fit_band_hz(spectrum: Spectrum) -> tuple[float, float]:
    """Return the ISO 10819 bands' range cut to the spectrum's range [Hz]."""
    lo = max(ISO_RANGE_HZ[0], float(spectrum.freq_hz[0]))
    hi = min(ISO_RANGE_HZ[1], float(spectrum.freq_hz[-1]))
    if lo >= hi:
        raise ValueError(
            f"{spectrum.name or spectrum.quantity}: covers {spectrum.freq_hz[0]:g}-"
            f"{spectrum.freq_hz[-1]:g} Hz, nothing of the ISO 10819 range "
            f"{ISO_RANGE_HZ[0]:.4g}-{ISO_RANGE_HZ[1]:.4g} Hz"
        )
    return lo, hi


@dataclass(frozen=True)
class Hand:
    """One subject's calibrated hand.

    Attributes
    ----------
    name : str
        Subject name.
    values : dict
        Resolved parameters of the calibrated hand [SI units].
    space : FitSpace
        The parameters drawn for the calibration uncertainty: their fit-space mean and
        covariance (log of log-scaled parameters).
    apparent_mass : Spectrum
        The measured apparent mass [kg].
    calibration : CalibrationResult
        The full calibration (fit errors, warnings).
    """

    name: str
    values: dict
    space: FitSpace
    apparent_mass: Spectrum
    calibration: CalibrationResult

    @property
    def fit_error(self) -> float:
        """RMS relative complex error of the fitted apparent mass in the fitting band [1]."""
        return float(self.calibration.rms_relative_error["apparent_mass"])


@dataclass(frozen=True)
class Population:
    """The subjects' calibrated hands, in subject order.

    Attributes
    ----------
    hands : tuple of Hand
        One per subject.
    model : Model
        The hand model they were calibrated with.
    """

    hands: tuple[Hand, ...]
    model: Model

    @property
    def names(self) -> list[str]:
        """Subject names, in order."""
        return [h.name for h in self.hands]

    def __len__(self) -> int:
        return len(self.hands)

    def parameters(self, draws: int = 0, seed: int = 0) -> dict[str, np.ndarray]:
        """Return stacked hand parameters, shape ``(S, 1)`` or ``(S, draws)``.

        Parameters
        ----------
        draws : int
            0: the calibrated values; otherwise that many draws per subject from its
            calibration covariance (Gaussian in the fit space, clipped to the bounds).
        seed : int
            Seed of the draws.
        """
        rng = np.random.default_rng(seed)
        names = list(self.model.params)
        width = max(draws, 1)
        out = {n: np.empty((len(self.hands), width)) for n in names}
        for i, hand in enumerate(self.hands):
            drawn = hand.space.sample(draws, rng) if draws else {}
            for n in names:
                out[n][i] = drawn.get(n, hand.values[n])
        return out

    def stiffness(self, freq_hz: np.ndarray, draws: int = 0, seed: int = 0) -> np.ndarray:
        """Return the hands' driving-point dynamic stiffness at the palm [N/m].

        One stacked solve for every subject (and draw) and frequency.

        Parameters
        ----------
        freq_hz : ndarray
            Frequency [Hz], shape ``(nf,)``.
        draws, seed : int
            As in `parameters`.

        Returns
        -------
        ndarray
            Shape ``(S, nf)`` without draws, ``(S, draws, nf)`` with.
        """
        p = self.parameters(draws, seed)
        flat = {n: v.reshape(-1, 1) for n, v in p.items()}
        omega = 2 * np.pi * np.asarray(freq_hz, dtype=float)
        # S_hand = -omega^2 M_ap: the model's own apparent mass, every hand in one solve
        stiffness = -(omega**2) * apparent_mass(self.model, freq_hz, flat)
        out = stiffness.reshape(len(self.hands), max(draws, 1), omega.size)
        return out[:, 0] if draws == 0 else out


def calibrate_population(
    spectra: Sequence[Spectrum],
    model: Model | None = None,
    params: dict | None = None,
    progress: Callable[[float, str], None] | None = None,
) -> Population:
    """Calibrate one hand per measured apparent mass (`app.calibrate.calibrate_hand`).

    Each hand is fitted over the ISO 10819 bands' range (22.4-1413 Hz) cut to what its
    measurement covers, the paper's seven hand parameters free.

    Parameters
    ----------
    spectra : sequence of Spectrum
        One apparent mass per subject [kg]; paths are read with `read_spectrum`.
    model : Model, optional
        The hand model (default the paper's).
    params : dict, optional
        Fixed parameter values (a body mass ``Mt`` [kg]) and start values.
    progress : callable, optional
        ``progress(fraction, stage)``.
    """
    model = model or paper_model()
    report = progress or (lambda fraction, stage: None)
    loaded = [s if isinstance(s, Spectrum) else read_spectrum(s, "apparent_mass") for s in spectra]
    if not loaded:
        raise ValueError("no subjects: give at least one apparent-mass file")
    names = [subject_name(s) for s in loaded]
    seen = {n for n in names if names.count(n) > 1}
    if seen:
        raise ValueError(f"subject name(s) {', '.join(sorted(seen))} given twice")
    hands = []
    for i, (name, s) in enumerate(zip(names, loaded, strict=True)):
        if s.quantity != "apparent_mass":
            raise ValueError(f"{s.name or name}: holds {s.quantity}, expected apparent_mass")
        report(i / len(loaded), f"calibrating hand {i + 1}/{len(loaded)} ({name})")
        try:
            result = calibrate_hand(model, s, params=params, band_hz=fit_band_hz(s))
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise ValueError(f"{s.name or name}: the hand calibration failed: {exc}") from None
        hands.append(Hand(name, dict(result.values), fit_space(model, result), s, result))
    report(1.0, f"{len(hands)} hands calibrated")
    return Population(tuple(hands), model)

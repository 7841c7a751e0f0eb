"""Subject groups: the median spectrum of several subjects, with inter-quartile range and spread.

Biodynamic groups are summarised per frequency by the median of the modulus and the median of the
phase, taken separately (the convention of the hand-arm and whole-body literature, e.g. the
median apparent mass of the 14 subjects the paper calibrates to). The median of complex values is
not defined, and the median of real and imaginary parts separately would mix subjects whose
resonances sit at different frequencies into a modulus smaller than any of theirs. Phases are
unwrapped along frequency first (each subject shifted by a whole number of turns to start within
half a turn of the first subject), so that a subject crossing +-180 deg does not split the group.

Every spectrum is interpolated (`app.physics.interpolate`: log-modulus and unwrapped phase,
linear in log-frequency) onto the first spectrum's frequencies inside every spectrum's range.

Spread: the inter-quartile ranges of modulus and phase, turned into normal-consistent standard
deviations (IQR / 1.349), give the complex spread
``std = sqrt(s_mag^2 + (|median| s_phase)^2)`` (radial and tangential parts), the same meaning as
a measured spectrum's ``std``: the r.m.s. modulus of a subject's deviation. It is the spread of
the subjects, not the (smaller) uncertainty of the median.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from app.physics import Spectrum, common_grid, interpolate

__all__ = ["GroupSummary", "median_spectrum"]

#: IQR of a standard normal distribution.
_IQR_PER_SIGMA = 1.3489795003921634


@dataclass(frozen=True)
class GroupSummary:
    """Median spectrum of a group and its per-frequency quartiles.

    Attributes
    ----------
    spectrum : Spectrum
        Median modulus and median unwrapped phase; ``std`` is the subjects' spread.
    magnitude_q1, magnitude_q3 : ndarray
        First and third quartiles of the modulus [unit].
    phase_q1_deg, phase_q3_deg : ndarray or None
        First and third quartiles of the unwrapped phase [deg]; None when a member is
        magnitude-only (then so is the median).
    members : tuple of str
        Names of the spectra summarised.
    phase_median_deg : ndarray or None
        Median of the unwrapped phase [deg], on the quartiles' branch (the median spectrum's
        phase is the same angle, wrapped to -180..180 deg); None as the quartiles.
    """

    spectrum: Spectrum
    magnitude_q1: np.ndarray
    magnitude_q3: np.ndarray
    phase_q1_deg: np.ndarray | None
    phase_q3_deg: np.ndarray | None
    members: tuple[str, ...]
    phase_median_deg: np.ndarray | None

    @property
    def n(self) -> int:
        """Number of spectra in the group."""
        return len(self.members)


def median_spectrum(spectra: Sequence[Spectrum], name: str = "median") -> GroupSummary:
    """Return the median of several spectra of one quantity (see the module notes).

    Parameters
    ----------
    spectra : sequence of Spectrum
        At least two spectra of the same quantity.
    name : str
        Name of the median spectrum.
    """
    spectra = list(spectra)
    if len(spectra) < 2:
        raise ValueError(f"a group needs at least 2 spectra, got {len(spectra)}")
    quantities = {s.quantity for s in spectra}
    if len(quantities) > 1:
        raise ValueError(f"spectra of different quantities cannot be grouped: {sorted(quantities)}")
    grid = common_grid(*spectra)
    if grid.size < 2:
        raise ValueError("the spectra share fewer than 2 frequencies of the first one's grid")
    on_grid = [interpolate(s, grid) for s in spectra]
    mag = np.stack([s.magnitude for s in on_grid])
    phase = np.stack([np.unwrap(np.angle(s.values)) for s in on_grid])
    phase -= 2 * np.pi * np.round((phase[:, :1] - phase[0, 0]) / (2 * np.pi))
    m_q1, m_med, m_q3 = np.percentile(mag, [25, 50, 75], axis=0)
    p_q1, p_med, p_q3 = np.percentile(phase, [25, 50, 75], axis=0)
    s_mag = (m_q3 - m_q1) / _IQR_PER_SIGMA
    s_phase = (p_q3 - p_q1) / _IQR_PER_SIGMA
    std = np.hypot(s_mag, m_med * s_phase)
    members = tuple(s.name or f"#{i + 1}" for i, s in enumerate(spectra))
    if not all(s.phase_known for s in spectra):  # moduli alone: no phase to summarise
        median = Spectrum(
            grid, m_med, spectra[0].quantity, std=s_mag, name=name,
            meta={"group": members, "warnings": []}, phase_known=False,
        )  # fmt: skip
        return GroupSummary(median, m_q1, m_q3, None, None, members, None)
    median = Spectrum(
        grid,
        m_med * np.exp(1j * p_med),
        spectra[0].quantity,
        std=std,
        name=name,
        meta={"group": members, "warnings": []},
    )
    return GroupSummary(
        median, m_q1, m_q3, np.rad2deg(p_q1), np.rad2deg(p_q3), members, np.rad2deg(p_med)
    )

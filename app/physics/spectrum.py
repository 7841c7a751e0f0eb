"""The frequency-domain spectrum type shared by every layer."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["QUANTITIES", "UNITS", "Spectrum", "as_measured"]

#: Quantities a spectrum may hold, with their SI unit.
UNITS: dict[str, str] = {
    "apparent_mass": "kg",
    "dynamic_stiffness": "N/m",
    "transmissibility": "1",
}
QUANTITIES: tuple[str, ...] = tuple(UNITS)


def as_measured(values, phase_known: bool):
    """Return complex `values` as a measurement of them holds them: as given, or their moduli
    (real, non-negative) when the phase is not measured."""
    return values if phase_known else np.abs(values).astype(complex)


@dataclass(frozen=True)
class Spectrum:
    """A complex frequency response sampled at strictly increasing frequencies.

    Parameters
    ----------
    freq_hz : ndarray
        Frequency [Hz], positive, strictly increasing.
    values : ndarray
        Complex values, same length as `freq_hz` [`unit`].
    quantity : str
        One of ``apparent_mass``, ``dynamic_stiffness``, ``transmissibility``.
    unit : str
        Unit of `values`; defaults to the SI unit of `quantity`.
    std : ndarray or None
        Standard deviation of the complex value [`unit`], when known.
    coherence : ndarray or None
        Ordinary coherence (0 to 1), when known.
    name : str
        Free label (file name, subject, model).
    phase_known : bool
        False for a magnitude-only spectrum (an ISO 10819 transmissibility from ratios of
        r.m.s. accelerations, a modulus read off a published curve): `values` hold the
        magnitudes (stored real and non-negative) and every comparison with a model is of
        moduli alone (`parts`).
    """

    freq_hz: np.ndarray
    values: np.ndarray
    quantity: str
    unit: str = ""
    std: np.ndarray | None = None
    coherence: np.ndarray | None = None
    name: str = ""
    meta: dict = field(default_factory=dict, compare=False)
    phase_known: bool = True

    def __post_init__(self) -> None:
        if self.quantity not in UNITS:
            raise ValueError(f"quantity {self.quantity!r} is not one of {', '.join(QUANTITIES)}")
        f = np.asarray(self.freq_hz, dtype=float).reshape(-1)
        v = np.asarray(self.values, dtype=complex).reshape(-1)
        if f.shape != v.shape:
            raise ValueError(f"freq_hz has {f.size} values but values has {v.size}")
        if f.size == 0:
            raise ValueError("a spectrum needs at least one frequency")
        if not np.all(np.isfinite(f)) or np.any(f <= 0):
            bad = int(np.flatnonzero(~np.isfinite(f) | (f <= 0))[0])
            raise ValueError(
                f"freq_hz[{bad}] = {float(f[bad])!r} is not a positive finite frequency"
            )
        if np.any(np.diff(f) <= 0):
            bad = int(np.flatnonzero(np.diff(f) <= 0)[0]) + 1
            raise ValueError(
                f"freq_hz must be strictly increasing: freq_hz[{bad}] = {float(f[bad])!r} "
                f"follows {float(f[bad - 1])!r}"
            )
        if not np.all(np.isfinite(v)):
            bad = int(np.flatnonzero(~np.isfinite(v))[0])
            raise ValueError(f"values[{bad}] = {complex(v[bad])!r} is not finite")
        v = as_measured(v, self.phase_known)
        object.__setattr__(self, "freq_hz", f)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "unit", self.unit or UNITS[self.quantity])
        for name in ("std", "coherence"):
            arr = getattr(self, name)
            if arr is None:
                continue
            a = np.asarray(arr, dtype=float).reshape(-1)
            if a.shape != f.shape:
                raise ValueError(f"{name} has {a.size} values but freq_hz has {f.size}")
            if not np.all(np.isfinite(a)) or np.any(a < 0):
                bad = int(np.flatnonzero(~np.isfinite(a) | (a < 0))[0])
                raise ValueError(f"{name}[{bad}] = {float(a[bad])!r} is not a finite value >= 0")
            object.__setattr__(self, name, a)
        for arr in (self.freq_hz, self.values, self.std, self.coherence):
            if arr is not None:
                arr.setflags(write=False)

    @property
    def magnitude(self) -> np.ndarray:
        """Modulus of the values [`unit`]."""
        return np.abs(self.values)

    @property
    def parts(self) -> tuple[str, ...]:
        """The parts of each value that were measured: ``("magnitude", "phase")``, or
        ``("magnitude",)`` for a magnitude-only spectrum."""
        return ("magnitude", "phase") if self.phase_known else ("magnitude",)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of the values [deg], in (-180, 180] (zeros when the phase was not measured:
        `phase_known`)."""
        return np.angle(self.values, deg=True)

    def as_measured(self, values):
        """Return model `values` (any shape ending in this spectrum's frequencies) as this
        spectrum measured them: their moduli when its phase was not measured, else as given."""
        return as_measured(values, self.phase_known)

    @property
    def part_std(self) -> np.ndarray | None:
        """Standard deviation of each measured real part [`unit`]: the complex value's `std`
        shared over its two parts (``std / sqrt 2``), or a modulus's own; None without a std."""
        return None if self.std is None else self.std / np.sqrt(len(self.parts))

    def __len__(self) -> int:
        return self.freq_hz.size

    def band(self, f_low_hz: float, f_high_hz: float) -> Spectrum:
        """Return the part of the spectrum with ``f_low_hz <= f <= f_high_hz``."""
        keep = (self.freq_hz >= f_low_hz) & (self.freq_hz <= f_high_hz)
        if not np.any(keep):
            raise ValueError(
                f"no frequencies of {self.name or self.quantity} lie in "
                f"{f_low_hz:g}-{f_high_hz:g} Hz (data cover "
                f"{self.freq_hz[0]:g}-{self.freq_hz[-1]:g} Hz)"
            )
        return replace(
            self,
            freq_hz=self.freq_hz[keep],
            values=self.values[keep],
            std=None if self.std is None else self.std[keep],
            coherence=None if self.coherence is None else self.coherence[keep],
        )

    def with_values(self, values: np.ndarray, **changes) -> Spectrum:
        """Return a copy with new values (and any other field changed)."""
        return replace(self, values=values, **changes)

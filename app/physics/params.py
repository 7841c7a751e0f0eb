"""Parameter tables: names, units, defaults, bounds and validation."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["Parameter", "ParameterTable", "check_freq_hz"]

_NON_NEGATIVE = frozenset({"stiffness", "damping", "mass", "length", "time"})
#: What a parameter value may be: a number, or an array of them (a vectorised sweep).
_NUMBERS = (int, float, np.floating, np.integer, np.ndarray)


@dataclass(frozen=True)
class Parameter:
    """One model parameter.

    Parameters
    ----------
    name : str
        Symbol, as in the paper (``k1``, ``c4``, ``m_ts``).
    unit : str
        SI unit (``N/m``, ``N*s/m``, ``kg``).
    default : float
        Default value [`unit`].
    bounds : tuple of float
        Physically reasonable (lower, upper) range for fitting and sliders [`unit`].
    description : str
        What the parameter is.
    kind : str
        ``stiffness``, ``damping``, ``mass``, ``length``, ``angle``, ``time`` or ``other``; used to
        decide which values must be non-negative.
    log : bool
        True when the range spans decades (fits in log space, logarithmic slider).
    """

    name: str
    unit: str
    default: float
    bounds: tuple[float, float]
    description: str
    kind: str = "other"
    log: bool = True

    def check(self, value) -> None:
        """Raise ValueError naming the parameter when `value` is not acceptable."""
        if isinstance(value, (float, int)):  # fast path: resolve() runs on every evaluation
            finite, negative = math.isfinite(value), value < 0
        else:
            v = np.asarray(value, dtype=float)
            finite, negative = bool(np.isfinite(v).all()), bool((v < 0).any())
        if not finite:
            raise ValueError(f"parameter {self.name} = {value!r} is not finite")
        if negative and self.kind in _NON_NEGATIVE:
            raise ValueError(
                f"parameter {self.name} = {value!r} {self.unit} is negative; "
                f"a {self.kind} must be >= 0"
            )


class ParameterTable(Mapping[str, Parameter]):
    """An ordered, immutable collection of parameters, looked up by name."""

    def __init__(self, params: Iterable[Parameter]):
        self._params: dict[str, Parameter] = {}
        for p in params:
            if p.name in self._params:
                raise ValueError(f"parameter {p.name} is defined twice")
            self._params[p.name] = p
        self._defaults = {name: p.default for name, p in self._params.items()}

    def __getitem__(self, name: str) -> Parameter:
        return self._params[name]

    def __iter__(self):
        return iter(self._params)

    def __len__(self) -> int:
        return len(self._params)

    def __add__(self, other: Iterable[Parameter]) -> ParameterTable:
        extra = other.values() if isinstance(other, ParameterTable) else other
        return ParameterTable([*self._params.values(), *extra])

    def defaults(self) -> dict[str, float]:
        """Return ``{name: default}`` for every parameter."""
        return dict(self._defaults)

    def resolve(self, values: Mapping[str, object] | None = None) -> dict[str, object]:
        """Merge `values` over the defaults, refusing unknown names and bad values.

        Values may be floats or numpy arrays (for vectorised parameter sweeps; they must
        broadcast against each other).
        """
        out: dict[str, object] = dict(self._defaults)
        for name, value in (values or {}).items():
            param = self._params.get(name)
            if param is None:
                known = ", ".join(self._params)
                raise ValueError(f"unknown parameter {name!r}; known parameters: {known}")
            if isinstance(value, bool) or not isinstance(value, _NUMBERS):
                raise ValueError(f"parameter {name} = {value!r} is not a number")
            if isinstance(value, np.ndarray):
                value = float(value) if value.ndim == 0 else value.astype(float, copy=False)
            else:
                value = float(value)
            param.check(value)
            out[name] = value
        return out


def check_freq_hz(freq_hz) -> np.ndarray:
    """Return `freq_hz` as a 1-D float array, refusing non-positive or non-finite values.

    Parameters
    ----------
    freq_hz : array_like
        Frequency [Hz].
    """
    f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    if f.ndim != 1 or f.size == 0:
        raise ValueError("freq_hz must be a non-empty 1-D array of frequencies in Hz")
    bad = ~np.isfinite(f) | (f <= 0)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"frequency freq_hz[{i}] = {float(f[i])!r} Hz is not positive and finite")
    return f

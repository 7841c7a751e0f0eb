"""Reading and writing spectra and time histories (CSV, MATLAB .mat, JSON)."""

from __future__ import annotations

from .errors import SpectrumFormatError
from .spectrum import (
    DEFAULT_MAX_BYTES,
    MIN_ROWS,
    read_spectrum,
    spectrum_from_json,
    spectrum_to_csv,
    spectrum_to_json,
    write_spectrum_csv,
)
from .timehistory import (
    DEFAULT_MAX_RECORDING_BYTES,
    MIN_SAMPLES,
    TimeHistory,
    read_time_history,
    write_time_history_csv,
)

__all__ = [
    "DEFAULT_MAX_BYTES",
    "DEFAULT_MAX_RECORDING_BYTES",
    "MIN_ROWS",
    "MIN_SAMPLES",
    "SpectrumFormatError",
    "TimeHistory",
    "read_spectrum",
    "read_time_history",
    "spectrum_from_json",
    "spectrum_to_csv",
    "spectrum_to_json",
    "write_spectrum_csv",
    "write_time_history_csv",
]

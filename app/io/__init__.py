"""Reading and writing spectra and time histories (CSV, JSON, MAT).

Placeholder: canonical CSV only, until the data issue brings the full reader. The public
signatures below are the contract other layers use.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.physics import Spectrum

__all__ = ["SpectrumFormatError", "read_spectrum"]


class SpectrumFormatError(ValueError):
    """A spectrum file was refused; the message names file, line and column.

    Attributes
    ----------
    file : str
        File name as given.
    line : int or None
        1-based line number of the problem.
    column : int or str or None
        1-based column number or column name.
    """

    def __init__(self, message: str, file: str = "", line=None, column=None):
        where = ", ".join(
            x for x in (file, line and f"line {line}", column and f"column {column}") if x
        )
        super().__init__(f"{where}: {message}" if where else message)
        self.file, self.line, self.column = file, line, column


def read_spectrum(source, quantity: str, name: str | None = None) -> Spectrum:
    """Read a spectrum file (path or bytes) of the given quantity.

    Parameters
    ----------
    source : str, Path or bytes
        File path, or the file's bytes.
    quantity : str
        ``apparent_mass``, ``dynamic_stiffness`` or ``transmissibility``.
    name : str, optional
        Label used in messages and on the spectrum (default: the file name).
    """
    if isinstance(source, bytes):
        text, label = source.decode("utf-8-sig"), name or "<upload>"
    else:
        text, label = Path(source).read_text(encoding="utf-8-sig"), name or str(source)
    rows = [r for r in text.splitlines() if r.strip() and not r.lstrip().startswith("#")]
    if len(rows) < 2:
        raise SpectrumFormatError("empty file", label)
    data = np.loadtxt(rows[1:], delimiter=",", ndmin=2)
    return Spectrum(data[:, 0], data[:, 1] + 1j * data[:, 2], quantity, name=label)

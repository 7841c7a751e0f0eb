"""The error every reader raises: what was wrong, and where (file, line, column)."""

from __future__ import annotations

__all__ = ["SpectrumFormatError"]


class SpectrumFormatError(ValueError):
    """A spectrum or time-history input was refused; the message names file, line and column.

    Attributes
    ----------
    file : str
        File name as given.
    line : int or None
        1-based line number of the problem (for MAT and JSON input: the 1-based element index;
        a malformed MAT file structure is located by "at byte N" in the message instead).
    column : int or str or None
        1-based column number (for MAT and JSON input: the variable or field name).
    """

    def __init__(self, message: str, file: str = "", line=None, column=None):
        where = ", ".join(
            x
            for x in (
                file,
                line is not None and f"line {line}",
                column is not None and f"column {column}",
            )
            if x
        )
        super().__init__(f"{where}: {message}" if where else message)
        self.file, self.line, self.column = file, line, column
        self.reason = message

"""Spectrum files: CSV dialects, MATLAB .mat and JSON in; canonical CSV and JSON out.

Accepted CSV (see ``docs/contracts.md``, "Spectrum CSV"): a header row naming ``frequency_hz``
(aliases ``frequency``, ``freq``, ``f``, ``hz``) and either ``real``, ``imag`` or ``magnitude``
(``mag``, ``abs``), ``phase_deg`` (``phase``; ``phase_rad`` in radians), optional ``std`` (of the
complex value) and ``coherence``. Names are case-insensitive and may carry a unit in parentheses
or brackets, which is honoured (``Frequency (kHz)``, ``Phase [rad]``, ``Magnitude (g)``,
``Real (N/mm)``). Comma, semicolon or tab delimiters, ``#`` comment lines, UTF-8 with or without
BOM, decimal comma with semicolon or tab delimiters. Rows out of frequency order are sorted and
the fact recorded in ``spectrum.meta["warnings"]`` (a list of strings; no Python warning is
issued). A ``# quantity: NAME`` comment, as the canonical writer emits, must match the quantity
asked for; an apparent mass may also be given as ``impedance`` or ``mobility`` (by that line, a
value-column unit such as ``N*s/m`` or ``m/(N*s)``, or the `read_spectrum` option) and is then
converted. ``# convention: exp(-iwt)`` files are conjugated to GloveLab's e^(+i omega t), and
test-condition lines (``# push_force_n: 50``) travel in ``meta["conditions"]`` (see
`app.io.metadata`).

Every refusal is a `SpectrumFormatError` naming file, line and column (for MAT and JSON input:
element index and variable or field name) and what was expected; nothing half-parsed is returned.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from app.physics import QUANTITIES, UNITS, Spectrum

from ._table import decode, is_mat, load_mat, load_source, mat_vector, parse_table
from .errors import SpectrumFormatError
from .metadata import (
    CONVENTIONS,
    SOURCE_QUANTITIES,
    SOURCE_UNITS,
    MetaField,
    convert_to_apparent_mass,
    parse_convention,
    read_metadata,
    source_of_unit,
)

__all__ = [
    "DEFAULT_MAX_BYTES",
    "JSON_FIELDS",
    "MIN_ROWS",
    "POLAR_TOLERANCE",
    "read_spectrum",
    "spectrum_from_json",
    "spectrum_to_csv",
    "spectrum_to_json",
    "write_spectrum_csv",
]

#: Default size limit of a spectrum file [bytes].
DEFAULT_MAX_BYTES = 10_000_000
#: Fewest frequencies a spectrum file must hold.
MIN_ROWS = 5

_ALIASES = {
    "frequency": ("frequency_hz", "frequency", "freq", "freq_hz", "f", "hz"),
    "real": ("real", "re", "real_part"),
    "imag": ("imag", "im", "imaginary", "imag_part"),
    "magnitude": ("magnitude", "mag", "abs", "modulus"),
    "phase": ("phase_deg", "phase", "phase_rad", "angle"),
    "std": ("std", "sd", "stdev", "std_dev", "sigma"),
    "coherence": ("coherence", "coh", "gamma2"),
}
_CANONICAL = {alias: key for key, names in _ALIASES.items() for alias in names}
_FREQ_UNITS = {"": 1.0, "hz": 1.0, "khz": 1e3, "rad/s": 1 / (2 * np.pi)}
_PHASE_UNITS = {
    "deg": "deg",
    "degree": "deg",
    "degrees": "deg",
    "°": "deg",
    "rad": "rad",
    "radian": "rad",
    "radians": "rad",
}
_VALUE_UNITS = {
    "apparent_mass": SOURCE_UNITS["apparent_mass"],
    "dynamic_stiffness": {"n/m": 1.0, "n/mm": 1e3, "kn/m": 1e3},
    "transmissibility": {"1": 1.0, "-": 1.0, "ratio": 1.0},
}
_NO_UNIT = {"", "1", "-"}
_EXPECTED = "frequency_hz and real,imag or magnitude,phase_deg (or magnitude alone)"


def _check_quantity(quantity: str) -> None:
    if quantity not in UNITS:
        raise ValueError(f"quantity {quantity!r} is not one of {', '.join(QUANTITIES)}")


def read_spectrum(
    source,
    quantity: str,
    name: str | None = None,
    *,
    max_bytes: int = DEFAULT_MAX_BYTES,
    source_quantity: str | None = None,
    convention: str | None = None,
    conditions=None,
) -> Spectrum:
    """Read a spectrum file (CSV, MATLAB .mat or JSON; path or bytes) of the given quantity.

    Parameters
    ----------
    source : str, Path or bytes
        File path, or the file's bytes.
    quantity : str
        ``apparent_mass``, ``dynamic_stiffness`` or ``transmissibility``.
    name : str, optional
        Label used in messages and on the spectrum (default: the file name).
    max_bytes : int
        Size limit [bytes]; a larger input is refused.
    source_quantity : str, optional
        What an apparent-mass file holds: ``apparent_mass`` [kg], ``impedance`` Z = F/v
        [N*s/m] or ``mobility`` Y = v/F [m/(N*s)], converted with M = Z/(i omega) or
        M = 1/(i omega Y). Default: what the file's column units or ``# quantity:`` line say,
        else apparent mass.
    convention : str, optional
        Time convention of the file's complex values, ``plus`` (e^(+i omega t), GloveLab's) or
        ``minus`` (e^(-i omega t): conjugated on read), or any spelling `parse_convention`
        accepts. Default: the file's ``# convention:`` line, else ``plus``.
    conditions : mapping or MeasurementConditions, optional
        Test conditions (``{"push_force_n": "50", ...}``), merged with the file's metadata.

    Returns
    -------
    Spectrum
        Sorted by frequency, in SI units, under e^(+i omega t). ``meta`` holds ``format``,
        ``warnings`` (what was repaired: unsorted rows), ``notes`` (conversions done),
        ``source_quantity``, ``source_unit``, ``convention`` (of the file) and ``conditions``
        (a `app.measure.conditions.MeasurementConditions`).

    Raises
    ------
    SpectrumFormatError
        The input was refused; the message names file, line, column and what was expected
        (also when an option contradicts the file's metadata).
    """
    _check_quantity(quantity)
    src = load_source(source, name, max_bytes)
    declared: dict = {}
    if is_mat(src):
        spectrum = _from_mat(load_mat(src, max_bytes), quantity, src.label)
    else:
        text = decode(src)
        if text.lstrip().startswith(("{", "[")):
            try:
                obj = json.loads(text)
            except json.JSONDecodeError as exc:
                raise SpectrumFormatError(
                    f"invalid JSON ({exc.msg}): expected a spectrum object",
                    src.label,
                    exc.lineno,
                    exc.colno,
                ) from None
            spectrum = spectrum_from_json(obj, quantity, name=src.label)
        else:
            spectrum, declared = _from_csv(text, quantity, src.label)
    return _interpret(spectrum, declared, source_quantity, convention, conditions)


def _interpret(spectrum: Spectrum, declared: dict, source_quantity, convention, conditions):
    """Apply the time convention, the conversion to apparent mass and the test conditions."""
    # imported here: app.measure imports app.io
    from app.measure.conditions import MeasurementConditions, parse_conditions

    label, quantity = spectrum.name, spectrum.quantity
    if source_quantity is not None and source_quantity not in SOURCE_QUANTITIES:
        raise ValueError(
            f"source quantity {source_quantity!r}: expected one of {', '.join(SOURCE_QUANTITIES)}"
        )
    if source_quantity not in (None, "apparent_mass") and quantity != "apparent_mass":
        raise ValueError(
            f"a {source_quantity} converts to an apparent mass only, not to {quantity}"
        )
    option = None if convention is None else parse_convention(convention)
    source = _agree("quantity", source_quantity, declared.get("source"), label)
    source = source or "apparent_mass"
    file_convention = declared.get("convention")
    chosen = _agree("convention", option, file_convention, label) or "plus"
    values, std, notes = spectrum.values, spectrum.std, []
    if chosen == "minus":
        values = np.conj(values)
        origin = "the option" if file_convention is None else _where(file_convention[1])
        notes.append(
            f"{label}: values given under exp(-iwt) ({origin}): conjugated to GloveLab's exp(+iwt)"
        )
    unit = declared.get("unit")
    if source != "apparent_mass":
        values, std = convert_to_apparent_mass(spectrum.freq_hz, values, std, source)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = int(bad[0])
            raise SpectrumFormatError(
                f"mobility 0 at {spectrum.freq_hz[i]:g} Hz cannot be converted to an apparent "
                "mass: expected a non-zero mobility",
                label,
            )
        given = f" [{unit.value}]" if unit is not None else ""
        origin = "the option" if "source" not in declared else _where(declared["source"][1])
        notes.append(
            f"{label}: read as {source}{given} ({origin}); converted to apparent mass with "
            f"{SOURCE_QUANTITIES[source]} under exp(+iwt)"
        )
    stated = declared.get("conditions", MeasurementConditions())
    if conditions is not None:
        given = (
            conditions
            if isinstance(conditions, MeasurementConditions)
            else parse_conditions(conditions)
        )
        try:
            stated = stated.merged(given)
        except ValueError as exc:
            raise SpectrumFormatError(
                f"test condition given twice: {exc} (file metadata and option or form field): "
                "expected them to agree",
                label,
            ) from None
    meta = {
        **spectrum.meta,
        "notes": notes,
        "source_quantity": source,
        "source_unit": None if unit is None else unit.value,
        "convention": chosen,
        "conditions": stated,
    }
    return Spectrum(
        spectrum.freq_hz,
        values,
        quantity,
        std=std,
        coherence=spectrum.coherence,
        name=label,
        meta=meta,
        phase_known=spectrum.phase_known,
    )


def _where(field: MetaField) -> str:
    return f"line {field.line}, column {field.column}"


def _agree(what: str, option, declared: MetaField | None, label: str):
    """Return the option or the file's declaration (``(value, MetaField)``); refuse a conflict."""
    if declared is None:
        return option
    value, field = declared
    if option is not None and option != value:
        raise SpectrumFormatError(
            f"the file declares {what} {value!r} ({field.value!r}) but {option!r} was asked "
            "for: expected them to agree (fix the file or drop the option)",
            label,
            field.line,
            field.column,
        )
    return value


def _unit_scale(unit: str, table: dict, label: str, line: int, column: int, what: str) -> float:
    key = unit.lower().replace(" ", "")
    if key == "" or key in table:
        return table.get(key, 1.0)
    raise SpectrumFormatError(
        f"unit {unit!r} of column {what!r} is not understood: expected "
        f"{', '.join(u for u in table if u) or 'no unit'}",
        label,
        line,
        column,
    )


def _csv_layout(hl, names, units, raw_names, quantity, label, default_unit=""):
    """Map header cells to canonical columns and unit scales; refuse bad headers.

    Returns the columns, the value pair, the unit scales and, for an apparent mass, the source
    quantity each unit names (``{"impedance": (unit, column)}``).
    """
    columns: dict[str, int] = {}
    sources: dict[str, tuple[str, int]] = {}
    for j, alias in enumerate(names):
        key = _CANONICAL.get(alias)
        if key is None:
            raise SpectrumFormatError(
                f"unknown column {raw_names[j]!r}: expected frequency_hz, real, imag, "
                "magnitude, phase_deg, phase_rad, std or coherence (or an alias: frequency, "
                "freq, f, hz, re, im, mag, abs, phase, sd, coh)",
                label,
                hl,
                j + 1,
            )
        if key in columns:
            raise SpectrumFormatError(
                f"column {raw_names[j]!r} repeats column {columns[key] + 1} "
                f"({raw_names[columns[key]]!r}): expected each column once",
                label,
                hl,
                j + 1,
            )
        columns[key] = j
    ncol = len(names) + 1
    if "frequency" not in columns:
        raise SpectrumFormatError(
            f"missing column frequency_hz: expected {_EXPECTED}", label, hl, ncol
        )
    cartesian = {"real", "imag"} & set(columns)
    polar = {"magnitude", "phase"} & set(columns)
    if cartesian and polar:
        j = max(columns[k] for k in cartesian | polar)
        raise SpectrumFormatError(
            "both real/imag and magnitude/phase columns: expected one of the two forms",
            label,
            hl,
            j + 1,
        )
    pair = ("real", "imag") if cartesian or not polar else ("magnitude", "phase")
    if polar == {"magnitude"}:
        pair = ("magnitude",)  # a magnitude-only spectrum (an ISO 10819 transmissibility)
    for key in pair:
        if key not in columns:
            raise SpectrumFormatError(
                f"missing column {key if key != 'phase' else 'phase_deg'}: expected {_EXPECTED}",
                label,
                hl,
                ncol,
            )
    scales = {}
    for key, j in columns.items():
        unit = units[j]
        raw = raw_names[j]
        if key == "frequency":
            if names[j] == "frequency_hz" and unit.lower() not in ("", "hz"):
                raise SpectrumFormatError(
                    f"column {raw!r} names Hz but gives unit {unit!r}: expected Hz",
                    label,
                    hl,
                    j + 1,
                )
            scales[key] = _unit_scale(unit, _FREQ_UNITS, label, hl, j + 1, raw)
        elif key == "phase":
            implied = {"phase_deg": "deg", "phase_rad": "rad"}.get(names[j])
            given = _PHASE_UNITS.get(unit.lower()) if unit else None
            if unit and given is None:
                raise SpectrumFormatError(
                    f"unit {unit!r} of column {raw!r} is not understood: expected deg or rad",
                    label,
                    hl,
                    j + 1,
                )
            if implied and given and implied != given:
                raise SpectrumFormatError(
                    f"column {raw!r} names {implied} but gives unit {unit!r}: expected {implied}",
                    label,
                    hl,
                    j + 1,
                )
            scales[key] = np.pi / 180 if (given or implied or "deg") == "deg" else 1.0
        elif key == "coherence":
            if unit.lower() not in _NO_UNIT:
                raise SpectrumFormatError(
                    f"unit {unit!r} of column {raw!r}: expected coherence without a unit",
                    label,
                    hl,
                    j + 1,
                )
            scales[key] = 1.0
        elif quantity == "apparent_mass":
            written = unit or default_unit
            found = source_of_unit(written) if written else ("", 1.0)
            if found is None:
                raise SpectrumFormatError(
                    f"unit {written!r} of column {raw!r} is not understood: expected kg, g "
                    "(apparent mass), N*s/m, N s/m, Ns/m, kg/s (impedance) or m/(N*s), m/N/s, "
                    "s/kg (mobility)",
                    label,
                    hl,
                    j + 1,
                )
            scales[key] = found[1]
            if found[0]:
                sources.setdefault(found[0], (written, j + 1))
        else:
            scales[key] = _unit_scale(
                unit or default_unit, _VALUE_UNITS[quantity], label, hl, j + 1, raw
            )
    if len(sources) > 1:
        (a, (ua, ja)), (b, (ub, jb)) = list(sources.items())[:2]
        raise SpectrumFormatError(
            f"column {jb} is in {ub!r} ({b}) but column {ja} in {ua!r} ({a}): expected every "
            "value column in one quantity's unit",
            label,
            hl,
            jb,
        )
    return columns, pair, scales, sources


def _meta_key(key: str) -> str | None:
    """The metadata fields a spectrum file may declare (see `app.io.metadata`)."""
    from app.measure.conditions import condition_key  # app.measure imports app.io

    if key in ("quantity", "unit"):
        return key
    if key in ("convention", "time_convention", "sign_convention"):
        return "convention"
    return condition_key(key)


def _declared(text: str, quantity: str, label: str) -> dict:
    """Return what the file's metadata lines declare: source, unit, convention, conditions."""
    from app.measure.conditions import MeasurementConditions, parse_conditions

    comments = [
        (n, line) for n, line in enumerate(text.splitlines(), start=1) if line.lstrip()[:1] == "#"
    ]
    try:
        fields = read_metadata(comments, _meta_key)
    except ValueError as exc:
        raise SpectrumFormatError(str(exc), label) from None
    out: dict = {"fields": fields}
    if "quantity" in fields:
        f = fields["quantity"]
        given = f.value.strip().lower().replace(" ", "_")
        if quantity == "apparent_mass" and given in SOURCE_QUANTITIES:
            out["source"] = (given, f)
        elif given != quantity:
            raise SpectrumFormatError(
                f"the file declares quantity {f.value!r}: expected {quantity!r}"
                + (" (or impedance, mobility)" if quantity == "apparent_mass" else ""),
                label,
                f.line,
                f.column,
            )
    if "convention" in fields:
        f = fields["convention"]
        try:
            out["convention"] = (parse_convention(f.value), f)
        except ValueError as exc:
            raise SpectrumFormatError(str(exc), label, f.line, f.column) from None
    if "unit" in fields:
        out["unit"] = fields["unit"]
    stated = {}
    for key, f in fields.items():
        if key not in ("quantity", "unit", "convention"):
            try:
                stated.update(parse_conditions({key: f.value}).to_dict())
            except ValueError as exc:
                raise SpectrumFormatError(str(exc), label, f.line, f.column) from None
    out["conditions"] = MeasurementConditions(**stated)
    return out


def _from_csv(text: str, quantity: str, label: str) -> tuple[Spectrum, dict]:
    declared = _declared(text, quantity, label)
    unit_field = declared.get("unit")
    default_unit = "" if unit_field is None else unit_field.value
    if quantity == "apparent_mass" and default_unit and source_of_unit(default_unit) is None:
        raise SpectrumFormatError(
            f"unit {default_unit!r} is not understood: expected kg, g, N*s/m or m/(N*s)",
            label,
            unit_field.line,
            unit_field.column,
        )
    layouts = []  # filled by the header check, before any data row is parsed

    def check(hl, names, units, raw_names):
        layouts.append(_csv_layout(hl, names, units, raw_names, quantity, label, default_unit))

    table = parse_table(text, label, _EXPECTED, check)
    columns, pair, scales, sources = layouts[0]
    if sources:
        ((unit_source, (written, column)),) = sources.items()
        where = (
            MetaField(written, unit_field.line, unit_field.column)
            if unit_field is not None and written == default_unit
            else MetaField(written, table.header_line, column)
        )
        if "source" in declared and declared["source"][0] != unit_source:
            given, f = declared["source"]
            raise SpectrumFormatError(
                f"the file declares quantity {given!r} (line {f.line}) but its unit "
                f"{written!r} is that of {unit_source}: expected them to agree",
                label,
                where.line,
                where.column,
            )
        declared["source"] = (unit_source, where)
        declared["unit"] = where
    data = table.data
    locate = {key: (table.lines, j + 1) for key, j in columns.items()}
    get = {key: data[:, j] * scales[key] for key, j in columns.items()}
    if pair == ("real", "imag"):
        values = get["real"] + 1j * get["imag"]
    else:
        _check_nonnegative(get["magnitude"], locate["magnitude"], label, "magnitude")
        values = get["magnitude"] * np.exp(1j * get.get("phase", 0.0))
    spectrum = _finish(
        get["frequency"],
        values,
        get.get("std"),
        get.get("coherence"),
        quantity,
        label,
        locate,
        table.header_line,
        {
            "format": "csv",
            "delimiter": table.delimiter,
            "decimal": table.decimal,
            "header_line": table.header_line,
            "columns": [
                {"header": table.raw_names[j], "reads_as": key, "unit": table.units[j]}
                for key, j in sorted(columns.items(), key=lambda item: item[1])
            ],
            "default_unit": default_unit,
            "head": [list(row) for row in table.head],
        },
        phase_known=pair != ("magnitude",),
    )
    return spectrum, declared


def _check_nonnegative(values, where, label, what, upper=None) -> None:
    lines, column = where
    bad = (values < 0) if upper is None else (values < 0) | (values > upper)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        expect = "a value >= 0" if upper is None else f"a value from 0 to {upper:g}"
        raise SpectrumFormatError(
            f"{what} {values[i]:g}: expected {expect}", label, int(lines[i]), column
        )


def _finish(
    freq, values, std, coherence, quantity, label, locate, end_line, meta, phase_known=True
) -> Spectrum:
    """Check frequencies, counts and ranges, sort, and build the spectrum (magnitude-only
    without `phase_known`)."""
    lines, fcol = locate["frequency"]
    bad = np.flatnonzero(freq <= 0)
    if bad.size:
        i = int(bad[0])
        raise SpectrumFormatError(
            f"frequency {freq[i]:g} Hz: expected a positive frequency", label, int(lines[i]), fcol
        )
    if std is not None:
        _check_nonnegative(std, locate["std"], label, "std")
    if coherence is not None:
        _check_nonnegative(coherence, locate["coherence"], label, "coherence", upper=1.0)
    if freq.size < MIN_ROWS:
        raise SpectrumFormatError(
            f"only {freq.size} data rows: expected at least {MIN_ROWS} frequencies",
            label,
            int(lines[-1]) + 1 if freq.size else end_line + 1,
            1,
        )
    warnings = []
    order = np.argsort(freq, kind="stable")
    if np.any(np.diff(freq) < 0):
        first = int(np.flatnonzero(np.diff(freq) < 0)[0]) + 1
        warnings.append(
            f"{label}: rows are not in increasing frequency order (line {int(lines[first])}); "
            "they were sorted"
        )
    fs = freq[order]
    dup = np.flatnonzero(np.diff(fs) == 0)
    if dup.size:
        a, b = sorted((int(order[dup[0]]), int(order[dup[0] + 1])))
        raise SpectrumFormatError(
            f"duplicate frequency {freq[b]:g} Hz, also on line {int(lines[a])}: expected each "
            "frequency once",
            label,
            int(lines[b]),
            fcol,
        )
    return Spectrum(
        fs,
        values[order],
        quantity,
        std=None if std is None else std[order],
        coherence=None if coherence is None else coherence[order],
        name=label,
        meta={**meta, "warnings": warnings},
        phase_known=phase_known,
    )


def _mat_unit(key: str, variable: str) -> str:
    """The unit a MAT variable is read in (values: the quantity's SI unit, shown as "")."""
    if key == "frequency":
        return "Hz"
    if key == "phase":
        return "rad" if variable == "phase_rad" else "deg"
    return ""


def _from_mat(vars_: dict, quantity: str, label: str) -> Spectrum:
    """Build a spectrum from MAT variables (frequency plus complex, real/imag or mag/phase)."""

    def find(key):
        return next((a for a in _ALIASES[key] if a in vars_), None)

    fkey = find("frequency")
    if fkey is None:
        raise SpectrumFormatError(
            f"no frequency vector among the variables {sorted(vars_)}: expected one named "
            "frequency_hz (or freq, f)",
            label,
            column="frequency_hz",
        )
    freq = mat_vector(vars_, fkey, label)
    n = freq.size
    keys = {"frequency": fkey}
    if find("real") and find("imag"):
        keys["real"], keys["imag"] = find("real"), find("imag")
    elif find("magnitude") and find("phase"):
        keys["magnitude"], keys["phase"] = find("magnitude"), find("phase")
    else:
        complex_keys = [k for k, v in vars_.items() if np.iscomplexobj(v) and k != fkey]
        preferred = [k for k in (quantity, "values", "value", "h", "frf") if k in complex_keys]
        if not complex_keys:
            raise SpectrumFormatError(
                f"no complex vector among {sorted(vars_)}: expected one, or "
                "real/imag or magnitude/phase_deg vectors",
                label,
                column="values",
            )
        if len(complex_keys) > 1 and not preferred:
            raise SpectrumFormatError(
                f"several complex vectors {sorted(complex_keys)}: expected one, or one named "
                f"{quantity!r} or 'values'",
                label,
                column="values",
            )
        keys["values"] = (preferred or complex_keys)[0]
    for key in ("std", "coherence"):
        if find(key) is not None:
            keys[key] = find(key)
    for k in keys.values():
        size = np.size(vars_[k])
        if size != n:
            raise SpectrumFormatError(
                f"variable {k!r} has {size} elements: expected {n}, as many as {fkey!r}",
                label,
                column=k,
            )
    index = np.arange(1, n + 1)
    get = {
        key: mat_vector(vars_, k, label, dtype=complex if key == "values" else float)
        for key, k in keys.items()
    }
    if "values" in get:
        values = get["values"]
    elif "real" in get:
        values = get["real"] + 1j * get["imag"]
    else:
        _check_nonnegative(get["magnitude"], (index, keys["magnitude"]), label, "magnitude")
        scale = 1.0 if keys["phase"] == "phase_rad" else np.pi / 180
        values = get["magnitude"] * np.exp(1j * scale * get["phase"])
    extras = {key: get[key] for key in ("std", "coherence") if key in get}
    locate = {key: (index, k) for key, k in keys.items()}
    return _finish(
        freq,
        values,
        extras.get("std"),
        extras.get("coherence"),
        quantity,
        label,
        locate,
        0,
        {
            "format": "mat",
            "columns": [
                {"header": k, "reads_as": key, "unit": _mat_unit(key, k)} for key, k in keys.items()
            ],
        },
    )


#: The fields of the spectrum JSON object (docs/contracts.md, "Spectrum JSON").
JSON_FIELDS = (
    "quantity",
    "unit",
    "name",
    "frequency_hz",
    "real",
    "imag",
    "magnitude",
    "phase_deg",
    "std",
    "coherence",
    "phase_known",
)
#: Units of the JSON fields that are not in the quantity's unit.
_JSON_UNITS = {"frequency_hz": "Hz", "phase_deg": "deg", "coherence": "1"}
#: Agreement required of real/imag and magnitude/phase_deg given together (relative to |value|).
POLAR_TOLERANCE = 1e-6


def spectrum_to_json(spectrum: Spectrum) -> dict:
    """Return the spectrum JSON object (the one shape of a spectrum in files, CLI and API).

    Keys ``quantity``, ``unit``, ``name`` (null when unnamed), ``frequency_hz`` [Hz], ``real``,
    ``imag``, ``magnitude``, ``phase_deg`` [deg] (the same complex values twice, for plotting
    without arithmetic), ``std`` and ``coherence`` (null when absent), ``phase_known`` (false
    for a magnitude-only spectrum, whose ``real``, ``imag`` and ``phase_deg`` are null); arrays
    as lists of floats.
    `spectrum_from_json` reads it back.
    """
    v = spectrum.values
    known = spectrum.phase_known  # a magnitude-only spectrum has no real, imag or phase
    return {
        "quantity": spectrum.quantity,
        "unit": spectrum.unit,
        "name": spectrum.name or None,
        "frequency_hz": spectrum.freq_hz.tolist(),
        "real": v.real.tolist() if known else None,
        "imag": v.imag.tolist() if known else None,
        "magnitude": np.abs(v).tolist(),
        "phase_deg": np.angle(v, deg=True).tolist() if known else None,
        "std": None if spectrum.std is None else spectrum.std.tolist(),
        "coherence": None if spectrum.coherence is None else spectrum.coherence.tolist(),
        "phase_known": known,
    }


def _json_array(obj: dict, key: str, label: str) -> np.ndarray | None:
    """Return field `key` as a float array (None when absent or null), refusing bad elements."""
    value = obj.get(key)
    if value is None:
        return None
    if not isinstance(value, list):
        raise SpectrumFormatError(
            f"field {key!r} is a {type(value).__name__}: expected a list of numbers",
            label,
            column=key,
        )
    for i, x in enumerate(value):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not np.isfinite(x):
            raise SpectrumFormatError(f"{x!r}: expected a finite number", label, i + 1, key)
    return np.asarray(value, dtype=float)


def _magnitude_alone(arrays: dict) -> bool:
    """Return whether the value fields given are `magnitude` alone (a magnitude-only spectrum)."""
    return set(arrays) & {"real", "imag", "magnitude", "phase_deg"} == {"magnitude"}


def _json_values(arrays: dict, label: str) -> np.ndarray:
    """Return the complex values from real/imag and/or magnitude/phase_deg, or the magnitudes
    (a magnitude-only spectrum: `magnitude` alone)."""
    if _magnitude_alone(arrays):
        magnitude = arrays["magnitude"]
        _check_nonnegative(
            magnitude, (np.arange(1, magnitude.size + 1), "magnitude"), label, "magnitude"
        )
        return magnitude.astype(complex)
    pairs = {"cartesian": ("real", "imag"), "polar": ("magnitude", "phase_deg")}
    given = {}
    for kind, (a, b) in pairs.items():
        if (a in arrays) != (b in arrays):
            have, lack = (a, b) if a in arrays else (b, a)
            raise SpectrumFormatError(
                f"missing field {lack!r}: {have!r} needs it", label, column=lack
            )
        if a in arrays:
            given[kind] = (arrays[a], arrays[b])
    if not given:
        raise SpectrumFormatError(
            "missing field 'real': expected real and imag, or magnitude and phase_deg (or "
            "magnitude alone)",
            label,
            column="real",
        )
    if "polar" in given:
        magnitude, phase_deg = given["polar"]
        _check_nonnegative(
            magnitude, (np.arange(1, magnitude.size + 1), "magnitude"), label, "magnitude"
        )
        polar = magnitude * np.exp(1j * np.deg2rad(phase_deg))
        if "cartesian" not in given:
            return polar
    real, imag = given["cartesian"]
    values = real + 1j * imag
    if "polar" in given:
        off = np.abs(polar - values) > POLAR_TOLERANCE * np.maximum(np.abs(values), 1e-300)
        if np.any(off):
            i = int(np.flatnonzero(off)[0])
            raise SpectrumFormatError(
                f"magnitude {magnitude[i]:g}, phase_deg {phase_deg[i]:g} disagree with real "
                f"{real[i]:g}, imag {imag[i]:g}: give one pair, or both describing the same value",
                label,
                i + 1,
                "magnitude",
            )
    return values


def spectrum_from_json(obj, quantity: str | None = None, name: str | None = None) -> Spectrum:
    """Build a spectrum from its JSON object, refusing bad fields by name and element.

    The one parser of spectrum JSON: files (`read_spectrum`), the REST upload and every other
    JSON input apply the same rules as the CSV reader (at least `MIN_ROWS` positive, distinct
    frequencies, finite values; rows out of order are sorted with a warning).

    Parameters
    ----------
    obj : dict
        ``{"quantity", "unit"?, "name"?, "frequency_hz", "real", "imag"}`` or ``magnitude``,
        ``phase_deg`` [deg] instead of (or consistent with) ``real``, ``imag``; optional ``std``
        (of the complex value, the unit of the values) and ``coherence`` (0-1); null is absent.
        ``unit`` may be a scaled unit of the quantity (``g``, ``N/mm``).
    quantity : str, optional
        The quantity expected; ``obj["quantity"]`` must match it when both are given.
    name : str, optional
        Label for messages and the spectrum (default ``obj["name"]`` or ``<json>``).

    Raises
    ------
    SpectrumFormatError
        Names the label, the element (as ``line``, 1-based) and the field (as ``column``).
    """
    label = name or (obj.get("name") if isinstance(obj, dict) else None) or "<json>"
    if not isinstance(obj, dict):
        raise SpectrumFormatError(
            f"got a JSON {type(obj).__name__}: expected an object with frequency_hz, real, imag",
            label,
        )
    unknown = sorted(set(obj) - set(JSON_FIELDS))
    if unknown:
        raise SpectrumFormatError(
            f"unknown field {unknown[0]!r}: expected only {', '.join(JSON_FIELDS)}",
            label,
            column=unknown[0],
        )
    given = obj.get("quantity") or quantity
    if quantity is not None and given != quantity:
        raise SpectrumFormatError(
            f"quantity {given!r}: expected {quantity!r}", label, column="quantity"
        )
    if given not in UNITS:
        raise SpectrumFormatError(
            f"quantity {given!r}: expected one of {', '.join(QUANTITIES)}",
            label,
            column="quantity",
        )
    unit = obj.get("unit") or UNITS[given]
    if not isinstance(unit, str):
        raise SpectrumFormatError(f"unit {unit!r}: expected a string", label, column="unit")
    table = {**_VALUE_UNITS[given], UNITS[given].lower(): 1.0}
    if unit.lower().replace(" ", "") not in table:
        raise SpectrumFormatError(
            f"unit {unit!r}: expected {', '.join(table)}", label, column="unit"
        )
    scale = table[unit.lower().replace(" ", "")]
    keys = ("frequency_hz", "real", "imag", "magnitude", "phase_deg", "std", "coherence")
    arrays = {k: a for k in keys if (a := _json_array(obj, k, label)) is not None}
    if "frequency_hz" not in arrays:
        raise SpectrumFormatError("missing field 'frequency_hz'", label, column="frequency_hz")
    n = arrays["frequency_hz"].size
    for key, arr in arrays.items():
        if arr.size != n:
            raise SpectrumFormatError(
                f"field {key!r} has {arr.size} values: expected {n}, as many as frequency_hz",
                label,
                column=key,
            )
    values = _json_values(arrays, label)
    flag = obj.get("phase_known", True)
    if not isinstance(flag, bool):
        raise SpectrumFormatError(
            f"phase_known {flag!r}: expected true or false", label, column="phase_known"
        )
    phase_known = flag and not _magnitude_alone(arrays)
    index = np.arange(1, n + 1)
    locate = {
        "frequency": (index, "frequency_hz"),
        "std": (index, "std"),
        "coherence": (index, "coherence"),
    }
    std = arrays.get("std")
    return _finish(
        arrays["frequency_hz"],
        values * scale,
        None if std is None else std * scale,
        arrays.get("coherence"),
        given,
        label,
        locate,
        0,
        {
            "format": "json",
            "columns": [
                {"header": k, "reads_as": k, "unit": _JSON_UNITS.get(k, unit)} for k in arrays
            ],
        },
        phase_known=phase_known,
    )


def spectrum_to_csv(spectrum: Spectrum) -> str:
    """Return the canonical CSV text of a spectrum (see `write_spectrum_csv`)."""
    columns = [spectrum.freq_hz, spectrum.values.real, spectrum.values.imag]
    header = ["frequency_hz", "real", "imag"]
    if not spectrum.phase_known:
        columns, header = [spectrum.freq_hz, spectrum.magnitude], ["frequency_hz", "magnitude"]
    for key in ("std", "coherence"):
        arr = getattr(spectrum, key)
        if arr is not None:
            columns.append(arr)
            header.append(key)
    lines = [
        f"# quantity: {spectrum.quantity}; unit: {spectrum.unit}; convention: {CONVENTIONS['plus']}"
    ]
    lines.extend(f"# note: {note}" for note in spectrum.meta.get("notes", ()))
    conditions = spectrum.meta.get("conditions")
    if conditions is not None:
        lines.extend(
            f"# {key}: {value!r}" if isinstance(value, float) else f"# {key}: {value}"
            for key, value in conditions.to_dict().items()
        )
    lines.append(",".join(header))
    lines.extend(",".join(map(repr, row)) for row in np.column_stack(columns).tolist())
    return "\n".join(lines) + "\n"


def write_spectrum_csv(spectrum: Spectrum, target) -> None:
    """Write a spectrum as canonical CSV: ``frequency_hz,real,imag[,std][,coherence]``
    (``frequency_hz,magnitude[,...]`` for a magnitude-only spectrum).

    A first comment line records quantity, unit and time convention (always e^(+i omega t));
    then ``# note:`` lines say what was converted on reading and ``# key: value`` lines give the
    test conditions (``meta["conditions"]``), so that they travel with the data. Every number
    is written as the shortest decimal that reads back as the same float (Python's ``repr``),
    so reading the file back is lossless and ``0.985865`` is not written as
    ``0.98586499999999999``.

    Parameters
    ----------
    spectrum : Spectrum
        The spectrum, in SI units.
    target : str, Path or text buffer
        File path, or an object with a ``write(str)`` method.
    """
    text = spectrum_to_csv(spectrum)
    if hasattr(target, "write"):
        target.write(text)
    else:
        Path(target).write_text(text, encoding="utf-8", newline="\n")

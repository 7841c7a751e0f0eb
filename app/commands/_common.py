"""Helpers shared by sub-commands: registration, parameter and data options, reading spectra."""

from __future__ import annotations

import argparse
import inspect
import json
import sys
from collections.abc import Callable, Collection, Mapping
from pathlib import Path

from app.io import read_spectrum
from app.io.metadata import SOURCE_QUANTITIES
from app.measure.conditions import MeasurementConditions, setup_differences
from app.measure.sanity import check
from app.physics import Model, Spectrum

__all__ = [
    "MEASURED_OPTIONS",
    "add_command",
    "add_input_options",
    "add_measured_options",
    "add_parameter_options",
    "calibration_conditions",
    "parameter_help",
    "parse_parameters",
    "read_input",
    "read_measured",
    "warn",
    "warn_setup",
]


#: The option and metavar of each measured-spectrum file a command reads, by quantity.
MEASURED_OPTIONS = {
    "apparent_mass": ("--apparent-mass", "A.csv"),
    "dynamic_stiffness": ("--dynamic-stiffness", "K.csv"),
    "transmissibility": ("--transmissibility", "T.csv"),
}


def add_command(
    sub: argparse._SubParsersAction,
    doc: str,
    run: Callable[[argparse.Namespace], int] | None,
    *,
    epilog: str | None = None,
) -> argparse.ArgumentParser:
    """Add the sub-command a docstring documents; return its parser for the command's options.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-commands to add to.
    doc : str
        ``"``glovelab NAME``: one-line help.\n\nDescription paragraphs."``: the module's
        docstring, so that ``--help`` says what the module says of itself.
    run : callable or None
        ``run(args) -> exit status``; None for a command of sub-commands.
    epilog : str, optional
        Printed as written below the options (e.g. `parameter_help`); the description then too.
    """
    summary, _, description = inspect.cleandoc(doc).partition("\n\n")
    head, sep, help = " ".join(summary.split()).partition(": ")
    if not (sep and head.startswith("``glovelab ") and head.endswith("``")):
        raise ValueError(f"{summary!r}: expected '``glovelab NAME``: help'")
    layout = {"epilog": epilog, "formatter_class": argparse.RawDescriptionHelpFormatter}
    parser = sub.add_parser(
        head.removeprefix("``glovelab ").removesuffix("``").split()[-1],
        help=help.removesuffix("."),
        description=description or None,
        **(layout if epilog else {}),
    )
    if run is not None:
        parser.set_defaults(func=run)
    return parser


def add_measured_options(
    parser: argparse.ArgumentParser, helps: dict[str, str], required: Collection[str] = ()
) -> None:
    """Add the measured-spectrum file options and how the files are read (`add_input_options`).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    helps : dict
        ``{quantity: help}``: one file option of `MEASURED_OPTIONS` per quantity.
    required : collection of str
        The quantities whose file must be given.
    """
    for quantity, text in helps.items():
        option, metavar = MEASURED_OPTIONS[quantity]
        parser.add_argument(
            option, type=Path, required=quantity in required, metavar=metavar, help=text
        )
    add_input_options(parser)


def warn(message: str, prefix: str = "warning") -> None:
    """Print one warning (or note) line on stderr."""
    print(f"{prefix}: {message}", file=sys.stderr)


def add_input_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--from`` and ``--convention``: how the measured spectrum files are to be read."""
    parser.add_argument(
        "--from",
        dest="source_quantity",
        choices=tuple(SOURCE_QUANTITIES),
        help="what the apparent-mass file holds: apparent_mass [kg], impedance Z = F/v "
        "[N*s/m] (M = Z/(i omega)) or mobility Y = v/F [m/(N*s)] (M = 1/(i omega Y)); default: "
        "what its column units or '# quantity:' line say, else apparent mass",
    )
    parser.add_argument(
        "--convention",
        choices=("plus", "minus"),
        help="time convention of the files' complex values: plus = exp(+iwt) (GloveLab's), "
        "minus = exp(-iwt) (conjugated on reading); default: each file's '# convention:' "
        "line, else plus",
    )


def read_input(path: Path, quantity: str, args: argparse.Namespace) -> Spectrum:
    """Read a measured spectrum with the ``--from`` / ``--convention`` options; warn on stderr.

    Prints the file's repairs, the conversions done (``note:``) and the failed sanity checks
    (`app.measure.sanity.check`) on stderr, so that stdout stays the command's result.
    """
    source = getattr(args, "source_quantity", None)
    spectrum = read_spectrum(
        path,
        quantity,
        source_quantity=source if quantity == "apparent_mass" else None,
        convention=getattr(args, "convention", None),
    )
    for note in spectrum.meta.get("notes", ()):
        warn(note, "note")
    for message in spectrum.meta.get("warnings", ()):
        warn(message)
    for finding in check(quantity, spectrum):
        if not finding.passed:
            warn(finding.message)
    return spectrum


def read_measured(
    paths: Mapping[str, Path | None], args: argparse.Namespace
) -> dict[str, Spectrum]:
    """Read the measured spectra given (`read_input`; None: not given) by quantity.

    A transmissibility measured in another set-up than the apparent mass is warned of by the
    calibration's and the diagnosis's own warnings (`app.services.setup_warnings`).
    """
    return {q: read_input(path, q, args) for q, path in paths.items() if path is not None}


def warn_setup(hand: MeasurementConditions | None, sample: MeasurementConditions | None) -> None:
    """Warn when the hand's calibration data and the transmissibility set-up differ."""
    if hand is None:
        return
    for line in setup_differences(hand, sample):
        warn(f"{line}: the set-ups differ, so the predicted transmissibility may not apply")


def parameter_help(model: Model) -> str:
    """Return a table of every parameter with unit and default, for ``--help``."""
    lines = ["parameters (--set NAME=VALUE):"]
    for p in model.params.values():
        lines.append(f"  {p.name:<11} {p.default:<10g} {p.unit:<10} {p.description}")
    lines.append(
        "  Mt          (none)     kg         body mass; sets m1 and m2 by the paper's rule"
    )
    return "\n".join(lines)


def add_parameter_options(parser: argparse.ArgumentParser, model: Model) -> None:
    """Add ``--set NAME=VALUE`` (repeatable) and ``--params FILE.json``.

    The table of `model`'s parameters (`parameter_help`) is printed below the options.
    """
    parser.epilog = parameter_help(model)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set one parameter (repeatable), e.g. --set k1=2500 --set c4=3.1",
    )
    parser.add_argument(
        "--params",
        type=Path,
        metavar="FILE.json",
        help="JSON object {name: value} of parameters (--set wins over it)",
    )


def calibration_conditions(args: argparse.Namespace) -> MeasurementConditions | None:
    """Return the test conditions of the apparent mass a ``--params`` result.json was fitted to.

    None when ``--params`` is not a calibration result or its data state no conditions.
    """
    if getattr(args, "params", None) is None:
        return None
    try:
        loaded = json.loads(args.params.read_text(encoding="utf-8"))
        stated = loaded["data"]["apparent_mass"]["conditions"]
        return MeasurementConditions(**stated) if stated else None
    except (json.JSONDecodeError, KeyError, TypeError):
        return None  # not a calibration result: parse_parameters reports bad JSON


def parse_parameters(args: argparse.Namespace) -> dict[str, float]:
    """Return the parameters given by ``--params`` and ``--set``; ValueError names the bad one."""
    values: dict[str, float] = {}
    if args.params is not None:
        try:
            loaded = json.loads(args.params.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ValueError(
                f"{args.params}: line {exc.lineno}, column {exc.colno}: invalid JSON: {exc.msg}"
            ) from None
        if not isinstance(loaded, dict):
            raise ValueError(f"{args.params}: expected a JSON object {{name: value}}")
        if isinstance(loaded.get("parameters"), dict):  # a calibration result.json
            loaded = {
                k: (v["value"] if isinstance(v, dict) else v)
                for k, v in loaded["parameters"].items()
            }
        for name, value in loaded.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{args.params}: parameter {name} = {value!r} is not a number")
            values[name] = float(value)
    for item in args.set:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set {item!r}: expected NAME=VALUE, e.g. --set k1=2500")
        try:
            values[name.strip()] = float(text)
        except ValueError:
            raise ValueError(
                f"--set {item!r}: parameter {name.strip()} = {text!r} is not a number"
            ) from None
    return values

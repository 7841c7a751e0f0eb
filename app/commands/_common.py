"""Helpers shared by sub-commands: the model parameter options."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from app.physics import Model

__all__ = ["add_parameter_options", "parameter_help", "parse_parameters"]


def parameter_help(model: Model) -> str:
    """Return a table of every parameter with unit and default, for ``--help``."""
    lines = ["parameters (--set NAME=VALUE):"]
    for p in model.params.values():
        lines.append(f"  {p.name:<11} {p.default:<10g} {p.unit:<10} {p.description}")
    lines.append(
        "  Mt          (none)     kg         body mass; sets m1 and m2 by the paper's rule"
    )
    return "\n".join(lines)


def add_parameter_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--set NAME=VALUE`` (repeatable) and ``--params FILE.json``."""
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

"""``glovelab calibrate``: fit the hand model to an apparent mass or the glove model to a dynamic
stiffness.

Bounded multi-start least-squares calibration with standard errors, 95 % intervals,
identifiability and goodness of fit. --set / --params give start values of free parameters and
values of fixed ones (a hand result.json may be passed to --params of the glove calibration).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from app.calibrate import DEFAULT_BAND_HZ, OBJECTIVES, CalibrationResult
from app.physics import paper_model
from app.services import PARTS, run_calibration
from app.services.calibrate import DEFAULT_STARTS

from ._common import (
    add_command,
    add_measured_options,
    add_parameter_options,
    parse_parameters,
    read_measured,
)

__all__ = ["format_summary", "register", "run"]

#: Half-widths below this fraction of the value are round-off of an end at the value [1].
_ROUND_OFF = 1e-9

_HAND = """``glovelab calibrate hand``: fit the hand to a measured apparent mass (optionally with a
transmissibility)."""
_GLOVE = """``glovelab calibrate glove``: fit the glove to a measured dynamic stiffness."""


def _names(text: str, option: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ValueError(f"{option} {text!r}: expected comma-separated parameter names")
    return names


def _bounds(items: list[str]) -> dict[str, tuple[float, float]]:
    out = {}
    for item in items:
        name, sep, rest = item.partition("=")
        lo, colon, hi = rest.partition(":")
        try:
            if not (sep and colon and name.strip()):
                raise ValueError
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise ValueError(
                f"--bound {item!r}: expected NAME=LO:HI, e.g. --bound k1=100:1e5"
            ) from None
    return out


def _add_common(parser: argparse.ArgumentParser, part: str) -> None:
    default_free = PARTS[part][2]
    parser.add_argument(
        "--band",
        nargs=2,
        type=float,
        default=DEFAULT_BAND_HZ,
        metavar=("LO", "HI"),
        help="fitting band [Hz] (default 20 200, as the paper)",
    )
    parser.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="default",
        help="default: relative complex residual (std-weighted when the file has std); "
        "paper: the paper's eq. 7 / eq. 8",
    )
    parser.add_argument(
        "--free",
        metavar="NAMES",
        help=f"comma-separated parameters to fit (default {','.join(default_free)})",
    )
    parser.add_argument(
        "--fix", metavar="NAMES", help="comma-separated parameters to hold fixed, e.g. k2,c2"
    )
    parser.add_argument(
        "--bound",
        action="append",
        default=[],
        metavar="NAME=LO:HI",
        help="override a parameter's bounds (repeatable)",
    )
    parser.add_argument(
        "--starts", type=int, default=DEFAULT_STARTS, help="maximum local optimisations"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the candidate starts")
    parser.add_argument(
        "--paper-caps", action="store_true", help="cap k2 and c2 as the paper did (Table 2)"
    )
    parser.add_argument("--out", type=Path, metavar="FILE.json", help="write result.json here")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_parameter_options(parser, paper_model())


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``calibrate hand`` and ``calibrate glove``."""
    parser = add_command(sub, __doc__, None)
    which = parser.add_subparsers(dest="part", metavar="PART", required=True)
    hand = add_command(which, _HAND, run)
    add_measured_options(
        hand,
        {
            "apparent_mass": "measured apparent mass at the palm (spectrum CSV, kg; or an "
            "impedance N*s/m or mobility m/(N*s), see --from)",
            "transmissibility": "measured glove transmissibility for a joint fit (glove "
            "parameters fixed)",
        },
        required=("apparent_mass",),
    )
    hand.add_argument(
        "--weight-transmissibility",
        type=float,
        default=1.0,
        metavar="W",
        help="relative weight of the transmissibility in a joint fit",
    )
    _add_common(hand, "hand")
    glove = add_command(which, _GLOVE, run)
    add_measured_options(
        glove,
        {"dynamic_stiffness": "measured glove dynamic stiffness (spectrum CSV, N/m)"},
        required=("dynamic_stiffness",),
    )
    _add_common(glove, "glove")


def _progress(fraction: float, stage: str) -> None:
    width = 20
    done = int(round(fraction * width))
    print(
        f"calibrate: [{'#' * done}{'.' * (width - done)}] {fraction:4.0%} {stage}", file=sys.stderr
    )


def format_summary(result: CalibrationResult, units: dict[str, str]) -> str:
    """Return the human summary table of a calibration.

    An interval from the profile likelihood says so in the note column, with its half-widths
    below and above the value, to read beside the stderr (which is the covariance's).
    """
    lines = [
        f"model {result.model}, objective {result.objective}, {result.method.replace('_', ' ')}"
        f" ({result.n_best} of {result.n_starts} starts reached the best cost)",
        f"{'parameter':<11} {'value':>11} {'stderr':>10} {'95 % interval':>25}  {'unit':<10} note",
    ]
    for name in result.free:
        lo, hi = result.ci95[name]
        notes = []
        if result.at_bound[name]:
            notes.append("at bound")
        if not result.identifiable[name]:
            notes.append("not identifiable")
        if result.interval_method.get(name) == "profile":
            value = abs(result.values[name])
            below, above = (
                0.0 if h <= _ROUND_OFF * value else h for h in result.profile_halfwidth[name]
            )
            notes.append(f"interval from the profile likelihood (-{below:.3g} / +{above:.3g})")
        lines.append(
            f"{name:<11} {result.values[name]:>11.5g} {result.stderr[name]:>10.3g} "
            f"{f'{lo:.4g} .. {hi:.4g}':>25}  {units[name]:<10} {', '.join(notes)}"
        )
    fixed = [n for n in result.values if n not in result.free]
    lines.append("fixed: " + ", ".join(f"{n}={result.values[n]:g}" for n in fixed))
    for q, rms in result.rms_relative_error.items():
        out = result.rms_relative_error_out.get(q)
        extra = f", out of band {out:.3f}" if out is not None else ""
        lines.append(f"RMS relative error {q}: {rms:.4f} in band{extra}")
    chi2 = "" if result.chi2_reduced is None else f", chi2/nu {result.chi2_reduced:.3f}"
    lines.append(
        f"cost {result.cost:.6g}, points {result.n_points}, AIC {result.aic:.2f}, "
        f"BIC {result.bic:.2f}{chi2}"
    )
    lines.extend(f"warning: {w}" for w in result.warnings)
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the calibration, print the summary and write ``result.json``."""
    model = paper_model()
    files = {PARTS[args.part][0]: getattr(args, PARTS[args.part][0])}
    weights = None
    if args.part == "hand" and args.transmissibility is not None:
        files["transmissibility"] = args.transmissibility
        weights = {"transmissibility": args.weight_transmissibility}
    data = read_measured(files, args)
    result = run_calibration(
        args.part,
        data,
        model=model,
        free=_names(args.free, "--free") if args.free else None,
        fix=_names(args.fix, "--fix") if args.fix else (),
        params=parse_parameters(args),
        bounds=_bounds(args.bound),
        band_hz=tuple(args.band),
        weights=weights,
        objective=args.objective,
        starts=args.starts,
        seed=args.seed,
        progress=None if args.quiet else _progress,
        paper_caps=args.paper_caps,
    )
    units = {name: p.unit for name, p in model.params.items()}
    print(format_summary(result, units))
    if args.out is not None:
        payload = result.to_dict()
        payload["data"] = {
            q: {
                "file": str(files[q]),
                "name": s.name,
                "conditions": s.meta["conditions"].to_dict(),
                "notes": list(s.meta["notes"]),
            }
            for q, s in data.items()
        }
        args.out.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {args.out}")
    return 0

"""``glovelab demo``: regenerate the synthetic demo datasets (deterministic, seeded)."""

from __future__ import annotations

import argparse
from pathlib import Path

from app.demo import SEED, generate

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` sub-command."""
    parser = sub.add_parser(
        "demo",
        help="regenerate the synthetic demo datasets",
        description="Write the demo apparent mass (median of 14 synthetic subjects), glove "
        "dynamic stiffness, transmissibility and raw recordings, from the truth model of "
        f"app.demo (paper hand + two-segment arm, Zener glove), seed {SEED}.",
    )
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="output folder")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Generate the files and list them."""
    written = generate(args.out)
    for key, path in written.items():
        print(f"{key:<18} {path}")
    return 0

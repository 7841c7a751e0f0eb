"""A small Dockerfile reader for the static checks (no Docker engine runs on CI machines)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Instruction", "exec_form", "final_stage", "read_dockerfile"]


@dataclass(frozen=True)
class Instruction:
    """One Dockerfile instruction: keyword (upper case), argument text, 1-based line."""

    keyword: str
    args: str
    line: int


def read_dockerfile(path: Path) -> list[Instruction]:
    """Return the instructions of `path`, continuation lines joined, comments dropped."""
    instructions, pending, start = [], "", 0
    for number, raw in enumerate(path.read_text().splitlines(), 1):
        stripped = raw.strip()
        if not pending and (not stripped or stripped.startswith("#")):
            continue
        if pending and stripped.startswith("#"):
            continue
        if not pending:
            start = number
        if stripped.endswith("\\"):
            pending += stripped[:-1] + " "
            continue
        text = pending + stripped
        pending = ""
        keyword, _, args = text.partition(" ")
        instructions.append(Instruction(keyword.upper(), re.sub(r"\s+", " ", args).strip(), start))
    return instructions


def final_stage(instructions: list[Instruction]) -> list[Instruction]:
    """Return the instructions of the last build stage (from its ``FROM`` on)."""
    starts = [i for i, ins in enumerate(instructions) if ins.keyword == "FROM"]
    return instructions[starts[-1] :]


def exec_form(args: str) -> list[str]:
    """Return the argv of an exec-form ``CMD``/``HEALTHCHECK ... CMD`` argument (a JSON list)."""
    value = json.loads(args[args.index("[") :])
    if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
        raise ValueError(f"not an exec-form list: {args}")
    return value

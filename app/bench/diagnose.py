"""Diagnosis on concealed effects: confusion matrix, before/after error and time per diagnosis.

Datasets come from `app.diagnose.synthetic`: truth models that contain one effect in a form
that is not the candidate extension's (a two-segment arm, power-law or Zener foams, two tissue
layers, a palm adapter on a finite contact stiffness, a Butterworth filter in one channel),
parameters drawn per seed, multiplicative noise of 2-4 % in magnitude and 1-3 deg in phase,
plus datasets from the base model alone. Each is diagnosed with all three spectra; the table
compares the true effect with the top-ranked one (``none`` when nothing was left out).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from app.diagnose import diagnose
from app.diagnose.diagnosis import _calibrate_base
from app.diagnose.evidence import gather
from app.diagnose.synthetic import EFFECTS, make_dataset
from app.physics import paper_model

__all__ = ["add_arguments", "run"]

#: Targets of the issue.
TOP1_TARGET = 0.90
EMPTY_TARGET = 0.95
SECONDS_TARGET = 10.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``glovelab bench diagnose``."""
    parser.add_argument(
        "--datasets", type=int, default=60, help="datasets with a concealed effect (round robin)"
    )
    parser.add_argument(
        "--base-datasets", type=int, default=20, help="datasets from the base model alone"
    )
    parser.add_argument("--seed", type=int, default=0, help="first seed")


def _confusion(rows: list[tuple[str, str]]) -> str:
    labels = list(EFFECTS)
    width = max(len(x) for x in labels) + 2
    head = "true \\ top".ljust(width) + "".join(f"{x[:10]:>11}" for x in labels)
    lines = [head]
    for truth in labels:
        counts = [sum(1 for t, p in rows if t == truth and p == pred) for pred in labels]
        if sum(counts):
            lines.append(truth.ljust(width) + "".join(f"{c:>11d}" for c in counts))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Generate, diagnose and print the confusion matrix and the summary figures."""
    if args.datasets < 0 or args.base_datasets < 0 or args.datasets + args.base_datasets == 0:
        raise ValueError("--datasets and --base-datasets must be >= 0 and not both 0")
    effects = EFFECTS[1:]
    jobs = [
        (effects[i % len(effects)], args.seed + i // len(effects)) for i in range(args.datasets)
    ]
    jobs += [("none", args.seed + i) for i in range(args.base_datasets)]
    rows, seconds, cpu_seconds, base_seconds = [], [], [], []
    errors: dict[str, list[tuple[float, float]]] = {}
    model = paper_model()
    for n, (effect, seed) in enumerate(jobs, 1):
        ds = make_dataset(effect, seed)
        t = time.perf_counter()
        _calibrate_base(model, gather(ds.data), (20.0, 200.0), None)
        base_seconds.append(time.perf_counter() - t)
        t, cpu = time.perf_counter(), time.process_time()
        result = diagnose(ds.data)
        seconds.append(time.perf_counter() - t)
        cpu_seconds.append(time.process_time() - cpu)
        rows.append((effect, result.top))
        if effect != "none":
            for q, (before, after) in result.improvement.items():
                errors.setdefault(q, []).append((before, after))
        print(
            f"[{n}/{len(jobs)}] seed {seed} {effect:<22} -> {result.top:<22} "
            f"{seconds[-1]:5.1f} s  ({ds.description})",
            file=sys.stderr,
            flush=True,
        )
    print(_confusion(rows))
    effect_rows = [(t, p) for t, p in rows if t != "none"]
    base_rows = [(t, p) for t, p in rows if t == "none"]
    print()
    if effect_rows:
        acc = np.mean([t == p for t, p in effect_rows])
        verdict = "PASS" if acc >= TOP1_TARGET else "FAIL"
        print(
            f"top-1 accuracy on {len(effect_rows)} concealed-effect datasets: {100 * acc:.1f} % "
            f"(target >= {100 * TOP1_TARGET:.0f} %: {verdict})"
        )
    if base_rows:
        empty = np.mean([p == "none" for _, p in base_rows])
        verdict = "PASS" if empty >= EMPTY_TARGET else "FAIL"
        print(
            f"left_out empty on {len(base_rows)} base-model datasets: {100 * empty:.1f} % "
            f"(target >= {100 * EMPTY_TARGET:.0f} %: {verdict})"
        )
    if errors:
        print("mean RMS relative error on concealed-effect datasets, before -> after:")
        for q, pairs in errors.items():
            b, a = np.mean(pairs, axis=0)
            print(f"  {q:<18} {100 * b:6.1f} % -> {100 * a:6.1f} %")
    s = np.asarray(seconds)
    verdict = "PASS" if s.max() < SECONDS_TARGET else "FAIL"
    print(
        f"time per diagnosis (three spectra): median {np.median(s):.2f} s, max {s.max():.2f} s "
        f"(target < {SECONDS_TARGET:.0f} s: {verdict}); baseline, base calibration alone: "
        f"median {np.median(base_seconds):.3f} s"
    )
    print(
        f"CPU time per diagnosis (this process; the wall time includes waiting for a shared "
        f"CPU): median {np.median(cpu_seconds):.2f} s, max {np.max(cpu_seconds):.2f} s"
    )
    return 0

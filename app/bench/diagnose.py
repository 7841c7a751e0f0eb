"""Diagnosis on concealed physics: family pass rates, confusion, reliability, time per diagnosis.

Every dataset is built by `app.synthetic` from `app.physics` pieces, never by the diagnosis's
own extension functions: multi-segment and distributed arms, two tissue layers with viscous or
structural damping, power-law, Zener, Prony-series and fractional-Zener foams, a palm adapter
on a contact stiffness, Butterworth filters from `scipy.signal`, accelerometers on compliant
mounts, bolted fixtures whose mass was not cancelled, a glove compressed by a densification
law. Families (issue 13, item 9):

``single``
    One effect (each of the eight ids in turn, every variant), all three measurements, 2-4 %
    noise. Pass: the effect is named and nothing else.
``compound``
    Two effects at once. Pass: both named, nothing else.
``sweep``
    One effect at strengths 0.05, 0.15, 0.4 and 1 of its nominal size. Pass: nothing wrong
    named (naming nothing is right for a weak case); the nominal strength must be named.
    The smallest strength at which each effect was named is reported.
``subsets``
    One effect, only some of the measurements (all seven non-empty subsets). Pass: an effect
    identifiable from the subset is named; one it cannot be told apart in may be named or
    not; one invisible in it must not be named; nothing else is named.
``noise``
    One effect at nominal strength, 6-8 % noise, on a coarse grid (10-500 Hz in 5 Hz steps,
    like hand-arm data measured on a handle) or a log grid. Pass as ``single``.
``oov``
    Physics unlike every candidate (a tissue stiffness dip, a thumb resonance, an H1 bias in a
    coherence loss band, a handle bending mode, the hand gripping harder in the
    transmissibility test). Pass: not called ``explained``.
``null``
    The base model alone, with outliers, coherence dips or heteroscedastic noise. Pass: silent
    (``no_mismatch`` or nothing in ``left_out``).

``--moduli transmissibility`` (or ``all``) gives the transmissibility (or every quantity) of
every case as moduli only, as an ISO 10819 table does (`as_moduli`): a delay in such a quantity
changes only what was not measured, so it is no longer required there (naming it would still
be wrong nowhere: it cannot be named).

``--baseline before.json`` (the ``--json`` file of an earlier run) ends the report with every
case of both runs whose verdict or named effects (probabilities to 2 decimals) differ, and the
right count of each: how a change meant to keep behaviour is checked on every seed.

The scoring (`score`) is a pure function of the truth record and the diagnosis JSON (version 2
of the contract in docs/diagnosis.md). The default 160 datasets took 5.6 CPU-minutes on the
diagnosis of December 2026 (median 1.7 s per diagnosis): about 3 minutes with ``--jobs 2`` on
an idle 2-core machine, 16 minutes on the shared one at load 12.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace

import numpy as np
from scipy.stats import binomtest

from app.diagnose import diagnose
from app.synthetic import (
    EFFECTS,
    OOV_KINDS,
    QUANTITY_NAMES,
    VARIANTS,
    NoiseSpec,
    Truth,
    effect_stage,
    grids,
    measure,
    oov_stage,
    scattered_parameters,
)

__all__ = [
    "FAMILIES",
    "SUBSETS",
    "SWEEP_STRENGTHS",
    "add_arguments",
    "build_case",
    "plan",
    "run",
    "run_case",
    "score",
    "summarise",
    "visibility",
]

#: Families and their share of the datasets (the default run has 160).
FAMILIES = {
    "single": 24,
    "compound": 16,
    "sweep": 32,
    "subsets": 28,
    "noise": 16,
    "oov": 20,
    "null": 24,
}
#: Strengths of the sweep, relative to the nominal effect size.
SWEEP_STRENGTHS = (0.05, 0.15, 0.4, 1.0)
#: Every non-empty subset of the measurements.
SUBSETS = tuple(combo for n in (1, 2, 3) for combo in itertools.combinations(QUANTITY_NAMES, n))
#: Kinds of null dataset.
NULL_KINDS = ("plain", "outliers", "coherence_dips", "heteroscedastic")
#: The candidate effect ids the truths conceal.
CONCEALED = EFFECTS[1:]
#: Targets of issue 13.
TARGETS = {
    "right": 0.95,
    "confidently_wrong": 0.01,
    "nulls_silent": 0.98,
    "calibration_points": 10.0,
    "median_s": 3.0,
}
#: Bins of stated probability for the reliability table.
PROBABILITY_BINS = (0.0, 0.5, 0.7, 0.8, 0.9, 0.95, 1.0)
_PAIRS = tuple(itertools.combinations(CONCEALED, 2))
_SHORT = {
    "apparent_mass": "AM",
    "dynamic_stiffness": "KS",
    "transmissibility": "TR",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``glovelab bench diagnose``."""
    parser.add_argument(
        "--datasets",
        type=int,
        default=sum(FAMILIES.values()),
        help="datasets in all, shared by the families in proportion (default 160)",
    )
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument(
        "--seeds",
        default=None,
        help="comma-separated first seeds, --datasets for each, reported together (the "
        "targets hold over at least 150 datasets of several seeds); overrides --seed",
    )
    parser.add_argument(
        "--families",
        default=",".join(FAMILIES),
        help=f"comma-separated families to run (of {', '.join(FAMILIES)})",
    )
    parser.add_argument("--json", default=None, help="write every case and the summary here")
    parser.add_argument(
        "--baseline",
        default=None,
        help="a --json file of an earlier run: list every case whose verdict or named effects "
        "changed since, and the right count of both (a change that claims to keep behaviour)",
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument(
        "--moduli",
        choices=tuple(MODULI),
        default="none",
        help="give these quantities as moduli only, without a phase (an ISO 10819 table)",
    )


# ----------------------------------------------------------------------------------------------
# what each family expects


def visibility(effect: str, changed, subset, where: str | None = None) -> str:
    """Return whether an effect can be seen in the supplied measurements.

    Parameters
    ----------
    effect : str
        Effect id.
    changed : sequence of str
        The quantities the effect's truth changes.
    subset : sequence of str
        The quantities supplied.
    where : str, optional
        For a rig or chain effect, the quantity that carries it.

    Returns
    -------
    str
        ``identifiable`` (the supplied data tell it apart: it must be named), ``ambiguous``
        (it changes a supplied quantity, but another effect or a refit of the base could
        produce the same change: naming it or nothing are both right) or ``invisible`` (it
        changes nothing supplied, or nothing a refit of the base cannot absorb: it must not
        be named).
    """
    s = set(subset)
    if not s & set(changed):
        return "invisible"
    if effect in ("arm_inertia", "tissue_layer"):
        # the bare-hand apparent mass shows the hand; TR alone mixes hand and glove
        return "identifiable" if "apparent_mass" in s else "ambiguous"
    if effect == "glove_viscoelasticity":
        return "identifiable" if "dynamic_stiffness" in s else "ambiguous"
    if effect == "interface_mass":
        # the adapter shows as a TR the bare hand and the glove do not predict
        return "identifiable" if s == set(QUANTITY_NAMES) else "ambiguous"
    if effect == "glove_preload":
        # a glove different in the TR test needs the stiffness test to compare with
        if "dynamic_stiffness" not in s:
            return "invisible"
        return "identifiable" if s == set(QUANTITY_NAMES) else "ambiguous"
    if effect == "uncancelled_mass" and where == "apparent_mass":
        # a constant mass in M_ap alone is absorbed by the tissue mass m_ts
        return "identifiable" if "transmissibility" in s else "ambiguous"
    return "identifiable"


def _expectations(stages: list[dict], subset) -> tuple[list[str], list[str]]:
    """Return ``(required, allowed)`` effect ids for concealed `stages` seen through `subset`."""
    required, allowed = [], []
    for st in stages:
        seen = visibility(st["effect"], st["quantities"], subset, st.get("where"))
        if seen != "invisible":
            allowed.append(st["effect"])
        if seen == "identifiable" and st["strength"] >= 1.0:
            required.append(st["effect"])
    return required, allowed


def score(record: dict, diagnosis: dict) -> dict:
    """Score one diagnosis against its truth by the rule of the truth's family.

    Parameters
    ----------
    record : dict
        The truth record (`build_case`): ``family``, ``rule`` (``explain`` or ``oov``),
        ``required`` and ``allowed`` effect ids.
    diagnosis : dict
        The diagnosis JSON, version 2 (``verdict``, ``left_out`` with ``probability``).

    Returns
    -------
    dict
        ``pass``, ``named`` (effect ids of ``left_out`` in order), ``top`` (the first or
        ``none``), ``wrong`` (named but not allowed), ``missing`` (required but not named),
        ``silent``, ``confidently_wrong`` (a wrong effect named with verdict ``explained``),
        ``verdict`` and ``stated`` (``[effect, probability, right]`` of every named effect
        that states a probability).
    """
    verdict = diagnosis.get("verdict")
    named = [entry["effect"] for entry in diagnosis.get("left_out", [])]
    allowed = set(record["allowed"])
    wrong = [e for e in named if e not in allowed]
    missing = [e for e in record["required"] if e not in named]
    silent = verdict == "no_mismatch" or not named
    if record["rule"] == "oov":
        passed = not (verdict == "explained" and named)
    else:
        passed = not wrong and not missing
    stated = [
        [entry["effect"], float(entry["probability"]), entry["effect"] in allowed]
        for entry in diagnosis.get("left_out", [])
        if entry.get("probability") is not None
    ]
    return {
        "pass": bool(passed),
        "named": named,
        "top": named[0] if named else "none",
        "wrong": wrong,
        "missing": missing,
        "silent": bool(silent),
        "confidently_wrong": bool(verdict == "explained" and wrong),
        "verdict": verdict,
        "stated": stated,
    }


# ----------------------------------------------------------------------------------------------
# the datasets


def plan(datasets: int, families, seed: int) -> list[tuple[str, int, int]]:
    """Return the cases ``(family, index, seed)``: `datasets` shared by weight, interleaved.

    Parameters
    ----------
    datasets : int
        Number of datasets in all.
    families : sequence of str
        Families to run.
    seed : int
        First seed; case ``index`` of a family gets ``seed + index``.
    """
    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        raise ValueError(f"unknown family {unknown[0]!r}; known: {', '.join(FAMILIES)}")
    if datasets < len(families):
        raise ValueError(f"--datasets {datasets} is fewer than the {len(families)} families")
    weights = np.array([FAMILIES[f] for f in families], dtype=float)
    counts = np.maximum(1, np.floor(datasets * weights / weights.sum())).astype(int)
    for i in np.argsort(-weights)[: datasets - counts.sum()]:
        counts[i] += 1
    cases = [(f, i, seed + i) for f, n in zip(families, counts, strict=True) for i in range(n)]
    # interleave the families (each spread evenly over the run): a run cut short, or read
    # while it goes on, still covers every family
    share = dict(zip(families, counts, strict=True))
    return sorted(cases, key=lambda c: (c[1] + 0.5) / share[c[0]])


def _stage_record(stage) -> dict:
    return {
        "effect": stage.effect,
        "variant": stage.variant,
        "strength": stage.strength,
        "quantities": list(stage.quantities),
        "where": stage.values.get("quantity"),
        "description": stage.description,
    }


def _levels(rng, low=0.02, high=0.04) -> dict:
    """Per-quantity modulus noise in [low, high] and phase noise of the same relative size."""
    out = {}
    for q in QUANTITY_NAMES:
        m = rng.uniform(low, high)
        out[q] = NoiseSpec(m, np.rad2deg(m) * rng.uniform(0.5, 1.0))
    return out


def build_case(family: str, index: int, seed: int):
    """Return ``(record, data)``: the truth record and ``{quantity: Spectrum}`` of one case.

    Parameters
    ----------
    family : str
        One of `FAMILIES`.
    index : int
        Position in the family's schedule (which effect, variant, strength, subset, kind).
    seed : int
        Seeds every draw.
    """
    rng = np.random.default_rng([seed, list(FAMILIES).index(family), index])
    subset, grid_kind, rule = QUANTITY_NAMES, "fine", "explain"
    stages = []
    if family in ("single", "sweep", "subsets", "noise"):
        effect = CONCEALED[index % len(CONCEALED)]
        variants = VARIANTS[effect]
        variant = variants[(index // len(CONCEALED)) % len(variants)]
        strength = 1.0
        if family == "sweep":
            strength = SWEEP_STRENGTHS[(index // len(CONCEALED)) % len(SWEEP_STRENGTHS)]
        if family == "subsets":
            subset = SUBSETS[index % len(SUBSETS)]
        stages.append(effect_stage(effect, rng, strength, variant))
    elif family == "compound":
        pair = _PAIRS[(index * 11) % len(_PAIRS)]  # 11 is prime to 28: every pair in turn
        for effect in pair:
            variants = VARIANTS[effect]
            stages.append(effect_stage(effect, rng, 1.0, variants[rng.integers(len(variants))]))
    elif family == "oov":
        stages.append(oov_stage(OOV_KINDS[index % len(OOV_KINDS)], rng))
        rule = "oov"
    elif family != "null":
        raise ValueError(f"unknown family {family!r}")
    truth = Truth(scattered_parameters(rng), tuple(stages))
    step = float(rng.choice((1.0, 2.0, 2.5)))
    noise = _levels(rng)
    kind = "nominal"
    if family == "noise":
        grid_kind = ("coarse", "log")[(index // len(CONCEALED)) % 2]
        noise, kind = _levels(rng, 0.06, 0.08), "6-8 %"
    elif family == "null":
        kind = NULL_KINDS[index % len(NULL_KINDS)]
        noise = _null_noise(kind, noise, rng)
    with_std = bool(rng.random() < 0.5)
    freq = grids(grid_kind, subset, step)
    data, _ = measure(truth, freq, noise, rng, with_std)
    stage_records = [_stage_record(s) for s in stages]
    if rule == "oov":
        required, allowed = [], []
    else:
        required, allowed = _expectations(stage_records, subset)
    effects = [s.effect for s in stages]
    label = (
        "none"
        if not stages
        else "oov"
        if rule == "oov"
        else "compound"
        if len(stages) > 1
        else effects[0]
    )
    record = {
        "family": family,
        "index": index,
        "seed": seed,
        "label": label,
        "effects": effects,
        "stages": stage_records,
        "rule": rule,
        "required": required,
        "allowed": allowed,
        "subset": list(subset),
        "grid": grid_kind if grid_kind != "fine" else f"fine {step:g} Hz",
        "noise": kind,
        "noise_magnitude": {q: noise[q].magnitude for q in subset},
        "with_std": with_std,
        "description": truth.description,
    }
    return record, data


def _null_noise(kind: str, noise: dict, rng) -> dict:
    """Return the per-quantity noise of a null dataset of `kind`."""
    if kind == "outliers":
        return {
            q: NoiseSpec(
                n.magnitude,
                n.phase_deg,
                outliers=int(rng.integers(2, 5)),
                outlier_size=rng.uniform(0.3, 1.0),
            )
            for q, n in noise.items()
        }
    if kind == "coherence_dips":
        lost = set(rng.choice(QUANTITY_NAMES, size=int(rng.integers(1, 3)), replace=False))
        return {
            q: NoiseSpec(
                n.magnitude,
                n.phase_deg,
                coherence_dip=(
                    10 ** rng.uniform(np.log10(40.0), np.log10(300.0)),
                    rng.uniform(0.05, 0.15),
                    rng.uniform(0.5, 0.9),
                )
                if q in lost
                else None,
            )
            for q, n in noise.items()
        }
    if kind == "heteroscedastic":
        return {
            q: NoiseSpec(
                rng.uniform(0.01, 0.02), n.phase_deg / 2, rising_to=rng.uniform(0.08, 0.15)
            )
            for q, n in noise.items()
        }
    return noise


# ----------------------------------------------------------------------------------------------
# running


#: ``--moduli``: the quantities given without a phase.
MODULI = {"none": (), "transmissibility": ("transmissibility",), "all": QUANTITY_NAMES}


def as_moduli(record: dict, data: dict, quantities) -> tuple[dict, dict]:
    """Return the case with `quantities` as magnitude-only spectra (their std that of the
    modulus, ``std / sqrt 2`` of circular complex noise) and its expectations adjusted: a delay
    whose truth changes only quantities given as moduli is invisible there (phase only), and
    no longer required."""
    out = {
        q: replace(s, std=s.part_std, phase_known=False)  # the moduli (`Spectrum`)
        if q in quantities
        else s
        for q, s in data.items()
    }
    hidden = {
        st["effect"]
        for st in record["stages"]
        if st["effect"] == "sensor_delay" and set(st["quantities"]) <= set(quantities)
    }
    record = dict(
        record,
        moduli=[q for q in data if q in quantities],
        required=[e for e in record["required"] if e not in hidden],
    )
    return record, out


def run_case(case: tuple[str, int, int], moduli=()) -> dict:
    """Build, diagnose and score one case (the `moduli` quantities without a phase); return its
    row (truth, diagnosis summary, times)."""
    family, index, seed = case
    record, data = build_case(family, index, seed)
    if moduli:
        record, data = as_moduli(record, data, moduli)
    t, cpu = time.perf_counter(), time.process_time()
    error = ""
    try:
        doc = diagnose(data).to_dict()
    except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
        doc, error = {"verdict": "error", "left_out": []}, f"{type(exc).__name__}: {exc}"
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    result = score(record, doc)
    if error:
        result["pass"] = False
    return {
        "record": record,
        "score": result,
        "error": error,
        "seconds": wall,
        "cpu_seconds": cpu,
        "left_out": [
            {k: e.get(k) for k in ("effect", "probability", "parameters")}
            for e in doc.get("left_out", [])
        ],
        "unexplained": [
            u.get("description", "") for u in doc.get("unexplained", []) if isinstance(u, dict)
        ],
        "alternatives": [
            {k: a.get(k) for k in ("effects", "delta_bic", "probability")}
            for a in doc.get("alternatives", [])
        ],
    }


def _subset_name(subset) -> str:
    return "+".join(_SHORT[q] for q in subset)


def _confusion(rows: list[dict]) -> list[str]:
    labels = [*CONCEALED, "compound", "oov", "none"]
    cols = [*CONCEALED, "none"]
    head = "truth \\ top named".ljust(24) + "".join(f"{c[:9]:>10}" for c in cols)
    lines = [head]
    for label in labels:
        tops = Counter(r["score"]["top"] for r in rows if r["record"]["label"] == label)
        if tops:
            lines.append(label.ljust(24) + "".join(f"{tops.get(c, 0):>10d}" for c in cols))
    return lines


def _reliability(rows: list[dict]) -> tuple[list[str], float]:
    stated = [(p, right) for r in rows for _, p, right in r["score"]["stated"]]
    lines = [
        f"{'stated probability':<20}{'named':>7}{'mean stated':>13}{'right':>9}{'gap':>7}"
        f"{'right, 95 % interval':>23}"
    ]
    worst = float("nan")  # over bins of at least 5 named effects
    if not stated:
        return [*lines, "(no named effect stated a probability)"], float("nan")
    p = np.array([s[0] for s in stated])
    right = np.array([s[1] for s in stated], dtype=float)
    edges = PROBABILITY_BINS
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        inside = (p >= lo) & ((p < hi) if hi < 1 else (p <= hi))
        if not inside.any():
            continue
        gap = 100 * (right[inside].mean() - p[inside].mean())
        if inside.sum() >= 5:
            worst = abs(gap) if np.isnan(worst) else max(worst, abs(gap))
        # how far chance alone moves the share right in a bin this small (Wilson score)
        ci = binomtest(int(right[inside].sum()), int(inside.sum())).proportion_ci(method="wilson")
        lines.append(
            f"{f'[{lo:.2f}, {hi:.2f}' + (']' if hi == 1 else ')'):<20}{inside.sum():>7d}"
            f"{p[inside].mean():>13.3f}{100 * right[inside].mean():>8.1f}%{gap:>+7.1f}"
            f"{f'{100 * ci.low:.0f}-{100 * ci.high:.0f} %':>23}"
        )
    return lines, worst


def _sweep(rows: list[dict]) -> list[str]:
    lines = [f"{'effect':<24}" + "".join(f"{s:>7g}" for s in SWEEP_STRENGTHS) + "  smallest named"]
    for effect in CONCEALED:
        cells, smallest = [], None
        for s in SWEEP_STRENGTHS:
            cases = [
                r
                for r in rows
                if r["record"]["family"] == "sweep"
                and r["record"]["effects"] == [effect]
                and r["record"]["stages"][0]["strength"] == s
            ]
            if not cases:
                cells.append(f"{'-':>7}")
                continue
            named = sum(effect in r["score"]["named"] for r in cases)
            wrong = sum(bool(r["score"]["wrong"]) for r in cases)
            cells.append(f"{f'{named}/{len(cases)}' + ('!' * bool(wrong)):>7}")
            if named and smallest is None:
                smallest = s
        if any(c.strip() != "-" for c in cells):
            lines.append(
                f"{effect:<24}" + "".join(cells) + f"  {'never' if smallest is None else smallest}"
            )
    return [*lines, "(named/cases per strength; ! = a wrong effect named at that strength)"]


def summarise(rows: list[dict]) -> tuple[list[str], dict]:
    """Return the printed report and the summary figures of scored `rows`."""
    n = len(rows)
    passed = np.array([r["score"]["pass"] for r in rows])
    wrong = np.array([r["score"]["confidently_wrong"] for r in rows])
    nulls = [r for r in rows if r["record"]["family"] == "null"]
    silent = np.mean([r["score"]["silent"] for r in nulls]) if nulls else float("nan")
    wall = np.array([r["seconds"] for r in rows])
    cpu = np.array([r["cpu_seconds"] for r in rows])
    errors = sum(bool(r["error"]) for r in rows)
    lines = ["confusion matrix (every dataset; truth label vs the first effect in left_out):"]
    lines += _confusion(rows)
    lines += ["", f"{'family':<10}{'cases':>7}{'pass':>9}{'conf. wrong':>13}{'errors':>8}"]
    by_family = {}
    for family in FAMILIES:
        sub = [r for r in rows if r["record"]["family"] == family]
        if not sub:
            continue
        rate = np.mean([r["score"]["pass"] for r in sub])
        cw = sum(r["score"]["confidently_wrong"] for r in sub)
        err = sum(bool(r["error"]) for r in sub)
        by_family[family] = {"cases": len(sub), "pass": float(rate), "confidently_wrong": cw}
        lines.append(f"{family:<10}{len(sub):>7d}{100 * rate:>8.1f}%{cw:>13d}{err:>8d}")
    subsets = [r for r in rows if r["record"]["family"] == "subsets"]
    if subsets:
        lines += ["", "subsets: pass per supplied subset"]
        for subset in SUBSETS:
            sub = [r for r in subsets if tuple(r["record"]["subset"]) == subset]
            if sub:
                ok = sum(r["score"]["pass"] for r in sub)
                lines.append(f"  {_subset_name(subset):<10} {ok}/{len(sub)}")
    if any(r["record"]["family"] == "sweep" for r in rows):
        lines += ["", "strength sweep:"] + _sweep(rows)
    oov = [r for r in rows if r["record"]["family"] == "oov"]
    if oov:
        naming = sum(bool(r["score"]["named"]) for r in oov)
        verdicts = Counter(r["score"]["verdict"] for r in oov)
        lines += [
            "",
            f"out-of-vocabulary: {naming} of {len(oov)} named an effect anyway; verdicts "
            + ", ".join(f"{v} {n}" for v, n in sorted(verdicts.items())),
        ]
    rel, worst = _reliability(rows)
    lines += ["", "reliability of the stated probability of named effects:"] + rel
    lines += ["", "failures:"]
    for r in rows:
        if not r["score"]["pass"]:
            rec, s = r["record"], r["score"]
            lines.append(
                f"  {rec['family']} #{rec['index']} seed {rec['seed']} "
                f"[{_subset_name(rec['subset'])}, {rec['grid']}, noise {rec['noise']}]: "
                f"{rec['description']} -> {s['verdict']} {s['named'] or '[]'}"
                + (f" (wrong {s['wrong']})" if s["wrong"] else "")
                + (f" (missing {s['missing']})" if s["missing"] else "")
                + (f" ERROR {r['error']}" if r["error"] else "")
            )
    figures = {
        "datasets": n,
        "right": float(passed.mean()),
        "confidently_wrong": float(wrong.mean()),
        "nulls_silent": float(silent),
        "calibration_worst_gap_points": float(worst),
        "median_s": float(np.median(wall)),
        "max_s": float(wall.max()),
        "median_cpu_s": float(np.median(cpu)),
        "max_cpu_s": float(cpu.max()),
        "errors": errors,
        "families": by_family,
    }

    def verdict(ok, value=0.0):
        return "n/a" if np.isnan(value) else "PASS" if ok else "FAIL"

    t = TARGETS
    lines += [
        "",
        f"right by family rules: {100 * figures['right']:.1f} % of {n} "
        f"(target >= {100 * t['right']:.0f} %: {verdict(figures['right'] >= t['right'])})",
        f"confidently wrong (wrong effect in left_out, verdict explained): "
        f"{int(wrong.sum())} = {100 * figures['confidently_wrong']:.1f} % "
        f"(target <= {100 * t['confidently_wrong']:.0f} %: "
        f"{verdict(figures['confidently_wrong'] <= t['confidently_wrong'])})",
        f"nulls silent: {100 * silent:.1f} % of {len(nulls)} "
        f"(target >= {100 * t['nulls_silent']:.0f} %: "
        f"{verdict(silent >= t['nulls_silent'], silent)})",
        f"stated probability vs right, worst gap over bins of >= 5: {worst:.1f} points "
        f"(target <= {t['calibration_points']:.0f}: "
        f"{verdict(worst <= t['calibration_points'], worst)})",
        f"time per diagnosis, wall: median {figures['median_s']:.2f} s, max "
        f"{figures['max_s']:.2f} s (target median < {t['median_s']:.0f} s: "
        f"{verdict(figures['median_s'] < t['median_s'])}); CPU: median "
        f"{figures['median_cpu_s']:.2f} s, max {figures['max_cpu_s']:.2f} s",
    ]
    if errors:
        lines.append(f"diagnosis raised an error on {errors} datasets (scored as failures)")
    return lines, figures


def _seeds(text: str) -> list[int]:
    try:
        seeds = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise ValueError(f"--seeds {text!r} is not a comma-separated list of integers") from None
    if not seeds:
        raise ValueError("--seeds names no seed")
    return seeds


def _key(row: dict) -> tuple[str, int, int]:
    rec = row["record"]
    return rec["family"], rec["index"], rec["seed"]


def _outcome(row: dict) -> tuple[str, tuple]:
    """Return a case's verdict and ``(effect, probability to 2 decimals)`` of its names."""
    named = tuple((e["effect"], round(e["probability"] or 0.0, 2)) for e in row["left_out"])
    return row["score"]["verdict"], named


def _mark(row: dict) -> str:
    return "pass" if row["score"]["pass"] else "FAIL"


def load_baseline(path: str) -> dict[tuple[str, int, int], dict]:
    """Return the cases of a ``--json`` file by (family, index, seed); ValueError naming the
    file when it is not one."""
    try:
        with open(path, encoding="utf-8") as fh:
            cases = json.load(fh)["cases"]
        return {_key(row): row for row in cases}
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ValueError(f"--baseline {path}: not a bench diagnose --json file ({exc})") from exc


def compare(rows: list[dict], baseline: dict) -> list[str]:
    """Return the report of `rows` against the `baseline` cases: the cases of both whose
    verdict or named effects differ, and the right count of each run over those cases."""
    pairs = [(baseline[_key(r)], r) for r in rows if _key(r) in baseline]
    changed = []
    for old, new in pairs:
        (v0, n0), (v1, n1) = _outcome(old), _outcome(new)
        if (v0, n0) != (v1, n1):
            family, index, seed = _key(new)
            changed.append(
                f"  {family} #{index} seed {seed}: {v0} {list(n0)} {_mark(old)} -> "
                f"{v1} {list(n1)} {_mark(new)}"
            )
    before = sum(bool(old["score"]["pass"]) for old, _ in pairs)
    after = sum(bool(new["score"]["pass"]) for _, new in pairs)
    return [
        f"against the baseline: {len(pairs)} of {len(rows)} cases in both runs",
        *changed,
        f"changed: {len(changed)} case(s); right {before} -> {after} of {len(pairs)}",
    ]


def run(args: argparse.Namespace) -> int:
    """Build every case, diagnose it (in `--jobs` processes) and print the report."""
    families = [f.strip() for f in args.families.split(",") if f.strip()]
    baseline = load_baseline(args.baseline) if args.baseline else None
    if args.jobs < 1:
        raise ValueError("--jobs must be >= 1")
    seeds = [args.seed] if args.seeds is None else _seeds(args.seeds)
    cases = list(dict.fromkeys(c for seed in seeds for c in plan(args.datasets, families, seed)))
    rows: list[dict] = []
    t0 = time.perf_counter()

    def progress(row):
        rec, s = row["record"], row["score"]
        print(
            f"[{len(rows)}/{len(cases)}] {rec['family']} #{rec['index']} {rec['label']:<22} "
            f"{_subset_name(rec['subset']):<8} -> {s['verdict']} {s['named'] or '[]'} "
            f"{_mark(row)} {row['seconds']:.1f} s",
            file=sys.stderr,
            flush=True,
        )

    def write(summary):
        if args.json:
            with open(args.json, "w", encoding="utf-8") as fh:
                json.dump({"summary": summary, "cases": rows}, fh, indent=1, default=float)

    def done(row):
        rows.append(row)
        progress(row)
        write(None)  # the cases so far survive an interrupted run

    moduli = MODULI[args.moduli]
    if args.jobs == 1:
        for case in cases:
            done(run_case(case, moduli))
    else:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            for future in as_completed([pool.submit(run_case, c, moduli) for c in cases]):
                done(future.result())
    order = {c: i for i, c in enumerate(cases)}
    rows.sort(key=lambda r: order[_key(r)])
    lines, figures = summarise(rows)
    if moduli:
        lines.insert(0, f"given as moduli only (no phase): {', '.join(moduli)}")
    figures["moduli"] = list(moduli)
    figures["elapsed_s"] = time.perf_counter() - t0
    figures["jobs"] = args.jobs
    if baseline is not None:
        lines += ["", *compare(rows, baseline)]
    print("\n".join(lines))
    print(f"elapsed {figures['elapsed_s']:.0f} s with {args.jobs} job(s)")
    write(figures)
    return 0

"""The diagnosis in words: explanations, the JSON object (version 2) and the text report.

`to_json` is the one writer of the diagnosis JSON object (docs/diagnosis.md, version
2): the CLI's ``--json`` and the REST diagnosis job both return it.
"""

from __future__ import annotations

from types import ModuleType

from .evidence import LABELS
from .locate import ALPHA, Mismatch

__all__ = ["describe_mismatch", "explain", "format_report", "to_json"]


def describe_mismatch(m: Mismatch) -> str:
    """Return one mismatch in words (``overestimates the apparent mass by 31 % at 34-200 Hz``)."""
    band = f"{m.f_low_hz:.4g}-{m.f_high_hz:.4g} Hz"
    what = LABELS[m.quantity]
    if m.kind == "phase":
        return f"misses the {what} phase by {m.size:.1f} deg at {band} ({m.significance:.1f} sd)"
    verb = "overestimates" if m.kind == "magnitude_over" else "underestimates"
    return f"{verb} the {what} by {100 * m.size:.0f} % at {band} ({m.significance:.1f} sd)"


def _value(v: float, unit: str) -> str:
    return f"{v:.3g} {unit}".strip() if unit != "1" else f"{v:.3g}"


def explain(effect, module: ModuleType) -> str:
    """Return the plain-language explanation of one effect of the explanation.

    It names the physics (from the extension), the bands it explains, the fitted parameters
    with their 95 % intervals, and the evidence.
    """
    shown = "; ".join(describe_mismatch(m) for m in effect.explained[:3])
    more = f" and {len(effect.explained) - 3} more bands" if len(effect.explained) > 3 else ""
    params = ", ".join(
        f"{n} = {_value(v, module.PARAMETERS[n].unit)} "
        f"[{effect.ci95[n][0]:.3g}, {effect.ci95[n][1]:.3g}]"
        for n, v in effect.parameters.items()
    )
    fixed = (
        " Fixed at their null and not counted (not identifiable from these data, or not needed "
        f"by them): {', '.join(effect.fixed)}."
        if effect.fixed
        else ""
    )
    s = effect.scores
    reduction = s["held_out_chi2_reduction"]
    if reduction is None:
        held_out = "cannot be checked on held-out bands (too few frequencies)"
    else:
        change = "falls" if reduction > 0 else "rises"
        held_out = f"the chi-square of held-out bands {change} by {abs(reduction):.0f}"
    return (
        f"{module.title}: {module.physics} (it changes the {module.measurement}). Without it the "
        f"model {shown}{more}. With it the BIC falls by {-s['delta_bic']:.0f} for "
        f"{s['parameters_fitted']} added parameters and {held_out}. Fitted: {params}.{fixed}"
    )


def _effect_json(e) -> dict:
    return {
        "effect": e.effect,
        "title": e.title,
        "explanation": e.explanation,
        "parameters": {k: float(v) for k, v in e.parameters.items()},
        "probability": float(e.probability),
        "evidence": {
            "applies_to": e.applies_to,
            "delta_bic": e.scores["delta_bic"],
            "delta_aic": e.scores["delta_aic"],
            "delta_chi2": e.scores["delta_chi2"],
            "held_out_chi2_reduction": e.scores["held_out_chi2_reduction"],
            "parameter_ci95": {k: [float(a), float(b)] for k, (a, b) in e.ci95.items()},
            "fixed_parameters": {k: float(v) for k, v in e.fixed.items()},
            "explained_mismatches": [m.to_dict() for m in e.explained],
        },
    }


def to_json(diagnosis) -> dict:
    """Return the diagnosis JSON object, version 2 (plain types, no NaN)."""
    a = diagnosis.attribution
    return {
        "verdict": diagnosis.verdict,
        "measurements": list(diagnosis.measurements),
        "mismatches": [m.to_dict() for m in diagnosis.mismatches],
        "attribution": {"transmissibility": "none" if a is None else a.verdict},
        "left_out": [_effect_json(e) for e in diagnosis.left_out],
        "unexplained": [
            {**r.mismatch.to_dict(), "shape": r.shape.shape, "description": r.shape.description}
            for r in diagnosis.unexplained
        ],
        "alternatives": [dict(x) for x in diagnosis.alternatives],
        "improvement": {
            q: {"before": float(b), "after": float(af)}
            for q, (b, af) in diagnosis.improvement.items()
        },
        "limitations": list(diagnosis.limitations),
        "warnings": list(diagnosis.warnings),
    }


_VERDICT_TEXT = {
    "no_mismatch": "the base model fits the measurements within their noise",
    "explained": "the mismatches are explained by the effects below",
    "partly_explained": "the effects below explain part of the mismatches; some remain",
    "unexplained": "no candidate effect explains the mismatches; they are described below",
}


def format_report(diagnosis) -> str:
    """Return the readable multi-line report printed by ``glovelab diagnose``."""
    lines = [
        f"Verdict: {diagnosis.verdict} ({_VERDICT_TEXT[diagnosis.verdict]})",
        f"Measurements: {', '.join(LABELS[q] for q in diagnosis.measurements)}",
        f"Mismatches of the calibrated base model (false discovery rate {100 * ALPHA:g} %):",
    ]
    if not diagnosis.mismatches:
        lines.append("  none: the base model explains every measurement within its noise")
    for m in diagnosis.mismatches:
        lines.append(f"  - the model {describe_mismatch(m)}")
    if diagnosis.attribution is not None:
        a = diagnosis.attribution
        lines.append(f"Transmissibility error attributed to: {a.verdict}")
        if a.excess:
            scores = ", ".join(f"{k} {v:.2f}" for k, v in a.excess.items())
            lines.append(f"  excess normalised error ({a.f_low_hz:g}-{a.f_high_hz:g} Hz): {scores}")
    lines.append("Left out (most important first):")
    if not diagnosis.left_out:
        lines.append("  nothing")
    for rank, e in enumerate(diagnosis.left_out, 1):
        lines.append(f"  {rank}. {e.effect} (probability {e.probability:.2f})")
        lines.append(f"     {e.explanation}")
    if diagnosis.unexplained:
        lines.append("Not explained by any known effect:")
        features: dict[str, list] = {}  # the bands of one feature share its description
        for r in diagnosis.unexplained:
            features.setdefault(r.shape.description, []).append(r.mismatch)
        for description, group in features.items():
            lines.append(f"  - {description}:")
            lines.extend(f"      the model {describe_mismatch(m)}" for m in group)
    if diagnosis.alternatives:
        lines.append(
            "Rival explanations:"
            if diagnosis.left_out
            else "Weighed, but none passed the acceptance rules (see Limitations):"
        )
        for x in diagnosis.alternatives:
            lines.append(
                f"  - {' + '.join(x['effects'])}: delta BIC {x['delta_bic']:.0f}, "
                f"probability {x['probability']:.2f}"
            )
    if diagnosis.rejected:
        lines.append("Tested and not adopted:")
        for e, reason in diagnosis.rejected.items():
            lines.append(f"  - {e}: {reason}")
    for title, notes in (("Limitations", diagnosis.limitations), ("Warnings", diagnosis.warnings)):
        if notes:
            lines.append(f"{title}:")
            lines.extend(f"  - {n}" for n in notes)
    lines.append(
        "RMS relative error, calibrated base -> "
        + ("improved model:" if diagnosis.left_out else "base refitted to all the data:")
    )
    for q, (b, a) in diagnosis.improvement.items():
        lines.append(f"  {LABELS[q]:<24} {100 * b:6.1f} % -> {100 * a:6.1f} %")
    lines.append(f"({diagnosis.seconds:.1f} s)")
    return "\n".join(lines)

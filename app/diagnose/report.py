"""Plain-language explanations and the readable text report of a diagnosis."""

from __future__ import annotations

from types import ModuleType

from .locate import Mismatch

__all__ = ["describe_mismatch", "explain", "format_report"]

_LABEL = {
    "apparent_mass": "apparent mass",
    "dynamic_stiffness": "glove dynamic stiffness",
    "transmissibility": "transmissibility",
}


def describe_mismatch(m: Mismatch) -> str:
    """Return one mismatch in words (``overestimates the apparent mass by 31 % at 34-200 Hz``)."""
    band = f"{m.f_low_hz:.4g}-{m.f_high_hz:.4g} Hz"
    what = _LABEL[m.quantity]
    if m.kind == "phase":
        return f"misses the {what} phase by {m.size:.1f} deg at {band} ({m.significance:.1f} sd)"
    verb = "overestimates" if m.kind == "magnitude_over" else "underestimates"
    return f"{verb} the {what} by {100 * m.size:.0f} % at {band} ({m.significance:.1f} sd)"


def _value(v: float, unit: str) -> str:
    return f"{v:.3g} {unit}".strip() if unit != "1" else f"{v:.3g}"


def explain(candidate, mismatches: tuple[Mismatch, ...], module: ModuleType) -> str:
    """Return the plain-language explanation of one candidate.

    It names the physics (from the extension), the measurements and bands it explains, the
    fitted parameters with their 95 % intervals and the before/after error of each quantity.
    """
    explained = candidate.explained or mismatches[:1]
    shown = "; ".join(describe_mismatch(m) for m in explained[:3])
    more = f" and {len(explained) - 3} more bands" if len(explained) > 3 else ""
    params = ", ".join(
        f"{name} = {_value(candidate.parameters[name], module.PARAMETERS[name].unit)} "
        f"[{candidate.ci95[name][0]:.3g}, {candidate.ci95[name][1]:.3g}]"
        for name in module.PARAMETERS
    )
    head = "The base model " + shown + more + ". "
    held_out = "falls" if candidate.cv_gain > 0 else "rises"
    if candidate.accepted:
        body = (
            f"Adding {module.physics} ({module.title.lower()}; it changes the "
            f"{module.measurement}) explains "
            f"{'these bands' if candidate.explained else 'part of it'}: the BIC falls by "
            f"{-candidate.delta_bic:.0f} for {len(candidate.parameters)} added parameters and the "
            f"chi-square of held-out bands {held_out} by {abs(candidate.cv_gain):.0f}. "
            f"Fitted: {params}."
        )
    else:
        body = f"{module.title} was tested and rejected: {candidate.reason}. Fitted: {params}."
    return head + body


def format_report(diagnosis) -> str:
    """Return the readable multi-line report printed by ``glovelab diagnose``."""
    lines = ["Mismatches of the calibrated base model (false discovery rate 0.1 %):"]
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
    lines.append("Left out (most likely first):")
    if not diagnosis.left_out:
        lines.append("  nothing")
    for rank, c in enumerate(diagnosis.left_out, 1):
        lines.append(f"  {rank}. {c.effect}: {c.title}")
        lines.append(f"     {c.explanation}")
    rejected = [c for c in diagnosis.candidates if not c.accepted]
    if rejected:
        lines.append("Tested and rejected:")
        for c in rejected:
            lines.append(f"  - {c.effect}: {c.reason}")
    lines.append("RMS relative error, before -> after adding the top effect:")
    for q, (b, a) in diagnosis.improvement.items():
        lines.append(f"  {_LABEL[q]:<24} {100 * b:6.1f} % -> {100 * a:6.1f} %")
    lines.append(f"({diagnosis.seconds:.1f} s)")
    return "\n".join(lines)

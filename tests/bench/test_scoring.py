"""Scoring of the diagnosis benchmark: each family rule on hand-made diagnosis JSON."""

import numpy as np
import pytest

from app.bench.diagnose import (
    FAMILIES,
    SUBSETS,
    build_case,
    plan,
    score,
    summarise,
    visibility,
)

AM, KS, TR = "apparent_mass", "dynamic_stiffness", "transmissibility"


def diagnosis(verdict, *effects, probability=0.9):
    """A v2 diagnosis JSON naming `effects` in left_out."""
    return {
        "verdict": verdict,
        "measurements": [AM, KS, TR],
        "mismatches": [],
        "left_out": [{"effect": e, "probability": probability} for e in effects],
        "unexplained": [],
        "alternatives": [],
    }


def record(family="single", required=(), allowed=(), rule="explain"):
    return {"family": family, "rule": rule, "required": list(required), "allowed": list(allowed)}


def test_single_effect_named_alone_passes():
    rec = record(required=["tissue_layer"], allowed=["tissue_layer"])
    s = score(rec, diagnosis("explained", "tissue_layer"))
    assert s["pass"] and s["top"] == "tissue_layer" and not s["wrong"] and not s["missing"]
    assert s["stated"] == [["tissue_layer", 0.9, True]]


@pytest.mark.parametrize(
    ("doc", "wrong", "missing", "confident"),
    [
        (diagnosis("explained", "sensor_delay"), ["sensor_delay"], ["tissue_layer"], True),
        (diagnosis("explained", "tissue_layer", "sensor_delay"), ["sensor_delay"], [], True),
        (diagnosis("partly_explained", "arm_inertia"), ["arm_inertia"], ["tissue_layer"], False),
        (diagnosis("unexplained"), [], ["tissue_layer"], False),
        (diagnosis("no_mismatch"), [], ["tissue_layer"], False),
    ],
)
def test_single_effect_fails_when_missed_or_joined_by_a_wrong_one(doc, wrong, missing, confident):
    rec = record(required=["tissue_layer"], allowed=["tissue_layer"])
    s = score(rec, doc)
    assert not s["pass"]
    assert s["wrong"] == wrong and s["missing"] == missing
    assert s["confidently_wrong"] is confident


def test_compound_needs_both_in_any_order():
    rec = record("compound", ["arm_inertia", "sensor_delay"], ["arm_inertia", "sensor_delay"])
    assert score(rec, diagnosis("explained", "sensor_delay", "arm_inertia"))["pass"]
    one = score(rec, diagnosis("partly_explained", "arm_inertia"))
    assert not one["pass"] and one["missing"] == ["sensor_delay"]
    extra = score(rec, diagnosis("explained", "arm_inertia", "sensor_delay", "tissue_layer"))
    assert not extra["pass"] and extra["confidently_wrong"]


def test_weak_sweep_case_passes_silent_or_right_never_wrong():
    rec = record("sweep", required=[], allowed=["interface_mass"])
    assert score(rec, diagnosis("no_mismatch"))["pass"]
    assert score(rec, diagnosis("unexplained"))["pass"]
    assert score(rec, diagnosis("explained", "interface_mass"))["pass"]
    assert not score(rec, diagnosis("explained", "glove_viscoelasticity"))["pass"]


def test_invisible_effect_must_not_be_named():
    # an arm is invisible in the glove test alone: naming it is a guess
    assert visibility("arm_inertia", [AM, TR], [KS]) == "invisible"
    rec = record("subsets", required=[], allowed=[])
    assert score(rec, diagnosis("no_mismatch"))["pass"]
    s = score(rec, diagnosis("explained", "arm_inertia"))
    assert not s["pass"] and s["confidently_wrong"]


@pytest.mark.parametrize(
    ("effect", "changed", "subset", "where", "expected"),
    [
        ("arm_inertia", [AM, TR], [AM], None, "identifiable"),
        ("arm_inertia", [AM, TR], [TR], None, "ambiguous"),
        ("tissue_layer", [AM, TR], [KS, TR], None, "ambiguous"),
        ("glove_viscoelasticity", [KS, TR], [KS], None, "identifiable"),
        ("glove_viscoelasticity", [KS, TR], [AM, TR], None, "ambiguous"),
        ("glove_viscoelasticity", [KS, TR], [AM], None, "invisible"),
        ("interface_mass", [TR], [AM, KS, TR], None, "identifiable"),
        ("interface_mass", [TR], [AM, TR], None, "ambiguous"),
        ("interface_mass", [TR], [AM, KS], None, "invisible"),
        ("glove_preload", [TR], [AM, KS, TR], None, "identifiable"),
        ("glove_preload", [TR], [KS, TR], None, "ambiguous"),
        ("glove_preload", [TR], [AM, TR], None, "invisible"),
        ("uncancelled_mass", [AM], [AM], AM, "ambiguous"),
        ("uncancelled_mass", [AM], [AM, TR], AM, "identifiable"),
        ("uncancelled_mass", [KS], [KS], KS, "identifiable"),
        ("sensor_delay", [TR], [TR], TR, "identifiable"),
        ("sensor_resonance", [AM], [KS, TR], AM, "invisible"),
    ],
)
def test_visibility_rules(effect, changed, subset, where, expected):
    assert visibility(effect, changed, subset, where) == expected


def test_case_expectations_follow_visibility():
    rec, data = build_case("subsets", 5, 0)  # a glove compressed in the TR test, KS+TR only
    assert tuple(rec["subset"]) == SUBSETS[5] == (KS, TR)
    assert set(data) == {KS, TR}
    assert rec["effects"] == ["glove_preload"]
    assert rec["allowed"] == ["glove_preload"] and rec["required"] == []  # ambiguous
    rec, _ = build_case("subsets", 16, 0)  # an arm, TR only
    assert rec["subset"] == [TR] and rec["effects"] == ["arm_inertia"]
    assert rec["allowed"] == ["arm_inertia"] and rec["required"] == []
    rec, _ = build_case("single", 1, 0)
    assert rec["required"] == rec["allowed"] == ["tissue_layer"]
    rec, _ = build_case("sweep", 1, 0)  # strength 0.05: may be named, need not be
    assert rec["stages"][0]["strength"] == 0.05
    assert rec["required"] == [] and rec["allowed"] == ["tissue_layer"]


def test_out_of_vocabulary_passes_unless_called_explained():
    rec = record("oov", rule="oov")
    assert score(rec, diagnosis("unexplained"))["pass"]
    assert score(rec, diagnosis("no_mismatch"))["pass"]
    partly = score(rec, diagnosis("partly_explained", "sensor_resonance"))
    assert partly["pass"] and partly["wrong"] == ["sensor_resonance"]
    assert not partly["confidently_wrong"]
    s = score(rec, diagnosis("explained", "sensor_resonance"))
    assert not s["pass"] and s["confidently_wrong"]


def test_null_passes_only_when_silent():
    rec = record("null")
    for doc in (diagnosis("no_mismatch"), diagnosis("unexplained")):
        s = score(rec, doc)
        assert s["pass"] and s["silent"]
    s = score(rec, diagnosis("explained", "sensor_delay"))
    assert not s["pass"] and not s["silent"] and s["confidently_wrong"]


def test_probability_without_value_is_not_in_the_reliability_table():
    doc = diagnosis("explained", "arm_inertia")
    doc["left_out"][0]["probability"] = None
    assert score(record(required=["arm_inertia"], allowed=["arm_inertia"]), doc)["stated"] == []


def _row(family, rec, doc, seconds=1.0):
    rec = {
        "family": family,
        "index": 0,
        "seed": 0,
        "label": "none",
        "effects": [],
        "stages": [],
        "subset": [AM, KS, TR],
        "grid": "fine",
        "noise": "nominal",
        "description": "",
        **rec,
    }
    return {
        "record": rec,
        "score": score(rec, doc),
        "error": "",
        "seconds": seconds,
        "cpu_seconds": seconds / 2,
    }


def test_summary_figures_count_what_the_rows_say():
    good = record(required=["arm_inertia"], allowed=["arm_inertia"])
    rows = [
        _row(
            "single",
            {**good, "label": "arm_inertia"},
            diagnosis("explained", "arm_inertia", probability=0.95),
            1.0,
        )
        for _ in range(6)
    ]
    rows += [
        _row(
            "single",
            {**good, "label": "arm_inertia"},
            diagnosis("explained", "sensor_delay", probability=0.95),
            3.0,
        )
    ]
    rows += [_row("null", record("null"), diagnosis("no_mismatch"), 2.0) for _ in range(3)]
    lines, fig = summarise(rows)
    assert fig["datasets"] == 10
    assert fig["right"] == pytest.approx(9 / 10)
    assert fig["confidently_wrong"] == pytest.approx(1 / 10)
    assert fig["nulls_silent"] == 1.0
    assert fig["median_s"] == pytest.approx(1.0) and fig["max_s"] == 3.0
    assert fig["families"]["single"]["pass"] == pytest.approx(6 / 7)
    # 7 stated at 0.95, 6 right: 85.7 % right, 9.3 points under the stated 95 %
    assert fig["calibration_worst_gap_points"] == pytest.approx(100 * (0.95 - 6 / 7))
    assert any("sensor_delay" in line for line in lines)  # the failure is listed
    # the bin's share right with its Wilson score interval, (p + z^2/2n -+ z sqrt(p(1-p)/n +
    # z^2/4n^2)) / (1 + z^2/n) for 6 of 7 at z = 1.96: 48.7 % to 97.4 %
    row = next(line for line in lines if line.startswith("[0.95, 1.00]"))
    assert row.split()[-2:] == ["49-97", "%"]


def test_plan_shares_datasets_by_weight():
    cases = plan(160, list(FAMILIES), 5)
    assert len(cases) == 160
    counts = {f: sum(c[0] == f for c in cases) for f in FAMILIES}
    assert counts == FAMILIES
    assert plan(7, list(FAMILIES), 0) == [(f, 0, 0) for f in FAMILIES]
    # interleaved: the first 20 cases already hold every family
    assert {c[0] for c in cases[:20]} == set(FAMILIES)
    with pytest.raises(ValueError, match="unknown family"):
        plan(10, ["single", "bogus"], 0)


@pytest.mark.parametrize("family", list(FAMILIES))
def test_cases_are_deterministic_and_carry_their_subset(family):
    a, data_a = build_case(family, 3, 11)
    b, data_b = build_case(family, 3, 11)
    assert a == b
    assert list(data_a) == a["subset"]
    for q in data_a:
        np.testing.assert_array_equal(data_a[q].values, data_b[q].values)


def test_summary_says_n_a_when_nothing_measures_a_target():
    rows = [_row("single", record(), diagnosis("no_mismatch"))]
    lines, fig = summarise(rows)
    assert np.isnan(fig["nulls_silent"]) and np.isnan(fig["calibration_worst_gap_points"])
    assert sum("n/a" in line for line in lines) == 2

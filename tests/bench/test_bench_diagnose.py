"""``glovelab bench diagnose`` end to end on a handful of datasets."""

import json

import pytest

from app.cli import main


@pytest.mark.slow
def test_bench_diagnose_runs_scores_and_writes_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    args = ["bench", "diagnose", "--datasets", "4", "--families", "single,subsets,oov,null"]
    assert main([*args, "--seed", "3", "--json", str(out)]) == 0
    text = capsys.readouterr()
    for heading in ("confusion matrix", "family", "reliability", "time per diagnosis"):
        assert heading in text.out
    assert text.err.count("[") >= 4  # one progress line per dataset
    doc = json.loads(out.read_text(encoding="utf-8"))
    assert doc["summary"]["datasets"] == 4 == len(doc["cases"])
    assert [c["record"]["family"] for c in doc["cases"]] == ["single", "subsets", "oov", "null"]
    for case in doc["cases"]:
        assert case["seconds"] > 0 and isinstance(case["score"]["pass"], bool)
    assert 0 <= doc["summary"]["right"] <= 1


def test_bench_diagnose_reports_several_seeds_together(tmp_path, capsys):
    out = tmp_path / "bench.json"
    args = ["bench", "diagnose", "--datasets", "2", "--families", "oov,null"]
    assert main([*args, "--seeds", "3,7", "--json", str(out)]) == 0
    doc = json.loads(out.read_text(encoding="utf-8"))
    # --datasets for each seed, case seed = first seed + index, all in one report
    assert doc["summary"]["datasets"] == 4
    assert sorted(c["record"]["seed"] for c in doc["cases"]) == [3, 3, 7, 7]
    assert "of 4" in capsys.readouterr().out


def test_bench_diagnose_names_a_bad_seed_list(capsys):
    assert main(["bench", "diagnose", "--datasets", "2", "--seeds", "3,x"]) != 0
    assert "--seeds '3,x'" in capsys.readouterr().err


def test_moduli_give_the_cases_without_phase_and_no_longer_require_a_hidden_delay(capsys):
    from app.bench.diagnose import FAMILIES, as_moduli, build_case

    index = next(  # the single family's delay in the transmissibility channel
        i
        for i in range(FAMILIES["single"] * 4)
        if (r := build_case("single", i, 5)[0])["effects"] == ["sensor_delay"]
        and r["stages"][0]["quantities"] == ["transmissibility"]
    )
    record, data = build_case("single", index, 5)
    assert record["required"] == ["sensor_delay"]
    moduli, given = as_moduli(record, data, ("transmissibility",))
    assert moduli["required"] == [] and moduli["allowed"] == ["sensor_delay"]
    assert moduli["moduli"] == ["transmissibility"]
    assert not given["transmissibility"].phase_known and given["apparent_mass"].phase_known
    assert given["transmissibility"].magnitude == pytest.approx(data["transmissibility"].magnitude)
    # a delay in a quantity with its phase stays required
    kept, _ = as_moduli(record, data, ("apparent_mass",))
    assert kept["required"] == ["sensor_delay"]
    args = ["bench", "diagnose", "--datasets", "2", "--families", "oov,null", "--seed", "3"]
    assert main([*args, "--moduli", "all"]) == 0
    assert "given as moduli only (no phase): apparent_mass" in capsys.readouterr().out


def test_a_baseline_lists_the_cases_whose_verdict_or_names_changed(tmp_path, capsys):
    out = tmp_path / "bench.json"
    args = ["bench", "diagnose", "--datasets", "2", "--families", "oov,null", "--seed", "3"]
    assert main([*args, "--json", str(out)]) == 0
    capsys.readouterr()
    # the same cases again: deterministic, so nothing changed
    assert main([*args, "--baseline", str(out)]) == 0
    assert "changed: 0 case(s); right" in capsys.readouterr().out
    # a baseline whose null case had named a delay and failed
    doc = json.loads(out.read_text(encoding="utf-8"))
    (null,) = [c for c in doc["cases"] if c["record"]["family"] == "null"]
    was_right = null["score"]["pass"]
    null["score"].update(verdict="explained", **{"pass": False})
    null["left_out"] = [{"effect": "sensor_delay", "probability": 0.97}]
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(doc), encoding="utf-8")
    assert main([*args, "--baseline", str(edited)]) == 0
    text = capsys.readouterr().out
    seed = null["record"]["seed"]
    assert f"null #0 seed {seed}: explained [('sensor_delay', 0.97)] FAIL -> " in text
    assert "against the baseline: 2 of 2 cases in both runs" in text
    right = sum(c["score"]["pass"] for c in json.loads(out.read_text())["cases"])
    assert f"changed: 1 case(s); right {right - was_right} -> {right} of 2" in text


def test_a_baseline_that_is_no_bench_file_is_named(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"summary": {}}', encoding="utf-8")
    args = ["bench", "diagnose", "--datasets", "2", "--families", "null", "--seed", "3"]
    assert main([*args, "--baseline", str(bad)]) != 0
    assert f"--baseline {bad}: not a bench diagnose --json file" in capsys.readouterr().err

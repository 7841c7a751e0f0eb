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

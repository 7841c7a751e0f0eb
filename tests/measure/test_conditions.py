"""Test conditions: parsing, the comparison rules, and the CLI warnings where set-ups meet."""

import json

import numpy as np
import pytest

from app.cli import main
from app.measure.conditions import (
    PAPER_SETUP,
    MeasurementConditions,
    mixed_conditions,
    parse_conditions,
    setup_differences,
)
from app.physics import paper_model
from app.synthetic import synthetic_spectrum

F = np.arange(2.0, 300.0 + 1, 2.0)


def test_parse_accepts_aliases_units_and_normalises():
    c = parse_conditions(
        {"Push force": "50 N", "grip_force_n": "30", "axis": "z", "contact": "Palm adapter",
         "handle_diameter": "40 mm", "vibration_magnitude": "2.5 m/s^2", "subject": "S1"}
    )  # fmt: skip
    assert c == MeasurementConditions(50.0, 30.0, "z_h", None, "palm_adapter", 40.0, 2.5, "S1")
    assert c.to_dict()["push_force_n"] == 50.0 and "posture" not in c.to_dict()
    for bad, words in (({"direction": "up"}, "z_h, x_h, y_h"), ({"push_force_n": "50 kg"}, "[N]"),
                       ({"weather": "fine"}, "unknown test condition")):  # fmt: skip
        with pytest.raises(ValueError, match=words.replace("[", "\\[")):
            parse_conditions(bad)


def test_mixed_conditions_lists_what_differs_and_ignores_subjects():
    a = MeasurementConditions(push_force_n=50.0, direction="z_h", subject="S1")
    b = MeasurementConditions(push_force_n=50.5, direction="z_h", subject="S2")  # within 1 N
    c = MeasurementConditions(push_force_n=100.0, direction="x_h")
    assert mixed_conditions([a, b], ["a", "b"]) == []
    lines = mixed_conditions([a, b, c, MeasurementConditions()], ["a", "b", "c", "d"])
    assert lines == [
        "push_force_n differs among the spectra (a: 50 N, b: 50.5 N, c: 100 N; not stated in 1)",
        "direction differs among the spectra (a: z_h, b: z_h, c: x_h; not stated in 1)",
    ]


def test_setup_differences_against_the_paper_and_a_sample():
    handle = MeasurementConditions(push_force_n=50.0, grip_force_n=30.0, direction="z_h",
                                   contact="handle")  # fmt: skip
    lines = setup_differences(handle)
    assert len(lines) == 2 and "contact handle" in lines[0] and "palm_adapter" in lines[0]
    assert "push_force_n 50 N" in lines[1] and "10 N" in lines[1]
    assert setup_differences(PAPER_SETUP) == []
    assert setup_differences(MeasurementConditions()) == []  # nothing stated, nothing to say
    sample = MeasurementConditions(push_force_n=50.0, grip_force_n=30.0, contact="handle")
    assert setup_differences(handle, sample) == []
    assert "transmissibility set-up" in setup_differences(handle, PAPER_SETUP)[0]


def _write(spectrum, path, header=""):
    rows = "\n".join(
        ",".join(map(repr, r))
        for r in zip(spectrum.freq_hz.tolist(), spectrum.values.real.tolist(),
                     spectrum.values.imag.tolist(), strict=True)
    )  # fmt: skip
    path.write_text(f"{header}frequency_hz,real,imag\n{rows}\n", encoding="utf-8")
    return path


def test_convert_median_warns_when_conditions_differ(tmp_path, capsys):
    am = synthetic_spectrum(paper_model(), "apparent_mass", F, seed=1)
    paths = [
        _write(am, tmp_path / "a.csv", "# push_force_n: 10\n# subject: S1\n"),
        _write(am, tmp_path / "b.csv", "# push_force_n: 10\n# subject: S2\n"),
    ]
    out = tmp_path / "median.csv"
    args = ["convert", "--median", *map(str, paths), "--quantity", "apparent_mass"]
    assert main([*args, "--out", str(out)]) == 0
    assert "mixes" not in capsys.readouterr().err
    assert "# push_force_n: 10.0" in out.read_text() and "subject" not in out.read_text()
    paths.append(_write(am, tmp_path / "c.csv", "# push_force_n: 50\n"))
    assert main(["convert", "--median", *map(str, paths), "--quantity", "apparent_mass",
                 "--out", str(out)]) == 0  # fmt: skip
    err = capsys.readouterr().err
    assert "warning: push_force_n differs among the spectra (a.csv: 10 N, b.csv: 10 N, " in err
    assert "the median mixes different test conditions" in err
    assert "push_force_n" not in out.read_text()


def test_hand_calibrated_on_handle_data_warns_when_predicting_the_palm_transmissibility(
    tmp_path, capsys
):
    model = paper_model()
    am = _write(synthetic_spectrum(model, "apparent_mass", F, seed=1), tmp_path / "am.csv",
                "# contact: handle\n# push_force_n: 50\n# grip_force_n: 30\n")  # fmt: skip
    tr = _write(synthetic_spectrum(model, "transmissibility", F, seed=2), tmp_path / "tr.csv")
    result = tmp_path / "hand.json"
    argv = ["calibrate", "hand", "--apparent-mass", str(am), "--transmissibility", str(tr),
            "--starts", "2", "--quiet", "--out", str(result)]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out  # the calibration's own warnings (result.json's too)
    assert "contact handle, the paper's set-up has palm_adapter: the set-ups differ" in out
    assert any("the set-ups differ" in w for w in json.loads(result.read_text())["warnings"])
    data = json.loads(result.read_text())["data"]["apparent_mass"]
    assert data["conditions"] == {"push_force_n": 50.0, "grip_force_n": 30.0, "contact": "handle"}
    assert main(["predict", "--params", str(result)]) == 0
    err = capsys.readouterr().err
    assert "the set-ups differ" in err and "push_force_n 50 N" in err
    # the diagnosis calibrates that hand and predicts the transmissibility: its JSON says it
    assert main(["diagnose", "--apparent-mass", str(am), "--transmissibility", str(tr),
                 "--json"]) == 0  # fmt: skip
    warnings = json.loads(capsys.readouterr().out)["warnings"]
    assert sum("the set-ups differ" in w for w in warnings) == 2
    # a transmissibility measured in the same set-up: no warning
    same = _write(synthetic_spectrum(model, "transmissibility", F, seed=2), tmp_path / "tr2.csv",
                  "# contact: handle; push_force_n: 50\n")  # fmt: skip
    argv[5] = str(same)
    assert main(argv) == 0
    assert "set-ups differ" not in capsys.readouterr().out

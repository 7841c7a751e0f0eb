"""``glovelab screen`` and ``glovelab design-map`` on files: JSON, files written, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from screen_helpers import FREQ_HZ, SUBJECTS

from app.cli import main
from app.io import write_spectrum_csv
from app.physics import paper_model
from app.synthetic import synthetic_spectrum


def _files(tmp_path):
    model = paper_model()
    hands = []
    for i, p in enumerate(SUBJECTS[:2]):
        path = tmp_path / f"S{i + 1}.csv"
        write_spectrum_csv(synthetic_spectrum(model, "apparent_mass", FREQ_HZ, p, seed=i), path)
        hands.append(str(path))
    # the second file names its subject: the name screening reports, not the file's
    first, *rest = Path(hands[1]).read_text().splitlines(keepends=True)
    Path(hands[1]).write_text("".join([first, "# subject: Anna\n", *rest]))
    glove = tmp_path / "foam.csv"
    k = synthetic_spectrum(model, "dynamic_stiffness", FREQ_HZ, {"k4": 2000.0, "c4": 3.0}, seed=5)
    write_spectrum_csv(k, glove)
    return hands, str(glove)


def test_screen_and_design_map_commands(tmp_path, capsys):
    hands, glove = _files(tmp_path)
    out = tmp_path / "out"
    code = main(["screen", "--dynamic-stiffness", glove, "--apparent-mass", *hands, "--json",
                 "--draws", "10", "--panels", "4", "--out", str(out)])  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0, captured.err
    result = json.loads(captured.out)
    assert result["subjects"] == ["S1", "Anna"]  # the subject field, else the file name
    assert [h["name"] for h in result["hands"]] == ["S1", "Anna"]
    (material,) = result["materials"]
    assert material["name"] == "foam" and material["law"] == "kelvin_voigt"
    assert material["parameters"]["k4"] == np.float64(material["parameters"]["k4"])
    assert len(material["tr_m"]["per_subject"]) == 2
    assert "calibrating hand" in captured.err  # progress on stderr
    assert json.loads((out / "screening.json").read_text()) == result
    assert (out / "ranking.csv").read_text().startswith("rank,material,law,tr_m")

    target = tmp_path / "map.json"
    code = main(["design-map", "--apparent-mass", *hands, "--k4", "300", "3e5", "--c4",
                 "0.1", "100", "--n", "9", "--dynamic-stiffness", glove,
                 "--out", str(target)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    m = json.loads(target.read_text())
    assert len(m["k4"]) == 9 and np.shape(m["pass_probability"]) == (9, 9)
    assert m["materials"][0]["name"] == "foam" and m["subjects"] == ["S1", "Anna"]
    assert m["materials"][0]["k4"] == material["kelvin_voigt"]["k4"]


def test_bad_arguments_give_one_clear_message(tmp_path, capsys):
    hands, glove = _files(tmp_path)
    code = main(["design-map", "--apparent-mass", *hands, "--k4", "3e5", "300", "--c4", "0.1", "1"])
    assert code == 2 and "0 < LO < HI" in capsys.readouterr().err
    code = main(["screen", "--dynamic-stiffness", hands[0], "--apparent-mass", *hands])
    err = capsys.readouterr().err
    assert code == 2 and "S1.csv" in err
    code = main(["screen", "--dynamic-stiffness", glove, "--panel-size", "0"])
    assert code == 2 and "--panel-size" in capsys.readouterr().err

"""``glovelab calibrate`` end to end."""

import json
import re

import numpy as np
import pytest

from app.cli import main
from app.physics import paper_model
from app.synthetic import synthetic_spectrum

F = np.arange(2.0, 300.0 + 1, 2.0)


def _write_csv(spectrum, path):
    """Write the canonical CSV (``frequency_hz,real,imag``) by hand, independent of app.io."""
    rows = np.column_stack([spectrum.freq_hz, spectrum.values.real, spectrum.values.imag])
    header = f"# quantity: {spectrum.quantity}\nfrequency_hz,real,imag"
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.17g")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("calibrate")
    model = paper_model()
    out = {}
    for q, seed in (("apparent_mass", 1), ("dynamic_stiffness", 2), ("transmissibility", 3)):
        out[q] = root / f"{q}.csv"
        _write_csv(synthetic_spectrum(model, q, F, seed=seed), out[q])
    return out


def test_calibrate_hand_writes_result_and_summary(files, tmp_path, capsys):
    out = tmp_path / "result.json"
    argv = ["calibrate", "hand", "--apparent-mass", str(files["apparent_mass"]), "--out", str(out)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "95 % interval" in captured.out and "not identifiable" in captured.out
    assert "100% done" in captured.err and "start 1/" in captured.err
    result = json.loads(out.read_text())
    k1 = result["parameters"]["k1"]
    assert k1["value"] == pytest.approx(2345.0, rel=0.05)
    assert k1["ci95"][0] < k1["value"] < k1["ci95"][1]
    assert result["parameters"]["k2"]["identifiable"] is False
    assert set(result["fit"]) >= {"rms_relative_error", "aic", "bic"}
    assert any("c2" in w for w in result["warnings"])
    assert result["data"]["apparent_mass"]["file"] == str(files["apparent_mass"])


def test_a_profile_interval_says_so_next_to_it(files, tmp_path, capsys):
    # k2 and c2 are not identifiable from the paper's apparent mass: their intervals come
    # from the profile likelihood, far from the covariance's stderr; the table says so
    out = tmp_path / "result.json"
    argv = ["calibrate", "hand", "--apparent-mass", str(files["apparent_mass"]), "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    rows = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()}
    parameters = json.loads(out.read_text())["parameters"]
    profiled = [n for n, p in parameters.items() if p.get("interval_method") == "profile"]
    assert profiled
    note = re.compile(r"interval from the profile likelihood \(-(\S+) / \+(\S+)\)")
    for name, p in parameters.items():
        if not p["free"]:
            continue
        found = note.search(rows[name])
        if name not in profiled:
            assert found is None and "profile" not in rows[name]
            continue
        lo, hi = p["ci95"]  # the half-widths from the interval itself, not from the engine
        tol = 1e-9 * abs(p["value"])
        assert float(found[1]) == pytest.approx(p["value"] - lo, rel=5e-3, abs=tol)  # 3 digits
        assert float(found[2]) == pytest.approx(hi - p["value"], rel=5e-3, abs=tol)  # 3 digits


def test_calibrate_hand_fix_band_objective(files, tmp_path, capsys):
    out = tmp_path / "r.json"
    argv = [
        "calibrate", "hand", "--apparent-mass", str(files["apparent_mass"]),
        "--band", "20", "150", "--objective", "paper", "--fix", "k2,c2", "--starts", "3",
        "--quiet", "--out", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    assert capsys.readouterr().err == ""
    result = json.loads(out.read_text())
    assert result["objective"] == "paper"
    fixed = result["parameters"]["k2"]
    assert {k: fixed[k] for k in ("value", "stderr", "ci95", "at_bound", "identifiable",
                                   "free")} == {
        "value": 0.018, "stderr": None, "ci95": None, "at_bound": False,
        "identifiable": None, "free": False,
    }  # fmt: skip
    assert fixed.get("interval_method") is None and fixed.get("profile_halfwidth") is None
    assert result["fit"]["band_hz"]["apparent_mass"] == [20.0, 150.0]
    assert result["starts"]["n"] <= 3


def test_calibrate_hand_joint_with_transmissibility(files, capsys):
    argv = [
        "calibrate", "hand", "--apparent-mass", str(files["apparent_mass"]),
        "--transmissibility", str(files["transmissibility"]), "--weight-transmissibility", "0.5",
        "--free", "k1,c1,kr3,m_ts", "--quiet",
    ]  # fmt: skip
    assert main(argv) == 0
    assert "RMS relative error transmissibility" in capsys.readouterr().out


def test_calibrate_glove_closed_form(files, tmp_path, capsys):
    out = tmp_path / "g.json"
    argv = ["calibrate", "glove", "--dynamic-stiffness", str(files["dynamic_stiffness"])]
    assert main([*argv, "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["method"] == "closed_form"
    assert result["parameters"]["k4"]["value"] == pytest.approx(1379.0, rel=0.03)
    assert result["parameters"]["c4"]["value"] == pytest.approx(4.12, rel=0.03)
    assert "k4" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--band", "200", "20"], "band 200-20 Hz is empty"),
        (["--band", "400", "500"], "band 400-500 Hz lies outside the apparent_mass data"),
        (["--fix", "k1,c1,k2,c2,kr3,cr3,m_ts"], "all parameters are fixed"),
        (["--bound", "k1=5000:100"], "bounds of k1 are inverted"),
        (["--bound", "k1=abc"], "expected NAME=LO:HI"),
        (["--band", "20", "25"], "hold 3 data points but 7 parameters are free"),
        (["--fix", "kx"], "fix: unknown parameter 'kx'"),
        (["--free", "k1,zz"], "unknown parameter 'zz'"),
        (["--set", "k1=5"], "start k1 = 5 N/m is outside its bounds"),
        (["--starts", "0"], "starts = 0 must be a positive integer"),
    ],
)
def test_bad_input_exit_2(files, capsys, extra, message):
    argv = ["calibrate", "hand", "--apparent-mass", str(files["apparent_mass"]), "--quiet"]
    assert main(argv + extra) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_missing_file_exit_2(tmp_path, capsys):
    missing = tmp_path / "nope.csv"
    assert main(["calibrate", "glove", "--dynamic-stiffness", str(missing)]) == 2
    assert "nope.csv" in capsys.readouterr().err

"""The realistic handle-impedance fixture: read, converted, checked, conditions kept."""

import json
import re

import numpy as np

from app.cli import main
from app.io import read_spectrum
from app.measure.conditions import MeasurementConditions
from app.measure.sanity import check
from tests.io.make_fixtures import FIXTURE, FREQ_HZ, impedance, write


def test_fixture_regenerates_byte_for_byte(tmp_path):
    assert write(tmp_path / "z.csv").read_bytes() == FIXTURE.read_bytes()


def test_fixture_reads_as_the_chain_apparent_mass_with_its_conditions():
    s = read_spectrum(FIXTURE, "apparent_mass")
    np.testing.assert_array_equal(s.freq_hz, FREQ_HZ)
    truth = impedance() / (2j * np.pi * FREQ_HZ)
    rel = np.abs(s.values / truth - 1)
    assert np.max(rel) < 0.1 and np.median(rel) < 0.03  # 1.5 % modulus, 1 deg phase noise
    assert s.meta["source_quantity"] == "impedance"
    assert s.meta["conditions"] == MeasurementConditions(
        push_force_n=50.0,
        grip_force_n=30.0,
        direction="z_h",
        contact="handle",
        handle_diameter_mm=40.0,
        vibration_magnitude_ms2=2.5,
    )
    assert all(f.passed for f in check("apparent_mass", s))
    # the same numbers with the unit dropped are taken as kg, and the check says why they fail
    text = FIXTURE.read_text().replace(" (N*s/m)", "")
    (found,) = check("apparent_mass", read_spectrum(text.encode(), "apparent_mass", name="z"))
    assert not found.passed and found.likely_cause == "impedance"


def test_convert_says_it_converted_and_keeps_the_conditions(tmp_path, capsys):
    out = tmp_path / "am.csv"
    assert main(["convert", str(FIXTURE), "--quantity", "apparent_mass", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "note:" in err and "read as impedance [N*s/m]" in err and "warning" not in err
    text = out.read_text()
    assert "# direction: z_h\n" in text and "# push_force_n: 50.0\n" in text
    back = read_spectrum(out, "apparent_mass")
    np.testing.assert_array_equal(back.values, read_spectrum(FIXTURE, "apparent_mass").values)


def test_the_unit_less_fixture_warns_in_each_command_and_from_impedance_reads_it(tmp_path, capsys):
    # the case: an impedance file without its unit, fed as apparent mass, used to give
    # a fit with every parameter at a bound and 97 % RMS error, and no hint
    bare = tmp_path / "z.csv"
    bare.write_text(FIXTURE.read_text().replace(" (N*s/m)", ""), encoding="utf-8")
    cal = ["calibrate", "hand", "--apparent-mass", str(bare), "--starts", "2", "--quiet"]
    for argv in (
        ["convert", str(bare), "--quantity", "apparent_mass", "--out", str(tmp_path / "o.csv")],
        cal,
        ["diagnose", "--apparent-mass", str(bare), "--json"],
    ):
        assert main(argv) == 0
        out, err = capsys.readouterr()
        assert "warning: " in err and "likely cause: impedance" in err and "--from impedance" in err
    assert json.loads(out)["left_out"] == []  # the diagnosis names no physics for it
    assert any("sanity checks" in line for line in json.loads(out)["limitations"])
    # read as what it is, it is the fixture: no warning, and a fit within its noise (5 %)
    assert main([*cal, "--from", "impedance"]) == 0
    out, err = capsys.readouterr()
    assert "warning" not in err and "converted to apparent mass" in err
    rms = float(re.search(r"RMS relative error apparent_mass: (\S+) in band", out)[1])
    assert rms < 0.1
    given = read_spectrum(bare, "apparent_mass", source_quantity="impedance")
    np.testing.assert_array_equal(given.values, read_spectrum(FIXTURE, "apparent_mass").values)

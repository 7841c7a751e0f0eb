"""``glovelab bench calibrate`` runs small and prints the comparison (not a timed test)."""

from app.cli import main


def test_bench_calibrate_runs_small(capsys):
    argv = ["bench", "calibrate", "--datasets", "2", "--reference-starts", "6"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "SLSQP from Table 2" in out and "reference (6 starts)" in out
    assert "ours reaches best >= 98 %: PASS" in out
    assert "SLSQP final cost better than ours: 0 of 2 datasets" in out


def test_bench_calibrate_refuses_bad_options(capsys):
    assert main(["bench", "calibrate", "--datasets", "0"]) == 2
    assert "--datasets" in capsys.readouterr().err

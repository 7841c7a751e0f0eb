"""``glovelab bench physics`` runs and checks stacked against loop results (not a timed test)."""

from app.cli import main


def test_bench_physics_runs_small(capsys):
    assert main(["bench", "physics", "--repeat", "1", "--sets", "200"]) == 0
    out = capsys.readouterr().out
    assert "transmissibility" in out and "speed-up" in out
    assert "sweep: transmissibility for 200 parameter sets" in out

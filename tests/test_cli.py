"""The `tribosim fmu` commands, run in-process."""

import json

from cosim.cli import main


def test_fmu_check_reports_interface_validation_and_runs(capsys):
    assert main(["fmu", "check", "archard_thermal", "--n", "1", "7"]) == 0
    out = capsys.readouterr().out
    assert "fmpy validation: no problems" in out and "Y_floor" in out
    assert out.count(" ok: ") == 4  # n = 1, 7 in Co-Simulation and Model Exchange


def test_fmu_check_of_a_missing_file_fails_with_a_message(capsys):
    assert main(["fmu", "check", "missing.fmu"]) == 1
    assert "missing.fmu" in capsys.readouterr().err


def test_fmu_demo_writes_figure_table_and_summary(tmp_path, capsys):
    assert main(["fmu", "demo", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "fmu_demo.json").read_text())
    cs, me = (summary[f"archard_thermal ({i})"]["final_recession_m"]
              for i in ("co-simulation", "model-exchange"))
    assert cs > 0 and abs(me / cs - 1) < 1e-3  # ZOH (CS) vs interpolated inputs (ME), dt = 2 ms
    assert (tmp_path / "fmu_demo.png").stat().st_size > 10_000
    assert len((tmp_path / "fmu_demo.csv").read_text().splitlines()) == 3002

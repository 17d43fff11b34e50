"""A failed run always writes summary.json (issue 19 item 6, issue 21): an unexpected Python
exception anywhere in the run loop (status "crashed", a one-line error naming where), and a
batch member killed past ``batch.timeout_s`` (status "timed_out", written by the batch)."""

import json
import re
from pathlib import Path

import h5py
import pytest

from components.wear_front.mesh_motion import AleMesh
from cosim.batch import run_batch
from cosim.run import run_scenario
from cosim.scenario import load_scenario, loads_scenario
from tests.test_cycle_jump import fretting

REFERENCE = Path(__file__).resolve().parents[1] / "scenarios" / "reference.toml"

SHORT = ["mesh.level=0", "loading.t_end=2.0", "output.snapshots=[2.0]", "output.figures=false",
         "output.vtu=false"]
CRASH_AFTER = 60  # ALE steps (one per body and accepted window) before the planted exception


def plant_crash(monkeypatch) -> None:
    """Make every ALE mesh's do_step raise ZeroDivisionError after CRASH_AFTER calls in all."""
    calls, step = [0], AleMesh.do_step

    def crashing(self, t, dt):
        calls[0] += 1
        if calls[0] > CRASH_AFTER:
            raise ZeroDivisionError(f"planted after {CRASH_AFTER} steps\nsecond line")
        step(self, t, dt)

    monkeypatch.setattr(AleMesh, "do_step", crashing)


@pytest.mark.parametrize("case", ["windows", "cycle_jump"])
def test_an_exception_in_the_run_loop_writes_a_crashed_summary(tmp_path, monkeypatch, case):
    """A ZeroDivisionError planted in a component's do_step after 30 windows (both ALE meshes
    step once per window), in a plain run and in a cycle-jumping one: the run re-raises it,
    and summary.json says ``status = "crashed"``, the one-line error with where it was raised,
    and the windows done, equal to those results.h5 holds (readable)."""
    scenario = (load_scenario(REFERENCE, SHORT) if case == "windows" else
                loads_scenario("", "jumps", fretting(40, True, elements=2)))
    plant_crash(monkeypatch)
    with pytest.raises(ZeroDivisionError, match="planted"):
        run_scenario(scenario, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "crashed"
    assert re.fullmatch(rf"ZeroDivisionError: planted after {CRASH_AFTER} steps \(at "
                        r"test_failure_summaries.py:\d+ in crashing\)", summary["error"])
    with h5py.File(tmp_path / "results.h5") as f:
        assert f["windows/t"].shape[0] == summary["windows"] == CRASH_AFTER // 2
        assert f["summary"].attrs["status"] == "crashed"
    assert summary["t_end_s"] > 0 and "midpoint_wear_base_m" in summary
    if case == "cycle_jump":
        assert summary["cycle_jump"]["cycles_reached"] < 40


def test_a_batch_member_past_its_timeout_gets_a_timed_out_summary(tmp_path):
    """A member still running at ``batch.timeout_s`` = 6 s (60 s of sliding at mesh level 0) is
    killed; the batch writes its summary.json: ``status = "timed_out"``, the table's error, and
    the windows and time its results.h5 holds; the table row stays "failed"."""
    long = [*SHORT[:1], "loading.t_end=60.0", "output.snapshots=[]", *SHORT[3:]]
    batch = tmp_path / "batch.toml"
    batch.write_text(f'[batch]\nruns = [{{ label = "long", scenario = "{REFERENCE}" }}]\n'
                     f'set = {json.dumps(long)}\ntimeout_s = 6\n')
    [row] = run_batch(batch, tmp_path / "out", workers=1)
    assert row["status"] == "failed" and row["error"] == "timed out after 6 s"
    summary = json.loads((tmp_path / "out" / "long" / "summary.json").read_text())
    assert summary["status"] == "timed_out" and summary["error"] == "timed out after 6 s"
    with h5py.File(tmp_path / "out" / "long" / "results.h5") as f:
        t = f["windows/t"][:]
    assert summary["windows"] == t.size == row["windows"]
    assert summary["t_end_s"] == (t[-1] if t.size else 0.0) < 60.0


def test_a_crash_before_the_first_window_still_writes_summary_json(tmp_path, monkeypatch):
    """An exception while the cycle jumps are set up (before any window, so results.h5 holds no
    rows yet): summary.json says "crashed" with 0 windows. Planted: the summary written into
    the results file regardless -> FileNotFoundError, no summary.json (the bug this guards)."""
    from cosim import cycle_jump

    def broken(self, *args, **kwargs):
        raise ZeroDivisionError("planted in set-up")

    monkeypatch.setattr(cycle_jump.CycleJumps, "__init__", broken)
    with pytest.raises(ZeroDivisionError, match="planted"):
        run_scenario(loads_scenario("", "jumps", fretting(40, True, elements=2)), tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "crashed" and summary["windows"] == 0
    assert "planted in set-up" in summary["error"]

"""Adaptive windows controlled by the wear's time-error estimate (coupling.adaptive with
coupling.wear_tolerance; cosim/wear_step.py): the runs meet the tolerance on the reference
scene, their snapshots are hit, the keys are checked, the control's state goes into a checkpoint."""

import h5py
import numpy as np
import pytest

from cosim.run import run_scenario
from cosim.scenario import ScenarioError, load_scenario
from cosim.wear_step import WearStepControl

SHORT = ["mesh.level=0", "loading.t_end=3.0", "output.vtu=false", "output.figures=false"]


def final_h(folder) -> dict[str, np.ndarray]:
    with h5py.File(folder / "results.h5") as f:
        return {b: f[f"interface/{b}/h"][-1] for b in ("slider", "base")}


def reference_h(form: str, tmp_path, path: str = "scenarios/reference.toml",
                short=SHORT) -> dict[str, np.ndarray]:
    """The recession at t_end of fixed-window runs of ``path`` (with the overrides ``short``)
    at 2.5 and 1.25 ms improved by one Richardson step of the form's order (1 held, 2 linear):
    the temporal reference (m)."""
    h = []
    for dt in (0.0025, 0.00125):
        out = tmp_path / f"fixed-{form}-{dt}"
        run_scenario(load_scenario(path, [
            *short, "output.snapshots=[]", f"coupling.dt={dt}", f'coupling.wear_inputs="{form}"']),
            out)
        h.append(final_h(out))
    q = 2.0 if form == "held" else 4.0
    return {b: (q * h[1][b] - h[0][b]) / (q - 1.0) for b in h[0]}


def adaptive_errors(form: str, tolerances, tmp_path, path: str = "scenarios/reference.toml",
                    short=SHORT, snapshot: float = 2.0) -> list[tuple[float, dict]]:
    """(worst true error over both bodies (m), summary) of adaptive runs of ``path`` (with the
    overrides ``short``) at each tolerance (m), started at dt = 10 ms with a snapshot at
    ``snapshot`` (s), which a window must end on."""
    ref = reference_h(form, tmp_path, path, short)
    out = []
    for tol in tolerances:
        folder = tmp_path / f"adaptive-{form}-{tol}"
        summary = run_scenario(load_scenario(path, [
            *short, f"output.snapshots=[{snapshot}]", "coupling.dt=0.01", "coupling.adaptive=true",
            f"coupling.wear_tolerance={tol}", f'coupling.wear_inputs="{form}"']), folder)
        h = final_h(folder)
        with h5py.File(folder / "results.h5") as f:
            assert f"snapshots/{snapshot:g}" in f
            assert np.any(np.abs(f["windows/t"][:] - snapshot) < 1e-9)
            dt = f["windows/dt"][:]
            assert dt.min() < 0.5 * dt.max()  # the windows did adapt
        out.append((max(float(np.max(np.abs(h[b] - ref[b]))) for b in h), summary))
    return out


def test_linear_adaptive_runs_meet_the_wear_tolerance(tmp_path):
    """'linear' wear inputs, tolerances 1e-10 and 3e-11 m: the worst true error of the recession
    (against fixed 2.5 / 1.25 ms runs with a Richardson step) is at most the tolerance and not
    below a tenth of it. Measured 2.8e-11 m (0.28 of 1e-10; 395 windows, 6 rejected) and
    2.8e-11 m (0.93 of 3e-11; 691 windows, 14 rejected): near 2.6e-11 m the error of the unchecked
    first windows after the slide start at coupling.dt = 10 ms is a floor (cosim/wear_step.py).
    Planted fault: the local tolerance not scaled by dt / t_span (tol_local = tol) -> 9.9e-10 m,
    10x the tolerance, caught."""
    for (error, summary), tol in zip(adaptive_errors("linear", (1e-10, 3e-11), tmp_path),
                                     (1e-10, 3e-11)):
        assert summary["status"] == "ok"
        assert 0.1 * tol <= error <= tol, (tol, error)


@pytest.mark.slow
def test_held_adaptive_runs_meet_the_wear_tolerance(tmp_path):
    """'held' (the default) at 1e-9 and 3e-10 m: the worst true error is at most the tolerance
    and above a twentieth of it. Measured 1.4e-10 m (0.14 of 1e-9, 1168 windows) and 2.9e-11 m
    (0.095 of 3e-10, 3897 windows, 1 rejected), 37 to 90 s in all on a loaded 2-core machine: the held step's local errors
    change sign over a stroke and largely cancel in the sum, which the local control does not
    count on (the summary's estimate, 1.7e-10 and 3.4e-11 m, tells the error)."""
    for (error, summary), tol in zip(adaptive_errors("held", (1e-9, 3e-10), tmp_path),
                                     (1e-9, 3e-10)):
        assert summary["status"] == "ok"
        assert 0.05 * tol <= error <= tol, (tol, error)


@pytest.mark.parametrize("overrides, words", [
    (["coupling.wear_tolerance=1e-9"], ["coupling.wear_tolerance = 1e-9 m",
                                        "needs coupling.adaptive = true"]),
    (["coupling.wear_tolerance=1e-9", "coupling.adaptive=true", "cycle_jump.enabled=true",
      "loading.cycles=10"], ["coupling.wear_tolerance = 1e-9 m", "cycle_jump.enabled = true"]),
    (["coupling.wear_tolerance=2e-3", "coupling.adaptive=true"], ["coupling.wear_tolerance"]),
])
def test_unsupported_wear_tolerances_are_refused_naming_the_keys(overrides, words):
    with pytest.raises(ScenarioError) as err:
        load_scenario("scenarios/reference.toml", overrides)
    assert "reference.toml" in str(err.value)
    assert all(w in str(err.value) for w in words), str(err.value)


def test_the_control_state_survives_a_checkpoint():
    """WearStepControl.state / load_state: the history of the last windows (what the next
    estimate needs) and the order come back equal (the run's checkpoint carries them:
    Master.run_state)."""
    from components.bodies.kinematics import Kinematics

    def make():
        return WearStepControl(lambda f: {"slider": f["h"], "base": f["h"][:1]},
                               {"slider": "linear", "base": "held"}, Kinematics(), 1e-9, 4.5,
                               0.0, 1e-6)
    a = make()
    for k in range(4):
        fields = {"h": np.array([1.0, 2.0]) * 1e-9 * (k + 1) ** 2}
        a.error(fields, 1.6 + 0.01 * k, 0.01)
        a.accept(fields, 1.6 + 0.01 * k, 0.01)
    b = make()
    b.load_state(a.state())
    fields = {"h": np.array([1.0, 2.0]) * 1e-9 * 27.0}
    assert b.error(fields, 1.64, 0.01) == a.error(fields, 1.64, 0.01)
    assert len(b.history) == 3


def test_an_interrupted_adaptive_run_resumes_to_the_same_result(tmp_path):
    """SIGINT after window 60 (in the sliding, with estimates), then --resume: results.h5 and
    summary.json equal the uninterrupted adaptive run's (tests/test_resume.py's comparison),
    since the checkpoint carries the control's history. Planted fault: the history left out
    of Master.run_state -> the resumed run chose other windows (global/X differs), caught."""
    import signal

    from cosim.checkpoint import RunInterrupted
    from tests.test_resume import _Signal, assert_same_run

    keys = [*SHORT, "output.snapshots=[]", "loading.t_end=2.0", "coupling.dt=0.01",
            "coupling.adaptive=true", "coupling.wear_tolerance=1e-10", 'coupling.wear_inputs="linear"']
    run_scenario(load_scenario("scenarios/reference.toml", keys), tmp_path / "whole")
    with pytest.raises(RunInterrupted):
        run_scenario(load_scenario("scenarios/reference.toml", keys), tmp_path / "cut",
                     [_Signal(signal.SIGINT, 60)])
    run_scenario(load_scenario("scenarios/reference.toml", keys), tmp_path / "cut", resume=True)
    assert_same_run(tmp_path / "whole", tmp_path / "cut")


@pytest.mark.slow
def test_linear_adaptive_runs_meet_the_wear_tolerance_in_3d(tmp_path):
    """The coarse 3D reference scene of tests/test_time_order.py (to 1.9 s), 'linear', at 1e-10
    and 3e-11 m: the worst true error is at most the tolerance and not below a tenth of it.
    Measured 2.3e-11 m (0.23 of 1e-10, 81 windows) and 2.4e-11 m (0.80 of 3e-11, 126 windows),
    the base's error near the 2D test's floor. Planted fault: tol_local = tol -> 3.3e-10 m at
    1e-10, caught."""
    from tests.test_time_order import COARSE_3D

    short = [*COARSE_3D, "output.vtu=false", "output.figures=false"]
    for (error, summary), tol in zip(adaptive_errors("linear", (1e-10, 3e-11), tmp_path,
                                                     "scenarios/reference_3d.toml", short, 1.7),
                                     (1e-10, 3e-11)):
        assert summary["status"] == "ok"
        assert 0.1 * tol <= error <= tol, (tol, error)

"""One coupled run: scenario -> scene -> master -> results.h5, summary.json, figures.

The run folder is claimed first (:func:`cosim.run_folder.claim`: locked while the run writes it;
a folder holding a run is refused unless ``overwrite``). ``summary.json`` keys (SI units):
``status`` ("ok", "failed", "interrupted": SIGINT/SIGTERM, with ``signal`` its name, or
"crashed": an unexpected exception in the run, re-raised once the summary is written),
``error`` (if not ok; for a crash one line: the exception's type, the first line of its
message and where it was raised, :func:`crash_message`), ``wall_time_s`` (with the runs resumed from),
``checkpoints`` (how many this process wrote), ``windows``,
``rejected_windows``, ``iterations_mean``, ``iterations_max``, ``components`` (the names
created), ``component_types`` (name -> class, e.g. which thermal or structural model filled the
role), ``midpoint_wear_slider_m``, ``midpoint_wear_base_m``, ``max_wear_slider_m``,
``max_wear_base_m``, ``max_temperature_slider_K``, ``max_temperature_base_K``,
``mass_audit_rel_error``, ``heat_audit_rel_error`` (the energy balance) and
``partition_audit_rel_error`` (:mod:`cosim.post.audits`), ``reassemblies`` (ALE re-assemblies),
``t_end_s``, ``frequency_Hz``, ``glass``, ``warnings`` (list of text: the scenario's, the
contact-travel guard's, the validity checks', cycle jumping's with heat and a run that cannot
be checkpointed), ``validity`` (:mod:`cosim.validity`), ``travel_guard`` (:mod:`cosim.guards`),
``wear_inputs`` (wear component -> ``"linear"`` or ``"held"``, the form its FMU used:
:mod:`components.wear.fmu`), ``wear_error_estimate_m`` and ``midpoint_wear_error_estimate_m``
(per body, m: the estimated time-discretisation error of the wear, :func:`wear_error_summary`), the
tribometer keys of
:mod:`cosim.tribometer` (``normal_control``, ``motion``, ``cycles_reached``,
``cycles_simulated``, ``duty_ratio``, ``cycle_jump``, ``specific_wear_rate_slider_1_per_Pa``,
``specific_wear_rate_base_1_per_Pa``), ``timings_s`` (set-up, each component,
acceleration, rollback, recording, checkpoint, figures).

With ``coupling.fmu_timeout_s`` > 0 the FMU watchdog (:mod:`components.fmi.watchdog`) watches
the run from the scene's build to the components' termination: an FMU call that does not
return within it ends the process (exit 1) after :func:`_end_hung_run` has flushed and closed
``results.h5`` (every accepted window) and written a ``summary.json`` with ``status =
"failed"``, the error, and what the master had recorded (``windows``, ``rejected_windows``,
``t_end_s``, ``components``, ``warnings``, ``wall_time_s``, ``timings_s``; no wear or audit
values: the fields were mid-window). Like any failed run it resumes from its last checkpoint.
"""

from __future__ import annotations

import json
import time
import traceback
from pathlib import Path

import numpy as np

from components.fmi.watchdog import watch
from components.discretisation.interface import scene_map_form
from components.bodies.kinematics import end_time, kinematics_from_scenario

from . import validity
from .checkpoint import (Checkpointer, RunInterrupted, StopRequest, read_checkpoint, signals_to,
                         unsupported)
from .cycle_jump import CycleJumps
from .post import audits
from .master import CouplingError, Master
from .results import Recorder, write_summary
from .run_folder import CHECKPOINT_NAME, OutputWriteError, ResumeError, claim, write_text
from .scene import GROUPS, build_scene
from .tribometer import specific_wear_rates, tribometer_summary
from .wear_error import body_forms, file_estimates
from .wear_step import wear_step_control


def run_scenario(scenario, out: str | Path, observers=(), overwrite: bool = False,
                 resume: bool = False, warn=None) -> dict:
    """Run ``scenario`` and write its results into the folder ``out``; returns the summary.

    The folder is locked for the run (RunFolderError, before anything is written, if another run
    holds it, or if it holds a run and not ``overwrite``). A failed coupling (CouplingError) or a
    failed write (OutputWriteError: disk full) still writes what it can and a summary with
    ``status = "failed"``, then raises. Checkpoints are written as :mod:`cosim.checkpoint` says;
    SIGINT or SIGTERM stops the run after the present window with a checkpoint and a summary
    with ``status = "interrupted"``, then raises RunInterrupted. ``resume``: go on with the
    interrupted or killed run ``out`` holds from its checkpoint (ResumeError if it cannot).
    ``warn``: None (silent), or called once with each warning of the run as soon as it is known
    (the scenario's and the travel guard's before the first window, the rest once the summary is
    written); every warning is in ``summary.json`` either way.
    """
    stop = StopRequest()  # from here a signal stops the run after a window (none before one)
    with signals_to(stop), claim(out, overwrite, resume):  # refuses "" before it becomes "."
        run = {"out": Path(out), "started": time.perf_counter()}  # for the FMU watchdog
        with watch(scenario.get("coupling.fmu_timeout_s"), lambda message: _end_hung_run(
                message, **run), "coupling.fmu_timeout_s"):
            return _run(scenario, Path(out), observers, stop, run, resume, _Teller(warn))


class _Teller:
    """Passes each warning once to ``warn`` (None: to no one)."""

    def __init__(self, warn):
        self.warn, self.told = warn, set()

    def __call__(self, warnings) -> None:
        for text in warnings:
            if self.warn is not None and text not in self.told:
                self.told.add(text)
                self.warn(text)


def _run(scenario, out: Path, observers, stop: StopRequest, run: dict,
         resume: bool = False, tell=_Teller(None)) -> dict:
    """The run; ``run`` gets the scene, recorder and master as they are made (for
    :func:`_end_hung_run`); ``tell`` (:class:`_Teller`) passes the warnings on."""
    started = run["started"]
    scene = build_scene(scenario)
    tell([*scenario.warnings, *scene.warnings])
    setup_s = time.perf_counter() - started
    recorder = Recorder(scene, out / "results.h5")
    try:
        master = Master(scene.stages, scene.fields, GROUPS, scene.settings, scene.post_stages,
                        scene.events, [recorder, *observers])
        master.step_control = wear_step_control(scene, end_time(scenario.get))
    except ValueError:  # e.g. a component without rollback in an iterative scheme
        scene.terminate()
        raise
    run.update(scene=scene, recorder=recorder, master=master, setup_s=setup_s)
    cannot, state = unsupported(master), None
    if resume:
        try:
            if cannot:
                raise ResumeError(f"{out}: cannot resume: {cannot}")
            state = read_checkpoint(out, scenario)
        except ResumeError:
            scene.terminate()
            raise
        recorder.resume_windows = state[0]["results_windows"]
        if "driver" in state[0]:  # cycle jumps
            recorder.resume_rows = {"cycle_jump": state[0]["driver"]["rows"]}
    elif cannot:
        cannot = f"no checkpoints, this run cannot be resumed: {cannot}"
        tell([cannot])
    checkpoints = Checkpointer(out, scenario, recorder,
                               scenario.get("output.checkpoint_interval_s"), stop,
                               enabled=not cannot,
                               wall_time_s=state[0]["wall_time_s"] if state else 0.0,
                               started=started)
    master.on_commit.append(checkpoints)
    error, write_failed, end, jumps, interrupted, crashed = None, False, None, None, None, None
    try:
        try:
            if scenario.get("cycle_jump.enabled"):
                jumps = CycleJumps(scene, master, recorder, checkpoints)
                jumps.run(resume=state)
            else:
                master.run(0.0, end_time(scenario.get), resume=state)
        except CouplingError as exc:
            error = str(exc)
        except OutputWriteError as exc:
            error, write_failed = str(exc), True
        except RunInterrupted as exc:
            interrupted = exc
        except Exception as exc:  # noqa: BLE001 -- a bug anywhere in the loop: said, then raised
            crashed, error = exc, crash_message(exc)
        if not write_failed:
            try:
                recorder.flush()
            except OutputWriteError as exc:
                error, write_failed = str(exc), True
        end = recorder.state_fields() if master.windows and crashed is None else None
    finally:
        scene.terminate()
    summary = (summarize(scene, master, recorder, error, end, jumps.summary() if jumps else None)
               if crashed is None else
               _crash_summary(crashed, error, scene, master, recorder, end, jumps))
    if cannot:
        summary["warnings"].append(cannot)
    if interrupted is not None and error is None:
        summary = {"status": "interrupted", "error": str(interrupted),
                   "signal": interrupted.signal, **{k: v for k, v in summary.items()
                                                    if k != "status"}}
    summary["checkpoints"] = checkpoints.written
    summary["timings_s"] = {"setup": setup_s, **master.timings}
    recorder.close(flush=not write_failed)
    h5 = out / "results.h5"
    try:
        from .post.outputs import draw_figures, write_snapshots

        for key, write in (("figures", draw_figures), ("vtu", write_snapshots)):
            if summary["status"] == "ok" and scenario.get(f"output.{key}"):
                t0 = time.perf_counter()
                write(h5, out)
                summary["timings_s"][key] = time.perf_counter() - t0
    except OSError as exc:  # a full disk while drawing: the results stay, the run failed
        error = f"{out}: cannot write the figures or VTU files ({exc.strerror or exc})"
        summary.update(status="failed", error=error)
        write_failed = True
    summary["wall_time_s"] = checkpoints.wall_time()
    if not write_failed and h5.exists():  # none if the run failed before its first window
        write_summary(h5, summary)
    write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    tell(summary["warnings"])
    if summary["status"] == "ok":
        (out / CHECKPOINT_NAME).unlink(missing_ok=True)  # a finished run has nothing to resume
    if write_failed:
        raise OutputWriteError(error)
    if crashed is not None:
        raise crashed
    if error is not None:
        raise CouplingError(error)
    if interrupted is not None:
        raise interrupted
    return summary


def crash_message(exc: BaseException) -> str:
    """One line saying what an unexpected exception was and where it was raised:
    ``<type>: <first line of its message> (at <file>:<line> in <function>)``."""
    text = (str(exc).strip().splitlines() or [""])[0]
    frames = traceback.extract_tb(exc.__traceback__)
    where = (f" (at {Path(frames[-1].filename).name}:{frames[-1].lineno} in {frames[-1].name})"
             if frames else "")
    return f"{type(exc).__name__}: {text}{where}"


def _crash_summary(exc: Exception, error: str, scene, master, recorder, end, jumps) -> dict:
    """The summary of a run that an unexpected exception ``exc`` ended (``error``: its
    :func:`crash_message`): ``status = "crashed"``, the error, and what :func:`summarize` can
    say of the windows done; if that fails too (the fields may be mid-window), the master's
    records alone, as :func:`_end_hung_run` writes them."""
    try:
        summary = summarize(scene, master, recorder, error, end,
                            jumps.summary() if jumps else None)
    except Exception:  # noqa: BLE001 -- the state is broken: the records the master kept
        summary = _records(master, scene)
        if jumps is not None:
            summary["cycle_jump"] = jumps.summary()
    return {"status": "crashed", "error": error, **{k: v for k, v in summary.items()
                                                    if k not in ("status", "error")}}


def _records(master, scene) -> dict:
    """What the master recorded (windows, rejected windows, the time reached) and the scene's
    components and warnings: the summary of a run whose fields cannot be trusted. ``master``,
    ``scene``: None if not made yet."""
    windows = master.windows if master is not None else []
    return {"windows": len(windows),
            "rejected_windows": master.rejected if master is not None else 0,
            "t_end_s": windows[-1].t + windows[-1].dt if windows else 0.0,
            "components": scene.components if scene is not None else [],
            "warnings": [*scene.scenario.warnings, *scene.warnings] if scene is not None else []}


def _end_hung_run(message: str, out: Path, started: float, scene=None, recorder=None,
                  master=None, setup_s: float = 0.0) -> str:
    """The FMU watchdog's end of a run (on the watchdog's thread, while the main thread is
    stuck in an FMU call it will not come back from: see :mod:`components.fmi.watchdog` for
    why the recorder's h5py file may be used here): flush and close ``results.h5`` (if the run
    got as far as opening it), write ``summary.json`` (status "failed"); returns the error,
    with what ``results.h5`` holds. ``scene``, ``recorder``, ``master``: None while the scene
    is built."""
    message += "; the run was ended"
    summary = {"status": "failed", "error": message, **_records(master, scene),
               "wall_time_s": time.perf_counter() - started,
               "timings_s": {"setup": setup_s, **(master.timings if master is not None else {})}}
    try:
        if recorder is not None and recorder.path.exists():
            recorder.close()  # flushes the buffered windows first
            summary["error"] = f"{message}; {recorder.path.name} holds {recorder.holds()}"
            write_summary(recorder.path, summary)
    finally:
        write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary["error"]


def summarize(scene, master, recorder, error, end=None, jumps: dict | None = None) -> dict:
    """The summary of a finished (or failed) run, from the master's records, the fields and the
    recorded series; ``end``: the nodal fields at the end (Recorder.state_fields), for the
    validity checks; ``jumps``: the cycle-jump summary
    (:meth:`cosim.cycle_jump.CycleJumps.summary`)."""
    import h5py

    fields = master.fields
    its = [w.iterations for w in master.windows]
    ms, mb = scene.midpoints
    h_s, h_b = scene.h_slider(fields), scene.h_base(fields)
    with h5py.File(recorder.path, "r") as f:
        T = {b: f[f"interface/{b}/T"][:] for b in ("slider", "base")}
        dt = f["windows/dt"][:]
        series = {k: f[f"global/{k}"][:] for k in audits.HEAT_SERIES}
        history = {"t": f["windows/t"][:], "p": f["interface/slider/p"][:],
                   "x": f["interface/slider/x"][:], "penetration": f["global/penetration"][:],
                   "T_slider": T["slider"], "T_base": T["base"]}
        force, distance = f["global/normal_force"][:], f["global/sliding_distance"][:]
    states = sorted(recorder.snapshots.items())
    t_end = master.windows[-1].t + master.windows[-1].dt if master.windows else 0.0
    if end is not None and master.windows:
        if not any(abs(t - t_end) <= master.settings.tick for t, _ in states):
            states.append((t_end, end))
    checks, warnings = validity.assess(scene.scenario, scene.meshes, scene.regions, states, history)
    worn = {b: float(fields[f"worn_{b}"][0]) for b in ("slider", "base") if f"worn_{b}" in fields}
    swept = {b: float(fields[f"swept_{b}"][0]) for b in worn}
    return {
        "status": "ok" if error is None else "failed",
        **({"error": error} if error else {}),
        "windows": len(master.windows),
        "rejected_windows": master.rejected,
        "iterations_mean": float(np.mean(its)) if its else 0.0,
        "iterations_max": int(max(its)) if its else 0,
        "components": scene.components,
        "component_types": {st.name: type(st.component).__name__
                            for st in scene.stages + scene.post_stages},
        "midpoint_wear_slider_m": float(h_s[ms]),
        "midpoint_wear_base_m": float(h_b[mb]),
        "max_wear_slider_m": float(np.max(h_s)),
        "max_wear_base_m": float(np.max(h_b)),
        "max_temperature_slider_K": float(np.max(T["slider"], initial=scene.T0)),
        "max_temperature_base_K": float(np.max(T["base"], initial=scene.T0)),
        "mass_audit_rel_error": audits.mass_audit(swept, worn),
        "heat_audit_rel_error": audits.heat_audit(dt, series),
        "partition_audit_rel_error": audits.partition_audit(dt, series),
        "reassemblies": int(fields.get("reassemblies", [0])[0]),
        "t_end_s": t_end,
        "frequency_Hz": scene.scenario.get("loading.frequency"),
        "glass": bool(scene.scenario.get("physics.glass")),
        **tribometer_summary(scene, fields, t_end, jumps),
        **specific_wear_rates(scene, worn, force, distance, {"slider": h_s, "base": h_b}),
        "warnings": [*scene.scenario.warnings, *scene.warnings, *warnings,
                     *([jumps["warning"]] if jumps and jumps["warning"] else [])],
        "validity": checks,
        "travel_guard": scene.travel_guard,
        "wear_inputs": {name: c.input_form for name, c in scene.wear.items()},
        "interface_map": scene_map_form(scene.scenario.get),
        **wear_error_summary(scene, recorder.path, master.settings.tick),
    }


def wear_error_summary(scene, path, tick: float) -> dict:
    """``wear_error_estimate_m`` (per body: the largest magnitude over the contact nodes of the
    signed sum of the windows' local error estimates, m) and ``midpoint_wear_error_estimate_m``
    (per body: that sum at the midpoint, signed, m: h minus the exact-in-time recession), from
    results.h5 (:mod:`cosim.wear_error`); none without the file."""
    import h5py

    if not Path(path).is_file():
        return {}
    with h5py.File(path, "r") as f:
        local = file_estimates(f, kinematics_from_scenario(scene.scenario.get),
                               body_forms(scene.wear), tick)
    total = {body: e.sum(axis=0) for body, e in local.items()}
    mids = dict(zip(("slider", "base"), scene.midpoints))
    return {"wear_error_estimate_m": {b: float(np.max(np.abs(v), initial=0.0))
                                      for b, v in total.items()},
            "midpoint_wear_error_estimate_m": {b: float(v[mids[b]]) if v.size else 0.0
                                               for b, v in total.items()}}

"""Rebuild a run folder's outputs from its ``results.h5`` alone.

:func:`report` writes, into the run folder, the figures and the ``.vtu`` snapshots of the run's
dimension (:mod:`cosim.post.outputs`, as ``run`` does) and ``summary.json``:

- a finished (or failed) run stored its summary in the ``/summary`` attributes; these are
  decoded (JSON-encoded lists, dicts and None back, numpy scalars to Python
  numbers) into the same keys and values as the run's ``summary.json``, in its key order.
  ``timings_s.figures`` is the time this report took to draw the figures. ``wall_time_s`` is
  taken from ``/summary`` when the run stored it there; otherwise it is rebuilt as
  ``timings_s.setup + sum(windows/seconds) + timings_s.figures`` (the run's own value also
  counts the time outside the windows, so it is somewhat larger);
- a run killed before it finished has no ``/summary``: what the datasets allow is recomputed
  (see :func:`recompute_summary`) and ``status`` is ``"incomplete"``, unless the folder's
  ``summary.json`` says the run ``failed`` or was ``interrupted`` (a full disk: the run could
  not store its summary in results.h5): that ``status``, ``error`` and ``signal`` are kept.

Errors name the file and what is missing (``ValueError``); a write that fails (a full disk, a
symbolic link among the outputs: :func:`cosim.post.files.refuse_links`) raises
:class:`cosim.post.files.OutputWriteError` naming the folder, and ``summary.json`` is replaced
only whole (:func:`cosim.post.files.write_text`), after the figures and VTU files.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from . import audits
from .figures import FIGURES, OPTIONAL_FIGURES
from .files import LinkError, OutputWriteError, refuse_links, write_text
from .outputs import draw_figures, write_snapshots
from .results_file import attribute, dataset, open_results, stored_scenario
from .snapshots import PVD_NAME

# summary.json's key order (cosim.run.summarize, then timings_s and wall_time_s)
ORDER = ("status", "error", "signal", "windows", "rejected_windows", "iterations_mean", "iterations_max",
         "components", "component_types", "midpoint_wear_slider_m", "midpoint_wear_base_m",
         "max_wear_slider_m",
         "max_wear_base_m", "max_temperature_slider_K", "max_temperature_base_K",
         "mass_audit_rel_error", "heat_audit_rel_error", "partition_audit_rel_error",
         "reassemblies", "t_end_s", "frequency_Hz", "glass", "normal_control", "motion",
         "cycles_reached", "cycles_simulated", "remeshes", "mesh_quality", "duty_ratio",
         "cycle_jump", "specific_wear_rate_slider_1_per_Pa", "specific_wear_rate_base_1_per_Pa",
         "warnings", "validity", "travel_guard", "wear_inputs", "interface_map",
         "wear_error_estimate_m",
         "midpoint_wear_error_estimate_m", "checkpoints", "timings_s",
         "wall_time_s")


def report(run_dir: str | Path) -> dict:
    """Rebuild the figures, the VTU files and ``summary.json`` of ``run_dir`` from its
    ``results.h5``. Returns ``{"summary": <what summary.json now holds>, "summary_path": Path,
    "figures": [Path, ...], "vtu": [Path, ...]}``."""
    run_dir = Path(run_dir)
    h5_path = run_dir / "results.h5"
    with open_results(h5_path) as f:
        for name in ("windows/t", "windows/dt", "windows/seconds"):
            dataset(f, name)
        if f["windows/t"].shape[0] == 0:
            raise ValueError(f"{h5_path}: no window recorded (dataset windows/t is empty)")
        summary = (stored_summary(f) if "summary" in f
                   else {**recompute_summary(f), **_stopped(run_dir / "summary.json")})
        stored_wall = "summary" in f and "wall_time_s" in f["summary"].attrs
        window_seconds = float(np.sum(f["windows/seconds"][()]))
    try:
        refuse_links(run_dir, {*FIGURES, *OPTIONAL_FIGURES, "summary.json", PVD_NAME},
                     "snapshot_t*_*.vtu")
    except LinkError as exc:
        raise OutputWriteError(str(exc)) from None
    started = time.perf_counter()
    try:
        figures = draw_figures(h5_path, run_dir)
        timings = summary.setdefault("timings_s", {})
        timings["figures"] = time.perf_counter() - started
        vtu = write_snapshots(h5_path, run_dir)
    except OSError as exc:  # a full disk while drawing (PIL, meshio)
        raise OutputWriteError(f"{run_dir}: cannot write the figures or VTU files "
                               f"({exc.strerror or exc}); summary.json is unchanged") from None
    if not stored_wall:
        summary["wall_time_s"] = timings.get("setup", 0.0) + window_seconds + timings["figures"]
    summary = _ordered(summary)
    path = run_dir / "summary.json"
    write_text(path, json.dumps(summary, indent=2) + "\n")
    return {"summary": summary, "summary_path": path, "figures": figures, "vtu": vtu}


def _stopped(path: Path) -> dict:
    """``status``, ``error`` and ``signal`` of the summary.json ``path`` if it says the run
    failed or was interrupted; {} otherwise (none, unreadable, another status)."""
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(summary, dict) or summary.get("status") not in ("failed", "interrupted"):
        return {}
    return {k: summary[k] for k in ("status", "error", "signal") if k in summary}


def stored_summary(f) -> dict:
    """The ``/summary`` attributes of the open results file, decoded."""
    return {key: _decode(value) for key, value in f["summary"].attrs.items()}


def _decode(value):
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str):
        if value == "null":  # None (cosim.results.write_summary)
            return None
        if value[:1] in "[{":
            try:
                decoded = json.loads(value)
            except json.JSONDecodeError:
                return value
            if isinstance(decoded, (list, dict)):
                return decoded
        return value
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def recompute_summary(f) -> dict:
    """The summary of a run that stopped before writing ``/summary``, from its datasets:
    windows, rejected windows and iterations from ``/windows``; midpoint wear from the last
    row of ``/midpoint/h_*``; largest wear from the last row of ``/interface/*/h``; largest
    contact temperature over every row of ``/interface/*/T`` (at least ``loading.T0``); the
    heat and partition audits (:mod:`cosim.post.audits`) from the ``/global`` heat series and
    ``windows/dt`` (a file written before the heat account was recorded has no heat audit); the
    mass audit from the last ``/global`` swept and worn areas; all over the rows that every one
    of these datasets has (a run killed while writing may have left some longer).
    ``reassemblies``, ``warnings``, ``validity`` and the component timings are not recorded in
    the datasets and are left out."""
    sc = stored_scenario(f)
    T0 = sc["loading"]["T0"]
    d = {name: dataset(f, name) for name in (
        "windows/t", "windows/dt", "windows/iterations", "windows/rejected",
        "midpoint/h_slider", "midpoint/h_base", "interface/slider/h", "interface/base/h",
        "interface/slider/T", "interface/base/T", "global/heat_slider", "global/heat_base",
        "global/heat_friction", "global/swept_slider", "global/worn_slider",
        "global/swept_base", "global/worn_base")}
    account = [f"global/{k}" for k in audits.HEAT_SERIES if f"global/{k}" not in d]
    if all(name in f for name in account):
        d.update({name: dataset(f, name) for name in account})
    n = min(value.shape[0] for value in d.values())  # rows every series has (a killed flush)
    if n == 0:
        short = min(d, key=lambda name: d[name].shape[0])
        raise ValueError(f"{f.filename}: no window recorded (dataset {short} is empty)")
    its = d["windows/iterations"][:n]
    worn = {b: float(d[f"global/worn_{b}"][n - 1]) for b in ("slider", "base")}
    swept = {b: float(d[f"global/swept_{b}"][n - 1]) for b in ("slider", "base")}
    dt = d["windows/dt"][:n]
    series = {k: d[f"global/{k}"][:n] for k in audits.HEAT_SERIES if f"global/{k}" in d}
    heat = ({"heat_audit_rel_error": audits.heat_audit(dt, series)}
            if len(series) == len(audits.HEAT_SERIES) else {})
    return {
        "status": "incomplete",
        "windows": int(n),
        "rejected_windows": int(np.sum(d["windows/rejected"][:n])),
        "iterations_mean": float(np.mean(its)),
        "iterations_max": int(np.max(its)),
        "components": json.loads(attribute(f, "components")),
        "midpoint_wear_slider_m": float(d["midpoint/h_slider"][n - 1]),
        "midpoint_wear_base_m": float(d["midpoint/h_base"][n - 1]),
        "max_wear_slider_m": float(np.max(d["interface/slider/h"][n - 1])),
        "max_wear_base_m": float(np.max(d["interface/base/h"][n - 1])),
        "max_temperature_slider_K": float(np.max(d["interface/slider/T"][:n], initial=T0)),
        "max_temperature_base_K": float(np.max(d["interface/base/T"][:n], initial=T0)),
        "mass_audit_rel_error": audits.mass_audit(swept, worn),
        **heat,
        "partition_audit_rel_error": audits.partition_audit(dt, series),
        "t_end_s": float(d["windows/t"][n - 1]),
        "frequency_Hz": sc["loading"]["frequency"],
        "glass": bool(sc["physics"]["glass"]),
    }


def _ordered(summary: dict) -> dict:
    """``summary`` in summary.json's key order (unknown keys before ``timings_s``)."""
    known = [k for k in ORDER if k in summary]
    extra = [k for k in summary if k not in ORDER]
    cut = known.index("timings_s") if "timings_s" in known else len(known)
    return {k: summary[k] for k in known[:cut] + extra + known[cut:]}

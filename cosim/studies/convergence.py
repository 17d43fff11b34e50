"""The convergence study: error against run time of coupling schemes, time windows,
tolerances and mesh levels; observed orders.

See :mod:`cosim.studies` for what the studies do.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..post.plotting import log_axes, pyplot, save
from .common import (COMMON, Case, ERROR_KEYS, LABEL_OFFSETS, OUTCOMES, SCHEMES, SCHEME_COLOURS,
                     SCHEME_LABELS, SCHEME_MARKERS, TARGET_ERROR, add_errors, classify, cost_to,
                     dt_text, fmt, log_slope, md_table, or_nan, ran_on, rel_diff, rel_path,
                     richardson, run_cases, run_metrics, scenario_info, successive_orders,
                     write_study_csv, write_study_h5)
from .time_order import (COARSE_3D, STUDY_DTS, crossing_histories, histories, load_record,
                         load_run, record)

#: the coarse 3D scene of the self-convergence check (full study only)
SCENE_3D = Path(__file__).resolve().parents[2] / "scenarios" / "reference_3d.toml"
#: the diagnostics' interface map: the schema's default, the base FE surface's shape functions (the
#: scenes take "averaged", docs/accuracy.md section 2)
LINEAR_MAP = "contact.interface_map=linear"


def convergence_plan(reduced: bool = False) -> dict:
    """Grids of the convergence study (full, or the reduced form the tests run)."""
    if reduced:
        return {"study": "convergence", "level": 0, "t_end": 2.5, "dts": [0.02, 0.01, 0.005], "rtol": 1e-6,
                "ref_dt": 0.00125, "ref_rtol": 1e-8, "rtols": [1e-3], "rtol_dt": 0.01,
                "levels": [0, 1], "level_ref": 2, "level_dt": 0.01, "budget_s": 300.0}
    return {"study": "convergence", "level": 1, "t_end": None, "dts": [0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125],
            # explicit needs a smaller Δt to reach the 1e-3 target: one more point for it
            "extra_dts": {"explicit": [0.000625]},
            "rtol": 1e-6, "ref_dt": 0.000625, "ref_rtol": 1e-8, "rtols": [1e-2, 1e-3, 1e-4, 1e-8],
            "rtol_dt": 0.01, "levels": [0, 1, 2], "level_ref": 3, "level_dt": 0.01,
            "budget_s": 1800.0}


def _convergence_cases(plan: dict) -> list[Case]:
    cases: dict[tuple, Case] = {}
    t_end, L = plan["t_end"], plan["level"]

    def add(groups, scheme, dt, rtol, level, name):
        c = Case(name, tuple(groups), scheme, dt, rtol, level, t_end)
        old = cases.get(c.key())
        cases[c.key()] = c if old is None else Case(old.name, old.groups + tuple(groups), scheme,
                                                    dt, rtol, level, t_end)

    add(["reference"], "gs-iqn-ils", plan["ref_dt"], plan["ref_rtol"], L,
        f"reference-dt{dt_text(plan['ref_dt'])}")
    add(["reference-companion"], "gs-iqn-ils", 2 * plan["ref_dt"], plan["ref_rtol"], L,
        f"reference-dt{dt_text(2 * plan['ref_dt'])}")
    for scheme in SCHEMES:
        for dt in [*plan["dts"], *plan.get("extra_dts", {}).get(scheme, [])]:
            add(["dt"], scheme, dt, plan["rtol"], L, f"{scheme}-dt{dt_text(dt)}-L{L}")
    for rtol in plan["rtols"]:
        add(["tolerance"], "gs-iqn-ils", plan["rtol_dt"], rtol, L,
            f"gs-iqn-ils-dt{dt_text(plan['rtol_dt'])}-rtol{rtol:g}-L{L}")
    add(["tolerance"], "gs-iqn-ils", plan["rtol_dt"], plan["rtol"], L,
        f"gs-iqn-ils-dt{dt_text(plan['rtol_dt'])}-L{L}")
    for level in [*plan["levels"], plan["level_ref"]]:
        add(["mesh-reference" if level == plan["level_ref"] else "mesh"], "gs-iqn-ils",
            plan["level_dt"], plan["rtol"], level, f"gs-iqn-ils-dt{dt_text(plan['level_dt'])}-L{level}")
    return list(cases.values())


def convergence_study(scenario_path, out_dir, reduced: bool = False, workers: int = 2,
                      progress=None, scheduler: str | None = None) -> dict:
    """Run the convergence (error vs cost) study of ``scenario_path`` into ``out_dir``, its runs on
    ``workers`` local processes or, with ``scheduler`` (a Dask address), on that cluster.

    Writes study.h5, study.csv, report.md, work_precision.png and orders.png; returns the
    analysis (orders, cost to 1e-3 wear error per scheme, references, output paths).
    """
    from ..scenario import load_scenario

    started = time.perf_counter()
    scenario_path, out = Path(scenario_path).resolve(), Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plan = convergence_plan(reduced)
    base = load_scenario(scenario_path, list(COMMON))
    if plan["t_end"] is None:
        plan["t_end"] = base.get("loading.t_end")
    plan.update(scenario=str(scenario_path), reduced=reduced, workers=workers, scheduler=scheduler,
                frequency_Hz=base.get("loading.frequency"))
    cases = _convergence_cases(plan)
    plan["cases"] = len(cases)
    results = run_cases(cases, scenario_path, out, workers, plan["budget_s"], progress,
                        scheduler=scheduler)
    plan["default_dt_s"] = base.get("coupling.dt")
    if not reduced:  # issue 19: the default's order on a coarse 3D scene, two 4-Δt ladders
        histories(SCENE_3D, COARSE_3D, out / "runs" / "coarse-3d", STUDY_DTS)
        # the diagnostics of the kinks (docs/accuracy.md), with the linear interface map: equal
        # windows, and window ends at the node crossings on halving ladders over the same Δt
        level = f"L{plan['level']}"
        histories(scenario_path, [f"mesh.level={plan['level']}", LINEAR_MAP],
                  out / "runs" / "linear-2d", STUDY_DTS)
        histories(SCENE_3D, [*COARSE_3D, LINEAR_MAP], out / "runs" / "linear-3d", STUDY_DTS)
        crossing_histories(scenario_path, [f"mesh.level={plan['level']}", LINEAR_MAP],
                           out / "runs" / f"gs-iqn-ils-dt{dt_text(plan['rtol_dt'])}-{level}",
                           out / "runs" / "crossings-2d", STUDY_DTS)
        crossing_histories(SCENE_3D, [*COARSE_3D, LINEAR_MAP], out / "runs" / "coarse-3d" / "dt10ms",
                           out / "runs" / "crossings-3d", STUDY_DTS)
    plan["run_wall_time_s"] = time.perf_counter() - started
    return postprocess_convergence(results, plan, out)


def postprocess_convergence(results: dict, plan: dict, out: Path) -> dict:
    """Errors, classification, analysis, tables, figures and report of a convergence study."""
    from ..scenario import load_scenario

    info = scenario_info(load_scenario(plan["scenario"], list(COMMON)))
    rows = sorted((run_metrics(results[name], info) for name in results), key=lambda r: (
        list(SCHEMES).index(r["scheme"]), -r["dt_s"], -r["rtol"], r["level"]))
    by_group = lambda g: [r for r in rows if g in r["groups"].split(";")]  # noqa: E731
    ref_row = by_group("reference")[0]
    comp_row = by_group("reference-companion")[0]
    mesh_ref = by_group("mesh-reference")[0]
    T0 = info["T0"]
    for r in rows:
        r["outcome"], guards = classify(r, results[r["name"]]["hist"], None, info["t_slide"])
        r["guards"] = "; ".join(guards)
    temporal = None
    if ref_row["outcome"] == "ok" and comp_row["outcome"] == "ok":
        temporal = richardson({"row": ref_row, "hist": results[ref_row["name"]]["hist"]},
                              {"row": comp_row, "hist": results[comp_row["name"]]["hist"]},
                              reference_order(info))
    spatial = {"row": mesh_ref, "hist": results[mesh_ref["name"]]["hist"]}
    empty = {"row": {}, "hist": {}}
    for r in rows:
        groups = set(r["groups"].split(";"))
        hist = results[r["name"]]["hist"]
        if groups & {"mesh", "mesh-reference"}:
            tmp = dict(r)
            add_errors(tmp, hist, spatial, T0)
            for k in ERROR_KEYS:
                r[f"{k}_spatial"] = tmp[k]
        if groups & {"dt", "tolerance", "reference", "reference-companion"}:
            r["reference"] = "temporal (Richardson)" if temporal else "none: the temporal reference failed"
            add_errors(r, hist, temporal or empty, T0)
        else:
            r["reference"] = "spatial"
            for k in ERROR_KEYS:
                r[k] = r[f"{k}_spatial"]
    analysis = _convergence_analysis(rows, plan, ref_row, comp_row, mesh_ref, temporal, info)
    analysis["wall_time_s"] = plan["run_wall_time_s"]
    analysis["self_convergence"] = _self_convergence(rows, plan, out)
    write_study_csv(rows, out)
    analysis["figures"] = {"work_precision": str(_work_precision_figure(
        rows, analysis, plan, out / "work_precision.png")),
        "orders": str(_orders_figure(rows, analysis, plan, out / "orders.png"))}
    write_study_h5(out / "study.h5", "convergence", plan, rows, results, analysis)
    (out / "report.md").write_text(_convergence_report(rows, analysis, plan))
    analysis["outputs"] = {k: str(out / k) for k in ("study.h5", "study.csv", "report.md")}
    return analysis


def _self_convergence(rows, plan, out: Path) -> dict:
    """Self-convergence records (:mod:`cosim.studies.time_order`) of the study's scene (its GS +
    IQN-ILS runs at :data:`STUDY_DTS`, from their folders) and of the coarse 3D scene (run by
    the full study into ``runs/coarse-3d``), and the study's temporal wear error at the scene's
    default Δt."""
    ok = {r["dt_s"]: r for r in rows if "dt" in r["groups"].split(";")
          and r["scheme"] == "gs-iqn-ils" and r["outcome"] == "ok"}
    found = {}
    if all(dt in ok for dt in STUDY_DTS):
        runs = [load_run(out / "runs" / ok[dt]["name"], dt) for dt in STUDY_DTS]
        found["2d"] = record(runs, plan["scenario"], [f"mesh.level={plan['level']}"])
    level, linear = [f"mesh.level={plan['level']}"], [*COARSE_3D, LINEAR_MAP]
    for key, args in (("3d", (SCENE_3D, COARSE_3D, out / "runs" / "coarse-3d")),
                      ("2d-linear", (plan["scenario"], [*level, LINEAR_MAP],
                                     out / "runs" / "linear-2d")),
                      ("3d-linear", (SCENE_3D, linear, out / "runs" / "linear-3d")),
                      ("2d-crossings", (plan["scenario"], [*level, LINEAR_MAP],
                                        out / "runs" / "crossings-2d")),
                      ("3d-crossings", (SCENE_3D, linear, out / "runs" / "crossings-3d"))):
        found.update({key: r} if (r := load_record(*args)) else {})
    default = ok.get(plan.get("default_dt_s"))
    if default:
        found["default_dt"] = {"dt_s": default["dt_s"], "err_wear": default["err_wear"],
                               "err_wear_slider": default["err_wear_slider"],
                               "err_wear_base": default["err_wear_base"],
                               "err_peak_T": default["err_peak_T"]}
    return found


def reference_order(info: dict) -> int:
    """The temporal order of the reference runs (GS + IQN-ILS): 2 with coupling.wear_inputs =
    'linear' (docs/fmus.md: the reference scene is then second order), else 1."""
    return 2 if info.get("wear_inputs") == "linear" else 1


def _convergence_analysis(rows, plan, ref_row, comp_row, mesh_ref, temporal, info) -> dict:
    a: dict = {"study": "convergence", "target_error": TARGET_ERROR}
    a["temporal_reference"] = {
        "run": ref_row["name"], "companion": comp_row["name"], "scheme": "gs-iqn-ils",
        "dt_s": plan["ref_dt"], "companion_dt_s": 2 * plan["ref_dt"], "rtol": plan["ref_rtol"],
        "level": plan["level"], "t_end_s": plan["t_end"], "outcome": ref_row["outcome"],
        "correction": ("one Richardson step of order 2: x* = (4 x(dt_ref) - x(2 dt_ref)) / 3"
                       if reference_order(info) == 2 else
                       "one Richardson step of order 1: x* = 2 x(dt_ref) - x(2 dt_ref)"),
        "midpoint_wear_slider_m": temporal["row"]["midpoint_wear_slider_m"] if temporal else None,
        "midpoint_wear_base_m": temporal["row"]["midpoint_wear_base_m"] if temporal else None,
        "estimated_error_of_plain_reference": max(
            rel_diff(ref_row[k], temporal["row"][k]) for k in ("midpoint_wear_slider_m",
                                                               "midpoint_wear_base_m")) if temporal else None,
        "wall_time_s": ref_row["wall_time_s"] + comp_row["wall_time_s"]}
    a["spatial_reference"] = {"run": mesh_ref["name"], "level": plan["level_ref"],
                              "dt_s": plan["level_dt"], "rtol": plan["rtol"], "scheme": "gs-iqn-ils",
                              "element_length_m": mesh_ref["element_length_m"],
                              "outcome": mesh_ref["outcome"], "wall_time_s": mesh_ref["wall_time_s"]}
    dt_rows = [r for r in rows if "dt" in r["groups"].split(";")]
    orders, costs, cpu = {}, {}, {}
    for scheme in SCHEMES:
        mine = sorted([r for r in dt_rows if r["scheme"] == scheme and r["outcome"] == "ok"],
                      key=lambda r: -r["dt_s"])
        dts = [r["dt_s"] for r in mine]
        orders[scheme] = {
            "wear": log_slope(dts, [r["err_wear"] for r in mine]),
            "wear_slider": log_slope(dts, [r["err_wear_slider"] for r in mine]),
            "wear_base": log_slope(dts, [r["err_wear_base"] for r in mine]),
            "peak_T": log_slope(dts, [r["err_peak_T"] for r in mine]),
            "volume": log_slope(dts, [r["err_volume"] for r in mine]),
            "successive_slider": successive_orders([r["midpoint_wear_slider_m"] for r in mine]),
            "successive_base": successive_orders([r["midpoint_wear_base_m"] for r in mine]),
            "dts": dts, "errors": [r["err_wear"] for r in mine],
            "wall_times": [r["wall_time_s"] for r in mine]}
        costs[scheme] = cost_to(mine)
        cpu[scheme] = cost_to(mine, time_key="cpu_time_s")
    a["orders_dt"] = orders
    a["cost_to_target"] = costs
    a["cpu_cost_to_target"] = cpu
    best_cpu = {s: c["wall_time_s"] for s, c in cpu.items() if math.isfinite(c["wall_time_s"])}
    if best_cpu and "explicit" in best_cpu:
        b = min(best_cpu, key=best_cpu.get)
        a["cpu_cheapest_to_target"] = b
        a["cpu_factor_over_explicit"] = best_cpu["explicit"] / best_cpu[b]
    reached = {s: c["wall_time_s"] for s, c in costs.items() if math.isfinite(c["wall_time_s"])}
    if reached:
        best = min(reached, key=reached.get)
        a["cheapest_to_target"] = best
        a["cheapest_wall_time_s"] = reached[best]
        a["factor_over_explicit"] = (reached["explicit"] / reached[best]
                                     if "explicit" in reached else None)
    mesh_rows = sorted([r for r in rows if "mesh" in r["groups"].split(";")], key=lambda r: r["level"])
    le = [r["element_length_m"] for r in mesh_rows]
    spatial_err = [r["err_wear_spatial"] for r in mesh_rows]
    seq = mesh_rows + [mesh_ref]
    a["orders_h"] = {
        "levels": [r["level"] for r in mesh_rows], "element_length_m": le,
        "errors": spatial_err,
        "errors_slider": [r["err_wear_slider_spatial"] for r in mesh_rows],
        "errors_base": [r["err_wear_base_spatial"] for r in mesh_rows],
        "errors_peak_T": [r["err_peak_T_spatial"] for r in mesh_rows],
        "wear": log_slope(le, spatial_err),
        "wear_slider": log_slope(le, [r["err_wear_slider_spatial"] for r in mesh_rows]),
        "wear_base": log_slope(le, [r["err_wear_base_spatial"] for r in mesh_rows]),
        "successive_slider": successive_orders([r["midpoint_wear_slider_m"] for r in seq]),
        "successive_base": successive_orders([r["midpoint_wear_base_m"] for r in seq]),
        "wall_times": [r["wall_time_s"] for r in seq]}
    tol_rows = sorted([r for r in rows if "tolerance" in r["groups"].split(";")], key=lambda r: -r["rtol"])
    a["tolerance"] = [{"rtol": r["rtol"], "err_wear": r["err_wear"], "iterations_mean": r["iterations_mean"],
                       "wall_time_s": r["wall_time_s"]} for r in tol_rows]
    a["outcomes"] = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    linear = reference_order(info) == 2
    a["expected_order_dt"] = reference_order(info)
    a["expected_order_reason"] = (
        ("the wear FMUs see their inputs linear over a window (coupling.wear_inputs = 'linear': "
         "the trapezoidal rule, order 2, held for the first window after the slide start) and the "
         "thermal BDF2 (order 2) restarts with one implicit-Euler step there, where the speed "
         "jumps from rest" if linear else
         "the wear FMUs hold their inputs over a window (coupling.wear_inputs = 'held', the "
         "default: a first-order step of dh/dt = k' p |v| / H; 'linear', the trapezoidal rule, is "
         "order 2)")
        + "; the structural step is quasi-static (explicit coupling holds the wear inputs and "
        "adds a lag error of first order)")
    return a


def _work_precision_figure(rows, a, plan, path: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    dt_rows = [r for r in rows if "dt" in r["groups"].split(";") and r["outcome"] == "ok"]
    for ax, key, what in ((axes[0], "err_wear", "relative midpoint wear error (max over t, both bodies)"),
                          (axes[1], "err_peak_T", "relative error of the peak temperature rise")):
        for scheme in SCHEMES:
            mine = sorted([r for r in dt_rows if r["scheme"] == scheme
                           and math.isfinite(r[key]) and r[key] > 0], key=lambda r: -r["dt_s"])
            if not mine:
                continue
            w, e = [r["wall_time_s"] for r in mine], [r[key] for r in mine]
            ax.loglog(w, e, marker=SCHEME_MARKERS[scheme], color=SCHEME_COLOURS[scheme],
                      label=SCHEME_LABELS[scheme])
            for r in mine if scheme != "gs-aitken" else []:  # Aitken's errors equal IQN-ILS's
                ax.annotate(f"{r['dt_s'] * 1e3:g}", (r["wall_time_s"], r[key]), fontsize=7,
                            textcoords="offset points", xytext=LABEL_OFFSETS[scheme],
                            color=SCHEME_COLOURS[scheme])
        tol = [r for r in rows if "tolerance" in r["groups"].split(";") and "dt" not in r["groups"].split(";")
               and r["outcome"] == "ok" and math.isfinite(r[key]) and r[key] > 0]
        if tol:
            ax.scatter([r["wall_time_s"] for r in tol], [r[key] for r in tol], marker="x", color="k",
                       zorder=5, label=f"GS IQN-ILS, rtol sweep at Δt = {plan['rtol_dt'] * 1e3:g} ms")
            for k, r in enumerate(sorted(tol, key=lambda r: r["wall_time_s"])):
                ax.annotate(f"rtol {r['rtol']:g}", (r["wall_time_s"], r[key]), fontsize=6.5,
                            textcoords="offset points", xytext=(-20, 8 + 8 * k) if k % 2 else (-20, -12 - 8 * k),
                            arrowprops={"arrowstyle": "-", "color": "0.6", "lw": 0.5})
        ax.set_xlabel("wall time of the run (s, one core each)")
        ax.set_ylabel(what)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].axhline(TARGET_ERROR, color="grey", ls="--", lw=1)
    for scheme, c in a["cost_to_target"].items():
        if math.isfinite(c["wall_time_s"]):
            extrapolated = "extrapolated" in c["how"]
            axes[0].plot([c["wall_time_s"]], [TARGET_ERROR], marker="*", ms=14,
                         color="white" if extrapolated else SCHEME_COLOURS[scheme],
                         markeredgecolor=SCHEME_COLOURS[scheme], markeredgewidth=1.5, zorder=6)
    axes[0].plot([], [], marker="*", ls="", color="grey", ms=12, label="cost to 1e-3 (hollow: extrapolated)")
    axes[0].annotate("target 1e-3", (0.0, TARGET_ERROR), xycoords=("axes fraction", "data"), fontsize=8,
                     textcoords="offset points", xytext=(4, 4), color="grey")
    axes[0].legend(fontsize=8, loc="upper right")
    for ax in axes:
        log_axes(ax)
    axes[0].set_title("Work–precision: midpoint wear (point labels: Δt in ms; Aitken's errors = IQN-ILS's)",
                      fontsize=10)
    axes[1].set_title("Work–precision: peak contact temperature rise")
    ref = a["temporal_reference"]
    fig.suptitle(f"Convergence study, f = {plan['frequency_Hz']:g} Hz, mesh level {plan['level']}, "
                 f"t_end = {plan['t_end']:g} s; reference GS IQN-ILS Δt = {ref['dt_s'] * 1e3:g} ms, "
                 f"rtol = {ref['rtol']:g} (+ Richardson)", fontsize=10)
    return save(fig, path, dpi=130, crop=True)


def _guide(ax, x, y0, x0, order, label, y_min=0.0, at_end=False):
    """A reference slope through (x0, y0) over the range of x, cut where it falls below y_min;
    labelled at its small end (or its large end with ``at_end``)."""
    lo = max(min(x), x0 * (y_min / y0) ** (1.0 / order)) if y_min > 0 else min(x)
    x = np.array([lo, max(x)])
    ax.loglog(x, y0 * (x / x0) ** order, color="grey", ls=":" if order == 2 else "--", lw=1)
    xl = x[1] if at_end else x[0]
    ax.annotate(label, (xl, y0 * (xl / x0) ** order), fontsize=8, color="grey",
                textcoords="offset points", xytext=(-40, 2) if at_end else (2, -10))


def _orders_figure(rows, a, plan, path: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    ax = axes[0]
    anchor, e_min = None, math.inf
    for scheme, o in a["orders_dt"].items():
        ok = [(d, e) for d, e in zip(o["dts"], o["errors"]) if math.isfinite(e) and e > 0]
        if not ok:
            continue
        d, e = zip(*ok)
        e_min = min(e_min, min(e))
        ax.loglog(np.array(d) * 1e3, e, marker=SCHEME_MARKERS[scheme], color=SCHEME_COLOURS[scheme],
                  label=f"{SCHEME_LABELS[scheme]}: slope {fmt(o['wear'], 3)}")
        if scheme == "gs-iqn-ils":
            anchor = (d[0] * 1e3, e[0], [x * 1e3 for x in d])
    if anchor:
        _guide(ax, anchor[2], anchor[1], anchor[0], 1, "order 1", e_min / 2)
        _guide(ax, anchor[2], anchor[1], anchor[0], 2, "order 2", e_min / 2)
    ax.set(xlabel="time window Δt (ms)", ylabel="relative midpoint wear error (max over t, both bodies)",
           title=f"Error vs Δt (mesh level {plan['level']}; reference Δt = {plan['ref_dt'] * 1e3:g} ms)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes[1]
    h = a["orders_h"]
    le = np.array(h["element_length_m"]) * 1e3
    for key, label, marker in (("errors_slider", "slider midpoint wear", "o"),
                               ("errors_base", "base midpoint wear", "s"),
                               ("errors_peak_T", "peak temperature rise", "^")):
        e = np.array(h[key], dtype=float)
        ok = np.isfinite(e) & (e > 0)
        if ok.sum():
            ax.loglog(le[ok], e[ok], marker=marker, label=f"{label}: slope {fmt(log_slope(le[ok], e[ok]), 3)}")
    e = np.array(h["errors"], dtype=float)
    ok = np.isfinite(e) & (e > 0)
    if ok.sum():
        floor = np.nanmin([np.nanmin(np.array(h[k], dtype=float)) for k in ("errors_slider", "errors_base")])
        _guide(ax, le[ok], e[ok][-1], le[ok][-1], 1, "order 1", floor / 2, at_end=True)
        _guide(ax, le[ok], e[ok][-1], le[ok][-1], 2, "order 2", floor / 2, at_end=True)
    for x, lev in zip(le, h["levels"]):
        ax.annotate(f"level {lev}", (x, ax.get_ylim()[0]), fontsize=7, textcoords="offset points",
                    xytext=(-12, 4))
    ax.set(xlabel="contact element length h (mm)",
           ylabel="relative error against the finest level (max over t)",
           title=f"Error vs h (Δt = {plan['level_dt'] * 1e3:g} ms; reference: level {plan['level_ref']})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    for ax in axes:
        log_axes(ax)
    axes[1].set_xticks(le, [f"{x:g}" for x in le])
    axes[1].xaxis.set_minor_formatter(__import__("matplotlib.ticker", fromlist=["NullFormatter"]).NullFormatter())
    return save(fig, path, dpi=130, crop=True)


def work_precision_reading(a: dict) -> str:
    """The work-precision reading in one paragraph, from the analysis (or its JSON)."""
    costs = {s: {k: (or_nan(v) if k in ("wall_time_s", "dt_s") else v) for k, v in c.items()}
             for s, c in a["cost_to_target"].items()}
    best = a.get("cheapest_to_target")
    if best is None:
        return "No scheme reached the 1e-3 relative wear error within the Δt grid."
    text = (f"**{SCHEME_LABELS[best]}** reaches a {TARGET_ERROR:g} relative midpoint wear error "
            f"cheapest: {a['cheapest_wall_time_s']:.3g} s of wall time "
            f"({costs[best]['how']}, at Δt ≈ {fmt(costs[best].get('dt_s', math.nan) * 1e3)} ms)")
    exp = costs.get("explicit", {})
    if a.get("factor_over_explicit") and best != "explicit":
        text += (f"; explicit coupling needs {exp['wall_time_s']:.3g} s ({exp['how']}, Δt ≈ "
                 f"{fmt(exp.get('dt_s', math.nan) * 1e3)} ms), **{a['factor_over_explicit']:.2g}× "
                 f"more**.")
    elif best == "explicit":
        text += "; explicit coupling itself is the cheapest."
    else:
        text += f"; explicit coupling did not reach it ({exp.get('how', 'no run')})."
    others = [f"{SCHEME_LABELS[s]} {fmt(c['wall_time_s'])} s ({c['how']})" for s, c in costs.items()
              if s not in (best, "explicit")]
    if others:
        text += " Others: " + "; ".join(others) + "."
    if a.get("cpu_cheapest_to_target"):
        text += (f" Measured in CPU time of the worker processes instead (less sensitive to what "
                 f"else runs on the machine), the cheapest is {SCHEME_LABELS[a['cpu_cheapest_to_target']]}, "
                 f"{or_nan(a['cpu_factor_over_explicit']):.2g}× cheaper than explicit.")
    return text


def self_convergence_lines(a: dict) -> list[str]:
    """The self-convergence section (Markdown lines) from the analysis (or its JSON): per scene
    and ladder of 4 Δt the observed orders, the successive orders of the base wear and the peak
    temperatures, the estimated wear error at each Δt, and the study's temporal wear error at
    the default Δt."""
    found = a.get("self_convergence") or {}
    names = {"2d": "the study's scene (2D)", "3d": "coarse 3D scene",
             "2d-linear": "the study's scene (2D), linear interface map",
             "3d-linear": "coarse 3D scene, linear interface map",
             "2d-crossings": "the study's scene (2D), linear map, window ends at the node crossings",
             "3d-crossings": "coarse 3D scene, linear map, window ends at the node crossings"}
    if not found:
        return []
    quantities = ("h_slider", "h_base", "T_slider", "T_base", "peak_T_slider", "peak_T_base",
                  "sampled_peak_T_slider", "sampled_peak_T_base")
    ms = lambda dts: ", ".join(f"{d * 1e3:g}" for d in dts)  # noqa: E731
    L = ["Self-convergence (`cosim/studies/time_order.py`), default keys: each ladder is 4 Δt "
         "halving three times; order = log2 of the first over the last successive difference, "
         "/ 2. Contact T: the largest difference over nodes and the window ends every run of the "
         "ladder has. "
         "**Peak T**: the peak of the BDF2 interpolant (per contact node the vertex of the "
         "parabola through the three window ends around its largest value, max over nodes). "
         "*Sampled peak T*: summary.json's `max_temperature_*`, the largest value at a window "
         "end; each Δt samples the maximum at other instants, an alias of up to "
         "(Δt/2)² |T''| / 2 that changes irregularly with Δt and is as large as the scheme's own "
         "differences, so its orders scatter (listed for comparison, not the measure).", ""]
    L += md_table(["scene", "wear inputs", "ladder Δt (ms)", "wear slider", "wear base",
                   "contact T slider", "contact T base", "peak T slider", "peak T base",
                   "sampled peak T slider", "sampled peak T base"],
                  [[f"{names[k]}: `{rel_path(r['scenario'])}` {' '.join(r['overrides'])}",
                    ", ".join(sorted(set(r["wear_inputs"].values()))), ms(ladder["dts_s"]),
                    *(fmt(ladder["orders"][q], 3) for q in quantities)]
                   for k, r in found.items() if k in names for ladder in r["ladders"]])
    L.append("")
    for k, r in found.items():
        if k not in names:
            continue
        succ = r["successive"]
        L.append(f"- {names[k]}, Δt = {ms(r['dts_s'])} ms: successive orders (reference-free) "
                 + "; ".join(f"{label} {', '.join(fmt(x, 3) for x in succ[q])}" for q, label in (
                     ("h_slider", "wear slider"), ("h_base", "wear base"),
                     ("peak_T_slider", "peak T slider"), ("peak_T_base", "peak T base"),
                     ("sampled_peak_T_slider", "sampled peak T slider"),
                     ("sampled_peak_T_base", "sampled peak T base")))
                 + "; wear error slider / base (Richardson of the two finest runs) "
                 + "; ".join(f"{dt}: {fmt(r['wear_errors']['h_slider'][dt], 2)} / "
                             f"{fmt(r['wear_errors']['h_base'][dt], 2)}"
                             for dt in r["wear_errors"]["h_slider"])
                 + "; windows " + ", ".join(str(n) for n in r["windows"])
                 + "; run times " + ", ".join(f"{fmt(w, 2)} s" for w in r["wall_times_s"])
                 + "".join(f"; the largest {body} T sample {_peak_place(places)}"
                           for body, places in (r.get("peak_at") or {}).items()) + ".")
    L += ["", *_kink_lines(found, names)]
    d = found.get("default_dt")
    if d:
        L += ["", f"At the default Δt = {d['dt_s'] * 1e3:g} ms the temporal error of the midpoint "
              f"wear (GS + IQN-ILS against the Richardson reference, max over t) is "
              f"{fmt(d['err_wear_slider'], 2)} (slider) and {fmt(d['err_wear_base'], 2)} (base); of "
              f"the peak temperature rise {fmt(d['err_peak_T'], 2)}."]
    return L


def _peak_place(places: list[dict]) -> str:
    """Where a body's largest temperature sample lies in a scene's runs
    (:func:`cosim.studies.time_order.peak_at`), e.g. "at x = 5 mm, z = 0 mm in every run, t =
    1.82 s in every run"."""
    def node(p):
        return f"x = {p['x_m'] * 1e3:g} mm" + ("" if p["z_m"] is None else
                                                f", z = {p['z_m'] * 1e3:g} mm")
    nodes, times = [node(p) for p in places], [round(p["t_s"], 9) for p in places]
    last = sum(p["last"] for p in places)
    return ((f"at {nodes[0]} in every run" if len(set(nodes)) == 1 else f"at {'; '.join(nodes)}")
            + (f", t = {times[0]:g} s in every run" if len(set(times)) == 1 else
               ", t = " + ", ".join(f"{t:g}" for t in times) + " s")
            + (f" (the last window end in {last} of {len(places)} runs)" if last else
               " (not the last window end)"))


#: the issue's must-show: the observed order of the midpoint wear and the peak temperature
MUST_ORDER = 1.9
MUST_KEYS = {"h_slider": "wear slider", "h_base": "wear base", "peak_T_slider": "peak T slider",
             "peak_T_base": "peak T base"}


def _ladder_windows(r: dict, at: int) -> str:
    """The window counts of the runs of ladder ``at`` (the 4 runs from the ``at``-th) of the
    self-convergence record ``r``."""
    return ", ".join(str(n) for n in r["windows"][at:at + 4])


def _kink_lines(found: dict, names: dict) -> list[str]:
    """Which ladders meet :data:`MUST_ORDER`, and why the orders scatter around 2 (Markdown
    lines), with the diagnostic runs' orders."""
    ms = lambda dts: "–".join(f"{d * 1e3:g}" for d in (dts[0], dts[-1]))  # noqa: E731
    L = []
    for key in ("2d", "3d"):
        for ladder in (found.get(key) or {}).get("ladders", []):
            low = [f"{label} {fmt(ladder['orders'][q], 3)}" for q, label in MUST_KEYS.items()
                   if not ladder["orders"][q] >= MUST_ORDER]
            L.append(f"{names[key][0].upper()}{names[key][1:]}, {ms(ladder['dts_s'])} ms: "
                     + (f"below {MUST_ORDER:g}: {', '.join(low)}" if low else
                        f"wear and peak T all >= {MUST_ORDER:g}") + ".")
    text = ["**Where the orders reach 1.9.** " + " ".join(L),
            "**Why the orders scatter around 2 with the linear interface map.** The scenes above "
            "take `contact.interface_map = 'auto'` (scenarios/reference.toml), which for their "
            "flat slider is `'averaged'` (`components/discretisation/interface.py`): along x the "
            "linear interpolant averaged over one smallest cell, so the map's weights are C¹ in "
            "the offset X. With `'linear'` (what `'auto'` gives the point and line contacts) "
            "the slider's contact forces are mapped linearly "
            "onto the base nodes (and the base surface is piecewise linear under the slider's "
            "nodes), so every time the slider's contact nodes pass the base's (X = k × the contact "
            "node spacing on these matching meshes) the base's wear inputs and the frictional heat "
            "source have a kink in time. The trapezoid over a window holding a kink (and a BDF2 "
            "step over it) has a local error O(Δt²) whose constant depends on where in the window "
            "the kink falls; halving Δt moves every kink to another place in its window, so the "
            "error stays O(Δt²) while its constant changes irregularly with Δt: the successive "
            "orders scatter around 2 instead of approaching it, and a finer ladder need not come "
            "closer to 2. "
            "The slide start and the sinusoidal reversals (where |v| has a kink) lie on window ends "
            "for every Δt and add no such term. The diagnostic runs put a window end on every node "
            "crossing (`cosim.studies.time_order.node_crossings`) and halve every window between "
            "them from rung to rung (`cosim.studies.time_order.WindowEnds`: ceil(L / the coarsest "
            "Δt) windows in each stretch L between consecutive crossings on the coarsest rung, "
            "twice as many on each next one; the master's equal windows of at most Δt up to each "
            "crossing would not halve where a stretch's window count is odd, a ladder of other "
            "step ratios than 2 whose orders are not the scheme's); not a default: it adds windows "
            "and needs matching contact meshes:"]
    for key in ("2d-crossings", "3d-crossings"):
        r, plain = found.get(key), found.get(f"{key[:2]}-linear")
        if not (r and plain):
            continue
        equal = {tuple(ladder["dts_s"]): at for at, ladder in enumerate(plain["ladders"])}
        for at, ladder in enumerate(r["ladders"]):
            if (at_plain := equal.get(tuple(ladder["dts_s"]))) is None:
                continue
            o, p = ladder["orders"], plain["ladders"][at_plain]["orders"]
            lo, lo_plain = min(o[q] for q in MUST_KEYS), min(p[q] for q in MUST_KEYS)
            text.append(
                f"{key[:2].upper()} ({ms(ladder['dts_s'])} ms, {_ladder_windows(r, at)} windows "
                f"against {_ladder_windows(plain, at_plain)}): "
                + ", ".join(f"{label} {fmt(o[q], 3)} (equal windows {fmt(p[q], 3)})"
                            for q, label in MUST_KEYS.items())
                + f"; the lowest of the four {'rises' if lo > lo_plain else 'falls'} from "
                  f"{fmt(lo_plain, 3)} to {fmt(lo, 3)}"
                + (f", so the kinks account for the shortfall below {MUST_ORDER:g} there."
                   if lo >= MUST_ORDER > lo_plain else
                   f", so the kinks do not account for the shortfall below {MUST_ORDER:g} there."
                   if lo < MUST_ORDER else "."))
    return [" ".join(text[:1]), "", *_linear_lines(found), "", " ".join(text[1:])]


def _linear_lines(found: dict) -> list[str]:
    """The scenes' ladders again with the linear interface map (``contact.interface_map =
    'linear'``, :mod:`components.discretisation.interface`; equal windows, the same Δt): each
    ladder's orders against the scenes' own map's (Markdown lines; none without the runs)."""
    ms = lambda dts: ", ".join(f"{d * 1e3:g}" for d in dts)  # noqa: E731
    text = []
    for key in ("2d-linear", "3d-linear"):
        r, own = found.get(key), found.get(key[:2])
        if not (r and own):
            continue
        for ladder, scene in zip(r["ladders"], own["ladders"]):
            o, p = ladder["orders"], scene["orders"]
            lo = min(o[q] for q in MUST_KEYS)
            text.append(f"{key[:2].upper()} ({ms(ladder['dts_s'])} ms): "
                        + ", ".join(f"{label} {fmt(o[q], 3)} (averaged {fmt(p[q], 3)})"
                                    for q, label in MUST_KEYS.items())
                        + f"; the lowest {fmt(lo, 3)}"
                        + (f" (>= {MUST_ORDER:g})." if lo >= MUST_ORDER else
                           f" (below {MUST_ORDER:g})."))
    if not text:
        return []
    return [" ".join(["**The same ladders with the linear map** (`contact.interface_map = "
                      "'linear'`, equal windows):", *text])]


def _convergence_report(rows, a, plan) -> str:
    ref, sref = a["temporal_reference"], a["spatial_reference"]
    L = ["# Convergence study: error against cost", "",
         f"Scenario `{plan['scenario']}`{' (reduced form)' if plan['reduced'] else ''}, "
         f"f = {plan['frequency_Hz']:g} Hz, t_end = {plan['t_end']:g} s, {plan['cases']} runs on "
         f"{ran_on(plan)}, {a['wall_time_s']:.0f} s in all.", "",
         "## References", "",
         f"- **Temporal** (scheme, Δt and tolerance grids): `{ref['run']}` — GS + IQN-ILS, mesh level "
         f"{ref['level']}, Δt = {ref['dt_s'] * 1e3:g} ms, rtol = {ref['rtol']:g}, corrected by one "
         f"Richardson step with `{ref['companion']}` (Δt = {ref['companion_dt_s'] * 1e3:g} ms): "
         f"{ref['correction']}. The correction (the plain reference's own estimated error) is "
         f"{fmt(ref['estimated_error_of_plain_reference'])} relative.",
         f"- **Spatial** (mesh grid): `{sref['run']}` — mesh level {sref['level']} (contact element "
         f"{fmt(sref['element_length_m'] * 1e3)} mm), Δt = {sref['dt_s'] * 1e3:g} ms, rtol = "
         f"{sref['rtol']:g}; each level's error is taken at the same Δt, so the temporal error cancels "
         "to leading order.", "",
         "Errors: midpoint wear = max over the window ends of |h − h_ref| / max h_ref, the worse of "
         "the two bodies; worn volume = final ∫h dx per unit depth, worse body; peak temperature = "
         "relative error of the peak contact temperature rise above T0, worse body.", "",
         "## Reading", "", work_precision_reading(a), "",
         "## Observed orders", "",
         f"Expected temporal order: {a['expected_order_dt']} — {a['expected_order_reason']}.", ""]
    L += md_table(["scheme", "order in Δt (wear)", "slider", "base", "peak T",
                   "successive orders, slider (ref.-free)"],
                  [[SCHEME_LABELS[s], fmt(o["wear"], 3), fmt(o["wear_slider"], 3),
                    fmt(o["wear_base"], 3), fmt(o["peak_T"], 3),
                    ", ".join(fmt(x, 2) for x in o["successive_slider"])]
                   for s, o in a["orders_dt"].items()])
    L += ["", *self_convergence_lines(a)]
    h = a["orders_h"]
    L += ["", f"Order in h (levels {h['levels']} against level {sref['level']}): wear "
          f"{fmt(h['wear'], 3)} (slider {fmt(h['wear_slider'], 3)}, base {fmt(h['wear_base'], 3)}); "
          f"reference-free successive orders slider {', '.join(fmt(x, 2) for x in h['successive_slider'])}, "
          f"base {', '.join(fmt(x, 2) for x in h['successive_base'])}.", "",
          "![work-precision](work_precision.png)", "", "![orders](orders.png)", "", "## Runs", ""]
    lines = [[r["name"], r["scheme"], fmt(r["dt_s"] * 1e3), f"{r['rtol']:g}", r["level"], r["outcome"],
              fmt(r["wall_time_s"]), r["windows"], fmt(r["iterations_mean"]), r["rejected_windows"],
              fmt(r["midpoint_wear_slider_m"] * 1e6, 5), fmt(r["midpoint_wear_base_m"] * 1e6, 5),
              fmt(r["err_wear"]), fmt(r["err_volume"]), fmt(r["err_peak_T"]), r["reference"]]
             for r in rows]
    L += md_table(["run", "scheme", "Δt (ms)", "rtol", "level", "outcome", "wall (s)", "windows",
                   "it/window", "rejected", "h_s mid (µm)", "h_b mid (µm)", "err wear", "err volume",
                   "err peak T", "reference"], lines)
    return "\n".join(L) + "\n"


# -- the stiffness study ------------------------------------------------------------------------



"""Comparison figures of a batch's pressure and temperature histories, from each run's
``results.h5`` (beside the wear figures of :mod:`cosim.post.compare`).

- ``pressure_histories.png``: mean contact pressure (the normal force over the slider's contact
  length, MPa) against time, one line per run (colour: the first sweep value, line style: the
  label);
- ``temperature_histories.png``: the hottest contact temperature of the slider and of the base
  (K) against time, likewise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .compare import RunStyles
from .plotting import pyplot, save
from .results_file import dataset, open_results

FIGURES = ("pressure_histories.png", "temperature_histories.png")


def _series(folder: Path) -> dict[str, np.ndarray]:
    with open_results(folder / "results.h5") as f:
        x = dataset(f, "interface/slider/x")
        return {"t": dataset(f, "windows/t"), "p": dataset(f, "global/normal_force") / np.ptp(x),
                "T_slider": dataset(f, "interface/slider/T").max(axis=1),
                "T_base": dataset(f, "interface/base/T").max(axis=1)}


def history_figures(rows: list[dict], sweep_keys: list[str], out: Path) -> list[Path]:
    """Draw the pressure and temperature histories of the successful runs ``rows`` into ``out``."""
    plt = pyplot()
    runs = RunStyles(plt, rows, sweep_keys)
    data = {r["run"]: _series(out / r["run"]) for r in rows}

    def line(ax, r, y, scale=1.0):
        runs.plot(ax, r, data[r["run"]]["t"], scale * data[r["run"]][y])

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for r in rows:
        line(ax, r, "p", 1e-6)
    ax.set(xlabel="time t (s)", ylabel="mean contact pressure (MPa)",
           title="Normal force over the slider's contact length")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    paths = [save(fig, out / FIGURES[0])]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for ax, body in zip(axes, ("slider", "base")):
        for r in rows:
            line(ax, r, f"T_{body}")
        ax.set(xlabel="time t (s)", ylabel="hottest contact temperature (K)",
               title=body.capitalize())
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    paths.append(save(fig, out / FIGURES[1]))
    return paths

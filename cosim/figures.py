"""Figures of one run, drawn from ``results.h5`` alone (matplotlib, headless).

- ``wear_midpoints.png``: recession at the slider's and the base's midpoint against time;
- ``wear_profiles.png``: recession along the contact of each body at the snapshot times and the end;
- ``temperatures.png``: hottest contact temperature of each body and the midpoint temperatures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

FIGURES = ("wear_midpoints.png", "wear_profiles.png", "temperatures.png")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def run_figures(h5_path: Path, out: Path) -> list[Path]:
    """Draw the run figures of ``h5_path`` into ``out``; returns their paths."""
    import h5py

    plt = _pyplot()
    out = Path(out)
    with h5py.File(h5_path, "r") as f:
        t = f["windows/t"][:]
        title = _title(f)
        mid = {k: f[f"midpoint/{k}"][:] for k in ("h_slider", "h_base", "T_slider", "T_base")}
        prof = {b: (f[f"interface/{b}/x"][:], f[f"interface/{b}/h"][:], f[f"interface/{b}/T"][:])
                for b in ("slider", "base")}
        snaps = sorted(float(k) for k in f["snapshots"]) if "snapshots" in f else []
    paths = []

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, 1e6 * mid["h_slider"], label="slider midpoint")
    ax.plot(t, 1e6 * mid["h_base"], label="base midpoint")
    ax.set(xlabel="time t (s)", ylabel="recession h (µm)", title=f"Midpoint wear — {title}")
    ax.grid(alpha=0.3)
    ax.legend()
    paths.append(_save(fig, out / FIGURES[0], plt))

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    times = [s for s in snaps if s <= t[-1] + 1e-12] + [float(t[-1])]
    for ax, body in zip(axes, ("slider", "base")):
        x, h, _ = prof[body]
        for ts in dict.fromkeys(times):
            i = int(np.argmin(np.abs(t - ts)))
            ax.plot(1e3 * x, 1e6 * h[i], label=f"t = {t[i]:.2f} s")
        ax.set(xlabel=f"x in the {body} frame (mm)", ylabel="recession h (µm)",
               title=f"{body.capitalize()} wear along the contact")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    paths.append(_save(fig, out / FIGURES[1], plt))

    fig, ax = plt.subplots(figsize=(7, 4))
    for body, style in (("slider", "-"), ("base", "--")):
        _, _, T = prof[body]
        ax.plot(t, T.max(axis=1), style, label=f"{body}: hottest contact node")
        ax.plot(t, mid[f"T_{body}"], style, alpha=0.6, label=f"{body}: midpoint")
    ax.set(xlabel="time t (s)", ylabel="temperature T (K)", title=f"Contact temperature — {title}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / FIGURES[2], plt))
    return paths


def _title(f) -> str:
    import tomllib

    sc = tomllib.loads(f.attrs["scenario"])
    pair = "with glass strip" if sc["physics"]["glass"] else "reference pair"
    return f"{pair}, f = {sc['loading']['frequency']:g} Hz"


def _save(fig, path: Path, plt) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

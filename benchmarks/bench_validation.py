"""Wall time of the long cycle-jumped cases on one core: the McColl 2004 fretting validation
(``--case mccoll``, issue 12: target <= 5 min; the published FE models took 4.7 h and 5.7 h on
one CPU) and the 3,600 m block-on-ring run (``--case block_on_ring_long``, issue 19 item 6:
target <= 5 min with the scene's coupling keys, the scar >= 20 contact half-widths wide).

Runs the case's scenario once in this process with one BLAS thread (``OMP_NUM_THREADS`` etc. set
to 1 before numpy loads), after building the FMUs, and reports the wall time with the breakdown
of ``summary.json["timings_s"]``, the windows, the cycles simulated and the jumps; for the
block-on-ring run also the block's scar (depth, width in Hertz half-widths) against Archard's
worn area and the conformal circle. The machine's load average at the start and the end is
reported beside it: this box is shared, and a loaded machine stretches every number.

Run: ``python benchmarks/bench_validation.py --case mccoll --out docs/benchmarks.md``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import datetime  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402

from bench_fmu import machine, write_section  # noqa: E402

from components.bodies.geometry import hertz_half_width  # noqa: E402
from components.bodies.materials import AL6061_T6, C18100, effective_modulus  # noqa: E402
from components.wear.build import build_fmu, shipped_laws  # noqa: E402
from cosim.run import run_scenario  # noqa: E402
from cosim.scenario import load_scenario  # noqa: E402

CASES = {  # case -> (scenario, section title, what it is)
    "mccoll": ("scenarios/validation/mccoll2004_fretting.toml",
               "McColl 2004 validation case (`benchmarks/bench_validation.py`)",
               "18,000 cycles", "the published models: 4.7 h and 5.7 h"),
    "block_on_ring_long": ("scenarios/tribometer/block_on_ring_long.toml",
                           "Block-on-ring to 3,600 m (`benchmarks/bench_validation.py --case "
                           "block_on_ring_long`)", "28,648 revolutions, 3,600 m",
                           "unjumped: 372,000 windows"),
}
RING_RADIUS, RING_LOAD = 20e-3, 5e4  # m, N/m: block_on_ring.toml's ring and its load
#: m: the Hertz half-width of the ring on the block (Al 6061-T6 on UNS C18100), 0.161 mm
HERTZ_B = hertz_half_width(RING_LOAD, RING_RADIUS, effective_modulus(AL6061_T6, C18100))


def scar(folder: Path, summary: dict) -> list[str]:
    """The block's scar of a block-on-ring run in ``folder``: depth, width (deeper than 1 % of
    the depth) in m and in Hertz half-widths, its worn area against the revolutions times the
    first revolution's (Archard: k P' s each) and the width against the conformal circle's
    (12 R A)^(1/3) (R = 20 mm)."""
    with h5py.File(folder / "results.h5") as f:
        x, h = f["interface/base/x"][:], f["interface/base/h"][-1]
        t, worn = f["windows/t"][:], f["global/worn_base"][:]
        first = worn[np.searchsorted(t, 1.0 + summary["cycle_jump"]["period_s"] - 1e-9)]
    width = float(np.ptp(x[h > 0.01 * h.max()]))
    circle = (12 * RING_RADIUS * worn[-1]) ** (1 / 3)
    n = summary["cycles_reached"]
    return [f"Scar: depth {1e6 * h.max():.1f} um, width {1e3 * width:.2f} mm = "
            f"{width / HERTZ_B:.0f} Hertz half-widths b = {1e3 * HERTZ_B:.3f} mm (the conformal "
            f"circle of its area: {1e3 * circle:.2f} mm); worn area {worn[-1]:.4g} m^2/m = "
            f"{worn[-1] / (n * first):.6f} x the revolutions times the first revolution's.", ""]


def report(case: str, summary: dict, load: tuple[float, float], extra: list[str]) -> str:
    scenario, title, what, other = CASES[case]
    t, jumps = summary["timings_s"], summary["cycle_jump"]
    parts = [(k, v) for k, v in t.items()]
    lines = [
        f"## {title}",
        "",
        f"Measured {datetime.date.today().isoformat()} on {machine()}, one BLAS thread, load "
        f"average {load[0]:.1f} at the start and {load[1]:.1f} at the end (2 cores; above 2 the "
        "machine was shared and the times are stretched by it).",
        "",
        f"`{scenario}` ({what}): **{summary['wall_time_s']:.0f} s** (target <= 300 s on "
        f"one core; {other}). {summary['windows']} windows, "
        f"{summary['iterations_mean']:.2f} coupling iterations each, {jumps['cycles_simulated']} "
        f"cycles simulated for {jumps['cycles_reached']} reached, {jumps['jumps']} jumps "
        f"({jumps['rejected']} rejected and redone), longest block {jumps['delta_N_max']} cycles, "
        f"{summary['reassemblies']} re-assemblies.",
        "",
        *extra,
        "| part | time (s) |",
        "|---|---:|",
        *(f"| `{name}` | {value:.1f} |" for name, value in parts),
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="Markdown file to update")
    ap.add_argument("--case", choices=sorted(CASES), default="mccoll")
    args = ap.parse_args()
    for law in shipped_laws():
        build_fmu(law)
    start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as folder:
        summary = run_scenario(load_scenario(CASES[args.case][0]), Path(folder))
        extra = scar(Path(folder), summary) if args.case == "block_on_ring_long" else []
    text = report(args.case, summary, (start, os.getloadavg()[0]), extra)
    print(text)
    if args.out:
        write_section(args.out, text)


if __name__ == "__main__":
    main()

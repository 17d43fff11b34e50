"""``tribosim fmu check``: an FMU's interface, fmpy's validation, and a short run."""

from __future__ import annotations

import numpy as np

from ..contract import ComponentError
from .archive import UnpackedFmu
from ..wear_fmu import WearFmuComponent, resolve_fmu


def describe(md) -> list[str]:
    """Lines describing the variables of a model description."""
    kinds = [k for k, v in (("Co-Simulation", md.coSimulation),
                            ("Model Exchange", md.modelExchange)) if v]
    lines = [f"{md.modelName}: FMI {md.fmiVersion}, {', '.join(kinds)}",
             f"  {md.description or ''}".rstrip(),
             f"  {'variable':<12} {'causality':<20} {'type':<8} {'unit':<6} {'dims':<6} start"]
    for v in md.modelVariables:
        dims = ",".join(d.variable.name if d.variable is not None else str(d.start)
                        for d in (getattr(v, "dimensions", None) or []))
        lines.append(f"  {v.name:<12} {v.causality:<20} {v.type:<8} {v.unit or '':<6} "
                     f"{dims:<6} {v.start if v.start is not None else ''}")
    return lines


def check_fmu(spec: str, sizes: list[int] | None = None) -> bool:
    """Print the interface and validation problems, run a few steps; True if all is well."""
    from fmpy.validation import validate_fmu

    path = resolve_fmu(spec)
    with UnpackedFmu(path) as unpacked:  # refuses unsafe or damaged archives
        md = unpacked.md
        print("\n".join(describe(md)))
        problems = validate_fmu(str(unpacked.root))
    print(f"fmpy validation: {'no problems' if not problems else f'{len(problems)} problem(s)'}")
    for p in problems:
        print(f"  - {p}")
    ok = not problems
    interfaces = [i for i, x in (("co-simulation", md.coSimulation),
                                 ("model-exchange", md.modelExchange)) if x]
    for iface in interfaces:
        for n in sizes or _default_sizes(path, iface):
            try:
                h = _smoke_run(path, n, iface)
                print(f"run {iface:<14} n = {n:<6} ok: h after 10 steps in "
                      f"[{h.min():.4g}, {h.max():.4g}] m")
            except ComponentError as exc:
                ok = False
                print(f"run {iface:<14} n = {n:<6} FAILED: {exc}")
    return ok


def _default_sizes(path, iface) -> list[int]:
    comp = WearFmuComponent(path, 1, interface=iface)
    array = comp.array
    comp.terminate()
    return [1, 7, 5000] if array else [1]


def _smoke_run(path, n: int, iface: str) -> np.ndarray:
    """Ten steps of 1 ms at 50 MPa, 0.1 m/s, mu 0.25, 293.15 K."""
    comp = WearFmuComponent(path, n, interface=iface)
    try:
        comp.set_inputs({"p": np.full(n, 50e6), "v": np.full(n, 0.1), "mu": np.full(n, 0.25),
                         "T": np.full(n, 293.15)})
        comp.initialize(0.0)
        for k in range(10):
            comp.do_step(k * 1e-3, 1e-3)
        return comp.get_outputs()["h"]
    finally:
        comp.terminate()

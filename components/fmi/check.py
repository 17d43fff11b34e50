"""``tribosim fmu check``: an FMU's interface, fmpy's validation, its variable map, a short run.

The variable map (``--map``, as ``wear.<body>.variable_map`` in a scenario) is resolved as a run
would resolve it: every field's variable exists, has the right causality, variability and type,
and a unit of the field's dimension (converted when not SI); then the FMU runs through it.
"""

from __future__ import annotations

import numpy as np

from ..contract import ComponentError
from .archive import UnpackedFmu
from .units import declared_unit
from ..wear_fmu import WearFmuComponent, resolve_fmu


def describe(md) -> list[str]:
    """Lines describing the variables of a model description."""
    kinds = [k for k, v in (("Co-Simulation", md.coSimulation),
                            ("Model Exchange", md.modelExchange)) if v]
    w = max([12, *(len(v.name) for v in md.modelVariables)])
    lines = [f"{md.modelName}: FMI {md.fmiVersion}, {', '.join(kinds)}",
             f"  {md.description or ''}".rstrip(),
             f"  {'variable':<{w}} {'causality':<20} {'type':<8} {'unit':<6} {'dims':<6} start"]
    for v in md.modelVariables:
        dims = ",".join(d.variable.name if d.variable is not None else str(d.start)
                        for d in (getattr(v, "dimensions", None) or []))
        lines.append(f"  {v.name:<{w}} {v.causality:<20} {v.type:<8} "
                     f"{declared_unit(v) or '':<6} {dims:<6} "
                     f"{v.start if v.start is not None else ''}")
    return lines


def check_fmu(spec: str, sizes: list[int] | None = None,
              variable_map: dict[str, str] | None = None) -> bool:
    """Print the interface and validation problems, resolve ``variable_map`` (our field ->
    the FMU's variable, as in a scenario) and run a few steps through it; True if all is well."""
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
    vmap = dict(variable_map or {})
    for iface in interfaces:
        try:
            probe = WearFmuComponent(path, 1, interface=iface, variable_map=vmap)
        except ComponentError as exc:
            print(f"map {iface:<14} FAILED: {exc}")
            ok = False
            continue
        array = probe.array
        print(f"map {iface:<14} ok:" + "".join(f"\n  {line}" for line in probe.mapping(True)))
        probe.terminate()
        for n in sizes or ([1, 7, 5000] if array else [1]):
            try:
                h = _smoke_run(path, n, iface, vmap)
                print(f"run {iface:<14} n = {n:<6} ok: h after 10 steps in "
                      f"[{h.min():.4g}, {h.max():.4g}] m")
            except ComponentError as exc:
                ok = False
                print(f"run {iface:<14} n = {n:<6} FAILED: {exc}")
    return ok


def _smoke_run(path, n: int, iface: str, vmap: dict[str, str]) -> np.ndarray:
    """Ten steps of 1 ms at 50 MPa, 0.1 m/s, mu 0.25, 293.15 K (h in m)."""
    return run_steps(path, {"p": np.full(n, 50e6), "v": np.full(n, 0.1), "mu": np.full(n, 0.25),
                            "T": np.full(n, 293.15)}, interface=iface, variable_map=vmap)


def run_steps(path, inputs: dict[str, np.ndarray], steps: int = 10, dt: float = 1e-3,
              **options) -> np.ndarray:
    """The recession h (m) of the wear FMU ``path`` after ``steps`` steps of ``dt`` (s) from
    t = 0 with the constant ``inputs`` (field -> array, SI: p Pa, v m/s, mu 1, T K; the point
    count is their length); ``options`` go to WearFmuComponent (interface, variable_map)."""
    comp = WearFmuComponent(path, len(inputs["p"]), **options)
    try:
        comp.set_inputs(inputs)
        comp.initialize(0.0)
        for k in range(steps):
            comp.do_step(k * dt, dt)
        return comp.get_outputs()["h"]
    finally:
        comp.terminate()

"""``tribosim validate``: check a scenario or batch file without running it.

Beyond the schema (:func:`cosim.scenario.load_scenario`), every wear FMU the scene would
create is loaded once with one interface point, so a missing file, a parameter the FMU does
not have, or a ``variable_map`` entry naming a variable it lacks is reported before any run,
as a ScenarioError naming the file and the key. With ``coupling.fmu_timeout_s`` the FMU
watchdog (:mod:`components.fmi.watchdog`) watches these calls too: one that hangs ends the
process with exit code 1 and an error naming the FMU and the function.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from components.roles import BuildContext, WearSite

from .scenario import ScenarioError, load_scenario, parse_toml, read_text


def wear_sites(scenario) -> list[WearSite]:
    """The wear sites (body, region, ``wear.<table>``) the scene would create, one point each."""
    g = scenario.get
    one = np.arange(1)
    sites = [WearSite("wear_slider", "slider", "slider", one)] if g("physics.slider_wear") else []
    if g("physics.base_wear"):
        sites.append(WearSite("wear_base", "base", "base", one))
        if g("physics.glass"):
            sites.append(WearSite("wear_glass", "base", "glass", one))
    return sites


def check_wear_fmus(scenario) -> None:
    """Build every wear component of ``scenario`` with one point (through the registry, as the
    scene does) and free it; raise ScenarioError naming the ``wear.<table>`` key."""
    from components import registry
    from components.contract import ComponentError

    from components.fmi.watchdog import watch

    cls = registry.lookup("wear", scenario.get("components.wear"))
    ctx = BuildContext(scenario, {}, {})
    # an FMU call past coupling.fmu_timeout_s ends the process (exit 1) with the FMU named
    with watch(scenario.get("coupling.fmu_timeout_s"), lambda message: None,
               "coupling.fmu_timeout_s"):
        for site in wear_sites(scenario):
            fmu = scenario.get(f"wear.{site.table}.fmu")
            try:
                comp = cls.from_scenario(ctx, site)
            except ComponentError as exc:
                raise ScenarioError(f"{scenario.path}: wear.{site.table} (fmu = {fmu!r}): "
                                    f"{exc}") from None
            comp.terminate()


def validate_file(path: str | Path, overrides=()) -> str:
    """Validate a scenario or a batch file; returns a one-line description of what it holds
    (then one ``warning: ...`` line per change the loader made, e.g. a dropped snapshot)."""
    path = Path(path)
    if "batch" in parse_toml(read_text(path, "scenario or batch file"), str(path)):
        from .batch import load_batch

        runs = load_batch(path)
        for scenario in {r.scenario: load_scenario(r.scenario, r.overrides) for r in runs}.values():
            check_wear_fmus(scenario)
        return f"{path}: batch of {len(runs)} runs, every scenario valid"
    scenario = load_scenario(path, overrides)
    check_wear_fmus(scenario)
    return (f"{path}: valid scenario (pair: {'glass' if scenario.get('physics.glass') else 'reference'}"
            f", f = {scenario.get('loading.frequency')} Hz, mesh level {scenario.get('mesh.level')}"
            f", wear FMUs: {', '.join(s.table for s in wear_sites(scenario)) or 'none'})"
            + "".join(f"\nwarning: {w}" for w in scenario.warnings))

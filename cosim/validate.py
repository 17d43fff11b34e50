"""``tribosim validate``: check a scenario or batch file without running it.

Beyond the schema (:func:`cosim.scenario.load_scenario`), every wear FMU the scene would
create is loaded once with one interface point, so a missing file, a parameter the FMU does
not have, or a ``variable_map`` entry naming a variable it lacks is reported before any run,
as a ScenarioError naming the file and the key.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from .scenario import ScenarioError, load_scenario


def wear_specs(scenario) -> dict[str, dict]:
    """The ``wear.<body>`` tables the scene uses: slider, base, and glass if present."""
    g = scenario.get
    used = []
    if g("physics.slider_wear"):
        used.append("slider")
    if g("physics.base_wear"):
        used += ["base"] + (["glass"] if g("physics.glass") else [])
    return {body: g(f"wear.{body}") for body in used}


def check_wear_fmus(scenario) -> None:
    """Load every wear FMU of ``scenario`` with n = 1; raise ScenarioError naming the key."""
    from components.contract import ComponentError
    from components.wear_fmu import WearFmuComponent

    for body, spec in wear_specs(scenario).items():
        try:
            comp = WearFmuComponent(spec["fmu"], 1, name=f"wear_{body}",
                                    parameters=spec["parameters"],
                                    variable_map=spec["variable_map"], interface=spec["interface"])
        except ComponentError as exc:
            raise ScenarioError(f"{scenario.path}: wear.{body} (fmu = {spec['fmu']!r}): {exc}") \
                from None
        comp.terminate()


def validate_file(path: str | Path, overrides=()) -> str:
    """Validate a scenario or a batch file; returns a one-line description of what it holds."""
    path = Path(path)
    try:
        is_batch = "batch" in tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError):
        is_batch = False  # let the loader report it with its own message
    if is_batch:
        from .batch import load_batch

        runs = load_batch(path)
        for scenario in {r.scenario: load_scenario(r.scenario, r.overrides) for r in runs}.values():
            check_wear_fmus(scenario)
        return f"{path}: batch of {len(runs)} runs, every scenario valid"
    scenario = load_scenario(path, overrides)
    check_wear_fmus(scenario)
    return (f"{path}: valid scenario (pair: {'glass' if scenario.get('physics.glass') else 'reference'}"
            f", f = {scenario.get('loading.frequency')} Hz, mesh level {scenario.get('mesh.level')}"
            f", wear FMUs: {', '.join(wear_specs(scenario)) or 'none'})")

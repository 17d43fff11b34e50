"""Wear laws swapped by scenario only: every shipped law, Model Exchange, and an outside FMU."""

import pytest

from cosim.run import run_scenario
from cosim.scenario import load_scenario
from tests.fmi2_point import build_point_fmu

COARSE = ["mesh.level=0", "loading.t_end=2.5", "output.snapshots=[2.0]", "output.figures=false"]


def run(path, tmp_path, *extra):
    return run_scenario(load_scenario(path, COARSE + list(extra)), tmp_path)


@pytest.fixture(scope="module")
def archard(tmp_path_factory):
    return run("scenarios/glass.toml", tmp_path_factory.mktemp("archard"))


@pytest.mark.parametrize("law", ["energy_dissipation", "oxidational"])
def test_each_shipped_law_runs_the_glass_pair(law, archard, tmp_path):
    s = run(f"scenarios/laws/glass_{law}.toml", tmp_path)
    assert s["status"] == "ok" and s["components"] == archard["components"]
    # both are matched to Archard at 293.15 K; the slider heats: the energy law has no thermal
    # softening (less wear), the Arrhenius law rises steeply with temperature (more wear)
    ratio = s["midpoint_wear_slider_m"] / archard["midpoint_wear_slider_m"]
    assert (0.5 < ratio < 1.0) if law == "energy_dissipation" else (ratio > 1.5), ratio
    assert s["midpoint_wear_slider_m"] > 3 * s["midpoint_wear_base_m"] > 0


def test_model_exchange_agrees_with_co_simulation(archard, tmp_path):
    s = run("scenarios/laws/glass_model_exchange.toml", tmp_path)
    for body in ("slider", "base"):
        assert s[f"midpoint_wear_{body}_m"] == pytest.approx(archard[f"midpoint_wear_{body}_m"],
                                                             rel=2e-2)


def test_an_outside_fmi2_fmu_given_by_path_with_a_variable_map(archard, tmp_path):
    fmu = build_point_fmu(tmp_path / "fmu")
    s = run("scenarios/laws/glass_external_fmu.toml", tmp_path / "run",
            f'wear.slider.fmu="{fmu}"')
    # the same Archard law in another FMU: the same slider wear
    assert s["midpoint_wear_slider_m"] == pytest.approx(archard["midpoint_wear_slider_m"], rel=1e-9)
    assert s["midpoint_wear_base_m"] == pytest.approx(archard["midpoint_wear_base_m"], rel=1e-9)

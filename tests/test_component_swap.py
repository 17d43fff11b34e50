"""Components swapped by scenario: reduced thermal and structural models in the same coupling."""

import pytest

from cosim.run import run_scenario
from cosim.scenario import load_scenario

COARSE = ["mesh.level=0", "loading.t_end=3.0", "output.snapshots=[2.0, 3.0]"]


@pytest.fixture(scope="module")
def fe(tmp_path_factory):
    return run_scenario(load_scenario("scenarios/glass.toml", COARSE),
                        tmp_path_factory.mktemp("fe"))


@pytest.mark.parametrize("swap, role, cls", [
    ("components.thermal=semi-infinite", "thermal", "SemiInfiniteThermal"),
    ("components.structural=winkler", "structural", "WinklerStructural"),
])
def test_a_reduced_component_fills_its_role(swap, role, cls, fe, tmp_path):
    s = run_scenario(load_scenario("scenarios/glass.toml", COARSE + [swap]), tmp_path)
    assert s["status"] == "ok" and s["component_types"][role] == cls
    assert s["components"] == fe["components"]
    assert s["mass_audit_rel_error"] <= 1e-8 and s["heat_audit_rel_error"] <= 1e-8
    # a cheaper model of the same physics: the same slider midpoint wear within 25 %
    assert s["midpoint_wear_slider_m"] == pytest.approx(fe["midpoint_wear_slider_m"], rel=0.25)
    figures = {p.name for p in tmp_path.glob("*.png")}
    assert "temperature_contours.png" in figures
    assert ("von_mises_contours.png" in figures) == (role != "structural")  # no stress fields

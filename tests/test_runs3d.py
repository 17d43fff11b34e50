"""Coupled runs of the 3D half model: the plane-strain reduction to 2D, the paper's findings at a
coarse 3D level, the outputs of a 3D run, and the checks of the 3D scenario keys."""

import json

import h5py
import numpy as np
import pytest

from cosim.run import run_scenario
from cosim.scenario import ScenarioError, load_scenario

KINDS_3D = ["geometry.dimension=3"]  # the same kinds (fe, ale) on hexahedral meshes
#: a coarse 3D level: 1 mm along the contact, 0.25 mm contact rows, z graded from 1 mm
COARSE_3D = KINDS_3D + ["mesh.refinement=1", "mesh.contact_spacing=1e-3",
                        "mesh.surface_height=0.25e-3", "mesh.edge_spacing=1e-3",
                        "mesh.width_spacing=2.5e-3"]
#: the z spacings (m) of the default 3D level before issue 19 refined it (mesh.edge_spacing /
#: mesh.width_spacing 0.5 / 1.5 mm): the tests that build reference_3d.toml's default z grid keep
#: their meshes, run times and measured numbers with them
LEVEL_2_Z = ["mesh.edge_spacing=0.5e-3", "mesh.width_spacing=1.5e-3"]
QUIET = ["output.figures=false", "output.vtu=false", "output.snapshots=[]"]


def run(tmp_path, name, scenario, sets):
    return run_scenario(load_scenario(scenario, sets), tmp_path / name)


def test_plane_strain_3d_reproduces_the_2d_glass_pair(tmp_path):
    """With u_z = 0 on both z faces, the base as wide as the slider and the glass across the whole
    width, the 3D pair is the 2D plane-strain pair at the matching in-plane mesh (2D level 0 =
    f = 1). The issue asks 2 %; the solution is z-invariant, so it agrees to the coupling
    tolerance (rtol 1e-6): measured 5e-8 / 7e-8 (slider / base midpoint wear), 3.6e-6 (the slider's
    largest wear, at its edge), 4e-9 / 3e-10 (peak temperatures); asserted 1e-5. Both with the
    linear interface map: the 3D base ends at x = +-10 mm, the slider's reach, where the 2D base
    goes on to +-20 mm, and the 'averaged' map (the scene's 'auto') narrows its window within half
    a cell of a grid's end lines: the slider's largest wear 6.1e-4 apart with it."""
    common = ["mesh.level=0", "loading.t_end=3.0", *QUIET, "contact.interface_map=linear"]
    two = run(tmp_path, "2d", "scenarios/glass.toml", common)
    three = run(tmp_path, "3d", "scenarios/glass.toml", common + KINDS_3D + [
        "mesh.refinement=1", "structural.side_faces=plane-strain", "geometry.base_half_width=5e-3",
        "geometry.glass_half_width=5e-3", "mesh.edge_spacing=2.5e-3", "mesh.width_spacing=2.5e-3"])
    for key in ("midpoint_wear_slider_m", "midpoint_wear_base_m", "max_wear_slider_m",
                "max_temperature_slider_K", "max_temperature_base_K"):
        assert three[key] == pytest.approx(two[key], rel=1e-5), key
    assert two["midpoint_wear_slider_m"] > 0 and two["max_temperature_slider_K"] > 300
    # audits: mass 4e-16, energy balance 9.6e-12, partition sum at round-off (issue 13's audits)
    assert three["mass_audit_rel_error"] < 1e-10 and three["heat_audit_rel_error"] < 3e-11
    assert three["partition_audit_rel_error"] < 1e-12


@pytest.fixture(scope="module")
def coarse_runs(tmp_path_factory):  # about 1 minute: used by a slow test
    """Both pairs at 0.3 and 0.5 Hz on the coarse 3D half model, 4 s (a cycle and a quarter)."""
    out = tmp_path_factory.mktemp("runs3d")
    runs = {}
    for pair in ("reference", "glass"):
        for f in (0.3, 0.5):
            sets = COARSE_3D + QUIET + [f"loading.frequency={f}", "loading.t_end=4.0"]
            runs[pair, f] = run_scenario(load_scenario(f"scenarios/{pair}.toml", sets),
                                         out / f"{pair}_{f}")
    return runs


@pytest.mark.slow
def test_the_papers_findings_at_a_coarse_3d_level(coarse_runs):
    r = coarse_runs
    for run_ in r.values():
        assert run_["status"] == "ok"
        assert run_["mass_audit_rel_error"] < 1e-10 and run_["heat_audit_rel_error"] < 3e-11
        assert run_["partition_audit_rel_error"] < 1e-12
        assert run_["midpoint_wear_slider_m"] > 3 * run_["midpoint_wear_base_m"] > 0  # slider >> base
    for pair in ("reference", "glass"):  # wear and temperature grow with frequency
        assert r[pair, 0.5]["midpoint_wear_slider_m"] > r[pair, 0.3]["midpoint_wear_slider_m"]
        assert r[pair, 0.5]["max_temperature_slider_K"] > r[pair, 0.3]["max_temperature_slider_K"]
    for f in (0.3, 0.5):  # glass: base wear lower, interface hotter, slider wear higher
        ref, glass = r["reference", f], r["glass", f]
        assert glass["midpoint_wear_base_m"] < 0.5 * ref["midpoint_wear_base_m"]
        assert glass["max_temperature_slider_K"] > ref["max_temperature_slider_K"]
        assert glass["midpoint_wear_slider_m"] > ref["midpoint_wear_slider_m"]


def test_a_3d_run_writes_its_outputs(tmp_path):
    """A coarse 3D run through the CLI path: results.h5 with z, figures, hexahedral VTU."""
    from cosim.post.half_model import FIGURES_3D

    summary = run(tmp_path, "r", "scenarios/glass_3d.toml", COARSE_3D + [
        "loading.t_end=2.5", "output.snapshots=[2.0, 2.5]"])
    out = tmp_path / "r"
    assert json.loads((out / "summary.json").read_text())["status"] == summary["status"] == "ok"
    for name in FIGURES_3D:
        assert (out / name).stat().st_size > 10_000, name
    with h5py.File(out / "results.h5", "r") as f:
        assert f["mesh/base/points"].shape[1] == 3 and f["mesh/base/cells"].shape[1] == 8
        z = f["interface/base/z"][:]
        assert z.min() == 0.0 and z.max() == pytest.approx(5e-3)
        assert f["snapshots/2/u_base"].shape[0] == 3
    import pyvista as pv

    grid = pv.read(out / "snapshot_t2.5_base.vtu")
    volume = grid.compute_cell_sizes()["Volume"]
    assert np.all(volume > 0) and volume.sum() == pytest.approx(40e-3 * 5e-3 * 10e-3, rel=1e-9)
    assert {"temperature_K", "von_mises_Pa", "displacement_m"} <= set(grid.point_data.keys())


def test_a_dimension_that_does_not_fit_the_kinds_is_refused():
    """The reduced kinds exist in 2D only; the retired 3D kinds are refused naming the key that
    replaces them; the 3D scenarios load as 2D ones with geometry.dimension = 2."""
    for role, kind in (("structural", "winkler"), ("thermal", "semi-infinite")):
        with pytest.raises(ScenarioError, match=rf'components.{role} = "{kind}" supports '
                                                r"geometry.dimension = 2 only, but "
                                                r"geometry.dimension = 3; kinds that fit: 'fe'"):
            load_scenario("scenarios/glass_3d.toml", [f"components.{role}={kind}"])
    for role, kind, new in (("structural", "fe-3d", "fe"), ("thermal", "fe-3d", "fe"),
                            ("wear_front", "ale-3d", "ale")):
        with pytest.raises(ScenarioError, match=rf'components.{role} = "{kind}" was removed: the '
                                                rf"'{new}' kind serves 2D and 3D, and "
                                                r"geometry.dimension = 3 alone"):
            load_scenario("scenarios/glass_3d.toml", [f"components.{role}={kind}"])
    assert load_scenario("scenarios/glass_3d.toml", ["geometry.dimension=2"]).get(
        "components.structural") == "fe"
    with pytest.raises(ScenarioError, match=r"glass_3d.toml.*geometry.glass_half_width = 0.02 m "
                                            r"must be <= geometry.base_half_width = 0.01 m"):
        load_scenario("scenarios/glass_3d.toml", ["geometry.glass_half_width=0.02"])
    # without glass too: the 3D geometry refuses a strip wider than the base whatever
    # physics.glass says, so validate does (planted: the check only with glass, caught)
    with pytest.raises(ScenarioError, match=r"reference_3d.toml.*geometry.glass_half_width = "
                                            r"0.02 m must be <= geometry.base_half_width"):
        load_scenario("scenarios/reference_3d.toml", ["geometry.glass_half_width=0.02"])


def test_a_2d_only_feature_would_be_refused_in_3d(monkeypatch):
    # issue 18 lifted every 2D-only tribometer feature (domain.PLANE_ONLY is empty); one planted
    # back is refused naming the file, key, value, what 3D takes and why, never run as if it had
    # not been asked
    from components.bodies import domain
    assert domain.PLANE_ONLY == {}
    monkeypatch.setitem(domain.PLANE_ONLY, "friction.model", (("stribeck",), "planted: not built"))
    setting, key, why = 'friction.model="coulomb"', "friction.model", "planted: not built"
    with pytest.raises(ScenarioError, match=rf"glass_3d.toml.*{key} = .* is 2D only: the 3D half "
                                            rf"model has {key} in \[.*\] \(.*{why}"):
        load_scenario("scenarios/glass_3d.toml", [setting])

"""Tribometer features on the 3D half model (issue 18 items 1-2): force control, motions, cycle
jumping and slider shapes, each against an exact property or its 2D counterpart."""

import h5py
import numpy as np
import pytest

from components.bodies.geometry import hertz_half_width
from components.bodies.kinematics import normal_load_from_scenario
from components.bodies.materials import AL6061_T6, C18100, effective_modulus
from cosim.run import run_scenario
from cosim.scenario import ScenarioError, load_scenario
from cosim.scene import build_scene

from .test_runs3d import COARSE_3D, LEVEL_2_Z, QUIET

REFERENCE_3D = "scenarios/reference_3d.toml"
FORCE_3D = ["loading.normal.control=force", "loading.normal.force=2500"]  # N: the half model's


def coarse(tmp_path, name, sets):
    """A coarse 3D reference run with ``sets``: (scenario, summary, the run folder)."""
    scenario = load_scenario(REFERENCE_3D, COARSE_3D + QUIET + sets)
    return scenario, run_scenario(scenario, tmp_path / name), tmp_path / name


def test_force_control_in_3d_carries_the_half_models_force_in_every_window(tmp_path):
    """Force control in 3D (F = 2500 N, the half model's total): the integral of p over the
    contact equals F(t) to 1e-8 in every window, through the press ramp and while sliding with
    the thermal strain on (measured 9e-16 by the recorded force, 7e-16 by p and the contact
    weights), and the structural reaction at the slider's top carries it too (measured 2e-15).
    Asserted 1e-8, the issue's bound. Planted fault: halving the load given to the Newton solve
    (the half of the machine's load applied twice) fails by 0.5."""
    scenario, summary, out = coarse(tmp_path, "force", FORCE_3D + ["loading.t_end=2.0"])
    assert summary["status"] == "ok" and summary["normal_control"] == "force"
    load = normal_load_from_scenario(scenario.get)
    scene = build_scene(scenario)
    w = scene.contact_weights("slider")
    with h5py.File(out / "results.h5") as f:
        t, force, p = f["windows/t"][:], f["global/normal_force"][:], f["interface/slider/p"][:]
    wanted = np.array([load(s) for s in t])
    assert wanted[0] < 0.1 * wanted[-1] and wanted[-1] == 2500.0  # ramped, then held
    assert np.max(np.abs(force - wanted) / wanted) < 1e-8
    assert np.max(np.abs(p @ w - wanted) / wanted) < 1e-8
    st = scene.structural  # the reaction of the clamped top face, from K u - f
    st.do_step(1.9, 0.1)
    reaction = st.fields()["reaction_slider"]
    assert abs(-reaction[1] / load(2.0) - 1) < 1e-8
    scene.terminate()


@pytest.mark.parametrize("dimension, force, hinted", [(2, 20.0, True), (3, 20.0, False),
                                                      (3, 0.5, False)])
def test_the_N_per_mm_hint_is_for_2d_line_loads_only(dimension, force, hinted):
    """A 2D force of 20 (N/m) is hinted 'is it in N/mm?'; in 3D the force is a total in N (a
    ball's few newtons, or less, are common), so no per-depth hint, and a refused force names N."""
    sc = load_scenario("scenarios/reference_3d.toml", [
        f"geometry.dimension={dimension}", *FORCE_3D[:1], f"loading.normal.force={force}"])
    assert len([w for w in sc.warnings if "is it in N/mm?" in w]) == hinted
    if dimension == 3:
        with pytest.raises(ScenarioError, match=r"loading.normal.force = 0.0 N must be > 0"):
            load_scenario(REFERENCE_3D, FORCE_3D[:1])


def test_triangular_motion_in_3d_is_the_2d_one_with_plane_strain_faces(tmp_path):
    """One triangular stroke cycle (A = 1 mm) of the 3D pair with u_z = 0 on both z faces and the
    base as wide as the slider is the 2D plane-strain run at the matching in-plane mesh: the
    windows end on the four reversals in both, the sliding distance is exactly 4 A, and the wear
    and temperatures agree to the coupling tolerance (measured 1.8e-7 / 1.2e-7 slider / base
    midpoint wear, 2.5e-5 the slider's largest wear at its edge, 4e-9 peak temperature;
    asserted 1e-6 and 1e-4). Planted fault: the 3D run silently given the paper's sinusoidal
    motion (what the former refusal guarded against) is caught by the reported motion and by the
    slider's midpoint wear, 2.6 % off. Both with the linear interface map: the 'averaged' one
    narrows its window within half a cell of the base's end lines, and the 3D base ends at the
    slider's reach where the 2D base goes on (tests/test_runs3d.py)."""
    common = ["mesh.level=0", *QUIET, "loading.motion=triangular", "loading.amplitude=1e-3",
              "loading.cycles=1", "contact.interface_map=linear"]
    runs = {"2d": run_scenario(load_scenario("scenarios/reference.toml", common), tmp_path / "2d"),
            "3d": run_scenario(load_scenario("scenarios/reference.toml", common + [
                "geometry.dimension=3", "mesh.refinement=1", "structural.side_faces=plane-strain",
                "geometry.base_half_width=5e-3", "mesh.edge_spacing=2.5e-3",
                "mesh.width_spacing=2.5e-3"]), tmp_path / "3d")}
    for name in runs:
        with h5py.File(tmp_path / name / "results.h5") as f:
            t, s = f["windows/t"][:], f["global/sliding_distance"][:]
        assert all(np.min(np.abs(t - r)) < 1e-9 for r in (1.75, 2.25, 2.75, 3.25)), name
        assert s[-1] == pytest.approx(4 * 1e-3, rel=1e-12, abs=0), name
    two, three = runs["2d"], runs["3d"]
    assert three["motion"] == "triangular" and two["midpoint_wear_slider_m"] > 0
    for key, rel in (("midpoint_wear_slider_m", 1e-6), ("midpoint_wear_base_m", 1e-6),
                     ("max_wear_slider_m", 1e-4), ("max_temperature_slider_K", 1e-6)):
        assert three[key] == pytest.approx(two[key], rel=rel, abs=0), key


def scar_3d(folder):
    """Largest recession (m) and worn volume (m^3) of the slider and the base of a 3D run."""
    with h5py.File(folder / "results.h5") as f:
        return np.array([f["interface/slider/h"][-1].max(), f["global/worn_slider"][-1],
                         f["interface/base/h"][-1].max(), f["global/worn_base"][-1]])


def test_cycle_jumping_in_3d_equals_the_unjumped_run(tmp_path):
    """200 triangular cycles (A = 0.5 mm, 1 Hz, 2500 N by force, isothermal, 8 windows a cycle)
    of the coarse 3D half model, jumped (the default tolerance 0.05) and not: the largest
    recessions within 2.5 % (slider) and 1.5 % (base) (measured +0.78 % and +0.46 %, 9 cycles
    simulated), the worn volumes within 3e-3 (base, measured 9e-4) and to round-off for the
    slider (its law's rate is p |v| times constants, so a jump extrapolates its volume exactly:
    measured 9e-16, asserted 1e-14). Planted fault: an extrapolation one cycle too long
    (``length`` for ``length - 1`` in CycleJumps) puts the slider's recession 4 % off."""
    sets = ["physics.thermal=false", *FORCE_3D, "loading.motion=triangular",
            "loading.amplitude=0.5e-3", "loading.frequency=1.0", "loading.t_press=0.5",
            "loading.t_slide=1.0", "loading.cycles=200", "coupling.dt=0.125",
            "coupling.dt_max=0.125"]
    _, plain, out0 = coarse(tmp_path, "plain", sets + ["cycle_jump.enabled=false"])
    _, jumped, out1 = coarse(tmp_path, "jumped", sets + ["cycle_jump.enabled=true"])
    assert plain["cycles_reached"] == jumped["cycles_reached"] == 200
    assert jumped["cycle_jump"]["jumps"] >= 3 and jumped["cycles_simulated"] < 20
    ratio = scar_3d(out1) / scar_3d(out0) - 1
    assert abs(ratio[0]) < 0.025 and abs(ratio[2]) < 0.015
    assert abs(ratio[1]) < 1e-14 and abs(ratio[3]) < 3e-3


#: Hertz sphere on the half model: a ball R = 10 mm cut to a 4 x 3 x 2 mm block (x, y, z half),
#: 100 N on the half model (200 N on the ball), Al 6061-T6 on C18100, frictionless (no sliding),
#: 4 level-0 elements per Hertz radius over 3 radii in x and z, then graded, refinement f = 1
SPHERE = ["geometry.dimension=3", "geometry.slider_shape=sphere", "geometry.sphere_radius=10e-3",
          "geometry.slider_length=4e-3", "geometry.slider_height=3e-3",
          "geometry.slider_half_width=2e-3", "loading.normal.control=force",
          "loading.normal.force=100", "loading.amplitude=0", "mesh.elements_per_half_width=4",
          "mesh.refinement=1", "physics.thermal=false", "physics.slider_wear=false",
          "physics.base_wear=false", "loading.t_end=2.0", "coupling.dt=0.1",
          "coupling.dt_max=0.1", *LEVEL_2_Z, *QUIET]


def test_hertz_sphere_on_the_half_model_with_force_control(tmp_path):
    """Issue 18's Hertz sphere: the half model's pressure at the full load F = 2 x 100 N has the
    contact radius a = (3 F R / 4 E*)^(1/3) = 0.312 mm and p0 = 3 F / (2 pi a^2) = 979 MPa
    within 1 % at 4 level-0 elements per a, f = 1 (a from the pressure's second moment,
    <r^2> = 2 a^2 / 5; p0 the largest nodal pressure): measured a +0.54 %, p0 +0.25 %
    (asserted 1 %, the issue's bound; about 30 s, the contact condensation of 700 + 1,300 contact
    nodes). Force control: ∫p dA = F(t) in every window to 1e-8 (measured 1e-15). Planted
    fault: the sphere's profile as the cylinder's (z ignored: a line contact along z) puts a
    5.9 times Hertz's."""
    import math

    from components.bodies.domain import scene_meshes
    from components.discretisation.fe import boundary_weights, contact_nodes
    from components.bodies.geometry import hertz_contact_radius

    scenario = load_scenario(REFERENCE_3D, SPHERE)
    summary = run_scenario(scenario, tmp_path)
    assert summary["status"] == "ok"
    E = effective_modulus(AL6061_T6, C18100)
    slider = scene_meshes(scenario.get, E, 100.0)[1][0]
    w = boundary_weights(slider, contact_nodes(slider))
    load = normal_load_from_scenario(scenario.get)
    with h5py.File(tmp_path / "results.h5") as f:
        t, force = f["windows/t"][:], f["global/normal_force"][:]
        p, x, z = f["interface/slider/p"][:], f["interface/slider/x"][:], f["interface/slider/z"][:]
    wanted = np.array([load(s) for s in t])
    assert wanted[-1] == 100.0 and np.max(np.abs(p @ w - wanted) / wanted) < 1e-8
    assert np.max(np.abs(force - wanted) / wanted) < 1e-8
    a_hertz = hertz_contact_radius(200.0, 10e-3, E)
    p0_hertz = 3 * 200.0 / (2 * math.pi * a_hertz ** 2)
    assert a_hertz == pytest.approx(0.3123e-3, rel=1e-3)
    assert p0_hertz == pytest.approx(979e6, rel=1e-3)
    a = math.sqrt(2.5 * np.sum(w * (x * x + z * z) * p[-1]) / np.sum(w * p[-1]))
    assert abs(a / a_hertz - 1) < 0.01 and abs(p[-1].max() / p0_hertz - 1) < 0.01


@pytest.mark.parametrize("shape", ["rounded", "cylinder", "sphere"])
def test_3d_slider_shapes_are_meshed_on_their_profile(shape):
    """The 3D slider's bottom lies on the shape (rounded and cylinder extruded along z, the sphere
    the exact ball), its top stays flat; the sphere's mesh is uniform over the zone in x and z
    (4 elements per Hertz radius), then graded."""
    from components.bodies.domain import scene_meshes
    from components.bodies.geometry import slider_profile

    sets = [f"geometry.slider_shape={shape}", "geometry.edge_radius=2e-3",
            "geometry.cylinder_radius=12e-3", "geometry.sphere_radius=12e-3",
            "geometry.slider_half_width=4e-3", "mesh.refinement=1",
            "loading.normal.control=force", "loading.normal.force=100",
            "mesh.elements_per_half_width=4", "mesh.zone_half_width=1e-3", *LEVEL_2_Z]
    scenario = load_scenario(REFERENCE_3D, sets)
    geometry, (slider, _) = scene_meshes(scenario.get, 50e9, 100.0)
    nodes = np.unique(slider.facets[:, slider.boundaries["contact"]])
    x, y, z = slider.p[:, nodes]
    np.testing.assert_allclose(y, slider_profile(geometry.plane, x, z), rtol=0, atol=1e-15)
    top = np.unique(slider.facets[:, slider.boundaries["top"]])
    assert np.allclose(slider.p[1, top], 5e-3, rtol=0, atol=1e-15)
    if shape == "sphere":
        assert y.max() > 1e-3 and np.ptp(y[np.abs(z - z[0]) < 1e-15]) > 0  # curved in x
        lines = np.unique(z)
        fine = np.diff(lines[lines <= 1e-3 + 1e-12])
        spacing = geometry.plane.contact_spacing  # at most it: a whole number over the zone
        assert np.ptp(fine) < 1e-12 and 0.9 * spacing < fine[0] <= spacing
        assert np.diff(lines)[-1] > 2 * fine[0]  # graded out to w_s
    else:  # extruded: the same height on every z line
        assert np.ptp(y.reshape(-1)[np.argsort(x, kind="stable")].reshape(
            np.unique(x).size, -1), axis=1).max() < 1e-15


def test_the_3d_cylinder_with_plane_strain_faces_is_the_2d_hertz_line_contact(tmp_path):
    """The 3D <-> 2D line-contact check: a cylinder (R = 10 mm, axis along z) with u_z = 0 on
    both z faces and the base as wide as the slider, pressed by F = P' w_s = 100 N/mm x 5 mm on
    the half model, has on every z line the 2D plane-strain pressure of P' = 100 N/mm at the
    matching in-plane mesh (2D level 0, f = 1, 4 elements per b): measured 3e-14 of p0, asserted
    1e-12 (the z-invariant solution, to round-off), and so its p0 is Hertz's within 0.5 %
    (measured +0.17 % at this level). Planted fault: the 3D load not spread over w_s for the
    mesh (graded to the Hertz b of 500 N/m as if it were per depth) is caught by the contact
    nodes' x differing."""
    common = ["geometry.slider_shape=cylinder", "geometry.cylinder_radius=10e-3",
              "loading.normal.control=force", "loading.amplitude=0",
              "mesh.elements_per_half_width=4", "mesh.level=0", "physics.thermal=false",
              "physics.slider_wear=false", "physics.base_wear=false", "loading.t_end=2.0",
              "coupling.dt=0.1", "coupling.dt_max=0.1", *QUIET]
    run_scenario(load_scenario("scenarios/reference.toml", common + ["loading.normal.force=1e5"]),
                 tmp_path / "2d")
    run_scenario(load_scenario("scenarios/reference.toml", common + [
        "loading.normal.force=500", "geometry.dimension=3", "mesh.refinement=1",
        "structural.side_faces=plane-strain", "geometry.base_half_width=5e-3",
        "mesh.edge_spacing=2.5e-3", "mesh.width_spacing=2.5e-3"]), tmp_path / "3d")
    with h5py.File(tmp_path / "2d" / "results.h5") as f:
        p2, x2 = f["interface/slider/p"][-1], f["interface/slider/x"][:]
    with h5py.File(tmp_path / "3d" / "results.h5") as f:
        p3, x3 = f["interface/slider/p"][-1], f["interface/slider/x"][:]
        z3 = f["interface/slider/z"][:]
    for zz in np.unique(z3):
        on = np.abs(z3 - zz) < 1e-15
        np.testing.assert_allclose(x3[on], x2, rtol=0, atol=1e-15)
        assert np.max(np.abs(p3[on] - p2)) < 1e-12 * p2.max()
    b = hertz_half_width(1e5, 10e-3, effective_modulus(AL6061_T6, C18100))
    assert abs(p3.max() / (2e5 / (np.pi * b)) - 1) < 5e-3


@pytest.mark.parametrize("sets, match", [
    (["geometry.slider_shape=sphere"], r'bad.toml: geometry.slider_shape = "sphere" is 3D only '
                                       r"\(a ball's point contact has no plane-strain section per "
                                       r"unit depth\): set geometry.dimension = 3"),
    (["geometry.dimension=3", "geometry.slider_shape=sphere", "geometry.sphere_radius=6e-3"],
     r"geometry.sphere_radius = 0.006 m must exceed the slider block's half-diagonal "
     r".* = 0.00707107 m"),
    (["geometry.dimension=3", "geometry.slider_shape=sphere", "geometry.sphere_radius=8e-3"],
     r"the shape rises 0.00425834 m at the slider's ends \(corners\), more than half "
     r"geometry.slider_height"),
])
def test_a_sphere_that_does_not_fit_is_refused_naming_the_key(sets, match):
    from cosim.scenario import loads_scenario

    with pytest.raises(ScenarioError, match=match):
        loads_scenario("", "bad.toml", sets)


def test_ball_on_flat_only_the_ball_wears_its_volume_is_k_F_s(tmp_path):
    """A force-pressed ball (the Hertz sphere above, 2 elements per a) on a flat that does not
    wear, one triangular stroke cycle of +-0.5 mm with the plain Archard law hdot = k p |v| on
    the ball: every contact point of a translating ball slides the rigid distance s = 4 A, so
    the ball's worn volume is k F s (F the half model's 100 N), within 1e-3, the issue's bound
    (measured -2.6e-4: the ALE's volume integrates h over the x-z projection, the force p over
    the facets' areas, which differ by the slope squared, a/R = 0.03), and the ALE audit holds
    to 1e-10 (measured 0). Planted fault: the ALE weights on the facets' areas instead of their
    projection (as before this issue) puts the audit at 2.6e-4. About 10 s."""
    k = 1e-13
    sets = [s for s in SPHERE if not s.startswith(("physics.slider_wear", "loading.amplitude",
                                                   "loading.t_end", "coupling.dt",
                                                   "mesh.elements_per_half_width"))]
    _, summary, out = coarse(tmp_path, "ball", sets + [
        "mesh.elements_per_half_width=2", "loading.motion=triangular", "loading.amplitude=0.5e-3",
        "loading.frequency=1.0", "loading.t_slide=1.0", "loading.cycles=1", "coupling.dt=0.0625",
        "coupling.dt_max=0.0625", "wear.slider.fmu=archard", f"wear.slider.parameters.k={k}"])
    with h5py.File(out / "results.h5") as f:
        worn, s = f["global/worn_slider"][-1], f["global/sliding_distance"][-1]
    assert s == pytest.approx(4 * 0.5e-3, rel=1e-12, abs=0) and summary["motion"] == "triangular"
    assert abs(worn / (k * 100.0 * s) - 1) < 1e-3
    assert summary["mass_audit_rel_error"] < 1e-10

"""Large wear (issue 12): the ALE front stays valid when the scar grows far beyond the initial
contact width and to many element heights, with re-assembly, re-meshing where the mesh quality
falls, and the swept-area audit kept; in 2D and in 3D (issue 18 item 2)."""

import h5py
import numpy as np
import pytest

from components.wear_front.mesh_motion import AleMesh
from components.contract import ComponentError
from components.discretisation.fe import contact_nodes
from components.bodies.geometry import SceneGeometry, build_meshes
from components.bodies.solid_geometry import SceneGeometry3D, build_meshes_3d
from cosim.run import run_scenario
from cosim.scenario import load_scenario, loads_scenario
from tests.test_coulomb import A_HERTZ, cylinder_on_flat
from tests.test_runs3d import COARSE_3D, QUIET

_, BASE = build_meshes(SceneGeometry(), 1)  # contact-row elements 50 um high, 250 um wide


def groove(depth: float) -> np.ndarray:
    """A deep, narrow scar (m): depth exp(-(x / 0.5 mm)^2) on the base's contact nodes."""
    return depth * np.exp(-(BASE.p[0, contact_nodes(BASE)] / 0.5e-3) ** 2)


def wear_in_steps(ale: AleMesh, depths, shape=groove) -> list[tuple[float, ...]]:
    """Grow the scar ``shape(depth)`` (m) through ``depths`` (m), re-assembling (taking the mesh)
    when asked; per re-assembly: (quality, volume the built mesh lost (m^3), worn volume (m^3),
    re-meshes so far, depth (m))."""
    assemblies = []
    for i, depth in enumerate(depths):
        ale.set_inputs({"h": shape(depth)})
        ale.do_step(float(i), 1.0)
        if ale.needs_reassembly():
            coords = ale.coords  # what the wear front hands to the physics components
            ale.mark_assembled()
            out = ale.get_outputs()
            assemblies.append((out["quality"][0], ale.area(ale.mesh.p) - ale.area(coords),
                               out["worn_area"][0], out["remeshes"][0], depth))
    return assemblies


def test_remeshing_keeps_a_deep_narrow_scar_valid():
    """A groove 1 mm deep (20 contact-element heights) and 1 mm wide: the harmonic extension
    alone squeezes the elements under it until one inverts (at 0.46 mm); re-meshing by columns
    where the quality falls below 0.5 keeps every element valid (4 re-meshes, quality 0.56 at
    the end), the audit holds to round-off (6e-16) and the boundaries keep their shape."""
    depths = np.linspace(10e-6, 1e-3, 100)
    with pytest.raises(ComponentError, match="inverts base element"):
        wear_in_steps(AleMesh(BASE, "base", remesh_quality=0.0), depths)
    ale = AleMesh(BASE, "base", remesh_quality=0.5)
    wear_in_steps(ale, depths)
    out = ale.get_outputs()
    assert out["remeshes"][0] >= 2 and out["quality"][0] >= 0.5
    assert abs(out["swept_area"][0] - out["worn_area"][0]) <= 1e-12 * out["worn_area"][0]
    coords = ale.coords
    assert ale.quality(coords) > 0 and np.array_equal(coords[0], BASE.p[0])
    bottom = np.unique(BASE.facets[:, BASE.boundaries["bottom"]])
    assert np.array_equal(coords[:, bottom], BASE.p[:, bottom])
    nodes = contact_nodes(BASE)
    np.testing.assert_allclose(coords[1, nodes], -groove(1e-3), rtol=0, atol=1e-15)
    # the re-mesh is part of the state: restored, the mesh before it comes back
    token = ale.save_state()
    ale.set_inputs({"h": groove(1.2e-3)})
    ale.do_step(200.0, 1.0)
    ale.restore_state(token)
    np.testing.assert_allclose(ale.coords, coords, rtol=0, atol=1e-15)


@pytest.mark.parametrize("body", ["slider", "base"])
def test_the_audit_is_the_area_the_mesh_loses(body):
    """The swept area reported every step (a linear functional of h) equals the area the mesh
    built from h has lost (shoelace over its elements), for a non-uniform scar, before and after
    a re-mesh; a mesh motion that did not follow h would break it (planted: the extension
    scaled by 1.001 gives 1e-3)."""
    slider, base = build_meshes(SceneGeometry(), 1)
    mesh = slider if body == "slider" else base
    ale = AleMesh(mesh, body, remesh_quality=0.999)  # re-meshes at the first re-assembly
    x = mesh.p[0, contact_nodes(mesh)]
    for i, depth in enumerate((3e-6, 40e-6, 90e-6)):
        ale.set_inputs({"h": depth * np.exp(-(x / 1e-3) ** 2)})
        ale.do_step(float(i), 1.0)
        lost = ale.area(mesh.p) - ale.area(ale.coords)
        swept = ale.get_outputs()["swept_area"][0]
        assert lost == pytest.approx(swept, rel=1e-10, abs=0)
        if ale.needs_reassembly():
            ale.mark_assembled()
    assert ale.get_outputs()["remeshes"][0] >= 1


#: the coarse 3D scene: 1 mm along the contact, 0.25 mm contact rows, bodies 5 mm high
COARSE_SOLID = dict(plane=SceneGeometry(contact_spacing=1e-3, surface_height=0.25e-3),
                 edge_spacing=1e-3, width_spacing=2.5e-3)


@pytest.mark.parametrize("symmetry", ["half", "none"])
@pytest.mark.parametrize("body", ["slider", "base"])
def test_remeshing_keeps_a_deep_narrow_3d_scar_valid(body, symmetry):
    """A dimple 1.2 mm deep (5 contact-row heights) and 1 mm in radius, exp(-(r / 1 mm)^2),
    about x = z = 0 on the coarse 3D half and full models: the harmonic extension alone inverts
    an element under it at 0.8 mm; re-meshing by node columns (x, z) where the quality falls
    below 0.5 keeps every assembled mesh at quality >= 0.5 (measured: 3 re-meshes, lowest
    0.512); right after a re-mesh the quality is the least stretched column's (height - h) /
    height (0.92, 0.85, 0.78; measured to 3e-15, asserted 1e-14); the volume the built mesh lost
    equals int h dA at every re-assembly (measured 3e-12 relative, asserted 1e-11); x and z
    never move, the far face and the base's top outside the footprint hold, and the surface
    sits at -+h. About 10 s for the four. Planted, each caught: the re-mesh a no-op (the
    harmonic mesh kept as the reference) inverts at 1.1 mm; the columns mapped from the wrong
    surface nodes (reversed) break the stretch; the column table sized ``columns.size`` (2 x
    the columns in 3D, the code before) and the base's columns outside the footprint left
    without a surface node (also the code before) refuse to re-mesh."""
    slider, base = build_meshes_3d(SceneGeometry3D(**COARSE_SOLID, symmetry=symmetry), 1)
    mesh = slider if body == "slider" else base
    sign = 1.0 if body == "slider" else -1.0
    nodes = contact_nodes(mesh)

    def dimple(depth: float) -> np.ndarray:
        x, z = mesh.p[0, nodes], mesh.p[2, nodes]
        return depth * np.exp(-(x ** 2 + z ** 2) / 1e-3 ** 2)

    depths = np.linspace(50e-6, 1.2e-3, 24)
    with pytest.raises(ComponentError, match=f"inverts {body} element"):
        wear_in_steps(AleMesh(mesh, body, remesh_quality=0.0), depths, dimple)
    ale = AleMesh(mesh, body, remesh_quality=0.5)
    assemblies = np.array(wear_in_steps(ale, depths, dimple))
    out = ale.get_outputs()
    assert out["remeshes"][0] >= 2 and np.all(assemblies[:, 0] >= 0.5)
    # a re-meshed corner's Jacobian is its column's stretch (x, z fixed): the quality right after
    # a re-mesh is the least stretched column's, (height - h) / height
    height = np.abs(mesh.p[1, nodes] - (mesh.p[1].max() if body == "slider" else mesh.p[1].min()))
    remeshed = np.flatnonzero(np.diff(assemblies[:, 3], prepend=0.0) > 0)
    stretch = [np.min(1 - dimple(depth) / height) for depth in assemblies[remeshed, 4]]
    np.testing.assert_allclose(assemblies[remeshed, 0], stretch, rtol=0, atol=1e-14)
    lost, worn = assemblies[:, 1], assemblies[:, 2]
    assert np.max(np.abs(lost - worn) / worn) < 1e-11
    coords = ale.coords
    assert ale.quality(coords) > 0 and np.array_equal(coords[[0, 2]], mesh.p[[0, 2]])
    far = "top" if body == "slider" else "bottom"
    held = np.union1d(np.unique(mesh.facets[:, mesh.boundaries[far]]),
                      np.setdiff1d(np.unique(mesh.facets[:, mesh.boundaries["surface"]]), nodes))
    assert np.array_equal(coords[:, held], mesh.p[:, held])
    np.testing.assert_allclose(coords[1, nodes], mesh.p[1, nodes] + sign * dimple(1.2e-3),
                               rtol=0, atol=1e-15)


#: the coarse 3D half model of reference_3d, isothermal, 2500 N by force, a +-0.5 mm triangular
#: stroke at 1 Hz, 5 cycles in 8 windows each, the wear coefficients 2000 (slider) and 20000
#: (base) times the reference's: both bodies wear 0.25 mm (a contact-row height) in 5 s
WORN_3D = COARSE_3D + QUIET + [
    "physics.thermal=false", "loading.normal.control=force", "loading.normal.force=2500",
    "loading.motion=triangular", "loading.amplitude=0.5e-3", "loading.frequency=1.0",
    "loading.t_press=0.5", "loading.t_slide=1.0", "loading.cycles=5", "coupling.dt=0.125",
    "coupling.dt_max=0.125", "cycle_jump.enabled=false", "wear.slider.parameters.k_wear=100",
    "wear.base.parameters.k_wear=200"]


def test_a_3d_run_re_meshes_and_wears_on_as_without(tmp_path):
    """The coupled 3D half model worn 0.25 mm deep (WORN_3D), re-meshed where its quality falls
    below 0.9 and not (0: the harmonic mesh alone, which stays valid to the end, at quality
    0.82): the re-meshed run re-meshes (measured 2) and ends at quality >= 0.9 (0.907), its ALE
    audit holds to round-off (2e-16, asserted 1e-12), and its wear goes on as the unre-meshed
    run's: the recessions at every common window end (windows end on the reversals; the runs
    reject different windows: 70 and 72 with the linear interface map; 55 common window ends
    with the scene's averaged one, asserted >= 45) within 5.5e-3 of the deepest (measured 8.5e-4 slider,
    1.8e-3 base: the moved interior changes the elastic solution), the worn volumes within 4e-4
    (base, 1.3e-4) and to round-off on the force-controlled slider (3e-15, asserted 1e-13).
    About 20 s. Planted: the re-meshed reference without the recession it holds (h0 = 0: the
    surface moved by h twice) ends at quality 0.018 after 40 re-meshes, caught."""
    runs = {q: run_scenario(load_scenario("scenarios/reference_3d.toml",
                                          WORN_3D + [f"ale.remesh_quality={q}"]), tmp_path / q)
            for q in ("0", "0.9")}
    plain, remeshed = runs["0"], runs["0.9"]
    assert plain["remeshes"] == 0 and plain["mesh_quality"] < 0.9
    assert remeshed["remeshes"] >= 1 and remeshed["mesh_quality"] >= 0.9
    assert remeshed["mass_audit_rel_error"] < 1e-12
    with h5py.File(tmp_path / "0" / "results.h5") as a, \
            h5py.File(tmp_path / "0.9" / "results.h5") as b:
        _, ia, ib = np.intersect1d(np.round(a["windows/t"][:], 9), np.round(b["windows/t"][:], 9),
                                   return_indices=True)
        assert ia.size >= 45
        for body, volume in (("slider", 1e-13), ("base", 4e-4)):
            h0, h1 = a[f"interface/{body}/h"][:][ia], b[f"interface/{body}/h"][:][ib]
            assert h0.max() > 0.2e-3
            assert np.max(np.abs(h1 - h0)) < 5.5e-3 * h0.max()
            w0, w1 = a[f"global/worn_{body}"][:][ia], b[f"global/worn_{body}"][:][ib]
            assert np.max(np.abs(w1 - w0)) < volume * w0[-1]


@pytest.mark.slow
def test_cylinder_worn_flat_far_beyond_its_contact(tmp_path):
    """A steel cylinder (R = 6 mm, 18.5 N/mm) worn against a non-wearing flat by continuous
    sliding until its scar is over 6 initial Hertz half-widths wide and 4 um deep (4 contact-
    element heights of 1 um): the ALE re-assembles as it goes, the audit holds (1e-10), the
    force is carried throughout, and the worn cylinder's pressure has spread over the scar."""
    keys = cylinder_on_flat(0.0, 3.0, wear=True)
    keys = [k for k in keys if not k.startswith(("loading.motion", "wear.base", "mesh.elements"))]
    keys += ["loading.motion=continuous", "loading.slip_speed=0.1", "physics.base_wear=false",
             "mesh.elements_per_half_width=8", "mesh.surface_height=1e-6",
             "mesh.zone_half_width=0.3e-3", "ale.reassembly_threshold=0.5",
             "wear.slider.parameters.k_wear=4e-13", "coupling.dt=0.02", "coupling.dt_max=0.02"]
    summary = run_scenario(loads_scenario("", "worn cylinder", keys), tmp_path)
    with h5py.File(tmp_path / "results.h5") as f:
        x, h, p = f["interface/slider/x"][:], f["interface/slider/h"][-1], f["interface/slider/p"][-1]
        force = f["global/normal_force"][:]
    depth, loaded = h.max(), x[p > 0]
    assert depth > 4e-6 and np.ptp(loaded) > 2 * 6 * A_HERTZ
    assert summary["reassemblies"] >= 5
    assert summary["mass_audit_rel_error"] < 1e-10
    assert np.allclose(force[-10:], 18.5e3, rtol=1e-10)
    assert p.max() < 0.5 * 2 * 18.5e3 / (np.pi * A_HERTZ)  # well below the initial Hertz p0

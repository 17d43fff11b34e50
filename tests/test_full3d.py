"""The full 3D model where no symmetry plane exists, ``geometry.symmetry = "none"`` (issue 18
item 1): on a symmetric case it reproduces the half model, its totals are the whole body's, its
mesh, memory estimate and figures know the doubled width."""

import h5py
import numpy as np
import pytest
from scipy.spatial import cKDTree

from components.bodies.domain import scene_meshes
from components.bodies.materials import AL6061_T6, C18100, effective_modulus
from components.bodies.solid_geometry import SceneGeometry3D, build_meshes_3d
from components.bodies.geometry import SceneGeometry
from components.discretisation.space import space_of
from cosim.post.half_model import _plane_triangles, full_width, is_half
from cosim.run import run_scenario
from cosim.scenario import ScenarioError, load_scenario, schema
from cosim.scenario.memory import body_sizes

from .test_runs3d import COARSE_3D, QUIET
from .test_tribometer3d import REFERENCE_3D, SPHERE

#: the Hertz sphere of tests/test_tribometer3d.py at 2 level-0 elements per a, 8 windows of 0.25 s
BALL = [s for s in SPHERE if not s.startswith(("mesh.elements_per_half_width", "loading.normal.force",
                                               "coupling.dt"))] + [
    "mesh.elements_per_half_width=2", "coupling.dt=0.25", "coupling.dt_max=0.25"]
GLASS = (-3e-3, 3e-3, 0.5e-3)  # m: x0, x1, depth of a strip in the mesh checks


def meshes(symmetry: str):
    """(slider, base) of the 3D glass scene at f = 2 with ``symmetry``."""
    g = SceneGeometry3D(plane=SceneGeometry(glass=GLASS), edge_spacing=1e-3, width_spacing=2.5e-3,
                        symmetry=symmetry)
    return build_meshes_3d(g, 2)


def test_the_full_mesh_is_the_half_mesh_mirrored_about_z_0():
    """Exact (round-off free: the z lines are mirrored after the refinement): the full mesh's
    points are the half mesh's and their mirror images, z = 0 kept once; the contact footprint
    |z| <= w_s, the glass strip |z| <= w_g and both side faces |z| = w are the half mesh's
    mirrored; no symmetry plane, so no u_z = 0 constraint. Planted fault: the mirror dropping
    the node line z = 0 (``-z[:0:-1]`` and ``z[1:]``) fails the point count and the plane."""
    half, full = meshes("half"), meshes("none")
    for h, f in zip(half, full):
        on_plane = np.sum(h.p[2] == 0.0)
        assert f.p.shape[1] == 2 * h.p.shape[1] - on_plane and np.sum(f.p[2] == 0.0) == on_plane
        mirror = np.c_[h.p[0], h.p[1], -h.p[2]]
        d, _ = cKDTree(f.p.T).query(np.r_[h.p.T, mirror])
        assert d.max() == 0.0
        assert "symmetry" in h.boundaries and "symmetry" not in f.boundaries
        for name in ("contact", "side", "left", "right", "surface"):
            zh = h.p[2, np.unique(h.facets[:, h.boundaries[name]])]
            zf = f.p[2, np.unique(f.facets[:, f.boundaries[name]])]
            assert np.array_equal(np.unique(np.abs(zf)), np.unique(zh)), name
            assert zf.size == 2 * zh.size - np.sum(zh == 0.0), name
        assert space_of(h).constraints("top", "free") == {"top": (0, 1, 2), "symmetry": (2,)}
        assert space_of(f).constraints("top", "free") == {"top": (0, 1, 2)}
    glass = [m.subdomains["glass"].size for m in (half[1], full[1])]
    assert glass[1] == 2 * glass[0]


def test_2d_refuses_the_full_model_naming_file_key_and_value():
    with pytest.raises(ScenarioError) as err:
        load_scenario("scenarios/reference.toml", ["geometry.symmetry=none"])
    assert str(err.value).startswith('scenarios/reference.toml: geometry.symmetry = "none" is 3D '
                                     "only")
    with pytest.raises(ScenarioError, match='geometry.symmetry = "both" is not one of the choices'):
        load_scenario(REFERENCE_3D, ["geometry.symmetry=both"])


def test_the_memory_estimate_counts_the_mirrored_mesh():
    """The estimate's node counts grow from the half model (100 N) to the full one (200 N, the
    same in-plane scene) as the built meshes' do (the estimate counts the tensor grids' lines,
    approximately: twice the z intervals in the full model): measured 1.95 against the built
    1.947 for the slider (1.4e-3), asserted 5e-3. Planted fault: the estimate without the
    doubling gives the ratio 1."""
    E = effective_modulus(AL6061_T6, C18100)  # Pa: the scene's pair, the sphere's Hertz radius
    counts = {}
    for symmetry, load in (("half", 100.0), ("none", 200.0)):
        scenario = load_scenario(REFERENCE_3D, SPHERE + [f"geometry.symmetry={symmetry}",
                                                         f"loading.normal.force={load}"])
        sizes = body_sizes({k.path: scenario.get(k.path) for k in schema()})
        built = scene_meshes(scenario.get, E, load)[1]
        counts[symmetry] = [(sizes[b].nodes, mesh.p.shape[1]) for b, mesh in
                            zip(("slider", "base"), built)]
    for (est_h, built_h), (est_f, built_f) in zip(counts["half"], counts["none"]):
        assert built_f / built_h > 1.8 and est_f / est_h == pytest.approx(built_f / built_h,
                                                                          rel=5e-3)


def test_the_plane_z_0_is_drawn_once_and_the_full_faces_are_not_mirrored():
    """The z = 0 contours take each face there once (the full mesh has elements on both sides:
    as many triangles as the half mesh); the recession maps mirror a half face only. Planted
    fault: taking every element with 4 nodes on z = 0 doubles the full model's triangles."""
    for h, f in zip(meshes("half"), meshes("none")):
        nodes_h, tri_h = _plane_triangles(h.p.T, h.t.T)
        nodes_f, tri_f = _plane_triangles(f.p.T, f.t.T)
        assert nodes_h.size == nodes_f.size and tri_h.shape == tri_f.shape
        assert np.array_equal(h.p[:2, nodes_h][:, tri_h], f.p[:2, nodes_f][:, tri_f])
    x, z = np.array([0.0, 1.0, 1.0]), np.array([0.0, 0.0, 2.0])
    assert is_half(z) and full_width(x, z, z)[1].tolist() == [0.0, 0.0, 2.0, -2.0]
    assert not is_half(-z) and full_width(x, -z, z)[1].tolist() == (-z).tolist()


def results(folder, names):
    with h5py.File(folder / "results.h5") as f:
        return {k: f[k][:] for k in names}


def mirrored_on_half(half, full, body="slider"):
    """Index of the half model's contact node under each full-model contact node (x, |z|)."""
    d, index = cKDTree(np.c_[half[f"interface/{body}/x"], half[f"interface/{body}/z"]]).query(
        np.c_[full[f"interface/{body}/x"], np.abs(full[f"interface/{body}/z"])])
    assert d.max() == 0.0
    return index


FIELDS = ("midpoint/h_slider", "midpoint/h_base", "midpoint/T_slider", "midpoint/T_base",
          "global/normal_force", "interface/slider/x", "interface/slider/z", "interface/slider/p",
          "interface/slider/T", "interface/base/T")


def test_the_full_model_reproduces_the_half_model_on_the_flat_reference(tmp_path):
    """Coarse reference_3d (flat slider, displacement control, wear and heat), 2.5 s: the full
    model's midpoint wear of both bodies equals the half model's within 1.5e-8 of its largest
    value (measured 3.6e-9 slider, 5.3e-9 base: the iterations' tolerance, not round-off),
    midpoint temperatures within 1.5e-9 K/K (measured 5.2e-10 with the scene's averaged interface
    map, 8e-11 with the linear one), the peak contact temperature of
    every window within 1.5e-9 (measured 4.6e-10), p at the contact
    nodes, mirrored, within 3e-7 of p's peak (measured 8.7e-8), and its total normal force is
    twice the half model's at the same press within 2.5e-7 (measured 7.8e-8 with the averaged
    map, 7.6e-9 with the linear one). The full model's
    z = 0 is a grid line, so the midpoint is the same node. Planted faults: the mirror dropping
    the line z = 0 moves the midpoint off z = 0 and fails the midpoint wear (9.4e-10 against
    the bound 1.3e-15 m); keeping u_z = 0 on z = 0 in the full model is NOT caught here (the
    symmetric solution has u_z = 0 there: planted, this test passed), only by the constraint
    check of the mesh test above. About 35 s."""
    sets = COARSE_3D + QUIET + ["loading.t_end=2.5"]
    runs = {}
    for symmetry in ("half", "none"):
        folder = tmp_path / symmetry
        summary = run_scenario(load_scenario(REFERENCE_3D, sets + [f"geometry.symmetry={symmetry}"]),
                               folder)
        assert summary["status"] == "ok"
        runs[symmetry] = results(folder, FIELDS)
    half, full = runs["half"], runs["none"]
    for key in ("midpoint/h_slider", "midpoint/h_base"):
        assert half[key][-1] > 0
        assert np.max(np.abs(full[key] - half[key])) < 1.5e-8 * np.abs(half[key]).max(), key
    for key in ("midpoint/T_slider", "midpoint/T_base"):
        assert np.max(np.abs(full[key] / half[key] - 1)) < 1.5e-9, key
    for key in ("interface/slider/T", "interface/base/T"):  # the peak of each window
        assert np.max(np.abs(full[key].max(axis=1) / half[key].max(axis=1) - 1)) < 1.5e-9, key
    index = mirrored_on_half(half, full)
    p_h, p_f = half["interface/slider/p"], full["interface/slider/p"]
    assert np.max(np.abs(p_f - p_h[:, index])) < 3e-7 * p_h.max()
    pressed = half["global/normal_force"] > 0
    assert pressed[-1]
    ratio = full["global/normal_force"][pressed] / half["global/normal_force"][pressed]
    assert np.max(np.abs(ratio / 2 - 1)) < 2.5e-7


def test_force_control_on_the_full_sphere_carries_the_machines_load(tmp_path):
    """The Hertz sphere (2 elements per a): the full model under F = 200 N (the machine's load)
    has the half model's pressure under 100 N at every contact node, mirrored, in every window,
    within 3e-14 of p's peak (measured 7.5e-15: the same in-plane mesh, since the full model's
    share of the load sizes it), and its recorded force is 200 N in every window after the press
    to 1e-8 (measured round-off). Planted fault: sizing the full model's mesh by the whole load
    (no halving in components.bodies.domain.in_plane_scene) grades it to another Hertz radius:
    the node match fails (nodes 0.1 mm apart). About 15 s."""
    runs = {}
    for symmetry, force in (("half", 100.0), ("none", 200.0)):
        folder = tmp_path / symmetry
        summary = run_scenario(load_scenario(REFERENCE_3D, BALL + [
            f"geometry.symmetry={symmetry}", f"loading.normal.force={force}"]), folder)
        assert summary["status"] == "ok"
        runs[symmetry] = results(folder, FIELDS[4:8])
    half, full = runs["half"], runs["none"]
    index = mirrored_on_half(half, full)
    p_h, p_f = half["interface/slider/p"], full["interface/slider/p"]
    assert np.max(np.abs(p_f - p_h[:, index])) < 3e-14 * p_h.max()
    force = full["global/normal_force"]
    assert force[-1] == pytest.approx(200.0, rel=1e-8)
    assert np.max(np.abs(force / half["global/normal_force"] / 2 - 1)) < 1e-8

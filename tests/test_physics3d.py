"""3D components against analytic solutions: flux under a uniform patch on a half-space, free
thermal expansion, Hertz line contact with plane-strain faces, heat audits, ALE swept volume."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import erf
from skfem import MeshHex1

from components.wear_front.mesh_motion import AleMesh
from components.contract import ComponentError
from components.bodies.geometry import SceneGeometry, graded
from components.bodies.solid_geometry import SceneGeometry3D, build_meshes_3d
from components.bodies.materials import AL6061_T6, C18100, SODA_LIME_GLASS, effective_modulus
from components.discretisation.solvers import solver
from components.structural.fe import ElasticBody, StructuralComponent
from components.thermal.fe import HeatBody, ThermalComponent

PARDISO = solver("pardiso")
COARSE = dict(contact_spacing=1e-3, surface_height=0.25e-3)
GLASS = (-6e-3, 6e-3, 0.5e-3)


def patch_lines(a, h, far, ratio=1.2):
    """0 .. far (m): spacing h over [0, a], graded beyond it."""
    core = np.linspace(0.0, a, int(round(a / h)) + 1)
    return np.concatenate([core, a + graded(far - a, h, ratio)[1:]])


def patch_rise_exact(mat, q, a, b, t):
    """Temperature rise (K) at the centre of a uniform flux q (W/m^2) over the 2a x 2b patch of a
    half-space, from the point-source Green's function integrated over the patch and time."""
    k = mat.diffusivity

    def integrand(tau):
        s = 2.0 * math.sqrt(k * tau)
        return erf(a / s) * erf(b / s) / math.sqrt(4 * math.pi * k * tau)

    return 2 * q / (mat.rho * mat.c) * quad(integrand, 0.0, t, limit=200)[0]


def test_half_space_flux_under_a_uniform_patch_within_1_percent():
    """Quarter model (x, z >= 0, both symmetry planes insulated) of a 2 x 2 mm patch of 1 MW/m^2
    on Al 6061-T6 for 0.1 s (sqrt(kappa t) = 2.6 mm, the body 16 mm): centre rise against the
    Green's-function integral. Measured -0.10 %; tolerance 1 % (the issue's)."""
    mat, q, a, t_end = AL6061_T6, 1e6, 1e-3, 0.1
    x = patch_lines(a, 0.1e-3, 16e-3)
    y = -graded(16e-3, 0.05e-3, 1.2)[::-1]
    tol = 1e-12
    mesh = MeshHex1.init_tensor(x, y, x).with_boundaries(
        {"contact": lambda p: (np.abs(p[1]) < tol) & (p[0] <= a + tol) & (p[2] <= a + tol)})
    body = HeatBody(mesh, [mat] * mesh.t.shape[1], solver=PARDISO)
    assert body.weights.sum() == pytest.approx(a * a, rel=1e-12)  # the patch's area
    T, T_prev, steps = np.zeros(mesh.p.shape[1]), None, 40
    dt = t_end / steps
    for _ in range(steps):
        T_new, _ = body.step(T, T_prev, dt, dt, body.weights * q)
        T_prev, T = T, T_new
    centre = int(np.argmin(np.sum(mesh.p ** 2, axis=0)))
    exact = patch_rise_exact(mat, q, a, a, t_end)
    assert exact == pytest.approx(5.908, abs=1e-3)  # a third of the 1D rise 17.7 K: spreading
    assert T[centre] == pytest.approx(exact, rel=0.01)


def free_block(materials=(AL6061_T6,)):
    """A 2 x 1 x 1.5 mm block, rollers on x = 0, y = 0 and z = 0 (the symmetry face)."""
    mesh = MeshHex1.init_tensor(np.linspace(0, 2e-3, 5), np.linspace(0, 1e-3, 4),
                                np.linspace(0, 1.5e-3, 4))
    tol = 1e-12
    mesh = mesh.with_boundaries({"contact": lambda p: np.abs(p[1] - 1e-3) < tol,
                                 "left": lambda p: np.abs(p[0]) < tol,
                                 "bottom": lambda p: np.abs(p[1]) < tol,
                                 "symmetry": lambda p: np.abs(p[2]) < tol})
    mats = [materials[e % len(materials)] for e in range(mesh.t.shape[1])]
    return mesh, ElasticBody(mesh, mats, {"left": (0,), "bottom": (1,), "symmetry": (2,)},
                             293.15, solver=PARDISO)


def test_free_thermal_expansion_is_exact():
    mesh, body = free_block()
    dT = 80.0
    T = np.full(mesh.p.shape[1], 293.15 + dT)
    f = body.thermal_load(T)
    u = body.displacement(f)
    strain = AL6061_T6.alpha * dT
    np.testing.assert_allclose(u[body.nodal_dofs], strain * mesh.p, rtol=0,
                               atol=1e-11 * strain * 2e-3)
    stress = body.stress(u, T)
    scale = AL6061_T6.E * strain
    for key in ("sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "sigma_yz", "sigma_xz", "von_mises"):
        assert np.max(np.abs(stress[key])) < 1e-8 * scale, key
    # the condensed thermal operator gives the same contact displacement as a back-solve
    un = body.thermal_normal_displacement(T)
    assert np.allclose(un, strain * mesh.p[1, body.nodes], rtol=1e-10)


def hertz_3d(n, width=1e-3, load=1e5):
    """Cylinder (axis z) on flat with plane-strain z faces, load control at P' (N/m) over the
    half-width: (b, p0) from the midplane row of the slider's contact nodes."""
    from tests.test_structural import B_HERTZ, R, hertz_lines

    h = B_HERTZ / n
    z = np.linspace(0.0, width, 3)
    tol = 1e-12

    def faces(far, far_y):
        return {"contact": lambda p: np.abs(p[1]) < tol, far: lambda p: np.abs(p[1] - far_y) < tol,
                "symmetry": lambda p: np.abs(p[2]) < tol, "side": lambda p: np.abs(p[2] - width) < tol}

    slider = MeshHex1.init_tensor(hertz_lines(5e-3, h), graded(5e-3, h, 1.2), z).with_boundaries(
        faces("top", 5e-3))
    base = MeshHex1.init_tensor(hertz_lines(10e-3, h), -graded(5e-3, h, 1.2)[::-1], z
                                ).with_boundaries(faces("bottom", -5e-3))
    comp = StructuralComponent(slider, base, AL6061_T6, C18100, crown_radius=R,
                                 normal_load=load * width, thermal_strain=False,
                                 side_faces="plane-strain", solver_method="pardiso")
    comp.do_step(0.4, 0.1)
    out = comp.get_outputs()
    xyz = comp.contact_coordinates("slider")
    row = np.abs(xyz[:, 2]) < 1e-12
    p = out["p"]
    assert np.allclose(p.reshape(-1), p, rtol=0)
    x, w = xyz[row, 0], comp.slider.weights[row]
    b = 2.0 * math.sqrt(np.sum(w * x * x * p[row]) / np.sum(w * p[row]))
    assert out["normal_force"][0] == pytest.approx(load * width, rel=1e-8)
    return b, p[row].max(), p, xyz


def test_hertz_line_contact_in_3d_with_plane_strain_faces():
    """b and p0 converge to Hertz; the issue asks 1 %: measured +0.09 % / +0.10 % at element
    size b/8 (+0.86 % / +0.03 % at b/4), asserted 0.3 %; the pressure is the same along z."""
    from tests.test_structural import B_HERTZ, P0_HERTZ

    b4, _, _, _ = hertz_3d(4)
    b, p0, p, xyz = hertz_3d(8)
    assert abs(b / B_HERTZ - 1) < abs(b4 / B_HERTZ - 1)  # falls with refinement
    assert abs(b / B_HERTZ - 1) < 0.003 and abs(p0 / P0_HERTZ - 1) < 0.003
    for x in np.unique(xyz[:, 0]):
        same = np.abs(xyz[:, 0] - x) < 1e-15
        assert np.ptp(p[same]) <= 1e-6 * P0_HERTZ


def scene_3d(glass_width=2.5e-3, factor=1):
    g = SceneGeometry3D(plane=SceneGeometry(glass=GLASS, **COARSE), edge_spacing=1e-3,
                        width_spacing=2.5e-3, glass_half_width=glass_width)
    return build_meshes_3d(g, factor)


@pytest.fixture(scope="module")
def thermal3d():
    slider, base = scene_3d()
    return ThermalComponent(slider, base, AL6061_T6, C18100, {"glass": SODA_LIME_GLASS},
                            scheme="implicit-euler", solver_method="pardiso")


def test_heat_is_partitioned_and_stored_to_round_off_in_3d(thermal3d):
    """Partition sum measured 5e-16 (asserted 2e-15); stored heat against the supplied heat with
    implicit Euler 3e-13 (asserted 1e-12); the design asks round-off."""
    comp = thermal3d
    comp.initialize(0.0)
    n = comp.slider_x.size
    rng = np.random.default_rng(5)
    supplied = 0.0
    for k, X in enumerate((-4e-3, 0.7e-3, 3.3e-3, 5e-3)):
        p = 50e6 * (1 + rng.random(n))
        comp.set_inputs({"p": p, "mu": np.full(n, 0.27), "v": np.full(n, 0.015), "X": [X]})
        comp.do_step(0.01 * k, 0.01)
        out = comp.get_outputs()
        power = np.sum(comp.slider.weights * 0.27 * p * 0.015)
        assert abs(out["heat_friction"][0] - power) <= 1e-13 * power
        assert abs(out["heat_slider"][0] + out["heat_base"][0] - power) <= 2e-15 * power
        supplied += 0.01 * power
    stored = sum(comp.stored_heat())
    assert abs(stored - supplied) <= 1e-12 * supplied  # implicit Euler conserves exactly
    assert [p.unit for p in comp.outputs if p.name.startswith("heat")] == ["W"] * 3


def test_partition_takes_the_glass_only_where_it_lies_under_the_slider(thermal3d):
    comp = thermal3d
    X = 4e-3
    a = comp.partition_factor(np.full(comp.slider_x.size, 0.015), X)
    xz = comp.slider_tangential + [X, 0.0]
    inside = (xz[:, 0] < 6e-3 - 1e-9) & (xz[:, 1] < 2.5e-3 - 1e-9)
    outside = (xz[:, 0] > 6e-3 + 1e-9) | (xz[:, 1] > 2.5e-3 + 1e-9)
    assert inside.any() and outside.any()
    assert np.all(a[inside] > 0.99) and np.all(a[outside] < 0.6)


def test_ale_swept_volume_equals_the_integral_of_h():
    """Swept volume = integral of h dA over the bilinear faces (the issue: 1e-10; measured 6e-16,
    asserted 3e-15) on both bodies, with h up to the footprint's edge; an inverting recession is
    refused."""
    slider, base = scene_3d()
    rng = np.random.default_rng(6)
    for mesh, body in ((slider, "slider"), (base, "base")):
        ale = AleMesh(mesh, body, solver=PARDISO)
        assert [p.unit for p in ale.outputs if "area" in p.name] == ["m^3", "m^3"]
        h = np.zeros(ale.nodes.size)
        for k in range(3):
            h = h + rng.uniform(0, 2e-6, h.size)
            ale.set_inputs({"h": h})
            ale.do_step(0.1 * k, 0.1)
            out = ale.get_outputs()
            worn = out["worn_area"][0]
            assert abs(out["swept_area"][0] - worn) <= 3e-15 * worn
        new = ale.coords
        assert np.array_equal(new[[0, 2]], mesh.p[[0, 2]])  # x and z never move
        held = np.unique(mesh.facets[:, mesh.boundaries["surface"]])
        moved = np.setdiff1d(held, ale.nodes)
        assert np.all(new[1, moved] == mesh.p[1, moved])  # the top outside the footprint holds
        h[np.argmax(mesh.p[0, ale.nodes])] = 10 * 0.25e-3  # a spike through its neighbours
        ale.set_inputs({"h": h})
        with pytest.raises(ComponentError, match="inverts"):
            ale.do_step(1.0, 0.1)


def test_3d_penalty_uses_the_element_length_along_x():
    slider, base = scene_3d()
    comp = StructuralComponent(slider, base, AL6061_T6, C18100, thermal_strain=False,
                                 solver_method="pardiso")
    assert comp.element_length == pytest.approx(1e-3)
    assert comp.penalty == pytest.approx(50 * effective_modulus(AL6061_T6, C18100) / 1e-3)
    assert {p.unit for p in comp.outputs if "force" in p.name} == {"N"}


def test_the_ale_step_of_a_3d_body_is_factorised_as_the_non_symmetric_matrix_it_is():
    """The carried step ``c0 M + dt K - C`` of a moved 3D mesh is not symmetric; its
    factorisation (PARDISO mtype 11) solves it to 1e-10 of spsolve (measured 4.5e-16). Planted:
    the SPD factorisation of the symmetric operators for it (the code before) -> 4.9e-3 off."""
    from scipy.sparse.linalg import spsolve

    mesh = MeshHex1.init_tensor(*(np.linspace(0.0, 1e-3, 5),) * 3).with_boundaries(
        {"contact": lambda x: np.abs(x[1] - 1e-3) < 1e-12})
    body = HeatBody(mesh, [C18100] * mesh.t.shape[1])
    d = np.zeros_like(mesh.p)
    d[1] = 0.05e-3 * np.sin(4e3 * mesh.p[0]) * mesh.p[1] / 1e-3  # a wavy y motion, 5 % of h
    body.assemble(mesh.p + d, d)
    A, _, factor = body.operator(1.0, 1e-3, carry=True)
    b = np.random.default_rng(1).standard_normal(A.shape[0])
    exact = spsolve(A.tocsc(), b)
    assert abs(A - A.T).max() > 1e-6 * abs(A).max()  # the case: not symmetric
    assert np.max(np.abs(factor.solve(b) - exact)) <= 1e-10 * np.max(np.abs(exact))

"""Slider-base interface map: consistent for fields, conservative for loads, in both forms
(``contact.interface_map``)."""

import numpy as np
import pytest

from components.discretisation.interface import MAP_FORMS, ContactGrid, InterfaceMap

BASE_X = np.concatenate([np.linspace(-20e-3, -10e-3, 6)[:-1], np.linspace(-10e-3, 10e-3, 81),
                         np.linspace(10e-3, 20e-3, 6)[1:]])
SLIDER_X = np.linspace(-5e-3, 5e-3, 33)  # not aligned with the base nodes


@pytest.mark.parametrize("form", MAP_FORMS)
@pytest.mark.parametrize("offset", [0.0, 1.234e-3, -5e-3])
def test_consistent_and_conservative(offset, form):
    m = InterfaceMap(ContactGrid(BASE_X, form), SLIDER_X, offset)
    np.testing.assert_allclose(np.asarray(m.P.sum(axis=1)).ravel(), 1.0, rtol=1e-15)
    linear = 3.0 + 200.0 * BASE_X
    np.testing.assert_allclose(m.to_slider(linear), 3.0 + 200.0 * (SLIDER_X + offset), rtol=1e-13)
    np.testing.assert_allclose(m.to_slider(np.sin(BASE_X * 300)), m.P @ np.sin(BASE_X * 300), rtol=1e-14)
    loads = np.random.default_rng(0).random(SLIDER_X.size)
    assert m.to_base(loads).sum() == pytest.approx(loads.sum(), rel=1e-14)
    np.testing.assert_allclose(m.to_base(loads), m.P.T @ loads, rtol=1e-14, atol=1e-16)
    # transpose pair: <P f, F> = <f, P^T F>
    f = np.cos(BASE_X * 500)
    assert np.dot(m.to_slider(f), loads) == pytest.approx(np.dot(f, m.to_base(loads)), rel=1e-13)


def test_slider_beyond_the_base_is_refused():
    with pytest.raises(ValueError, match=r"offset X = 0.016 m .* outside the base surface"):
        InterfaceMap(BASE_X, SLIDER_X, 16e-3)
    with pytest.raises(ValueError, match="tensor grid over x"):
        InterfaceMap(np.append(BASE_X, BASE_X[3]), SLIDER_X, 0.0)


def test_node_order_does_not_matter():
    """The grid takes the base nodes in any order: the same map to round-off (0 here)."""
    order = np.random.default_rng(1).permutation(BASE_X.size)
    m, shuffled = InterfaceMap(BASE_X, SLIDER_X, 1e-3), InterfaceMap(BASE_X[order], SLIDER_X, 1e-3)
    f = np.sin(BASE_X * 300)
    np.testing.assert_array_equal(shuffled.to_slider(f[order]), m.to_slider(f))


@pytest.mark.parametrize("form", MAP_FORMS)
def test_bilinear_face_mapping_is_consistent_and_conservative(form):
    """3D: bilinear fields exact at the slider points (atol 1e-12), totals kept to 1e-13."""
    rng = np.random.default_rng(4)
    bx, bz = np.sort(rng.uniform(-10, 10, 15)), np.sort(rng.uniform(0, 5, 7))
    bx[0], bx[-1], bz[0], bz[-1] = -10, 10, 0, 5
    base = np.array([(x, z) for x in bx for z in bz])
    grid = ContactGrid(base[rng.permutation(len(base))], form)  # any node order
    nodes = grid.node
    slider = np.column_stack([rng.uniform(-5, 5, 40), rng.uniform(0, 5, 40)])
    slider[:4] = [(-5, 0), (5, 5), (-5, 5), (5, 0)]  # corners on the face's edge at X = +-5
    for X in (-5.0, 0.3, 5.0):
        m = InterfaceMap(grid, slider, X)
        coords = np.empty((grid.node.size, 2))
        coords[nodes.ravel()] = np.array([(x, z) for x in grid.lines[0] for z in grid.lines[1]])
        bilinear = lambda p: 1.0 + 2 * p[:, 0] - 3 * p[:, 1] + 0.5 * p[:, 0] * p[:, 1]  # noqa: E731
        pts = slider + [X, 0]
        assert np.allclose(m.to_slider(bilinear(coords)), bilinear(pts), rtol=0, atol=1e-12)
        assert np.allclose(m.P @ bilinear(coords), bilinear(pts), rtol=0, atol=1e-12)
        F = rng.standard_normal(len(slider))
        assert abs(m.to_base(F).sum() - F.sum()) <= 1e-13 * np.abs(F).sum()
        np.testing.assert_allclose(m.to_base(F), m.P.T @ F, rtol=1e-13, atol=1e-15)
    with pytest.raises(ValueError, match="z in .* outside the base surface"):
        InterfaceMap(grid, slider + [0, 0.5], 0.0)
    with pytest.raises(ValueError, match="tensor grid"):
        ContactGrid(base[:-1])


# -- the averaged form (contact.interface_map = "averaged", scenarios/reference.toml's) ----------
def _offset_derivatives(form, f, X, delta=1e-9):
    """One-sided derivatives (per m of X) of the mapped field at offset X, from either side."""
    grid = ContactGrid(BASE_X, form)
    g = lambda x: InterfaceMap(grid, SLIDER_X, x).to_slider(f)  # noqa: E731
    return (g(X) - g(X - delta)) / delta, (g(X + delta) - g(X)) / delta


def test_averaged_weights_are_nonnegative_and_exact_for_linear_fields():
    """Everywhere on the non-uniform BASE_X, its end cells included: weights >= 0 and linear
    fields exact (measured 1.6e-14 relative, asserted 1e-13); on the uniform cells a quadratic
    f is smoothed by f'' h^2 / 8 at every point (the window one cell wide: the mean of the
    linear interpolant's error, f'' h^2 / 12, plus the window's own f'' h^2 / 24; measured to
    1e-12 relative, asserted 1e-9). Planted once: the window not narrowed at the grid's ends
    (weights off the grid dropped): the linear field off by 6.9e-4 there (caught)."""
    points = np.concatenate([np.linspace(-20e-3, 20e-3, 97), [-19.99e-3, 19.999e-3]])
    m = InterfaceMap(ContactGrid(BASE_X, "averaged"), points, 0.0)
    assert np.all(m.weights >= 0)
    np.testing.assert_allclose(m.to_slider(5.0 + 200.0 * BASE_X), 5.0 + 200.0 * points,
                               rtol=1e-13)
    inside = np.abs(points) < 9e-3  # on the uniform cells, h = 0.25 mm
    h = np.min(np.diff(BASE_X))
    err = m.to_slider(4e4 * BASE_X ** 2)[inside] - 4e4 * points[inside] ** 2
    np.testing.assert_allclose(err, 8e4 * h ** 2 / 8, rtol=1e-9)


def test_averaged_weights_have_no_kink_when_nodes_pass():
    """d(P f)/dX is continuous where a slider node passes a base node (X = 0: SLIDER_X's node at
    x = 0 on a base node): the one-sided derivatives agree to MEASURED_A of their size with
    'averaged' (the finite difference's own error; asserted 1e-6), and differ by O(h f'')
    with 'linear' (measured 0.075, asserted > 0.025: the kink the form removes; planted once,
    the linear stencil along x under 'averaged', caught here)."""
    f = np.sin(300.0 * BASE_X)
    jumps = {}
    for form in ("averaged", "linear"):
        left, right = _offset_derivatives(form, f, 0.0)
        jumps[form] = np.max(np.abs(left - right)) / np.max(np.abs(left))
    assert jumps["averaged"] < 1e-6 and jumps["linear"] > 0.025, jumps


def test_averaged_across_z_is_linear_and_keeps_totals():
    """3D: averaged along x (3 lines), linear across z (2): 6 base nodes per slider node, rows
    summing to one (1e-15), weights >= 0, totals kept (1e-13), exact for x z."""
    rng = np.random.default_rng(5)
    bx, bz = np.linspace(-10, 10, 21), np.sort(np.append(rng.uniform(0.5, 4.5, 5), [0.0, 5.0]))
    grid = ContactGrid(np.array([(x, z) for x in bx for z in bz]), "averaged")
    slider = np.column_stack([rng.uniform(-5, 5, 30), rng.uniform(0, 5, 30)])
    m = InterfaceMap(grid, slider, 0.7)
    assert m.corners.shape == (30, 6) and np.all(m.weights >= 0)
    np.testing.assert_allclose(np.asarray(m.P.sum(axis=1)).ravel(), 1.0, rtol=1e-15)
    coords = np.empty((grid.node.size, 2))
    coords[grid.node.ravel()] = np.array([(x, z) for x in grid.lines[0] for z in grid.lines[1]])
    field = lambda p: 2.0 + p[:, 0] * p[:, 1] - 3.0 * p[:, 1]  # noqa: E731
    assert np.allclose(m.to_slider(field(coords)), field(slider + [0.7, 0]), rtol=0, atol=1e-12)
    F = rng.standard_normal(30)
    assert abs(m.to_base(F).sum() - F.sum()) <= 1e-13 * np.abs(F).sum()


def test_an_unknown_form_is_refused():
    with pytest.raises(ValueError, match=r"contact.interface_map = 'cubic' is not one of"):
        ContactGrid(BASE_X, "cubic")


def test_averaged_window_stops_at_a_material_edge():
    """A break line (the base's surface material changes there) stops the window as the grid's
    ends do: nothing of a point on one side reaches a node beyond the line, linear fields stay
    exact (1e-13), and a point 0.3 cells past it averages normally again."""
    grid = ContactGrid(np.linspace(-10.0, 10.0, 41), "averaged")  # cells of 0.5
    grid.break_at([6.0])
    points = np.array([5.8, 6.0, 6.1, 6.3])
    m = InterfaceMap(grid, points, 0.0)
    beyond = [grid.lines[0][m.corners[k]] for k in range(points.size)]
    weights = [m.weights[k] for k in range(points.size)]
    assert np.all(weights[0][beyond[0] > 6.0] == 0) and np.all(weights[2][beyond[2] < 6.0] == 0)
    np.testing.assert_allclose(m.weights[1], [1.0, 0.0, 0.0])
    assert m.weights[3][2] > 0  # the window reaches the next cell: averaged, not linear
    np.testing.assert_allclose(m.to_slider(3.0 + 2.0 * grid.lines[0]), 3.0 + 2.0 * points,
                               rtol=1e-13)


def test_averaged_map_keeps_the_glass_edge_as_the_linear_map_does(tmp_path):
    """The glass scene (level 0, 4 s): with the window stopped at the glass edges (the base's
    material edges, ``material_breaks``) the averaged map's largest base temperature is the
    linear map's within 0.019 K of a 2.46 K rise (asserted 0.06 K) and the base midpoint wear
    within 1.2e-3. Planted once: no breaks, so heat the partition split for copper spread onto
    the glass node next to the edge: +1.96 K there (caught)."""
    from cosim.run import run_scenario
    from cosim.scenario import load_scenario

    common = ["mesh.level=0", "loading.t_end=4.0", "output.vtu=false", "output.figures=false",
              "output.snapshots=[]"]
    runs = {form: run_scenario(load_scenario("scenarios/glass.toml",
                                             common + [f"contact.interface_map={form}"]),
                               tmp_path / form) for form in MAP_FORMS}
    averaged, linear = runs["averaged"], runs["linear"]
    assert averaged["interface_map"] == "averaged" and linear["interface_map"] == "linear"
    assert abs(averaged["max_temperature_base_K"] - linear["max_temperature_base_K"]) < 0.06
    assert averaged["midpoint_wear_base_m"] == pytest.approx(linear["midpoint_wear_base_m"],
                                                             rel=4e-3)

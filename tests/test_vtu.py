"""Issue 20 item 5: the VTU snapshots and ``snapshots.pvd`` open in pyvista with h, p, tau, the
stress components, von Mises, T and region ids, both bodies in the base frame, in 2D and 3D.

Every value in the files is a copy of a results.h5 dataset, so the checks are exact (tolerance
0, measured 0): the fields equal the snapshot's datasets, h/p/tau on the contact nodes equal the
window's ``interface/<body>/*`` row and are 0 elsewhere, the slider's points equal its snapshot
points + (X, 0[, 0]) bit for bit. The region ids are checked against the glass strip's geometry
from the stored scenario (element centroids inside ``[x0, x1] x [-depth, 0]``, in 3D also
``z <= glass_half_width``)."""

import h5py
import numpy as np
import pytest

from cosim.post.results_file import stored_scenario
from cosim.run import run_scenario
from cosim.scenario import load_scenario
from tests.test_runs3d import COARSE_3D

pv = pytest.importorskip("pyvista")

BODIES = ("slider", "base")
SHORT = ["loading.t_end=2.5", "output.snapshots=[2.0, 2.5]", "output.figures=false"]
STRESS = {2: ("xx", "yy", "zz", "xy"), 3: ("xx", "yy", "zz", "xy", "yz", "xz")}


@pytest.fixture(scope="module", params=[2, 3], ids=["2d", "3d"])
def run(request, tmp_path_factory):
    """The glass pair to 2.5 s (slider at X = A = 5 mm at 2 s, X = 0 at 2.5 s) with its VTU
    files: 2D at mesh level 0, 3D at the coarse level of tests/test_runs3d.py (~4 s each)."""
    dim = request.param
    out = tmp_path_factory.mktemp(f"vtu{dim}d")
    scenario, sets = (("scenarios/glass.toml", ["mesh.level=0"]) if dim == 2 else
                      ("scenarios/glass_3d.toml", COARSE_3D))
    summary = run_scenario(load_scenario(scenario, sets + SHORT), out)
    assert summary["status"] == "ok", summary.get("error")
    return dim, out


def window_row(f, t: float) -> int:
    """The row of the window that ends at ``t`` (s)."""
    i = int(np.argmin(np.abs(f["windows/t"][:] - t)))
    assert abs(f["windows/t"][i] - t) < 1e-9
    return i


def contact_nodes(f, body: str, dim: int) -> np.ndarray:
    """The mesh nodes of ``interface/<body>/x`` (and ``z``), found by their coordinates on the
    reference mesh's contact face y = 0."""
    points = f[f"mesh/{body}/points"][:]
    keys = ["x"] + (["z"] if dim == 3 else [])
    columns = [0] + ([2] if dim == 3 else [])
    top = {tuple(points[i, columns]): i for i in np.flatnonzero(points[:, 1] == 0.0)}
    coords = np.column_stack([f[f"interface/{body}/{k}"][:] for k in keys])
    return np.array([top[tuple(c)] for c in coords])


def test_vtu_fields_are_the_snapshot_in_the_base_frame(run):
    dim, out = run
    with h5py.File(out / "results.h5") as f:
        g = stored_scenario(f)["geometry"]
        for group, t in (("2", 2.0), ("2.5", 2.5)):
            snap, i = f[f"snapshots/{group}"], window_row(f, t)
            X = f["global/X"][i]
            for body in BODIES:
                grid = pv.read(out / f"snapshot_t{group}_{body}.vtu")
                points = snap[f"points_{body}"][:]
                n = points.shape[0]
                # the base frame: the slider at its offset X, the base where it is
                shift = np.zeros(3)
                shift[0] = X if body == "slider" else 0.0
                assert np.array_equal(grid.points[:, :dim], points + shift[:dim]), body
                assert np.all(grid.points[:, dim:] == 0.0)
                assert grid.field_data["X_m"][0] == X and grid.field_data["t_s"][0] == t
                names = ["temperature_K", "von_mises_Pa", "h_m", "p_Pa", "tau_Pa",
                         "displacement_m", *(f"sigma_{ij}_Pa" for ij in STRESS[dim])]
                for name in names:
                    assert name in grid.point_data, name
                    assert np.all(np.isfinite(grid.point_data[name])), name
                assert np.array_equal(grid.point_data["temperature_K"], snap[f"T_{body}_field"][:])
                assert np.array_equal(grid.point_data["von_mises_Pa"], snap[f"von_mises_{body}"][:])
                for ij in STRESS[dim]:
                    stored = snap[f"sigma_{ij}_{body}"]
                    assert stored.attrs["units"] == "Pa"
                    assert np.array_equal(grid.point_data[f"sigma_{ij}_Pa"], stored[:]), ij
                assert np.array_equal(grid.point_data["displacement_m"][:, :dim],
                                      snap[f"u_{body}"][:].T)
                # h, p, tau: the window's contact values on the contact nodes, 0 elsewhere
                nodes = contact_nodes(f, body, dim)
                off = np.setdiff1d(np.arange(n), nodes)
                for name, key in (("h_m", "h"), ("p_Pa", "p"), ("tau_Pa", "tau")):
                    value = grid.point_data[name]
                    assert np.array_equal(value[nodes], f[f"interface/{body}/{key}"][i]), name
                    assert np.all(value[off] == 0.0), name
                assert grid.point_data["p_Pa"].max() > 1e6  # in contact: MPa pressures
                assert grid.point_data["h_m"].max() > 0.0  # both bodies have worn by then
                # region ids: the glass strip's elements by its geometry, from the scenario
                region = grid.cell_data["region_id"]
                assert list(grid.field_data["region_names"]) == ["slider", "substrate", "glass"]
                centre = f[f"mesh/{body}/points"][:][f[f"mesh/{body}/cells"][:]].mean(axis=1)
                glass = ((centre[:, 0] > g["glass_x0"]) & (centre[:, 0] < g["glass_x1"])
                         & (centre[:, 1] > -g["glass_depth"]))
                if dim == 3:
                    glass &= centre[:, 2] < g["glass_half_width"]
                expected = np.zeros(grid.n_cells) if body == "slider" else np.where(glass, 2, 1)
                assert np.array_equal(region, expected), body
                assert body == "slider" or 0 < glass.sum() < grid.n_cells


def test_pvd_lists_the_snapshots_as_a_time_series(run):
    dim, out = run
    reader = pv.get_reader(out / "snapshots.pvd")
    assert isinstance(reader, pv.PVDReader)
    assert reader.time_values == [2.0, 2.5]
    for group, t in (("2", 2.0), ("2.5", 2.5)):
        reader.set_active_time_value(t)
        blocks = reader.read()
        assert len(blocks) == 2
        for block, body in zip(blocks, BODIES):
            alone = pv.read(out / f"snapshot_t{group}_{body}.vtu")
            assert np.array_equal(block.points, alone.points), (t, body)
            assert block.field_data["t_s"][0] == t
            for name in ("h_m", "p_Pa", "tau_Pa", "von_mises_Pa", "temperature_K"):
                assert np.array_equal(block.point_data[name], alone.point_data[name]), name
            assert np.array_equal(block.cell_data["region_id"], alone.cell_data["region_id"])
    # the slider stands on the base where it presses: the base's loaded nodes lie under the
    # slider's x extent in the shared frame (at 2 s the slider is 5 mm off the base's origin),
    # or on the first base node beyond each edge (the scene's averaged interface map spreads an
    # edge node's load over a window half a contact cell beyond it)
    reader.set_active_time_value(2.0)
    slider, base = reader.read()
    loaded = base.points[base.point_data["p_Pa"] > 0.0, 0]
    xs = np.unique(base.points[:, 0])
    below, above = xs[xs < slider.bounds[0] - 1e-12][-1], xs[xs > slider.bounds[1] + 1e-12][0]
    assert loaded.size and below <= loaded.min() and loaded.max() <= above
    assert slider.field_data["X_m"][0] == pytest.approx(5e-3, rel=1e-12)

"""Mapping between the slider's and the base's contact nodes at the sliding offset X(t).

The slider's contact node at tangential position ``(x, ...)`` (its own frame, m) lies over the
base's contact surface at ``(x + X, ...)``: the other tangential coordinate (z in 3D) is the
same in both frames. The base's contact nodes form a tensor grid over the tangential axes
(:class:`ContactGrid`: one axis, x, in 2D; two, x and z, in 3D), and ``P`` interpolates base
nodal values at the slider's points, as a tensor product of one stencil per axis
(``contact.interface_map``, :data:`MAP_FORMS`, :func:`map_form`):

- ``"linear"`` (what the schema's ``"auto"`` gives point and line contacts, the flat pin and
  Coulomb stick-slip: :func:`map_form`): the grid's linear (one axis) or bilinear (two axes)
  shape functions, the base FE surface itself, exact at the nodes. The weights have a kink in X
  where a slider node passes a base node, so the base's wear inputs, its frictional heat and
  the gap under the slider have a kink in time there: a local error O(Δt^2) per window holding
  one, with a constant that changes irregularly with Δt (docs/accuracy.md section 2).
- ``"averaged"`` (``"auto"`` for the flat and rounded sliders under Stribeck friction, the
  paper's scenes): along x, the sliding axis, the linear interpolant averaged over a window as
  wide as the grid's smallest cell, centred on the point (narrowed within half a cell of the
  grid's end lines and of the lines where the base's surface material changes, the glass
  strip's edges, which it then does not cross: :func:`surface_grid`); across (z), linear. The weights vary with X(t) with a
  continuous derivative (the average of a continuous function over a sliding window): no kink.
  They are >= 0 and linear fields are exact; a smooth field is smoothed by f'' h^2 / 8 on a
  uniform grid (h the cell), the linear interpolation's own largest error.

No map is >= 0, exact at the nodes, exact for linear fields and C1 at once (docs/design.md
section 2); a C1 cubic Hermite map (exact at the nodes, negative weights) was tried and
rejected: the wear laws clip the negative loads it gives base nodes outside the contact, and the
base wore 2.8 % more than the slider's p v drives in partial slip.

For either form:

- consistent (fields: temperature, recession, displacement): ``f_s = P f_b``;
- conservative (nodal forces, nodal heat rates): ``F_b = P^T F_s``.

Every row of ``P`` sums to one, so the conservative map keeps totals to round-off
(``sum(P^T F) = sum(F)``). Units: m; loads in N/m, W/m (2D) or N, W (3D).
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import scipy.sparse as sp

from ..keys import Key

AXIS_NAMES = ("x", "z")  # the tangential axes, in the order of the coordinates' columns
#: the forms of the map (module docstring)
MAP_FORMS = ("linear", "averaged")
#: the slider shapes (``geometry.slider_shape``) whose contact spans the slider, many elements
#: wide: ``"auto"`` averages there (:func:`map_form`)
SPREAD_SHAPES = ("flat", "rounded")
MAP_KEY = Key("contact.interface_map", str, "auto", "",
              "how base nodal values are interpolated at the slider's contact nodes (and loads "
              "spread back) along the sliding axis x: 'averaged' (the linear interpolant averaged "
              "over one smallest cell: C1 in X, so no kink in time when nodes pass each other; "
              "weights >= 0), 'linear' (the base FE surface's shape functions, exact at the "
              "nodes) or 'auto' (averaged for the flat and rounded sliders under Stribeck "
              "friction, linear for the point and line contacts, the flat pin and Coulomb "
              "stick-slip); linear across z", choices=("auto", *MAP_FORMS))


def map_form(choice: str, slider_shape: str, friction_model: str) -> str:
    """The form ``contact.interface_map = choice`` stands for: ``"auto"`` is ``"averaged"`` for
    the sliders of :data:`SPREAD_SHAPES` under Stribeck friction (sliding over many node
    spacings, where the linear map's kinks cost the scheme its second order in Δt) and
    ``"linear"`` otherwise (a contact a few elements wide needs the nodes exact: Hertz's peak
    pressure; Coulomb stick needs a slider node over its base node to read that node)."""
    if choice != "auto":
        return choice
    return "averaged" if slider_shape in SPREAD_SHAPES and friction_model != "coulomb" else "linear"


def scene_map_form(get) -> str:
    """:func:`map_form` of the scenario whose key getter is ``get`` (``contact.interface_map``,
    ``geometry.slider_shape``, ``friction.model``)."""
    return map_form(get("contact.interface_map"), get("geometry.slider_shape"),
                    get("friction.model"))


def _tangential(coordinates: np.ndarray) -> np.ndarray:
    """Tangential coordinates (m) as (n, axes): a 1D array is one axis (x)."""
    c = np.asarray(coordinates, dtype=float)
    return c[:, None] if c.ndim == 1 else c


class ContactGrid:
    """The base's contact nodes as a tensor grid: the sorted grid lines (m) of each tangential
    axis and the node at each grid point. base: (nb,) x positions (2D) or (nb, 2) positions
    (x, z) (3D) of the base's contact nodes, in any order; form: the interpolation of the maps
    on it (:data:`MAP_FORMS`)."""

    def __init__(self, base: np.ndarray, form: str = "linear"):
        if form not in MAP_FORMS:
            raise ValueError(f"contact.interface_map = {form!r} is not one of {MAP_FORMS}")
        self.form = form
        base = _tangential(base)
        self.tol = 1e-9 * float(sum(np.ptp(base[:, k]) for k in range(base.shape[1])))
        found = [_lines(base[:, k], self.tol) for k in range(base.shape[1])]
        self.lines = tuple(lines for lines, _ in found)
        self.node = np.full(tuple(lines.size for lines in self.lines), -1)
        self.node[tuple(index for _, index in found)] = np.arange(base.shape[0])
        if np.any(self.node < 0) or self.node.size != base.shape[0]:
            raise ValueError("base contact nodes do not form a tensor grid over "
                             f"{', '.join(AXIS_NAMES[:base.shape[1]])} (a node repeated or "
                             "missing)")
        #: the x lines (m) an averaging window does not cross: the grid's ends and the lines
        #: where the base's surface material changes (:meth:`break_at`)
        self.stops = self.lines[0][[0, -1]]

    def break_at(self, lines: np.ndarray) -> None:
        """Make the x grid ``lines`` (m) stops of the averaged form's window, as the grid's ends
        are (:func:`surface_grid`)."""
        self.stops = np.unique(np.concatenate([self.lines[0][[0, -1]], np.asarray(lines, float)]))

    def cells(self, points: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Grid cell index (per axis) and position in it (0..1, per axis) of every point
        (n, axes) (m), points beyond the grid clipped onto its edge cells."""
        index, local = [], []
        for k, lines in enumerate(self.lines):
            p = np.clip(points[:, k], lines[0], lines[-1])
            i = np.clip(np.searchsorted(lines, p, side="right") - 1, 0, lines.size - 2)
            index.append(i)
            local.append((p - lines[i]) / (lines[i + 1] - lines[i]))
        return index, local


def _lines(values: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """The distinct values (m, merged within ``tol``) and each value's index among them."""
    order = np.sort(values)
    lines = order[np.append(True, np.diff(order) > tol)]
    index = np.clip(np.searchsorted(lines, values - tol), 0, lines.size - 1)
    return lines, index


def _linear(lines: np.ndarray, i: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Grid lines (n, 2) and weights (n, 2) of the linear shape functions of cell ``i`` at its
    local positions ``t`` (0..1)."""
    return np.stack([i, i + 1], axis=1), np.stack([1.0 - t, t], axis=1)


def _averaged(lines: np.ndarray, i: np.ndarray, t: np.ndarray,
              stops: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Grid lines (n, 3) and weights (n, 3) of the linear interpolant averaged over the window
    [x - r, x + r] around each point x (cell ``i``, local position ``t``): r is half the grid's
    smallest cell, or the distance to the nearest of the sorted ``stops`` (m: the grid's end
    lines, the base's material edges) where that is less (a point on a stop then takes the
    linear weights). The window spans at most two cells, so three lines carry weight (the third
    0 where the window stays in one cell)."""
    last = lines.size - 1
    x = lines[i] + t * (lines[i + 1] - lines[i])
    j = np.clip(np.searchsorted(stops, x), 1, stops.size - 1)
    r = np.minimum(0.5 * np.min(np.diff(lines)), np.minimum(x - stops[j - 1], stops[j] - x))
    lo, hi = x - r, x + r
    start = np.clip(np.searchsorted(lines, lo, side="right") - 1, 0, last - 1)
    weights = np.zeros((x.size, 3))
    split = np.minimum(hi, lines[start + 1])  # the window's end in its first cell
    for k, (p, q) in enumerate(((lo, split), (split, hi))):  # its parts in cells start, start+1
        cell = np.minimum(start + k, last - 1)
        x0, x1 = lines[cell], lines[cell + 1]
        h = x1 - x0
        weights[:, k] += ((x1 - p) ** 2 - (x1 - q) ** 2) / (2.0 * h)
        weights[:, k + 1] += ((q - x0) ** 2 - (p - x0) ** 2) / (2.0 * h)
    width = hi - lo
    with np.errstate(divide="ignore", invalid="ignore"):
        weights = np.where((width > 0)[:, None], weights / width[:, None], 0.0)
    at_end = width <= 0  # on an end line: the linear weights of its cell
    weights[at_end] = np.stack([1.0 - t, t, np.zeros_like(t)], axis=1)[at_end]
    nodes = np.stack([start, start + 1, np.minimum(start + 2, last)], axis=1)
    nodes[at_end] = np.stack([i, i + 1, np.minimum(i + 2, last)], axis=1)[at_end]
    return nodes, weights


class InterfaceMap:
    """Interpolation matrix from the base's contact nodes to the slider's, in the grid's form
    (module docstring). base: a :class:`ContactGrid`, or the base contact nodes' tangential
    coordinates to build one from (default form); slider: the slider contact nodes' tangential
    coordinates (m), (ns,) or (ns, 2); offset: X (m) along x."""

    def __init__(self, base, slider: np.ndarray, offset: float):
        grid = base if isinstance(base, ContactGrid) else ContactGrid(base)
        points = _tangential(slider).copy()
        points[:, 0] += float(offset)
        for k, lines in enumerate(grid.lines):
            lo, hi = points[:, k].min(), points[:, k].max()
            if lo < lines[0] - grid.tol or hi > lines[-1] + grid.tol:
                raise ValueError(
                    f"slider contact at offset X = {offset:.6g} m spans {AXIS_NAMES[k]} in "
                    f"[{lo:.6g}, {hi:.6g}] m, outside the base surface [{lines[0]:.6g}, "
                    f"{lines[-1]:.6g}] m")
        index, local = grid.cells(points)
        stencils = [_averaged(lines, i, t, grid.stops) if k == 0 and grid.form == "averaged"
                    else _linear(lines, i, t)
                    for k, (lines, i, t) in enumerate(zip(grid.lines, index, local))]
        corners, weights = [], []
        for combo in itertools.product(*(range(w.shape[1]) for _, w in stencils)):
            corners.append(grid.node[tuple(at[:, c] for (at, _), c in zip(stencils, combo))])
            weights.append(functools.reduce(np.multiply, [w[:, c] for (_, w), c
                                                          in zip(stencils, combo)]))
        self.offset, self.n_base = float(offset), int(grid.node.size)
        self.points = points
        self.corners = np.stack(corners, axis=1)  # (ns, stencil) base nodes around each point
        self.weights = np.stack(weights, axis=1)  # their shape-function values

    @functools.cached_property
    def P(self) -> sp.csr_matrix:
        """The interpolation matrix (slider nodes x base nodes)."""
        n, k = self.corners.shape
        return sp.csr_matrix((self.weights.ravel(), (np.repeat(np.arange(n), k),
                                                     self.corners.ravel())),
                             shape=(n, self.n_base))

    def to_slider(self, base_values: np.ndarray) -> np.ndarray:
        """Consistent map of a base nodal field onto the slider's contact nodes."""
        f = np.asarray(base_values)
        return np.sum(self.weights * f[self.corners], axis=1)

    def to_base(self, slider_loads: np.ndarray) -> np.ndarray:
        """Conservative map of slider nodal loads (N/m, W/m; N, W in 3D) onto the base's contact
        nodes: each corner's share summed in turn."""
        F = np.asarray(slider_loads)
        return functools.reduce(np.add, (np.bincount(self.corners[:, k], self.weights[:, k] * F,
                                                     self.n_base)
                                         for k in range(self.corners.shape[1])))


def surface_materials(grid: ContactGrid, mesh, materials: list) -> list:
    """The material of the base contact facet on each cell of ``grid`` (flat cell index,
    :func:`cells_of`): the facets of ``mesh``'s ``contact`` boundary, each with the material of
    its element (``materials``, one per element of ``mesh``)."""
    facets = mesh.boundaries["contact"]
    centres = mesh.p[:, mesh.facets[:, facets]].mean(axis=1).T  # (facets, dim): x, y(, z)
    cell = cells_of(grid, centres[:, [0, 2][:len(grid.lines)]])
    facet = np.full(int(np.prod([lines.size - 1 for lines in grid.lines])), -1)
    facet[cell] = np.arange(facets.size)
    if np.any(facet < 0):
        raise ValueError("base contact facets do not tile the grid of its contact nodes")
    return [materials[e] for e in mesh.f2t[0, facets[facet]]]


def material_breaks(grid: ContactGrid, cell_materials: list) -> np.ndarray:
    """The x lines (m) of ``grid`` on which the material of its cells (``cell_materials``, flat
    cell index: :func:`surface_materials`) changes along x, at any z."""
    kinds: list = []
    for m in cell_materials:
        if m not in kinds:
            kinds.append(m)
    key = np.array([kinds.index(m) for m in cell_materials]).reshape(
        [lines.size - 1 for lines in grid.lines])
    changes = key[1:] != key[:-1]  # between consecutive cells along x
    return grid.lines[0][1:-1][np.any(changes.reshape(changes.shape[0], -1), axis=1)]


def surface_grid(base: np.ndarray, form: str, mesh, materials: list) -> ContactGrid:
    """The :class:`ContactGrid` of the base contact nodes' tangential coordinates ``base`` (m)
    in ``form``, its averaging window stopped at the base's material edges along x (so a load
    the partition split for one material is not spread onto nodes of the other); ``mesh`` and
    ``materials`` (one per element) as in :func:`surface_materials`."""
    grid = ContactGrid(base, form)
    grid.break_at(material_breaks(grid, surface_materials(grid, mesh, materials)))
    return grid


def cells_of(grid: ContactGrid, centres: np.ndarray) -> np.ndarray:
    """Flat grid-cell index (row-major over the axes) of each point ``centres`` (n, axes) (m),
    e.g. the centres of the base's contact facets."""
    index, _ = grid.cells(_tangential(centres))
    shape = tuple(lines.size - 1 for lines in grid.lines)
    return np.ravel_multi_index(tuple(index), shape)


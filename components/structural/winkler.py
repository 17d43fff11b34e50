"""The reduced (fast, approximate) ``winkler`` structural kind, a drop-in for the ``fe`` kind
(:class:`components.structural.fe.StructuralComponent`): each body is an elastic (Winkler)
foundation of independent columns, in series with the penalty. It has the constructor
arguments, inputs and outputs (names, locations, shapes, units) of its FE counterpart, so the
coupling graph (``cosim/scene.py``) can create either by scenario. Exact in its own model (closed
forms, no Newton); it neglects the shear coupling between columns (see the class for where that
matters). Units: m, s, Pa, K; forces per unit depth (N/m) in 2D.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import scipy.sparse as sp

from . import friction as friction_laws
from ..discretisation.fe import element_materials
from ..discretisation.interface import InterfaceMap, surface_grid
from ..discretisation.surface import (ReducedBody, facet_under, node_average, reduced_body,
                                      surface_facets)
from ..bodies.materials import Material
from ..registry import register
from ..roles import BuildContext, check_mesh_motion
from .fe import CONTACT_KEYS, ContactStepping, contact_state, friction_direction, structural_arguments


def constrained_modulus(m: Material) -> float:
    """Oedometric (uniaxial-strain) modulus E' = E (1 - nu) / ((1 + nu)(1 - 2 nu)) (Pa)."""
    return m.E * (1.0 - m.nu) / ((1.0 + m.nu) * (1.0 - 2.0 * m.nu))


def _columns(mesh, nodes: np.ndarray) -> list[np.ndarray]:
    """For each contact node, the mesh nodes of its vertical column (same x), sorted by the
    distance from the contact node. Needs node columns under the contact nodes (the tensor
    meshes of components.bodies.geometry)."""
    x, y = mesh.p[0], mesh.p[1]
    tol = 1e-9 * float(np.ptp(x))
    order = np.argsort(x, kind="stable")
    xs = x[order]
    out = []
    for n in nodes:
        lo, hi = np.searchsorted(xs, x[n] - tol), np.searchsorted(xs, x[n] + tol, side="right")
        col = order[lo:hi]
        out.append(col[np.argsort(np.abs(y[col] - y[n]), kind="stable")])
    return out


class WinklerBody(ReducedBody):
    """One body as a bed of independent elastic columns (Winkler foundation).

    facet_compliance: per contact facet (sorted by x), the column's normal compliance per unit
    area (m/Pa), ``sum over the elements under the facet of height / E'`` (E' the constrained
    modulus): ``H/E'`` for one material, ``d/E'_glass + (H - d)/E'_copper`` under the glass strip.
    node_compliance: per contact node, the length-weighted mean of its facets' compliances.
    expansion: sparse operator from nodal ``T - T0`` (K) to each contact node's free thermal
    expansion along its column (m): ``integral of (1 + nu) alpha (T - T0) dy`` (plane strain),
    trapezoidal over the column's nodes with each segment's material.
    """

    def __init__(self, mesh, materials: list[Material], thermal: bool):
        body = reduced_body(mesh)
        super().__init__(body.mesh, body.nodes, body.weights)
        self.materials = materials
        self.height = float(np.ptp(mesh.p[1]))
        self.facet_left, self.facet_right, _ = surface_facets(mesh, materials)
        centroid = mesh.p[0, mesh.t].mean(axis=0)
        el_height = np.ptp(mesh.p[1, mesh.t], axis=0)
        el_comp = el_height / np.array([constrained_modulus(m) for m in materials])
        tol = 1e-9 * float(np.ptp(mesh.p[0]))
        order = np.argsort(centroid)
        cs = centroid[order]
        lo = np.searchsorted(cs, self.facet_left + tol)
        hi = np.searchsorted(cs, self.facet_right - tol, side="right")
        csum = np.concatenate([[0.0], np.cumsum(el_comp[order])])
        self.facet_compliance = csum[hi] - csum[lo]
        heights = np.concatenate([[0.0], np.cumsum(el_height[order])])[hi] \
            - np.concatenate([[0.0], np.cumsum(el_height[order])])[lo]
        if np.any(np.abs(heights - self.height) > 1e-6 * self.height):
            raise ValueError("Winkler foundation: the elements under a contact facet do not form a "
                             "column through the body's height (needs a tensor mesh)")
        self.node_compliance = node_average(self.facet_left, self.facet_right,
                                            self.facet_compliance, mesh.p[0, self.nodes])
        self.coef = np.array([(1.0 + m.nu) * m.alpha for m in materials])
        self.expansion = self._expansion_operator() if thermal else None

    def _expansion_operator(self) -> sp.csr_matrix:
        mesh = self.mesh
        edge_elements: dict[tuple[int, int], list[int]] = {}
        for f in range(mesh.facets.shape[1]):
            a, b = sorted(int(n) for n in mesh.facets[:, f])
            edge_elements[(a, b)] = [int(e) for e in mesh.f2t[:, f] if e >= 0]
        rows, cols, vals = [], [], []
        for i, col in enumerate(_columns(mesh, self.nodes)):
            y = mesh.p[1, col]
            if abs(np.ptp(y) - self.height) > 1e-6 * self.height:
                raise ValueError("Winkler foundation: no node column through the body's height under "
                                 f"the contact node at x = {mesh.p[0, self.nodes[i]]:.6g} m")
            for a, b, length in zip(col[:-1], col[1:], np.abs(np.diff(y))):
                elements = edge_elements.get(tuple(sorted((int(a), int(b)))))
                if not elements:
                    raise ValueError("Winkler foundation: a node column is not made of element edges")
                c = float(np.mean(self.coef[elements])) * length / 2.0
                rows += [i, i]
                cols += [int(a), int(b)]
                vals += [c, c]
        return sp.csr_matrix((vals, (rows, cols)), shape=(self.nodes.size, mesh.p.shape[1]))

    def thermal_expansion(self, T: np.ndarray | None, T0: float) -> np.ndarray:
        """Free expansion (m) of each contact node's column towards the other body."""
        if T is None or self.expansion is None:
            return np.zeros(self.nodes.size)
        return self.expansion @ (np.asarray(T, dtype=float) - T0)


@register
class WinklerStructural(ContactStepping):
    """Reduced structural component: both bodies Winkler foundations in penalty contact.

    A drop-in for :class:`components.structural.fe.StructuralComponent` (same constructor, inputs
    and outputs; ``thermal_operator_bytes`` and ``newton_tol`` are accepted and ignored: there is
    no operator and no Newton). Each body is a bed of independent columns of normal stiffness per
    area ``k = E'/H`` (``E' = E (1 - nu)/((1 + nu)(1 - 2 nu))`` the constrained modulus, H the
    body's height from the mesh; under the glass strip the two layers in series,
    ``1/k_b = d/E'_glass + (H - d)/E'_copper`` with d the y extent of the glass elements), so the
    local compliance is ``1/k_s(x) + 1/k_b(x + X)`` (the base column under the point), in series
    with the penalty ``eps_N = penalty_factor E*/l_e`` (``l_e`` the smallest slider contact node
    spacing). The pressure is then closed form, pointwise:
    ``p = <-g_0> / (1/k_s + 1/k_b + 1/eps_N)`` with the undeformed gap
    ``g_0 = Y(t) + profile(x) + y_s - y_b(x + X) + h_s + h_b(x + X) - d_s - d_b(x + X)``
    (``y``: the contact nodes' heights, which carry the recession already moved into the meshes;
    ``d``: each body's free thermal expansion along its column, ``integral of (1 + nu) alpha
    (T - T0) dy``, if ``thermal_strain``). The output ``gap`` is the deformed one,
    ``g_0 + (1/k_s + 1/k_b) p`` (= ``-p/eps_N`` where in contact), as in StructuralComponent.
    Under ``normal_load`` Y is found exactly: ``sum(w p)`` is piecewise linear and monotone in Y.

    Friction, slip speed, the base mapping (conservative ``P^T`` of the nodal forces, divided by
    the base's lumped weights) and all outputs are those of StructuralComponent.

    Neglected: the shear coupling between columns (no load spreading, no Poisson bulging), so the
    pressure is exact only for uniform loading; edges and pressure peaks of finite punches differ
    from FE. There are no displacement or stress fields: :meth:`fields` gives the reactions and
    the contact nodes' normal displacements only (no ``u_*``, no ``sigma_*``/``von_mises_*``).
    """

    role, kind, scenario_keys = "structural", "winkler", CONTACT_KEYS
    dimensions = (2,)  # columns under contact lines: the plane scene only
    supports = {"geometry.slider_shape": ("flat",), "friction.model": ("stribeck",),
                "structural.base_frame": ("lab",)}
    supports_why = {
        "structural.base_frame": "the moving block is a condensed FE body",
        "geometry.slider_shape": "a Winkler foundation's columns need a tensor mesh under the "
                                 "contact, which only the flat punch's is",
        "friction.model": "Coulomb stick and slip needs the tangential compliance of the "
                          "bodies, which a Winkler foundation does not have"}
    relation_checks = staticmethod(friction_laws.law_checks)

    @classmethod
    def from_scenario(cls, ctx: BuildContext) -> "WinklerStructural":
        return cls(**structural_arguments(ctx))

    def __init__(self, slider_mesh, base_mesh, slider_material: Material, base_material: Material,
                 base_regions: Mapping[str, Material] | None = None, **options):
        """``options``: those of every structural kind (:meth:`ContactStepping._keep_options`)."""
        self._keep_options(**options)
        self.slider = WinklerBody(slider_mesh, [slider_material] * slider_mesh.t.shape[1],
                                  self.thermal_strain)
        base_mats = element_materials(base_mesh, base_regions or {}, base_material)
        self.base = WinklerBody(base_mesh, base_mats, self.thermal_strain)
        self.outputs = self._contact_ports(slider_mesh, base_mesh, slider_material, base_material)
        self._heights = {"slider": slider_mesh.p[1, self.slider.nodes].copy(),
                         "base": base_mesh.p[1, self.base.nodes].copy()}
        self.base_grid = surface_grid(self.base_x, self.interface_form, base_mesh, base_mats)
        self._map_key = None
        self.initialize(0.0)

    # -- contract -------------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        self.t = float(t0)
        self._state = self._zero_state(self.t)

    def terminate(self) -> None:
        self._map_key = None

    # -- contact --------------------------------------------------------------------------
    def _map(self, X: float):
        """Interface map and the base column compliance (m/Pa) under every slider node at X."""
        if self._map_key != X:
            self._map_key = X
            under = facet_under(self.base.facet_left, self.slider_x + X)
            self._map_value = (InterfaceMap(self.base_grid, self.slider_x, X),
                               self.base.facet_compliance[under])
        return self._map_value

    def compliance(self, X: float) -> np.ndarray:
        """Total normal compliance (m/Pa) at each slider node at offset X: slider column, base
        column under it, penalty."""
        return self.slider.node_compliance + self._map(X)[1] + 1.0 / self.penalty

    def rigid_gap(self, X: float) -> np.ndarray:
        """Undeformed gap (m) at each slider node without the frame offset Y."""
        m = self._map(X)[0]
        Ts, Tb = (self._in["T_slider_field"], self._in["T_base_field"]) if self.thermal_strain \
            else (None, None)
        return (self.profile + self._heights["slider"] - m.to_slider(self._heights["base"])
                + self._in["h_slider"] + m.to_slider(self._in["h_base"])
                - self.slider.thermal_expansion(Ts, self.T0)
                - m.to_slider(self.base.thermal_expansion(Tb, self.T0)))

    def solve(self, t: float) -> dict[str, np.ndarray]:
        """Contact state at time t (s) for the current inputs."""
        k = self.kinematics
        X, V = k.X(t), k.V(t)
        m, c_b = self._map(X)
        c = self.slider.node_compliance + c_b + 1.0 / self.penalty
        g0 = self.rigid_gap(X)
        w = self.slider.weights
        Y = k.Y(t) if self.normal_load is None else self._offset_for_load(g0, w / c,
                                                                           self.normal_load(t))
        p = np.maximum(-(g0 + Y), 0.0) / c
        gap = g0 + Y + (self.slider.node_compliance + c_b) * p
        mu = float(friction_laws.stribeck(abs(V), **self.friction))
        sign = friction_direction(V, self.v_reg)
        return contact_state(t, k, Y, p, gap, mu, sign, w, m, self.base.weights)

    @staticmethod
    def _offset_for_load(g0: np.ndarray, s: np.ndarray, load: float) -> float:
        """Y (m) with ``sum(s <-(g0 + Y)>) = load`` (N/m): exact, since the force is piecewise
        linear and decreasing in Y (s = w/c, N/m per m)."""
        order = np.argsort(g0, kind="stable")
        r, sk = g0[order], s[order]
        S, R = np.cumsum(sk), np.cumsum(sk * r)
        if load == 0.0:
            return float(-r[0])
        Yk = -(load + R) / S  # Y if the k+1 most penetrating nodes carry the load
        ok = np.append(Yk[:-1] >= -r[1:], True)
        return float(Yk[np.argmax(ok)])

    def move_mesh(self, body: str, coords: np.ndarray) -> None:
        """ALE hook of StructuralComponent. A Winkler foundation has no mesh operators, so nothing
        is re-assembled and its stiffness stays that of the initial heights (the worn depth, µm,
        is negligible against the mm heights); only the contact nodes' heights are taken from
        ``coords``, since the master then passes as ``h_slider``/``h_base`` just the recession not
        yet in the mesh (as StructuralComponent expects): the gap sees the whole recession."""
        check_mesh_motion({"slider": self.slider.mesh, "base": self.base.mesh}, body, coords)
        target = self.body(body)
        self._heights[body] = np.asarray(coords, dtype=float)[1, target.nodes].copy()

    def _geometry(self) -> dict[str, np.ndarray]:
        """The contact nodes' heights (m) of each body, which :meth:`move_mesh` moves."""
        return {f"heights_{body}": h for body, h in self._heights.items()}

    def _rebuild(self, geometry) -> None:
        """Take the contact nodes' heights (m) of ``geometry``."""
        for body in self._heights:
            self._heights[body] = np.array(geometry[f"heights_{body}"], dtype=float)

    def fields(self) -> dict[str, np.ndarray]:
        """Fields for the last solved state: each body's total reaction (N/m, ``[x, y]``) on its
        constrained boundary (``reaction_slider``: slider top, ``reaction_base``: base bottom;
        they balance the contact forces) and the contact nodes' normal displacement (m,
        ``un_slider``: slider surface, positive = towards its top; ``un_base``: base surface,
        negative = towards its bottom).
        No displacement or stress fields: a Winkler foundation has none."""
        s = self._state
        m, c_b = self._map(s["X"][0])
        w = self.slider.weights
        Fx, Fy = s["tau"] * w, s["p"] * w
        # base displacement under the slider points, spread back conservatively onto base nodes
        lifted = m.to_base(c_b * Fy) / self.base.weights
        return {"reaction_slider": -np.array([Fx.sum(), Fy.sum()]),
                "reaction_base": np.array([Fx.sum(), Fy.sum()]),
                "un_slider": self.slider.node_compliance * s["p"], "un_base": -lifted}

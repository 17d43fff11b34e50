"""The reduced (fast, approximate) ``semi-infinite`` thermal kind, a drop-in for the ``fe`` kind
(:class:`components.thermal.fe.ThermalComponent`): each body is a 1D semi-infinite solid under
every contact node (Duhamel integral of the flux history). It has the constructor arguments,
inputs and outputs (names, locations, shapes, units) of its FE counterpart, so the coupling graph
(``cosim/scene.py``) can create either by scenario. Exact in its own model (closed forms, no
factorisation); it neglects lateral conduction (see the class for where that matters). Units: m,
s, Pa, K, W; heat rates per unit depth (W/m) in 2D.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from scipy.special import erfc

from . import partition as partition_laws
from ..contract import ComponentError, NativeComponent
from ..discretisation.fe import element_materials
from ..discretisation.interface import MAP_KEY, InterfaceMap, surface_grid
from ..discretisation.surface import (ReducedBody, facet_under, node_average, reduced_body,
                                      surface_facets)
from ..bodies.materials import Material
from ..registry import register
from ..roles import BuildContext, check_mesh_motion
from .fe import check_options as check_thermal_options
from .fe import PARTITION_KEY, frictional_loads, thermal_arguments, thermal_ports


def half_space_response(y, tau, kappa) -> np.ndarray:
    """Temperature rise times effusivity (K W s^0.5/m^2 per W/m^2, i.e. s^0.5) at depth y (m) of a
    half-space of diffusivity kappa (m^2/s) a time tau (s) after a unit flux was switched on:
    ``2 sqrt(tau/pi) exp(-y^2/(4 kappa tau)) - (y/sqrt(kappa)) erfc(y/(2 sqrt(kappa tau)))``;
    0 for tau <= 0. Divide by e = sqrt(k rho c) for kelvins per W/m^2."""
    y, tau, kappa = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (y, tau, kappa)))
    on = tau > 0
    ts = np.where(on, tau, 1.0)
    root = np.sqrt(kappa * ts)
    F = 2.0 * np.sqrt(ts / math.pi) * np.exp(-(y / (2.0 * root)) ** 2) \
        - y / np.sqrt(kappa) * erfc(y / (2.0 * root))
    return np.where(on, F, 0.0)


@register
class SemiInfiniteThermal(NativeComponent):
    """Reduced thermal component: each body a 1D semi-infinite solid under each contact node.

    A drop-in for :class:`components.thermal.fe.ThermalComponent` (same constructor, inputs and
    outputs; ``scheme`` is validated like there and otherwise ignored: the solution is a closed
    form). Under every contact node the body is a half-space conducting only into the depth (no
    lateral conduction, no finite depth: the insulated far side is not seen), heated by that
    node's flux history ``q(s)``; the surface rise is the Duhamel integral
    ``T - T0 = (1/e) sqrt(1/pi) integral_0^t q(s) / sqrt(t - s) ds``, ``e = sqrt(k rho c)``.
    The flux is piecewise constant per window (the window's end-of-window inputs, as the implicit
    FE schemes use them), so each window contributes exactly
    ``q_j 2 (sqrt(t - s_j) - sqrt(t - s_{j+1})) / (e sqrt(pi))``; a constant flux reproduces the
    half-space solution ``(2 q/k) sqrt(kappa t/pi)`` to round-off whatever the steps.

    Fluxes are formed as in ThermalComponent: ``q = mu <p> |v|`` per slider node, ``a`` from
    :mod:`components.thermal.partition` with the base material under each slider node (at ``x + X``),
    ``q_s = a q``; the base's share ``(1 - a) q`` is mapped conservatively
    (:meth:`InterfaceMap.to_base` of the nodal heat rates) and divided by the base nodes' lumped
    boundary weights (W/m^2). Each base node conducts into the material under it (glass or
    copper; a node on the glass edge into both halves of its segment at a common temperature,
    i.e. the length-weighted mean effusivity of its facets). Heat audit: ``heat_slider + heat_base =
    heat_friction`` to round-off.

    With ``fields=True`` the nodal fields are the same 1D semi-infinite solution at each node's
    depth below the contact node of its column (same x):
    ``T(y, t) - T0 = sum_j q_j / e [F(y, t - s_j) - F(y, t - s_{j+1})]`` with the constant-flux
    response F of :func:`half_space_response`. This is a 1D semi-infinite approximation: valid
    while the heated depth ``sqrt(kappa t)`` is small against the body's height (Al, 5 mm:
    t << 0.4 s) and the heated width; later the FE bodies, insulated at the far side, run hotter.

    State (for rollback): the window lengths and the per-node flux histories; consecutive windows
    with identical fluxes are merged (exact for piecewise-constant flux), and leading zero-flux
    windows are not stored. Cost per step: O(windows) per contact node, O(windows) per mesh node
    with ``fields`` (the depth response is evaluated once per distinct depth and material, then
    one product with the flux history gives every column).
    """

    role, kind, scenario_keys = "thermal", "semi-infinite", (PARTITION_KEY, MAP_KEY)
    dimensions = (2,)  # columns under contact lines: the plane scene only

    @classmethod
    def from_scenario(cls, ctx: BuildContext) -> "SemiInfiniteThermal":
        return cls(**thermal_arguments(ctx))

    def __init__(self, slider_mesh, base_mesh, slider_material: Material, base_material: Material,
                 base_regions: Mapping[str, Material] | None = None, partition: str = "eq21",
                 scheme: str = "bdf2", T0: float = 293.15, fields: bool = False,
                 interface_map: str = "linear", name: str = "thermal"):
        check_thermal_options(partition, scheme, T0)
        self.name, self.partition, self.scheme, self.T0 = name, partition, scheme, float(T0)
        self.slider_material = slider_material
        self.slider, self.base = reduced_body(slider_mesh), reduced_body(base_mesh)
        base_mats = element_materials(base_mesh, base_regions or {}, base_material)
        self._facet_left, facet_right, facet_mat = surface_facets(base_mesh, base_mats)
        self._facet_props = np.array([[m.k, m.diffusivity, m.effusivity] for m in facet_mat]).T
        self.slider_x = slider_mesh.p[0, self.slider.nodes]
        self.base_x = base_mesh.p[0, self.base.nodes]
        self.base_grid = surface_grid(self.base_x, interface_map, base_mesh, base_mats)
        self.slider_length = float(np.ptp(self.slider_x))
        s = slider_material
        self._e_s, self._kappa_s = s.effusivity, s.diffusivity
        # each base node conducts into the material under it; on a material edge its lumped
        # segment is half one, half the other at a common temperature: the length-weighted mean
        # effusivity is then exact for the surface (the diffusivity, for the depth profile, is
        # blended the same way)
        self._kappa_b, self._e_b = (node_average(self._facet_left, facet_right, prop, self.base_x)
                                    for prop in self._facet_props[1:])
        self._under_key = None
        ns, nb = self.slider_x.size, self.base_x.size
        self.inputs, self.outputs = thermal_ports(ns, nb, slider_mesh.p.shape[1],
                                                  base_mesh.p.shape[1], fields)
        self._fields = bool(fields)
        self._field_geometry = {"slider": self._depths(self.slider, np.full(ns, self._kappa_s),
                                                       np.full(ns, self._e_s)),
                                "base": self._depths(self.base, self._kappa_b, self._e_b)}
        self._in = {"p": np.zeros(ns), "mu": np.zeros(ns), "v": np.zeros(ns), "X": np.zeros(1)}
        self.initialize(0.0)

    @staticmethod
    def _depths(body: ReducedBody, kappa: np.ndarray, e: np.ndarray):
        """Per mesh node: its column (the contact node with the nearest x) and the index of its
        (depth below that contact node, diffusivity) pair among the distinct pairs; the distinct
        depths (m) and diffusivities (m^2/s); and each node's effusivity. The response depends on
        the depth and the material only, so it is evaluated once per distinct pair."""
        x, y = body.mesh.p[0], body.mesh.p[1]
        xc = x[body.nodes]
        j = np.clip(np.searchsorted(xc, x), 1, xc.size - 1)
        col = np.where(np.abs(x - xc[j - 1]) <= np.abs(x - xc[j]), j - 1, j)
        depth = np.abs(y - y[body.nodes][col])
        pairs, pair = np.unique(np.column_stack([depth, kappa[col]]), axis=0, return_inverse=True)
        return col, pair.ravel(), pairs[:, 0], pairs[:, 1], e[col]

    # -- contract -------------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        self.t = float(t0)
        ns, nb = self.slider_x.size, self.base_x.size
        self._state = {
            "t": np.array([self.t]), "dts": np.zeros(0), "qs": np.zeros((0, ns)),
            "qb": np.zeros((0, nb)), "a": np.zeros(ns), "heat": np.zeros(3),
            "Ts": np.full(ns, self.T0), "Tb": np.full(nb, self.T0), "balance": np.zeros(2),
        }
        if self._fields:
            self._state["Ts_field"] = np.full(self.slider.mesh.p.shape[1], self.T0)
            self._state["Tb_field"] = np.full(self.base.mesh.p.shape[1], self.T0)

    def do_step(self, t: float, dt: float) -> None:
        self._check_step(dt)
        s = self._state
        load_s, load_b, q_total, a = self.contact_loads()
        qs, qb = load_s / self.slider.weights, load_b / self.base.weights  # W/m^2
        dts, Qs, Qb = s["dts"], s["qs"], s["qb"]
        if dts.size and np.array_equal(qs, Qs[-1]) and np.array_equal(qb, Qb[-1]):
            dts = dts.copy()
            dts[-1] += dt  # the same flux goes on: one longer window, exactly
        elif dts.size or np.any(qs) or np.any(qb):
            dts, Qs, Qb = np.append(dts, dt), np.vstack([Qs, qs]), np.vstack([Qb, qb])
        # else: no heat so far, nothing to remember
        start = np.cumsum(dts[::-1])[::-1]  # time since each window began (s)
        end = np.append(start[1:], 0.0)  # time since it ended
        kernel = 2.0 / math.sqrt(math.pi) * dts / (np.sqrt(start) + np.sqrt(end))
        Ts = self.T0 + (kernel @ Qs) / self._e_s
        Tb = self.T0 + (kernel @ Qb) / self._e_b
        if not (np.all(np.isfinite(Ts)) and np.all(np.isfinite(Tb))):
            raise ComponentError(f"{self.name}: temperature became non-finite at t = {t + dt} s")
        before = self.stored_heat()
        new = {"t": np.array([t + dt]), "dts": dts, "qs": Qs, "qb": Qb, "a": a, "Ts": Ts, "Tb": Tb,
               "heat": np.array([load_s.sum(), load_b.sum(), q_total])}
        if self._fields:
            for key, body, Q, T_surf in (("Ts_field", "slider", Qs, Ts), ("Tb_field", "base", Qb, Tb)):
                new[key] = self._field(body, Q, start, end, T_surf)
        s.update(new)
        s["balance"] = np.subtract(self.stored_heat(), before)
        self.t = t + dt

    def _field(self, body: str, Q: np.ndarray, start: np.ndarray, end: np.ndarray,
               T_surface: np.ndarray) -> np.ndarray:
        col, pair, depth, kappa, e = self._field_geometry[body]
        rise = np.zeros(col.size)
        if start.size:
            # response at every window boundary once: window j is F(start_j) - F(end_j), with
            # end_j = start_{j+1}
            F = half_space_response(depth[None, :], np.append(start, 0.0)[:, None], kappa[None, :])
            dF = F[:-1] - F[1:]
            rise = (Q.T @ dF)[col, pair] / e  # (columns x distinct depths), picked per node
        T = self.T0 + rise
        nodes = (self.slider if body == "slider" else self.base).nodes
        T[nodes] = T_surface  # depth 0: the same value, computed without cancellation
        return T

    def get_outputs(self) -> dict[str, np.ndarray]:
        s = self._state
        return {"T_slider": s["Ts"].copy(), "T_base": s["Tb"].copy(), "a": s["a"].copy(),
                "heat_slider": s["heat"][:1].copy(), "heat_base": s["heat"][1:2].copy(),
                "heat_friction": s["heat"][2:].copy(), **(self.fields() if self._fields else {})}

    def terminate(self) -> None:
        self._under_key = None

    # -- physics --------------------------------------------------------------------------
    def partition_factor(self, v: np.ndarray, X: float) -> np.ndarray:
        """Fraction ``a`` of the flux into the slider at each slider contact node (docs/design.md
        section 2), with the base material of the surface facet under the node at ``x + X``."""
        k_b, kappa_b, e_b = self._facet_props[:, self._under(X)[1]]
        return partition_laws.factor(self.partition, v, self.slider_material, k_b, kappa_b, e_b,
                                     self.slider_length)

    def _under(self, X: float):
        if self._under_key != X:
            self._under_key = X
            self._under_value = (InterfaceMap(self.base_grid, self.slider_x, X),
                                 facet_under(self._facet_left, self.slider_x + X))
        return self._under_value

    def contact_loads(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """Nodal heat rates (W/m) into slider and base contact nodes, total frictional power (W/m),
        and a, formed as ThermalComponent forms them."""
        p, mu, v, X = (self._in[k] for k in ("p", "mu", "v", "X"))
        a = self.partition_factor(v, X[0])
        return (*frictional_loads(p, mu, v, a, self.slider.weights, self._under(X[0])[0]), a)

    def stored_heat(self) -> tuple[float, float]:
        """Heat stored above T0 in slider and base (J/m): a half-space keeps all it received."""
        s = self._state
        return (float(s["dts"] @ (s["qs"] @ self.slider.weights)),
                float(s["dts"] @ (s["qb"] @ self.base.weights)))

    def heat_balance(self) -> dict[str, float]:
        """The heat account of the last step (J/m): the change of :meth:`stored_heat` of each body
        (a half-space keeps what it receives, so this is the step's nodal heat, by construction),
        nothing lost, no mesh term (the closed form has no mesh operator)."""
        stored_s, stored_b = (float(x) for x in self._state["balance"])
        return {"stored_slider": stored_s, "stored_base": stored_b, "lost": 0.0, "mesh": 0.0}

    def move_mesh(self, body: str, coords: np.ndarray, displacement: np.ndarray | None = None) -> None:
        """ALE hook of ThermalComponent, here a validating no-op: the half-space solution has no
        mesh operator and lives in the frame of the (receding) surface, and the recession speed
        (nm/s to µm/s) is negligible against conduction (Péclet number ~ 1e-6), so neither the
        new positions nor the mesh velocity change it. Field depths stay those of the initial mesh
        (the worn depth, µm, is far below the heated depth)."""
        check_mesh_motion({"slider": self.slider.mesh, "base": self.base.mesh}, body, coords,
                          displacement)

    def fields(self) -> dict[str, np.ndarray]:
        """Nodal temperatures (K) of the last step: the 1D semi-infinite solution at each node's
        depth (see the class docstring), computed now if the run does not keep them."""
        s = self._state
        if self._fields:
            return {"T_slider_field": s["Ts_field"].copy(), "T_base_field": s["Tb_field"].copy()}
        start = np.cumsum(s["dts"][::-1])[::-1]
        end = np.append(start[1:], 0.0)
        return {"T_slider_field": self._field("slider", s["qs"], start, end, s["Ts"]),
                "T_base_field": self._field("base", s["qb"], start, end, s["Tb"])}

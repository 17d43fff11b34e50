"""Thermal component: transient heat conduction in slider and base (paper Eq. 17).

Each body solves ``rho c dT/dt = div(k grad T)`` on its own mesh with linear
elements (quadrilaterals in 2D, hexahedra in 3D: :mod:`components.discretisation.space`), insulated everywhere
(in 3D the symmetry plane z = 0 too) except on the faces that convect to an ambient temperature or
are held at one (:mod:`components.thermal.heat_boundary`) and on the contact surface, where it receives
its share of the frictional flux ``q = mu p |v|`` (Eq. 19) split by the
partition factor ``a`` (Eqs. 20-21): ``q_s = a q`` into the slider,
``q_b = (1 - a) q`` into the base. The master supplies ``p, mu, v`` on the
slider's contact nodes and the sliding offset ``X``; ``a`` is evaluated per
slider node with the base material under it at ``x + X`` (and z in 3D: glass or copper), and
the base's share is mapped onto the base's contact nodes conservatively (the transpose of the
linear, in 3D bilinear, interpolation of :mod:`components.discretisation.interface`), so
``Q_s + Q_b = integral of mu p |v|`` to round-off.

Time schemes: ``implicit-euler`` (order 1) and ``bdf2`` (order 2, variable
step, started by one implicit-Euler step). BDF2 restarts with one implicit-Euler step at a
window that starts where ``restart(t)`` is true (from the scenario: the sliding speed jumps there,
:meth:`components.bodies.kinematics.Kinematics.speed_jumps`, so the frictional flux and dT/dt jump and
the two-step history across the jump would cost O(dt) in the temperature; issue 19). The operator ``c0 M + dt K`` is
factorised once per mesh and step size and reused (a small cache serves the
step cuts of the master). Inputs set before ``do_step`` are the end-of-window
values (both schemes are implicit).

ALE hook: ``move_mesh`` puts a body on new node positions, reached by a nodal displacement
``d`` since the mesh it was on (the wear front's jump at a re-assembly). The next step carries
the field along that motion: it solves the non-conservative ALE form
``M dT/dt - C(w) T + K T = F`` with the mesh velocity ``w = d / dt`` of that step,
``C_ij = integral of rho c (w . grad phi_j) phi_i``; the steps after it are on a mesh at rest
until the next ``move_mesh``. Whether the next step carries is part of the rolled-back state, so
a retried window carries again.

Material flow: the rotating body of a continuous motion carries its heat with its material
through its mesh (``flows``; the stabilised ``rho c (w . grad T)`` and the weak inflow of
:mod:`components.thermal.advection`), and its step account adds the heat advected in and out.

Heat account (:meth:`ThermalComponent.heat_balance`): each step's change of stored heat in the
scheme's own discrete form, ``1^T M (c0 (T_{n+1} - T0) + c1 (T_n - T0) + c2 (T_{n-1} - T0))``
with the weights of :func:`time_weights` (implicit Euler ``(1, -1, 0)``; variable-step BDF2
``((1 + 2 om)/(1 + om), -(1 + om), om^2/(1 + om))``, ``om = dt/dt_prev``), the weights the step
itself solves with; at a constant step its sum telescopes to the stored energy
``(3 E_n - E_{n-1})/2`` of docs/design.md section 6), and the heat the ALE term brings in,
``dt 1^T C(w) T_{n+1}`` on the step that carries, and the heat lost through the convection and
held faces (``lost``, :mod:`components.thermal.heat_boundary`). Since ``K`` has zero row sums,
``stored = dt (Q_s + Q_b) + mesh - lost`` holds to round-off; a flux that is not applied, a
boundary that leaks unaccounted or a wrong solve breaks it. It takes every term on the mesh
the step was solved on: the heat that a re-assembly on the worn mesh removes with the worn layer
shows as a step in :meth:`stored_heat`, not in the balance.

Units: T in K, q in W/m^2, heat rates per unit depth in W/m (2D; in 3D the modelled body's totals
in W, stored heat in J). Operators are factorised by SuperLU in 2D and by ``solver.sparse``
in 3D (PARDISO by default).
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from typing import Callable, Mapping

import numpy as np
import scipy.sparse as sp

from . import partition as partition_laws
from ..contract import ComponentError, NativeComponent, Port
from .advection import ADVECTION_KEYS, Advection, MaterialFlow, flow_of, mirror_nodes
from .heat_boundary import BOUNDARY_KEYS, HeatBoundary, boundary_of
from ..discretisation.fe import (Factorization, boundary_weights, contact_nodes, element_field, element_materials,
                 scalar_basis)
from ..discretisation.interface import (MAP_KEY, InterfaceMap, cells_of, scene_map_form,
                                        surface_grid, surface_materials)
from ..discretisation.solvers import GeneralLUFactorization
from ..keys import Key
from ..bodies.kinematics import kinematics_from_scenario
from ..bodies.materials import Material
from ..registry import register
from ..roles import BuildContext, check_mesh_motion
from ..discretisation.space import SOLVER_KEY, space_of, tangential_coordinates

SCHEMES = ("implicit-euler", "bdf2")


def check_options(partition: str, scheme: str, T0: float) -> None:
    """Refuse an unknown partition law or time scheme, or a non-positive T0 (K)."""
    if partition not in partition_laws.LAWS:
        raise ValueError(f"partition {partition!r}; expected one of {partition_laws.LAWS}")
    if scheme not in SCHEMES:
        raise ValueError(f"thermal scheme {scheme!r}; expected one of {SCHEMES}")
    if not T0 > 0:
        raise ValueError(f"initial temperature T0 = {T0} K must be > 0")


def frictional_loads(p, mu, v, a, weights: np.ndarray, imap: InterfaceMap):
    """Nodal heat rates (W/m) from ``q = mu p |v|`` on the slider's contact nodes (lumped
    ``weights``, m) split by ``a``: into the slider's nodes, into the base's (mapped
    conservatively by ``imap``), and their total (the frictional power, W/m)."""
    power = weights * mu * np.maximum(p, 0.0) * np.abs(v)
    to_slider = a * power
    return to_slider, imap.to_base(power - to_slider), float(power.sum())


def thermal_ports(ns: int, nb: int, n_slider: int, n_base: int, fields: bool):
    """Inputs and outputs of a thermal component: ``ns``/``nb`` contact nodes, ``n_slider``/
    ``n_base`` mesh nodes (the full fields, with ``fields``)."""
    inputs = (
        Port("p", "slider.contact", (ns,), "Pa", "contact pressure"),
        Port("mu", "slider.contact", (ns,), "1", "friction coefficient"),
        Port("v", "slider.contact", (ns,), "m/s", "slip speed (sign ignored)"),
        Port("X", "slider", (1,), "m", "offset of the slider frame along the base"),
    )
    outputs = [
        Port("T_slider", "slider.contact", (ns,), "K", "slider contact temperature"),
        Port("T_base", "base.contact", (nb,), "K", "base contact temperature"),
        Port("a", "slider.contact", (ns,), "1", "fraction of the flux into the slider"),
        Port("heat_slider", "slider", (1,), "W/m", "heat rate into the slider"),
        Port("heat_base", "base", (1,), "W/m", "heat rate into the base"),
        Port("heat_friction", "interface", (1,), "W/m", "frictional power integral of mu p |v|"),
    ]
    if fields:
        outputs += [Port("T_slider_field", "slider.nodes", (n_slider,), "K"),
                    Port("T_base_field", "base.nodes", (n_base,), "K")]
    return inputs, tuple(outputs)


#: the key every thermal kind reads (:func:`thermal_arguments`)
PARTITION_KEY = Key("partition.law", str, partition_laws.LAWS[0], "",
                    "heat partition law (Eq. 21 is the paper's)", choices=partition_laws.LAWS)


def thermal_arguments(ctx: BuildContext) -> dict:
    """Constructor arguments every thermal kind takes from the scenario (``from_scenario``):
    meshes, materials, ``partition.law``, ``contact.interface_map``, T0, and the nodal field
    outputs when the structural component takes the thermal strain."""
    return dict(slider_mesh=ctx.meshes["slider"], base_mesh=ctx.meshes["base"],
                slider_material=ctx.materials["slider"], base_material=ctx.materials["base"],
                base_regions=dict(ctx.base_regions), partition=ctx.scenario.get("partition.law"),
                interface_map=scene_map_form(ctx.scenario.get), T0=ctx.T0,
                fields=ctx.thermal_strain)


def time_weights(dt: float, dt_prev: float, bdf2: bool) -> tuple[float, float, float]:
    """(c0, c1, c2) with ``dt dT/dt ~ c0 T_{n+1} + c1 T_n + c2 T_{n-1}``: implicit Euler
    (1, -1, 0), variable-step BDF2 ((1 + 2 om)/(1 + om), -(1 + om), om^2/(1 + om)), om = dt/dt_prev
    (s/s). They sum to 0."""
    if not bdf2:
        return 1.0, -1.0, 0.0
    om = dt / dt_prev
    return (1.0 + 2.0 * om) / (1.0 + om), -(1.0 + om), om * om / (1.0 + om)


class HeatBody:
    """Linear conduction ``M dT/dt + (K + H - C) T = F`` on one body; F on the contact nodes
    and the convection faces, held faces fixed.

    materials: one Material per element. solver, general_solver: ``A -> factorisation`` of the
    symmetric operators and of the ALE step's non-symmetric one (:mod:`components.discretisation.solvers`;
    default: those of the mesh's space, :mod:`components.discretisation.space`; a flowing body
    always takes the pivoting SuperLU: its operator is not symmetric).
    conditions: the body's convection and held faces (:class:`HeatBoundary`; None: insulated).
    flow: the rigid flow of the body's material through the mesh (a rotating body in the
    contact's frame, :mod:`components.thermal.advection`; None: at rest), which adds the
    stabilised ``rho c (w . grad T)`` and the weak inflow condition.
    """

    def __init__(self, mesh, materials: list[Material], boundary: str = "contact",
                 solver=None, conditions: HeatBoundary | None = None,
                 flow: MaterialFlow | None = None, general_solver=None):
        self.mesh, self.materials = mesh, materials
        self.solver = (GeneralLUFactorization if flow is not None  # advection: not symmetric
                       else space_of(mesh).solver if solver is None else solver)
        self.general_solver = (self.solver if flow is not None else space_of(mesh).general_solver
                               if general_solver is None else general_solver)
        self.conditions = HeatBoundary() if conditions is None else conditions
        self.flow = flow
        every = np.arange(mesh.p.shape[1])
        self.mirror = (None if flow is None else every if flow.inflow == "held"
                       else mirror_nodes(mesh.p, every))
        self.nodes, self.boundary = contact_nodes(mesh, boundary), boundary
        self._cache: OrderedDict[tuple[float, float], Factorization] = OrderedDict()
        self.assemble(mesh.p, None)

    def assemble(self, coords: np.ndarray, displacement: np.ndarray | None) -> None:
        """(Re)assemble M and K on ``coords`` (m), and with ``displacement`` (m, nodal: how far the
        nodes moved to get there) the ALE term ``C`` of that motion, which a step with ``carry``
        applies once (the mesh velocity ``w = displacement / dt`` over that step)."""
        from skfem import BilinearForm
        from skfem.helpers import dot, grad

        mesh = dataclasses.replace(self.mesh, doflocs=np.asarray(coords, dtype=float))
        self.mesh = mesh
        self.displacement = None if displacement is None else np.array(displacement, dtype=float)
        basis = scalar_basis(mesh)
        k = element_field(basis, self.materials, lambda m: m.k)
        rho_c = element_field(basis, self.materials, lambda m: m.rho * m.c)
        self.K = BilinearForm(lambda u, v, w: w.k * dot(grad(u), grad(v))).assemble(basis, k=k)
        self.M = BilinearForm(lambda u, v, w: w.rc * u * v).assemble(basis, rc=rho_c)
        self.heat_capacity = np.asarray(self.M.sum(axis=0)).ravel()  # 1^T M: J/(m K) per node
        if displacement is not None:
            dim = mesh.p.shape[0]
            comps = {f"d{i}": basis.interpolate(np.asarray(displacement[i], dtype=float))
                     for i in range(dim)}

            def convection(u, v, w):
                return w.rc * sum(w[f"d{i}"] * u.grad[i] for i in range(dim)) * v

            self.C = BilinearForm(convection).assemble(basis, rc=rho_c, **comps)  # J/K per dt
        else:
            self.C = None
        self.advection = (None if self.flow is None
                          else Advection(mesh, self.materials, self.flow, self.mirror))
        self.weights = boundary_weights(mesh, self.nodes, self.boundary)
        self.H = self.conditions.robin(mesh)  # W/K: the convection faces (None: insulated)
        self.held, self.T_held = self.conditions.held_values(mesh)
        self.free = np.setdiff1d(np.arange(mesh.p.shape[1]), self.held)
        self._cache.clear()

    @property
    def mass(self):
        """The mass the time derivative is tested with (J/K): ``M``, plus the SUPG term ``Ms``
        of a flowing body (:mod:`components.thermal.advection`; it adds no heat, ``1^T Ms =
        0``)."""
        return self.M if self.advection is None else self.M + self.advection.Ms

    def operator(self, c0: float, dt: float, carry: bool = False) -> tuple:
        """``A = c0 M + dt (K + H)`` (``- C`` with ``carry``: the step that carries the field
        along the last mesh motion; with a material flow ``c0 Ms + dt (C_w + B)`` besides), its
        block of free rows and held columns (None: none held), and the factorisation of its free
        block (the nodes not held), cached per (c0, dt, carry)."""
        carry = carry and self.C is not None
        key = (round(c0, 12), dt, carry)
        if key not in self._cache:
            A = c0 * self.mass + dt * (self.K if self.H is None else self.K + self.H)
            if self.advection is not None:
                A = A + dt * (self.advection.C + self.advection.B)
            A = sp.csr_matrix(A - self.C if carry else A)
            factor = self.general_solver if carry else self.solver  # - C: not symmetric
            if self.held.size == 0:
                self._cache[key] = A, None, factor(sp.csc_matrix(A))
            else:
                rows = A[self.free]
                self._cache[key] = (A, rows[:, self.held],
                                    factor(sp.csc_matrix(rows[:, self.free])))
            while len(self._cache) > 4:
                self._cache.popitem(last=False)
        self._cache.move_to_end(key)
        return self._cache[key]

    def step(self, T: np.ndarray, T_prev: np.ndarray | None, dt: float, dt_prev: float,
             contact_load: np.ndarray, carry: bool = False) -> tuple[np.ndarray, float]:
        """Temperature after one step of ``dt`` (s), and the heat lost over it through the
        convection and held faces (J/m in 2D, J in 3D; :mod:`components.thermal.heat_boundary`).

        T_prev None ⇒ implicit Euler, else variable-step BDF2 with ratio dt/dt_prev.
        contact_load: nodal heat rate into the contact nodes (W/m in 2D). carry: this step
        solves the ALE form with the mesh motion of the last :meth:`assemble`. A flowing body
        takes its inflow temperature from ``T`` (:mod:`components.thermal.advection`).
        """
        c0, c1, c2 = time_weights(dt, dt_prev, T_prev is not None)
        hist = T if T_prev is None else (-c1) * T - c2 * T_prev
        rhs = self.mass @ hist
        rhs[self.nodes] += dt * contact_load
        if self.advection is not None:
            rhs += dt * (self.advection.B @ self.advection.inflow(T))
        if self.H is not None:
            rhs += dt * self.conditions.T_ambient * np.asarray(self.H.sum(axis=1)).ravel()
        A, coupling, factor = self.operator(c0, dt, carry)
        if self.held.size == 0:
            T_new, lost = factor.solve(rhs), 0.0
        else:
            T_new = np.empty_like(rhs)
            T_new[self.held] = self.T_held
            T_new[self.free] = factor.solve(rhs[self.free] - coupling @ self.T_held)
            lost = -float(np.sum(A[self.held] @ T_new - rhs[self.held]))  # drawn by held faces
        if self.H is not None:
            lost += dt * float(np.sum(self.H @ (T_new - self.conditions.T_ambient)))
        return T_new, lost

    def stored_heat(self, T: np.ndarray, T0: float) -> float:
        """Heat stored above T0: integral of rho c (T - T0) (J/m in 2D)."""
        return float(self.heat_capacity @ (T - T0))

    def step_heat(self, T_new: np.ndarray, T: np.ndarray, T_prev: np.ndarray | None, dt: float,
                  dt_prev: float, T0: float, carry: bool = False) -> tuple[float, ...]:
        """The heat account of the step ``T -> T_new`` (J/m in 2D) that :meth:`step` made with
        the same arguments: the change of stored heat in the scheme's discrete form (implicit
        Euler if ``T_prev`` is None, else variable-step BDF2), the heat the ALE mesh-velocity
        term brought in (``1^T C T_new`` on the step that carries the field, else 0), and the
        heat a material flow advected in and out (above T0; 0 without one)."""
        if T_prev is None:
            change = T_new - T
        else:
            c0, c1, c2 = time_weights(dt, dt_prev, True)
            change = c0 * (T_new - T0) + c1 * (T - T0) + c2 * (T_prev - T0)
        mesh = float(np.sum(self.C @ T_new)) if carry and self.C is not None else 0.0
        advected = (0.0, 0.0) if self.advection is None else self.advection.heat(T_new, T, dt, T0)
        return float(self.heat_capacity @ change), mesh, *advected


@register
class ThermalComponent(NativeComponent):
    """Both bodies' conduction, coupled through the partitioned frictional flux.

    slider_mesh, base_mesh: meshes with a ``contact`` boundary (geometry.build_meshes).
    base_regions: subdomain name -> Material (e.g. ``{"glass": SODA_LIME_GLASS}``); the rest of
    the base is ``base_material``. partition: ``eq21`` | ``blok-jaeger`` | ``effusivity``.
    fields: also output the full nodal fields ``T_slider_field``, ``T_base_field``.
    conditions: body -> its convection and held faces (:class:`HeatBoundary`; a body not named
    is insulated). interface_map: the form of the map between the contact nodes
    (:data:`components.discretisation.interface.MAP_FORMS`). restart: t (s) -> whether a step starting at t restarts BDF2 with implicit
    Euler (default: none but the first). flows: body -> the flow of its material through its
    mesh (the rotating body of a continuous motion, :mod:`components.thermal.advection`; a body
    not named is at rest).
    solver_method (3D): ``auto`` | ``pardiso`` | ``superlu``; 2D always factorises with
    SuperLU. In 3D the heat rates are the modelled body's totals (W).
    """

    role, kind = "thermal", "fe"
    dimensions = (2, 3)
    scenario_keys = (PARTITION_KEY, MAP_KEY, Key("thermal.scheme", str, "bdf2", "",
                                        "fe: time integrator of heat conduction", choices=SCHEMES),
                     SOLVER_KEY, *BOUNDARY_KEYS, *ADVECTION_KEYS)

    @classmethod
    def from_scenario(cls, ctx: BuildContext) -> "ThermalComponent":
        g = ctx.scenario.get
        return cls(**thermal_arguments(ctx), scheme=g("thermal.scheme"),
                   solver_method=g("solver.sparse"),
                   conditions={body: boundary_of(g, body) for body in ("slider", "base")},
                   restart=kinematics_from_scenario(g).speed_jumps,
                   flows={body: flow_of(g, body, ctx.meshes[body]) for body in ("slider", "base")})

    def __init__(self, slider_mesh, base_mesh, slider_material: Material, base_material: Material,
                 base_regions: Mapping[str, Material] | None = None, partition: str = "eq21",
                 scheme: str = "bdf2", T0: float = 293.15, fields: bool = False,
                 interface_map: str = "linear", solver_method: str = "auto",
                 name: str = "thermal",
                 conditions: Mapping[str, HeatBoundary] | None = None,
                 restart: Callable[[float], bool] | None = None,
                 flows: Mapping[str, MaterialFlow | None] | None = None):
        check_options(partition, scheme, T0)
        self._restart = restart or (lambda t: False)
        self.conditions = dict(conditions or {})
        self.flows = dict(flows or {})
        self.name, self.partition, self.scheme, self.T0 = name, partition, scheme, float(T0)
        self.space = space_of(slider_mesh, solver_method)
        self.slider_material = slider_material
        self.slider = self.make_body("slider", slider_mesh,
                                     [slider_material] * slider_mesh.t.shape[1])
        base_mats = element_materials(base_mesh, base_regions or {}, base_material)
        self.base = self.make_body("base", base_mesh, base_mats)
        along = {b: tangential_coordinates(self.space, mesh.p[:, body.nodes].T)
                 for b, mesh, body in (("slider", slider_mesh, self.slider),
                                       ("base", base_mesh, self.base))}
        self.slider_tangential = along["slider"]
        self.base_grid = surface_grid(along["base"], interface_map, base_mesh, base_mats)
        surface = surface_materials(self.base_grid, base_mesh, base_mats)
        self._surface_props = np.array([[m.k, m.diffusivity, m.effusivity] for m in surface]).T
        self._under_key = None
        xs = slider_mesh.p[0, self.slider.nodes]
        self.slider_x, self.base_x = xs, base_mesh.p[0, self.base.nodes]
        self.slider_length = float(np.ptp(xs))
        ns, nb = xs.size, self.base_x.size
        self.inputs, outputs = thermal_ports(ns, nb, slider_mesh.p.shape[1],
                                             base_mesh.p.shape[1], fields)
        self.outputs = self.space.totals(outputs)
        self._in = {"p": np.zeros(ns), "mu": np.zeros(ns), "v": np.zeros(ns), "X": np.zeros(1)}
        self.initialize(0.0)

    # -- contract -------------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        self.t = float(t0)
        self._state = {
            "Ts": np.full(self.slider.mesh.p.shape[1], self.T0),
            "Tb": np.full(self.base.mesh.p.shape[1], self.T0),
            "Ts_prev": np.zeros(0), "Tb_prev": np.zeros(0), "dt_prev": np.zeros(1),
            "t": np.array([self.t]), "a": np.zeros(self.slider_x.size), "heat": np.zeros(3),
            "balance": np.zeros(6), "carry": np.zeros(2),
        }

    def do_step(self, t: float, dt: float) -> None:
        self._check_step(dt)
        s = self._state
        load_s, load_b, q_total, a = self.contact_loads()
        bdf2 = self.scheme == "bdf2" and s["Ts_prev"].size > 0 and not self._restart(float(t))
        carry_s, carry_b = (bool(c) for c in s["carry"])
        prev_s, prev_b = (s["Ts_prev"], s["Tb_prev"]) if bdf2 else (None, None)
        Ts, lost_s = self.slider.step(s["Ts"], prev_s, dt, s["dt_prev"][0], load_s, carry_s)
        Tb, lost_b = self.base.step(s["Tb"], prev_b, dt, s["dt_prev"][0], load_b, carry_b)
        if not (np.all(np.isfinite(Ts)) and np.all(np.isfinite(Tb))):
            raise ComponentError(f"{self.name}: temperature became non-finite at t = {t + dt} s")
        stored_s, mesh_s, in_s, out_s = self.slider.step_heat(
            Ts, s["Ts"], prev_s, dt, s["dt_prev"][0], self.T0, carry_s)
        stored_b, mesh_b, in_b, out_b = self.base.step_heat(
            Tb, s["Tb"], prev_b, dt, s["dt_prev"][0], self.T0, carry_b)
        s.update(Ts_prev=s["Ts"], Tb_prev=s["Tb"], Ts=Ts, Tb=Tb, dt_prev=np.array([dt]),
                 t=np.array([t + dt]), a=a, heat=np.array([load_s.sum(), load_b.sum(), q_total]),
                 balance=np.array([stored_s, stored_b, mesh_s + mesh_b, lost_s + lost_b,
                                  in_s + in_b, out_s + out_b]),
                 carry=np.zeros(2))
        self.t = t + dt

    def get_outputs(self) -> dict[str, np.ndarray]:
        s = self._state
        fields = any(p.name == "T_slider_field" for p in self.outputs)
        return {"T_slider": s["Ts"][self.slider.nodes], "T_base": s["Tb"][self.base.nodes],
                "a": s["a"].copy(), "heat_slider": s["heat"][:1].copy(),
                "heat_base": s["heat"][1:2].copy(), "heat_friction": s["heat"][2:].copy(),
                **(self.fields() if fields else {})}

    def terminate(self) -> None:
        self.slider._cache.clear()
        self.base._cache.clear()

    # -- physics --------------------------------------------------------------------------
    def partition_factor(self, v: np.ndarray, X: float) -> np.ndarray:
        """Fraction ``a`` of the flux into the slider at each slider contact node
        (docs/design.md section 2)."""
        k_b, kappa_b, e_b = self._surface_props[:, self._under(X)[1]]
        return partition_laws.factor(self.partition, v, self.slider_material, k_b, kappa_b, e_b,
                                     self.slider_length)

    def _under(self, X: float) -> tuple[InterfaceMap, np.ndarray]:
        """Interface map and base surface facet under every slider node at offset X (cached)."""
        if self._under_key != X:
            self._under_key = X
            self._under_value = (self.interface_map(X), self.facets_under(X))
        return self._under_value

    # -- the bodies and the contact surface ----------------------------------------------
    def make_body(self, body: str, mesh, materials: list[Material]) -> HeatBody:
        """One body's conduction model with its boundary conditions, factorised by the space's
        solver."""
        return HeatBody(mesh, materials, solver=self.space.solver,
                        conditions=self.conditions.get(body), flow=self.flows.get(body),
                        general_solver=self.space.general_solver)

    def interface_map(self, X: float) -> InterfaceMap:
        """Map between the slider's and the base's contact nodes at offset X (m)."""
        return InterfaceMap(self.base_grid, self.slider_tangential, X)

    def facets_under(self, X: float) -> np.ndarray:
        """Index of the base contact facet (its grid cell) under each slider contact node at
        offset X (m)."""
        points = self.slider_tangential.copy()
        points[:, 0] += X
        return cells_of(self.base_grid, points)

    def contact_loads(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """Nodal heat rates (W/m) into slider and base contact nodes, total frictional power (W/m),
        and a."""
        p, mu, v, X = (self._in[k] for k in ("p", "mu", "v", "X"))
        a = self.partition_factor(v, X[0])
        return (*frictional_loads(p, mu, v, a, self.slider.weights, self._under(X[0])[0]), a)

    def stored_heat(self) -> tuple[float, float]:
        """Heat stored above T0 in slider and base (J/m): integral of rho c (T - T0) on the mesh
        each body is on now."""
        s = self._state
        return self.slider.stored_heat(s["Ts"], self.T0), self.base.stored_heat(s["Tb"], self.T0)

    def heat_balance(self) -> dict[str, float]:
        """The heat account of the last step (J/m), in the time scheme's discrete form (see the
        module docstring): ``stored_slider``, ``stored_base``, ``lost`` (through the convection
        and held faces of both bodies, :mod:`components.thermal.heat_boundary`), ``mesh`` (brought in
        by the ALE mesh-velocity term), ``advected_in`` and ``advected_out`` (carried in and out
        by the rotating body's material flow above T0, :mod:`components.thermal.advection`)."""
        stored_s, stored_b, mesh, lost, into, out = (float(x) for x in self._state["balance"])
        return {"stored_slider": stored_s, "stored_base": stored_b, "lost": lost, "mesh": mesh,
                "advected_in": into, "advected_out": out}

    def move_mesh(self, body: str, coords: np.ndarray,
                  displacement: np.ndarray | None = None) -> None:
        """ALE hook: put ``body`` (``slider``/``base``) on node positions ``coords`` (m), reached
        by the nodal ``displacement`` (m); the next step carries the field along it (module
        docstring). Operators are re-assembled and re-factorised on the next step."""
        check_mesh_motion({"slider": self.slider.mesh, "base": self.base.mesh}, body, coords,
                          displacement)
        (self.slider if body == "slider" else self.base).assemble(coords, displacement)
        carry = self._state["carry"].copy()
        carry[("slider", "base").index(body)] = float(displacement is not None)
        self._state["carry"] = carry

    def _geometry(self) -> dict[str, np.ndarray]:
        """Each body's present node coordinates (m) and the displacement (m) of its last
        :meth:`move_mesh`, which the next step may still carry the field along."""
        out = {}
        for name in ("slider", "base"):
            body = getattr(self, name)
            out[f"coords_{name}"] = body.mesh.p
            if body.displacement is not None:
                out[f"displacement_{name}"] = body.displacement
        return out

    def _rebuild(self, geometry) -> None:
        """Re-assemble each body moved (or moved with a displacement) in ``geometry``."""
        for name in ("slider", "base"):
            body, coords = getattr(self, name), geometry[f"coords_{name}"]
            displacement = geometry.get(f"displacement_{name}")
            if displacement is not None or not np.array_equal(body.mesh.p, coords):
                check_mesh_motion({name: body.mesh}, name, coords, displacement)
                body.assemble(coords, displacement)

    def fields(self) -> dict[str, np.ndarray]:
        """Nodal temperatures (K) of the last step: ``T_slider_field``, ``T_base_field``."""
        return {"T_slider_field": self._state["Ts"].copy(), "T_base_field": self._state["Tb"].copy()}


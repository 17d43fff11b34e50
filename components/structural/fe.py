"""Structural component: thermoelastic slider and base with penalty contact and Stribeck friction.

Each body solves small-strain ``div sigma = 0``, ``sigma = C:eps - beta (T - T0) I``,
``beta = E alpha / (1 - 2 nu)`` (paper Eqs. 15-16) with linear elements on its own mesh,
plane strain on quadrilaterals in 2D or trilinear hexahedra in 3D (the half model: ``u_z = 0``
on the symmetry plane z = 0, the outer z faces free or, with ``structural.side_faces =
"plane-strain"``, held at ``u_z = 0``); the discretisation is the mesh's
(:mod:`components.discretisation.space`). The base's bottom is fixed; the slider's top
is fixed *in the slider frame*, which moves rigidly: vertically by ``Y(t)``
(approach, then press) and along the base by ``X(t)`` (reciprocation), see
:class:`Kinematics`. Sliding (mm) is large against deformation (µm), so
the contact search maps the slider's contact node at ``x`` (and z in 3D) to the base surface
at ``x + X(t)`` (:mod:`components.discretisation.interface`: linear in 2D, bilinear in 3D).
With ``structural.base_frame = "slider"`` the base is solved as a block moving with the slider,
at offset 0, and only its ports stay on the lab-frame mesh at X(t)
(:mod:`components.structural.moving_block`).

Contact (docs/design.md section 2): penalty ``p = eps_N <-g>`` at the slider's
contact nodes with the gap
``g = Y + g0(x) + h_s + h_b(x + X) + u_y^s - u_y^b(x + X)``,
so both recessions open the gap (the part of them already moved into the
meshes by ALE enters through the contact nodes' heights); friction ``tau = -s mu(|V|) p`` on the slider
(``s``: the sign of the sliding speed ``V = dX/dt``, regularised for
``|V| < v_reg`` by :func:`friction_direction`) and the opposite on the base; on a rotating disc
(pin-on-disc in 3D) each node slides at its own ``omega x r`` and its traction has x and z
components along ``-(R_t + z, -x) / |r|`` (:meth:`StructuralComponent._contact_operator`).

Solution on the interface: each body's stiffness is factorised once per mesh
and condensed onto its contact DOFs (compliance by multi-RHS back-solves of
the one factorisation, in blocks in 3D, using symmetry to load the normal DOFs only). A step
then costs one back-solve per body for the thermal load and a small dense
semi-smooth Newton solve for ``p``. Displacement and von Mises fields are
reconstructed only on request (:meth:`StructuralComponent.fields`).

Units: m, Pa, N/m (forces per unit depth in 2D; in 3D N, the modelled body's totals), K, s.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Mapping

import numpy as np
import scipy.sparse as sp

from . import friction as friction_laws
from ..contract import ComponentError, NativeComponent, Port
from .moving_block import BASE_FRAME_KEY, TRACK_KEY, ContactSurface, block_mesh, frame_checks
from .coulomb import InterfaceOperator, StickSlip, StickSlipError, plastic_slip, solve_stick_slip
from ..discretisation.fe import boundary_weights, contact_nodes, element_materials
from ..discretisation.interface import (MAP_KEY, ContactGrid, InterfaceMap, scene_map_form,
                                        surface_grid)
from ..discretisation.mirror import mirror_nodes
from ..bodies.kinematics import Kinematics, kinematics_from_scenario, load_function, normal_load_from_scenario
from ..keys import COEFFICIENT, PENALTY, Key
from ..bodies.materials import Material, effective_modulus
from ..registry import register
from ..roles import BuildContext, TwoBodies, check_mesh_motion
from ..discretisation.space import SIDE_FACES_KEY, SOLVER_KEY, space_of, tangential_coordinates


FRICTION_MODELS = ("stribeck", "coulomb")
#: memory budget (bytes) of the Coulomb interface operators kept per sliding offset X with their
#: factorisations (:meth:`StructuralComponent._coulomb_operator`; a fretting stroke meets the
#: same few offsets every cycle: 21 at 40 windows a cycle); the least recently used are dropped
#: when a new one is built. 256 MB: the 3D McColl half model's (4 MB an operator, with its
#: factors up to 11 MB) fit, where 48 MB rebuilt one every window (docs/tribometers.md)
OPERATOR_CACHE_BYTES = 256e6


def friction_direction(V: float, v_reg: float) -> float:
    """Regularised sign of the sliding speed V (m/s): exactly +-1 for |V| >= v_reg, and the C1 cubic
    ``r (3 - r^2) / 2`` of ``r = V / v_reg`` below, so friction vanishes smoothly at a reversal."""
    r = V / v_reg
    return math.copysign(1.0, r) if abs(r) >= 1.0 else 0.5 * r * (3.0 - r * r)


def structural_ports(ns: int, nb: int, n_slider: int, n_base: int, thermal_strain: bool):
    """Inputs and outputs of a structural component: ``ns``/``nb`` contact nodes, ``n_slider``/
    ``n_base`` mesh nodes (the temperature fields, with ``thermal_strain``)."""
    inputs = [Port("h_slider", "slider.contact", (ns,), "m", "slider recession"),
              Port("h_base", "base.contact", (nb,), "m", "base recession")]
    if thermal_strain:
        inputs += [Port("T_slider_field", "slider.nodes", (n_slider,), "K"),
                   Port("T_base_field", "base.nodes", (n_base,), "K")]
    outputs = (
        Port("p", "slider.contact", (ns,), "Pa", "contact pressure"),
        Port("tau", "slider.contact", (ns,), "Pa", "shear traction on the slider along x"),
        Port("mu", "slider.contact", (ns,), "1", "friction coefficient"),
        Port("v", "slider.contact", (ns,), "m/s", "slip speed |V|"),
        Port("gap", "slider.contact", (ns,), "m", "normal gap (negative: penetration)"),
        Port("p_base", "base.contact", (nb,), "Pa", "contact pressure on the base"),
        Port("tau_base", "base.contact", (nb,), "Pa", "shear traction on the base along x"),
        Port("v_base", "base.contact", (nb,), "m/s", "slip speed where the base is loaded"),
        Port("mu_base", "base.contact", (nb,), "1", "friction coefficient on the base"),
        Port("X", "slider", (1,), "m", "sliding offset of the slider frame"),
        Port("Y", "slider", (1,), "m", "vertical offset of the slider frame"),
        Port("normal_force", "slider", (1,), "N/m", "integral of p"),
        Port("tangential_force", "slider", (1,), "N/m", "integral of tau"),
    )
    return tuple(inputs), outputs


#: the keys every structural kind reads (:func:`structural_arguments`; docs/design.md section 2)
CONTACT_KEYS = (
    Key("contact.penalty_factor", float, 50.0, "1",
        "penalty stiffness eps_N = factor E*/l_e (l_e: interface element length)", **PENALTY),
    *friction_laws.KEYS,
    Key("friction.v_reg", float, 1e-4, "m/s",
        "speed below which the friction direction is regularised (up to 10 m/s)", min=1e-12,
        max=10.0),
    MAP_KEY,
)


def structural_arguments(ctx: BuildContext) -> dict:
    """Constructor arguments every structural kind takes from the scenario (``from_scenario``):
    meshes, materials, the prescribed kinematics and the normal load under force control
    (``loading.*``, :mod:`components.bodies.kinematics`), friction (``friction.*``),
    ``contact.penalty_factor``, ``contact.interface_map``, T0 and whether the thermal strain is
    on."""
    g = ctx.scenario.get
    return dict(slider_mesh=ctx.meshes["slider"], base_mesh=ctx.meshes["base"],
                slider_material=ctx.materials["slider"], base_material=ctx.materials["base"],
                base_regions=dict(ctx.base_regions), kinematics=kinematics_from_scenario(g),
                normal_load=normal_load_from_scenario(g),
                friction=friction_laws.law_arguments(g),
                penalty_factor=g("contact.penalty_factor"), v_reg=g("friction.v_reg"),
                interface_map=scene_map_form(g), thermal_strain=ctx.thermal_strain,
                T0=ctx.T0)


def contact_state(t: float, kinematics: "Kinematics", Y: float, p: np.ndarray, gap: np.ndarray,
                  mu, sign: float, w: np.ndarray, m: InterfaceMap,
                  wb: np.ndarray, speeds=None, mu_base=None, along=None) -> dict[str, np.ndarray]:
    """The structural outputs at time t (s) from the slider's contact pressure p (Pa) and gap (m):
    friction ``tau = -sign mu p`` (mu: one value or one per slider node), the base's tractions
    from the forces mapped conservatively (``w``, ``wb``: lumped contact weights of slider and
    base, m), slip speeds and totals. ``speeds``: the (slider, base) nodes' slip speeds (m/s),
    default ``|V(t)|`` everywhere; ``mu_base``: the base nodes' friction coefficient, default mu;
    ``along``: the slider nodes' unit slip directions (2, ns) along (x, z) (a radial disc), whose
    x component ``tau`` and ``tau_base`` carry and whose (x, z) tractions the state keeps as
    ``shear``; default along x."""
    speed = abs(kinematics.V(t))
    ns, nb = p.size, wb.size
    v, v_base = (np.full(ns, speed), speed) if speeds is None else speeds
    ax = 1.0 if along is None else along[0]
    Fx, Fy = -sign * mu * w * p * ax, w * p
    base_Fx, base_Fy = -m.to_base(Fx), -m.to_base(Fy)
    tau = -sign * mu * p * ax
    shear = {} if along is None else {"shear": np.concatenate([tau, -sign * mu * p * along[1]])}
    return {"t": np.array([t]), "p": p, "tau": tau, "mu": np.full(ns, mu),
            "v": v, "gap": gap, "p_base": -base_Fy / wb,
            "tau_base": base_Fx / wb, "v_base": np.where(base_Fy < 0, v_base, 0.0),
            "mu_base": np.full(nb, mu) if mu_base is None else mu_base,
            "X": np.array([kinematics.X(t)]), "Y": np.array([Y]),
            "normal_force": np.array([Fy.sum()]), "tangential_force": np.array([Fx.sum()]),
            **shear}


def coulomb_state(t: float, X: float, Y: float, p: np.ndarray, tau: np.ndarray, v: np.ndarray,
                  gap: np.ndarray, mu: float, w: np.ndarray, m: InterfaceMap,
                  wb: np.ndarray) -> dict[str, np.ndarray]:
    """The structural outputs at time t (s) under Coulomb stick-slip: the slider's pressure p and
    shear tau (Pa), local slip speed v (m/s) and gap (m); the base's tractions from the forces
    mapped conservatively, and its slip speed such that ``p_base v_base`` carries the slider's
    ``p v`` conservatively too (both bodies see the same frictional slip: ``∫ p v`` is equal)."""
    Fx, Fy = w * tau, w * p
    base_Fx, base_Fy = -m.to_base(Fx), -m.to_base(Fy)
    power = m.to_base(w * p * v)  # N/m x m/s per base node
    loaded = base_Fy < 0
    v_base = np.zeros(wb.size)
    v_base[loaded] = power[loaded] / -base_Fy[loaded]
    return {"t": np.array([t]), "p": p, "tau": tau, "mu": np.full(p.size, mu), "v": v,
            "gap": gap, "p_base": -base_Fy / wb, "tau_base": base_Fx / wb, "v_base": v_base,
            "mu_base": np.full(wb.size, mu), "X": np.array([X]), "Y": np.array([Y]),
            "normal_force": np.array([Fy.sum()]), "tangential_force": np.array([Fx.sum()])}


class ElasticBody:
    """Linear thermoelasticity of one body, condensed onto its contact nodes.

    materials: one Material per element. constraints: boundary name -> displacement components
    held at zero there (``{"bottom": (0, 1)}`` clamps; ``{"left": (0,)}`` is a roller).
    Interface ordering: ``[u_x of the contact nodes..., u_y of the contact nodes...]``, then
    ``u_z`` in 3D with ``tangential``.
    thermal_operator_bytes: largest size of the dense operator from nodal temperatures to the
    contact nodes' normal displacement; within it, the thermal strain costs a dense product per
    step instead of a back-solve (0 disables it).
    solver: ``(A, units=rows) -> factorisation`` of the stiffness on the free DOFs, ``units`` the
    free DOFs whose unit loads the condensation solves (:mod:`components.discretisation.solvers`;
    default: the space's). space: the discretisation (:mod:`components.discretisation.space`; default: the
    mesh's).
    weights: lumped contact weights (m) to use instead of those of ``mesh`` (a body re-assembled
    on its worn mesh keeps the reference ones, see :meth:`StructuralComponent.move_mesh`).
    tangential: condense the tangential (x, and z in 3D) columns too (Coulomb stick-slip needs
    the whole compliance and the tangential thermal displacement).
    shear_z: in 3D, keep the z rows of the normal back-solves, ``C[z, y]`` and by symmetry
    ``C[y, z]`` (the normal gap's response to friction along z: a radial disc's slip along
    omega x r), at no extra back-solve (implied by ``tangential``).
    """

    def __init__(self, mesh, materials: list[Material], constraints: Mapping[str, tuple[int, ...]],
                 T0: float, boundary: str = "contact", thermal_operator_bytes: float = 256e6,
                 solver=None, weights: np.ndarray | None = None,
                 tangential: bool = False, space=None, shear_z: bool = False):
        self.mesh, self.materials, self.T0 = mesh, materials, float(T0)
        self.constraints, self.thermal_operator_bytes = dict(constraints), thermal_operator_bytes
        self.space = space_of(mesh) if space is None else space
        solver = self.space.solver if solver is None else solver
        self.solver, self.tangential, self.shear_z = solver, bool(tangential), bool(shear_z)
        self.nodal_dofs, self.K, self.B = self.assemble()
        fixed_dofs = []
        for boundary_name, comps in constraints.items():
            if boundary_name not in mesh.boundaries:
                raise ValueError(f"mesh has no boundary named {boundary_name!r} "
                                 f"(has {sorted(mesh.boundaries)})")
            nodes = np.unique(mesh.facets[:, mesh.boundaries[boundary_name]])
            fixed_dofs += [self.nodal_dofs[c, nodes] for c in comps]
        self.fixed = np.unique(np.concatenate(fixed_dofs))
        self.free = np.setdiff1d(np.arange(self.K.shape[0]), self.fixed)
        self.nodes = contact_nodes(mesh, boundary)
        self.weights = (boundary_weights(mesh, self.nodes, boundary) if weights is None
                        else np.asarray(weights, dtype=float))
        nc = self.nodes.size
        components = 3 if (self.tangential or self.shear_z) and self.space.dim == 3 else 2
        self.dofs = self.nodal_dofs[:components, self.nodes].ravel()  # x-, y- (then z-) DOFs
        #: the interface rows of the tangential displacements, component by component (x, z)
        self.tangential_rows = np.concatenate([np.arange(c * nc, (c + 1) * nc)
                                               for c in (0, 2)[:components - 1]])
        pos = np.full(self.K.shape[0], -1)
        pos[self.free] = np.arange(self.free.size)
        self._free_pos = pos[self.dofs]  # -1 where a contact DOF is also constrained
        self._normal_free = self._free_pos[nc:2 * nc] >= 0
        self._tangential_free = self._free_pos[self.tangential_rows] >= 0
        self._mirror = self._contact_mirror()
        # the DOFs whose unit loads the condensation solves (the solver may order them for it)
        loaded = self._free_pos[self._normal_loads()[1]]
        if self.tangential:
            loaded = np.concatenate([loaded, self._free_pos[self.tangential_rows]])
        self.factor = solver(self.K[self.free][:, self.free].tocsc(), units=loaded[loaded >= 0])
        self._B_free = self.B[self.free]
        self.thermal_tangential_operator = None
        self.compliance = self._condense()
        if self.tangential:
            self._condense_tangential()

    def assemble(self):
        """(nodal DOFs (dim, nodes), stiffness K (N/m; per m of depth in 2D), thermal load per
        kelvin B) by the space's elasticity (:mod:`components.discretisation.space`)."""
        self.elasticity = self.space.elasticity(self.mesh, self.materials)
        return self.elasticity.nodal_dofs, self.elasticity.K, self.elasticity.B

    def _unit_responses(self, loaded: np.ndarray):
        """(start, the DOFs, their back-solves) for unit loads on the interface DOFs ``loaded``
        (free ones), in blocks of the space's ``condense_block`` right-hand sides."""
        pos = self._free_pos
        block = self.space.condense_block or max(loaded.size, 1)
        for start in range(0, loaded.size, block):
            part = loaded[start:start + block]
            yield start, part, self.factor.solve_units(pos[part])

    def _condense_tangential(self) -> None:
        """Fill the tangential-tangential blocks of the compliance (back-solves for the x, and in
        3D z, unit loads) and keep the operator from nodal temperatures to the contact's
        tangential displacements where it fits ``thermal_operator_bytes``."""
        pos, tangent = self._free_pos, self.tangential_rows
        loaded = tangent[pos[tangent] >= 0]
        fits = 8.0 * loaded.size * self.mesh.p.shape[1] <= self.thermal_operator_bytes
        thermal = np.empty((loaded.size, self.mesh.p.shape[1])) if fits else None
        rows = pos[tangent] >= 0
        block = np.zeros((tangent.size, tangent.size))  # C[t, t]; constrained DOFs do not move
        column = np.full(pos.size, -1)
        column[tangent] = np.arange(tangent.size)
        for start, part, solved in self._unit_responses(loaded):
            block[np.ix_(rows, column[part])] = solved[pos[tangent][rows]]
            if thermal is not None:
                thermal[start:start + part.size] = (self._B_free.T @ solved).T
        self.thermal_tangential_operator = thermal
        self.compliance[np.ix_(tangent, tangent)] = 0.5 * (block + block.T)  # symmetric

    def thermal_tangential_displacement(self, T: np.ndarray | None) -> np.ndarray:
        """Tangential displacements (m) of the contact nodes from the thermal strain alone
        (bodies condensed with ``tangential``), x then (3D) z: a dense product or one
        back-solve."""
        return self._thermal_displacement(T, self.thermal_tangential_operator,
                                          self.tangential_rows, self._tangential_free)

    def _thermal_displacement(self, T: np.ndarray | None, operator: np.ndarray | None,
                              part, free: np.ndarray) -> np.ndarray:
        """Displacement (m) of the contact nodes along one or more directions (``part``: their
        rows of the interface ordering; ``free``: which of them are free) from the thermal
        strain alone, for nodal temperatures T (K): a dense product with the condensed
        operator, or one back-solve where that operator is over its memory budget."""
        u = np.zeros(free.size)
        if T is None:
            return u
        dT = np.asarray(T, dtype=float) - self.T0
        if operator is not None:
            u[free] = operator @ dT
        else:
            x = self.factor.solve(self._B_free @ dT)
            u[free] = x[self._free_pos[part][free]]
        return u

    @functools.cached_property
    def interface_blocks(self) -> dict[tuple[str, str], np.ndarray]:
        """The compliance's blocks between the normal (``"n"``: y) and the tangential (``"t"``:
        x, and z in 3D) contact rows, ``{(a, b): C[a, b]}`` (m/(N/m) in 2D, m/N in 3D): cut once
        per mesh, as the Coulomb interface operator at every offset needs them (a body whose mesh
        moves is rebuilt, and cuts them anew)."""
        nc = self.nodes.size
        rows = {"n": np.arange(nc, 2 * nc), "t": self.tangential_rows}
        return {(a, b): self.compliance[np.ix_(rows[a], rows[b])] for a in rows for b in rows}

    def _condense(self) -> np.ndarray:
        """Dense compliance (m/(N/m) in 2D, m/N in 3D) of the contact DOFs: u_c = C f_c.

        Loads only the normal (y) DOFs, in blocks of the space's ``condense_block`` right-hand
        sides; by symmetry ``C[y, :] = C[:, y]^T``. The blocks between tangential DOFs are not
        needed for the gap and are left NaN (``tangential`` fills them). By symmetry of K, the
        normal contact displacement under the thermal load B dT is ``solved^T B_free dT``: that
        operator is kept when it fits ``thermal_operator_bytes``. A body symmetric about a
        plane x = c (:mod:`components.discretisation.mirror`, where the space's
        ``condense_mirror``) back-solves one load of each mirror pair and mirrors the other.
        """
        nc, pos = self.nodes.size, self._free_pos
        normal = np.arange(nc, 2 * nc)
        loaded, solved_here = self._normal_loads()
        keep = pos >= 0
        fits = 8.0 * loaded.size * self.mesh.p.shape[1] <= self.thermal_operator_bytes
        thermal = np.empty((loaded.size, self.mesh.p.shape[1])) if fits else None
        row = np.full(nc, -1)
        row[loaded - nc] = np.arange(loaded.size)  # the thermal operator's row of a contact node
        cols = np.zeros((pos.size, nc))  # C[:, y]; constrained DOFs do not move
        for _, part, solved in self._unit_responses(solved_here):
            cols[np.ix_(keep, part - nc)] = solved[pos[keep]]
            if thermal is not None:
                thermal[row[part - nc]] = (self._B_free.T @ solved).T
        if self._mirror is not None:  # the load at a node's mirror: the mirrored response
            nodes, contact, rows, signs = self._mirror
            own = solved_here[contact[solved_here - nc] != solved_here - nc] - nc
            cols[:, contact[own]] = signs[:, None] * cols[rows][:, own]
            for start in range(0, own.size if thermal is not None else 0,
                               self.space.condense_block):  # rows in blocks: little memory
                part = own[start:start + self.space.condense_block]
                thermal[row[contact[part]]] = thermal[row[part]][:, nodes]
        self.thermal_operator = thermal
        C = np.full((pos.size, pos.size), np.nan)
        C[:, normal] = cols
        C[normal, :] = cols.T
        return C

    def _normal_loads(self) -> tuple[np.ndarray, np.ndarray]:
        """The interface rows of the free normal (y) contact DOFs, and those of them whose unit
        loads are back-solved: all, or with the body's mirror one of each mirror pair."""
        nc = self.nodes.size
        normal = np.arange(nc, 2 * nc)
        loaded = normal[self._free_pos[normal] >= 0]
        if self._mirror is None:
            return loaded, loaded
        return loaded, loaded[self._mirror[1][loaded - nc] >= loaded - nc]

    def _contact_mirror(self):
        """The body's mirror symmetry (:func:`components.discretisation.mirror.mirror_nodes`)
        as the condensation uses it: (the mirror of every node, of every contact node (its
        index), the interface row of each row's mirror, its sign: -1 on x), or None where the
        space does not mirror or the body is not symmetric."""
        if not self.space.condense_mirror:
            return None
        held = np.zeros(self.K.shape[0], dtype=bool)
        held[self.fixed] = True
        c = self.elasticity.constants
        nodes = mirror_nodes(self.mesh.p, self.mesh.t,
                             np.column_stack([c["lam"], c["mu"], c["beta"]]),
                             held[self.nodal_dofs].T)
        if nodes is None:
            return None
        nc = self.nodes.size
        index = np.full(nodes.size, -1)
        index[self.nodes] = np.arange(nc)
        contact = index[nodes[self.nodes]]
        if np.any(contact < 0):
            return None
        components = self._free_pos.size // nc
        rows = (np.arange(components)[:, None] * nc + contact[None, :]).ravel()
        signs = np.repeat(np.where(np.arange(components) == 0, -1.0, 1.0), nc)
        return nodes, contact, rows, signs

    def thermal_load(self, T: np.ndarray | None) -> np.ndarray:
        """Nodal force vector (N/m) of the thermal strain for nodal temperatures T (K)."""
        if T is None:
            return np.zeros(self.K.shape[0])
        return self.B @ (np.asarray(T, dtype=float) - self.T0)

    def thermal_normal_displacement(self, T: np.ndarray | None) -> np.ndarray:
        """Normal (y) displacement (m) of the contact nodes from the thermal strain alone, for
        nodal temperatures T (K): a dense product with the condensed thermal operator, or one
        back-solve where that operator is over its memory budget."""
        nc = self.nodes.size
        return self._thermal_displacement(T, self.thermal_operator, slice(nc, 2 * nc),
                                          self._normal_free)

    def displacement(self, f: np.ndarray) -> np.ndarray:
        """Full displacement (m) under the nodal force vector f (clamped DOFs zero): one back-solve."""
        u = np.zeros(self.K.shape[0])
        u[self.free] = self.factor.solve(f[self.free])
        return u

    def reaction(self, u: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Total reaction force (N/m), per component, on the constrained DOFs for displacement u
        under the applied nodal forces f."""
        r = np.zeros(self.K.shape[0])
        r[self.fixed] = (self.K @ u - f)[self.fixed]
        return r[self.nodal_dofs].sum(axis=1)

    def contact_force_vector(self, Fx: np.ndarray, Fy: np.ndarray,
                             Fz: np.ndarray | None = None) -> np.ndarray:
        """Global force vector from nodal contact forces (N/m; N in 3D) on the contact nodes
        (``Fz``: along z, for a body condensed with its z DOFs)."""
        f = np.zeros(self.K.shape[0])
        nc = self.nodes.size
        f[self.dofs[:nc]] = Fx
        f[self.dofs[nc:2 * nc]] = Fy
        if Fz is not None:
            f[self.dofs[2 * nc:]] = Fz
        return f

    def stress(self, u: np.ndarray, T: np.ndarray | None) -> dict[str, np.ndarray]:
        """Nodal stresses (Pa) by lumped L2 projection: components and von Mises (plane strain
        adds ``sigma_zz``; 3D has the six components), for nodal temperatures T (K)."""
        dT = None if T is None else np.asarray(T, dtype=float) - self.T0
        return self.elasticity.stress(u, dT)


class ContactStepping(TwoBodies, NativeComponent):
    """What the structural kinds share of the contract: ``solve(t)`` gives the state at t (s),
    the outputs are the state's arrays of the output ports, and every input starts at 0 but the
    nodal temperature fields (``T_*``), at T0 (K)."""

    def _keep_options(self, kinematics: Kinematics = Kinematics(), friction: Mapping | None = None,
                      penalty_factor: float = 50.0, v_reg: float = 1e-4,
                      crown_radius: float | None = None, normal_load=None,
                      interface_map: str = "linear", thermal_strain: bool = True,
                      T0: float = 293.15, name: str = "structural") -> None:
        """Check and keep the options every structural kind takes (:func:`structural_arguments`):
        the prescribed motion, the Stribeck law's keys, the penalty factor, the regularisation
        speed (m/s), the crown radius (m), the normal load (N/m or N, a function of t), the
        interface map's form (:data:`components.discretisation.interface.MAP_FORMS`), T0 (K)."""
        for key, value in (("contact.penalty_factor", penalty_factor), ("friction.v_reg", v_reg),
                           ("crown_radius", 1.0 if crown_radius is None else crown_radius)):
            if not value > 0:
                raise ValueError(f"{key} = {value} must be > 0")
        self.name, self.kinematics, self.v_reg = name, kinematics, float(v_reg)
        self.friction = dict(friction or {})
        friction_laws.stribeck(0.0, **self.friction)  # validates the keys and the form
        self.normal_load = load_function(normal_load)
        self.thermal_strain, self.T0 = thermal_strain, float(T0)
        self.penalty_factor, self.crown_radius = penalty_factor, crown_radius
        self.interface_form = interface_map  # checked by the ContactGrid it builds

    def _contact_ports(self, slider_mesh, base_mesh, slider_material: Material,
                       base_material: Material) -> tuple:
        """Once the bodies are built: their contact nodes' x (m), the initial gap profile (m) of
        the crown, the smallest element length l_e (m) along x, the penalty ``eps_N =
        penalty_factor E*/l_e`` (Pa/m), the inputs (at their initial values) and the outputs."""
        self.slider_x = slider_mesh.p[0, self.slider.nodes]
        ports = self.port_body("base")
        self.base_x = base_mesh.p[0, ports.nodes]
        self.node_z = {b: mesh.p[2, body.nodes] if mesh.p.shape[0] == 3 else np.zeros(body.nodes.size)
                       for b, mesh, body in (("slider", slider_mesh, self.slider),
                                             ("base", base_mesh, ports))}
        R = self.crown_radius
        self.profile = np.zeros_like(self.slider_x) if R is None else self.slider_x ** 2 / (2 * R)
        # the contact facets' smallest x extent: the x lines' spacing on a tensor mesh, and on
        # the flat pin's columns mapped onto its disc (whose x do not line up) as well
        facets = slider_mesh.facets[:, slider_mesh.boundaries["contact"]]
        self.element_length = float(np.min(np.ptp(slider_mesh.p[0, facets], axis=0)))
        self.penalty = self.penalty_factor * effective_modulus(
            slider_material, base_material) / self.element_length
        self.inputs, outputs = structural_ports(self.slider_x.size, self.base_x.size,
                                                slider_mesh.p.shape[1], base_mesh.p.shape[1],
                                                self.thermal_strain)
        self._in = {p.name: np.zeros(p.shape) if not p.name.startswith("T_") else
                    np.full(p.shape, self.T0) for p in self.inputs}
        return outputs

    def do_step(self, t: float, dt: float) -> None:
        self._check_step(dt)
        self._state.update(self.solve(t + dt))
        self.t = t + dt

    def get_outputs(self) -> dict[str, np.ndarray]:
        return {p.name: self._state[p.name].copy() for p in self.outputs}


@register
class StructuralComponent(ContactStepping):
    """Slider and base, thermoelastic, in penalty contact with Stribeck friction.

    friction: keyword arguments of :func:`components.structural.friction.stribeck` (``mu_stat``, ``mu_dyn``,
    ``alpha_f``, ``a_s``, ``form``). penalty_factor: ``eps_N = penalty_factor E* / l_e``.
    v_reg: regularisation speed (m/s) of the friction direction at V = 0.
    crown_radius: radius (m) of a cylindrical slider surface (initial gap ``x^2/(2R)``), None = flat.
    normal_load: if given (a constant in N/m, in 3D N of the modelled body, or a callable of t
    such as :class:`components.bodies.kinematics.NormalLoad`), the vertical offset Y is solved for so
    that the contact force is this load at every step (force control) instead of following
    ``kinematics.Y``.
    thermal_strain: declare the inputs ``T_slider_field``/``T_base_field`` (nodal, K).
    thermal_operator_bytes: memory budget per body of the condensed thermal-strain operator
    (see :class:`ElasticBody`); 0 makes every step back-solve the thermal load instead.
    coulomb: if given, the Coulomb friction coefficient: stick and slip by a tangential penalty
    ``eps_T = tangential_penalty_factor E*/l_e`` with return mapping
    (:mod:`components.structural.coulomb`) instead of the Stribeck law; the slip speed ``v`` is then the
    local slip of each node over the step (rigid stroke plus elastic deformation), zero where
    it sticks; in 3D the shear has two components (x, z; the state's ``shear``, the port
    ``tau`` its x part) and the slip is the length of the slip 2-vector.
    side_faces (3D): ``"free"`` (the paper's half model) or ``"plane-strain"`` (``u_z = 0`` on the
    outer z faces too). solver_method (3D): ``auto`` | ``pardiso`` | ``superlu``; 2D always
    factorises with SuperLU. The space (:mod:`components.discretisation.space`) is the meshes': in 3D the
    forces are those of the modelled body, half or full (N).
    """

    role, kind = "structural", "fe"
    dimensions = (2, 3)

    @staticmethod
    def relation_checks(values: dict) -> list[str]:
        """The friction law's and the moving block's (:func:`moving_block.frame_checks`)."""
        return friction_laws.law_checks(values) + frame_checks(values)

    scenario_keys = (
        *CONTACT_KEYS,
        Key("structural.thermal_operator_mb", float, 256.0, "MB",
            "fe: memory budget per body of the dense operator from nodal temperatures to the "
            "contact displacement; above it, one back-solve per body and iteration instead (up to 1e6 MB)",
            max=1e6, min=0.0, min_exclusive=True),
        Key("friction.model", str, FRICTION_MODELS[0], "",
            "fe: 'stribeck' (regularised Eq. 18, sliding at the rigid speed) or 'coulomb' (stick "
            "and slip, tangential penalty with return mapping, in 3D on the disc |tau| <= mu p of "
            "the two tangential components; the wear laws get the local slip)",
            choices=FRICTION_MODELS),
        Key("friction.mu", float, 0.3, "1", "fe, coulomb: the Coulomb friction coefficient",
            **COEFFICIENT),
        Key("friction.tangential_penalty_factor", float, 50.0, "1",
            "fe, coulomb: tangential penalty eps_T = factor E*/l_e (the stick stiffness)",
            **PENALTY),
        SIDE_FACES_KEY,
        SOLVER_KEY,
        BASE_FRAME_KEY,
        TRACK_KEY,
    )

    @classmethod
    def from_scenario(cls, ctx: BuildContext) -> "StructuralComponent":
        g = ctx.scenario.get
        return cls(**structural_arguments(ctx), thermal_operator_bytes=1e6 * g(
            "structural.thermal_operator_mb"),
            coulomb=g("friction.mu") if g("friction.model") == "coulomb" else None,
            tangential_penalty_factor=g("friction.tangential_penalty_factor"),
            side_faces=g("structural.side_faces"), solver_method=g("solver.sparse"),
            base_block=block_mesh(ctx) if g("structural.base_frame") == "slider" else None)

    def __init__(self, slider_mesh, base_mesh, slider_material: Material, base_material: Material,
                 base_regions: Mapping[str, Material] | None = None,
                 thermal_operator_bytes: float = 256e6, newton_tol: float = 1e-12,
                 coulomb: float | None = None, tangential_penalty_factor: float = 50.0,
                 side_faces: str = "free", solver_method: str = "auto", base_block=None,
                 **options):
        """``base_block``: the mesh of the moving block (:mod:`components.structural.moving_block`)
        the base is solved on at offset 0, ``base_mesh`` then carrying the base's contact ports
        only; None: the base is ``base_mesh`` (the lab frame). ``options``: those of every
        structural kind (:meth:`ContactStepping._keep_options`)."""
        self._keep_options(**options)
        self.space = space_of(slider_mesh, solver_method)
        constraints = {body: self.space.constraints(far, side_faces)
                       for body, far in (("slider", "top"), ("base", "bottom"))}
        if coulomb is not None and not (coulomb >= 0 and tangential_penalty_factor > 0):
            raise ValueError(f"friction.mu = {coulomb} must be >= 0 and "
                             f"friction.tangential_penalty_factor = {tangential_penalty_factor} > 0")
        if coulomb is not None and base_block is not None:
            raise ValueError("structural.base_frame = 'slider' takes friction.model = 'stribeck' "
                             "only (Coulomb stick-slip is not built on the moving block)")
        self.coulomb = None if coulomb is None else float(coulomb)
        self.newton_tol, tangential = newton_tol, self.coulomb is not None
        if not self.thermal_strain:  # no temperature field comes in: no thermal operator to keep
            thermal_operator_bytes = 0
        self.slider = self.make_body(slider_mesh, [slider_material] * slider_mesh.t.shape[1],
                                     constraints["slider"], self.T0, thermal_operator_bytes,
                                     tangential=tangential, shear_z=self.kinematics.radial)
        structural_base = base_mesh if base_block is None else base_block
        base_mats = element_materials(structural_base, base_regions or {}, base_material)
        self.base = self.make_body(structural_base, base_mats, constraints["base"], self.T0,
                                   thermal_operator_bytes, tangential=tangential,
                                   shear_z=self.kinematics.radial)
        #: the lab-frame base surface of the moving block (None: the ports are the base body's)
        self._lab_surface = None if base_block is None else ContactSurface(base_mesh)
        self.outputs = self.space.totals(self._contact_ports(slider_mesh, base_mesh,
                                                             slider_material, base_material))
        along = {b: tangential_coordinates(self.space, self.contact_coordinates(b))
                 for b in ("slider", "base")}
        self.slider_tangential = along["slider"]
        # the lab-frame ports' grid; the moving block carries no material edges (frame_checks)
        self.base_grid = (surface_grid(along["base"], self.interface_form, base_mesh, base_mats)
                          if base_block is None else ContactGrid(along["base"], self.interface_form))
        #: the slider-to-block map at offset 0 (None: the base is solved in the lab frame)
        self.block_map = None if base_block is None else InterfaceMap(
            ContactGrid(tangential_coordinates(self.space, self.base.mesh.p[:, self.base.nodes].T),
                        self.interface_form), self.slider_tangential, 0.0)
        self._gap_key = self._blocks = None
        self.tangential_penalty = self.penalty * tangential_penalty_factor / self.penalty_factor
        self._operator_key = None
        self._coulomb_operators: dict[float, tuple] = {}  # X -> (map, operator, hints)
        self.initialize(0.0)

    # -- contract -------------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        self.t = float(t0)
        tangential = len(self.space.axes) * self.slider_x.size  # flat: x (then z)
        self._state = self._zero_state(self.t, newton_iterations=np.zeros(1),
                                       g_pl=np.zeros(tangential), shear=np.zeros(tangential))

    def terminate(self) -> None:
        self.slider.factor = self.base.factor = None

    def make_body(self, mesh, materials, constraints, T0, thermal_operator_bytes,
                  **options) -> ElasticBody:
        """One body's condensed thermoelastic model in the component's space; ``options``:
        ElasticBody's ``weights``, ``tangential`` and ``shear_z``."""
        return ElasticBody(mesh, materials, constraints, T0,
                           thermal_operator_bytes=thermal_operator_bytes, space=self.space,
                           **options)

    @property
    def base_surface(self):
        """The base whose contact nodes the ports are on: the body itself (as ALE moves it), or
        the lab-frame surface of the moving block."""
        return self.base if self._lab_surface is None else self._lab_surface

    def port_body(self, name: str):
        """The lab-frame base surface for ``"base"`` (the body itself in the lab frame)."""
        return self.base_surface if name == "base" else self.body(name)

    def interface_map(self, X: float) -> InterfaceMap:
        """Map between the slider's and the base's contact ports (lab frame) at offset X (m)."""
        return InterfaceMap(self.base_grid, self.slider_tangential, X)

    def operator_map(self, m: InterfaceMap) -> InterfaceMap:
        """The map the base body is solved through: ``m`` (the lab frame's at X) or the moving
        block's at offset 0."""
        return m if self.block_map is None else self.block_map

    # -- contact --------------------------------------------------------------------------
    def _temperatures(self):
        if not self.thermal_strain:
            return None, None
        return self._in["T_slider_field"], self._in["T_base_field"]

    def _rigid_gap(self, m: InterfaceMap, Ts, Tb) -> np.ndarray:
        """Normal gap (m) at the slider's contact nodes before Y and the contact tractions:
        profile, node heights (the recession already moved into the meshes by ALE), the rest of
        both recessions, and the thermal displacements."""
        us_th = self.slider.thermal_normal_displacement(Ts)
        ub_th = self.base.thermal_normal_displacement(Tb)
        ports = self.base_surface
        y_s, y_b = self.slider.mesh.p[1, self.slider.nodes], ports.mesh.p[1, ports.nodes]
        return (self.profile + y_s - m.to_slider(y_b) + self._in["h_slider"]
                + m.to_slider(self._in["h_base"]) + us_th - self.operator_map(m).to_slider(ub_th))

    def solve(self, t: float) -> dict[str, np.ndarray]:
        """Contact state at time t (s) for the current inputs (the step from ``self.t``)."""
        if self.coulomb is not None:
            return self._solve_coulomb(t)
        k = self.kinematics
        m, A, mu, sign, local = self._contact_operator(k.X(t), k.V(t))
        g_rigid = self._rigid_gap(m, *self._temperatures())
        load = None if self.normal_load is None else self.normal_load(t)
        p, Y, its = self._newton(A, g_rigid, k.Y(t), self._state["p"], load)
        return {**contact_state(t, k, Y, p, g_rigid + Y + A @ p, mu, sign, self.slider.weights, m,
                                self.base_surface.weights, **local),
                "newton_iterations": np.array([its])}

    def _solve_coulomb(self, t: float) -> dict[str, np.ndarray]:
        """Contact state at time t (s) with Coulomb stick-slip (:mod:`components.structural.coulomb`)."""
        k, state = self.kinematics, self._state
        X = k.X(t)
        m, op, hints = self._coulomb_operator(X)
        Ts, Tb = self._temperatures()
        w = self.slider.weights
        gn0 = self._rigid_gap(m, Ts, Tb)
        # the rigid tangential offset per node, x (then z): on a radial disc along omega x r
        rigid = k.slip_offsets(t, self.slider_x, self.node_z["slider"])[:len(self.space.axes)]
        base_th = self.base.thermal_tangential_displacement(Tb).reshape(len(rigid), -1)
        gt0 = (rigid.ravel()
               + self.slider.thermal_tangential_displacement(Ts)
               - np.concatenate([m.to_slider(u) for u in base_th]))
        load = None if self.normal_load is None else self.normal_load(t)
        p0, tau0 = state["p"], state["shear"]
        if load is None:
            Y = k.Y(t)
        else:  # warm start, else the penetration carrying the load rigidly
            Y = state["Y"][0] if np.any(p0 > 0) else -np.min(gn0) - load / (self.penalty * w.sum())
        problem = StickSlip(op, gn0, gt0, state["g_pl"], self.coulomb, self.penalty,
                            self.tangential_penalty, w, load, fresh=p0 <= 0)
        direction = math.copysign(1.0, k.V(t)) if k.V(t) else 0.0
        try:
            sol = solve_stick_slip(problem, p0, tau0, Y, guess=hints.get(direction))
        except StickSlipError as exc:
            raise ComponentError(f"{self.name}: Coulomb contact at t = {t:.9g} s: {exc}") from exc
        hints[direction] = sol.state
        g_pl, slip = plastic_slip(problem, sol)
        dt = t - self.t
        v = slip / dt if dt > 0 else np.zeros_like(sol.p)
        return {**coulomb_state(t, X, sol.Y, sol.p, sol.tau[:sol.p.size], v, sol.gn,
                                self.coulomb, w, m, self.base.weights),
                "newton_iterations": np.array([sol.iterations]), "g_pl": g_pl,
                "shear": sol.tau}

    def _coulomb_operator(self, X: float):
        """Interface map, the condensed relative-displacement operators (m/Pa) of both bodies at
        offset X (m) and the node states last solved there per direction of motion (the first
        guess of the next solve there), kept per X within :data:`OPERATOR_CACHE_BYTES` (least
        recently used dropped first) until a body is rebuilt (:meth:`move_mesh`)."""
        kept = self._coulomb_operators
        found = kept.pop(X, None)  # re-inserted below: the most recently used last
        if found is None:
            found = self._build_coulomb_operator(X)
            while kept and found[1].nbytes + sum(e[1].nbytes for e in kept.values()) > \
                    OPERATOR_CACHE_BYTES:
                del kept[next(iter(kept))]
        kept[X] = found
        return found

    def _build_coulomb_operator(self, X: float):
        """(interface map, :class:`InterfaceOperator`, no hints) at offset X (m)."""
        ns = self.slider_x.size
        m = self.interface_map(X)
        Cs, Cb, w = self.slider.interface_blocks, self.base.interface_blocks, self.slider.weights
        k = self.slider.tangential_rows.size // ns  # tangential components: P per direction
        P = {"n": m.P, "t": m.P if k == 1 else sp.block_diag([m.P] * k, format="csr")}

        def block(a, b):  # (C_s[a, b] + P C_b[a, b] P^T) W
            return (Cs[a, b] + P[a] @ (P[b] @ Cb[a, b].T).T) * np.tile(w, Cs[a, b].shape[1] // ns)

        op = InterfaceOperator(nn=block("n", "n"), nt=block("n", "t"), tn=block("t", "n"),
                               tt=block("t", "t"))
        return m, op, {}

    def _contact_operator(self, X: float, V: float):
        """Interface map, gap-per-pressure matrix A (m/Pa), friction coefficient and direction at
        offset X (m) and sliding speed V (m/s), and what :func:`contact_state` takes for a radial
        disc (every node of both bodies slides at its own ``|omega x r|`` with its own friction,
        the slider's traction opposing its own slip direction ``(R_t + z, -x) / |r|`` along (x,
        z): :meth:`Kinematics.slip_velocities`; else nothing); cached, since every iteration of
        a window reuses it (on the moving block A depends on V only, and is kept across
        offsets)."""
        if self._operator_key == (X, V):
            return self._operator
        m = self.interface_map(X)
        gap_key = (X if self.block_map is None else None, V)
        if self._gap_key != gap_key:
            k, local, ns = self.kinematics, {}, self.slider_x.size
            if k.radial:
                slip = k.slip_velocities(abs(V), self.slider_x, self.node_z["slider"])
                speeds = (np.hypot(*slip),
                          k.local_speeds(abs(V), self.base_x, self.node_z["base"]))
                mu = friction_laws.stribeck(speeds[0], **self.friction)
                along = slip / np.where(speeds[0] > 0, speeds[0], 1.0)  # unit slip direction
                local = dict(speeds=speeds,
                             mu_base=friction_laws.stribeck(speeds[1], **self.friction),
                             along=along)
            else:
                mu, along = float(friction_laws.stribeck(abs(V), **self.friction)), np.ones((1, ns))
            sign = friction_direction(V, self.v_reg)
            w = self.slider.weights
            S, B = self._gap_blocks(self.operator_map(m))
            # the friction force on the slider per unit pressure -sign mu w along x (then z on a
            # radial disc: N/m per Pa; 3D: N/Pa), the normal force w
            gx = -sign * mu * w * along[0]
            A = S[0] * gx + S[1] * w
            A += B[0] * gx + B[1] * w
            if k.radial:
                gz = -sign * mu * w * along[1]
                A += S[2] * gz + B[2] * gz
            self._gap_key, self._gap = gap_key, (A, mu, sign, local)
        self._operator_key = (X, V)
        self._operator = (m, *self._gap)
        return self._operator

    def _gap_blocks(self, mo: InterfaceMap) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
        """The normal gap at the slider's contact nodes per unit x-, y- (and, for bodies
        condensed with ``shear_z``, z-) force on them (m/N; 2D m/(N/m)), the slider's part
        ``C_s[y, .]`` and the base's, loaded by the opposite forces through ``mo`` (``-P^T``),
        its y-displacement read back at the slider's points, ``P C_b[y, .] P^T``: two tuples
        (x, y[, z]); the moving block's kept until a body is rebuilt."""
        if self._blocks is not None and self._blocks[0] is mo:
            return self._blocks[1:]
        ns, nb = self.slider_x.size, self.base.nodes.size
        Cs, Cb, P = self.slider.compliance, self.base.compliance, mo.P
        ys, yb = slice(ns, 2 * ns), slice(nb, 2 * nb)
        columns = [(slice(0, ns), slice(0, nb)), (ys, yb)]
        if Cs.shape[1] == 3 * ns:
            columns.append((slice(2 * ns, 3 * ns), slice(2 * nb, 3 * nb)))
        S = tuple(Cs[ys, cs] for cs, _ in columns)
        B = tuple(P @ (P @ Cb[yb, cb].T).T for _, cb in columns)
        if mo is self.block_map:
            self._blocks = (mo, S, B)
        return S, B

    def _newton(self, A: np.ndarray, g_rigid: np.ndarray, Y: float, p0: np.ndarray,
                load: float | None):
        """Semi-smooth Newton (primal-dual active set) for ``p = eps <-(g_rigid + Y + A p)>``.

        On a fixed active set the problem is linear, so each iteration solves it exactly there;
        it has converged when the gaps of the result reproduce the active set. Under force control
        Y is an unknown too, with ``sum(w p) = load`` (N/m; 3D: N). Returns (p, Y, iterations).
        """
        eps, w = self.penalty, self.slider.weights
        if load is not None:  # warm start, else the penetration carrying the load rigidly
            Y = self._state["Y"][0] if np.any(p0 > 0) else -np.min(g_rigid) - load / (eps * w.sum())
        active = (g_rigid + Y + A @ p0) < 0
        for it in range(1, 101):
            if load is not None and not active.any():
                active[np.argmin(g_rigid + Y)] = True
            idx = np.flatnonzero(active)
            J = eps * A[np.ix_(idx, idx)]
            J[np.diag_indices_from(J)] += 1.0
            p = np.zeros_like(g_rigid)
            if load is not None:  # unknowns (p_A, Y)
                J = np.block([[J, np.full((idx.size, 1), eps)], [w[None, idx], np.zeros((1, 1))]])
                sol = np.linalg.solve(J, np.append(-eps * g_rigid[idx], load))
                p[idx], Y = sol[:-1], sol[-1]
            elif idx.size:
                p[idx] = np.linalg.solve(J, -eps * (g_rigid[idx] + Y))
            now_active = (g_rigid + Y + A @ p) < 0
            if np.array_equal(now_active, active):
                return p, Y, it
            active = now_active
        raise ComponentError(f"{self.name}: contact Newton did not converge in 100 iterations "
                             "(the active set keeps changing)")

    def move_mesh(self, body: str, coords: np.ndarray) -> None:
        """ALE hook: rebuild ``body`` (``slider``/``base``) on node positions ``coords`` (m):
        re-assembly, factorisation and condensation. The inputs ``h_slider``/``h_base`` must then
        be the recession not yet in the mesh. The contact weights stay those of the reference
        mesh: the ALE moves nodes along y only, the pressure acts along y on the length each node
        stands for, and so the contact force and the worn area (the ALE audit's ``∫h dA``)
        integrate with the same weights whatever the wear."""
        check_mesh_motion({"slider": self.slider.mesh, "base": self.base.mesh}, body, coords)
        if body == "base" and self.block_map is not None:
            raise ValueError("move_mesh: the moving block (structural.base_frame = 'slider') "
                             "is a flat that does not wear")
        old = self.body(body)
        mesh = dataclasses.replace(old.mesh, doflocs=np.asarray(coords, dtype=float))
        setattr(self, body, self.make_body(mesh, old.materials, old.constraints, old.T0,
                                           old.thermal_operator_bytes, weights=old.weights,
                                           tangential=old.tangential, shear_z=old.shear_z))
        self._operator_key = self._gap_key = self._blocks = None
        self._coulomb_operators.clear()

    def _geometry(self) -> dict[str, np.ndarray]:
        """Each body's present node coordinates (m): the mesh its operators are built on."""
        return {f"coords_{name}": self.body(name).mesh.p for name in ("slider", "base")}

    def _rebuild(self, geometry) -> None:
        """Rebuild each body whose mesh ``geometry`` has moved (:meth:`move_mesh`)."""
        for name in ("slider", "base"):
            if not np.array_equal(self.body(name).mesh.p, geometry[f"coords_{name}"]):
                self.move_mesh(name, geometry[f"coords_{name}"])

    def fields(self) -> dict[str, np.ndarray]:
        """Full fields for the last solved state (snapshots): displacements (m, shape (dim, nodes)),
        nodal stresses and von Mises (Pa) of both bodies, and each body's total reaction force (N/m; N in 3D)
        on its constrained boundary (``reaction_slider``: slider top, ``reaction_base``: base bottom).
        A moving block's base gives its reaction only (its fields are not on the base's mesh)."""
        s = self._state
        m = self.operator_map(self.interface_map(s["X"][0]))
        w = self.slider.weights
        Fx, Fy = s["tau"] * w, s["p"] * w
        Fz = s["shear"][w.size:] * w if self.slider.tangential_rows.size > w.size else None
        Ts, Tb = self._temperatures()
        out = {}
        for name, body, fx, fy, fz, T in (
                ("slider", self.slider, Fx, Fy, Fz, Ts),
                ("base", self.base, -m.to_base(Fx), -m.to_base(Fy),
                 None if Fz is None else -m.to_base(Fz), Tb)):
            f = body.contact_force_vector(fx, fy, fz) + body.thermal_load(T)
            u = body.displacement(f)
            out[f"u_{name}"] = u[body.nodal_dofs]
            out.update({f"{key}_{name}": value for key, value in body.stress(u, T).items()})
            out[f"reaction_{name}"] = body.reaction(u, f)
        if self.block_map is not None:
            out = {k: v for k, v in out.items() if not k.endswith("_base") or k == "reaction_base"}
        return out

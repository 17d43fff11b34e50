"""Structural component of the 3D half model: thermoelastic hexahedral slider and base in
penalty contact (kind ``fe-3d``; the 2D :class:`components.structural.StructuralComponent`'s
physics and contact solve, on 3D bodies).

Each body solves small-strain thermoelasticity (paper Eqs. 15-16) on trilinear hexahedra
(:mod:`components.hex8`), with the symmetry condition ``u_z = 0`` on ``z = 0``, the base bottom and
the slider top (in the slider frame) clamped, and the outer z faces free (``side_faces = "free"``)
or held at ``u_z = 0`` (``"plane-strain"``: the 3D model of a 2D plane-strain scene). The
contact is the 2D kind's: penalty ``p = eps_N <-g>`` at the slider's contact nodes with both
recessions in the gap, Stribeck friction along the slip direction x, each body condensed onto
its contact nodes' x and y DOFs (normal unit loads only; symmetry gives the x rows), the base's
fields mapped bilinearly at ``(x + X, z)`` (:class:`components.interface3d.InterfaceMap3D`).

Condensation in 3D is one back-solve per normal contact DOF, in blocks of ``BLOCK`` right-hand
sides, with the sparse solver of ``solver.sparse`` (PARDISO by default, :mod:`components.solvers`).
Units: m, Pa, N (forces of the half model), K, s.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from . import hex8
from .interface3d import FaceGrid, InterfaceMap3D
from .keys import Key
from .registry import register
from .roles import BuildContext
from .solvers import METHODS, solver
from .structural import ElasticBody, StructuralComponent, structural_arguments

BLOCK = 128  # right-hand sides per condensation back-solve (memory: 8 B x free DOFs x BLOCK)
SIDE_FACES = ("free", "plane-strain")
SOLVER_KEY = Key("solver.sparse", str, "auto", "",
                 "3D kinds: sparse direct solver ('auto': PARDISO where MKL loads, else "
                 "SuperLU); the 2D kinds always use SuperLU", choices=METHODS)


def per_depth_to_total(ports):
    """The 2D ports with per-depth units (N/m, W/m, m^2) turned into the 3D half model's totals
    (N, W, m^3)."""
    units = {"N/m": "N", "W/m": "W", "m^2": "m^3"}
    return tuple(dataclasses.replace(p, unit=units.get(p.unit, p.unit)) for p in ports)


def element_constants(materials) -> dict[str, np.ndarray]:
    """Per-element Lame constants lam, mu (Pa) and thermal stress modulus beta (Pa/K)."""
    E = np.array([m.E for m in materials])
    nu = np.array([m.nu for m in materials])
    alpha = np.array([m.alpha for m in materials])
    return {"lam": E * nu / ((1 + nu) * (1 - 2 * nu)), "mu": E / (2 * (1 + nu)),
            "beta": E * alpha / (1 - 2 * nu)}


class ElasticBody3D(ElasticBody):
    """A hexahedral body condensed onto its contact nodes (see :class:`ElasticBody`); the
    compliance holds the x and y DOFs of the contact nodes (z is never loaded)."""

    def assemble(self):
        """(nodal DOFs (3, nodes), stiffness K, thermal load per kelvin B) by the hex8 kernel."""
        mesh = self.mesh
        self.constants = element_constants(self.materials)
        c = self.constants
        n = mesh.p.shape[1]
        nodal_dofs = 3 * np.arange(n)[None, :] + np.arange(3)[:, None]
        K = hex8.elasticity(mesh.p, mesh.t, c["lam"], c["mu"])
        B = hex8.thermal_coupling(mesh.p, mesh.t, c["beta"])
        return nodal_dofs, K, B

    def _condense(self) -> np.ndarray:
        """Compliance (m/N) of the contact nodes' [x..., y...] DOFs from blocked back-solves of the
        normal unit loads (the x-x block, not needed for the gap, is NaN); the thermal operator
        too where it fits ``thermal_operator_bytes``."""
        nc = self.nodes.size
        pos = self._free_pos
        normal = np.arange(nc, 2 * nc)
        loaded = normal[pos[normal] >= 0]
        keep = np.flatnonzero(pos >= 0)
        cols = np.zeros((2 * nc, loaded.size))
        fits = 8.0 * loaded.size * self.mesh.p.shape[1] <= self.thermal_operator_bytes
        thermal = np.zeros((loaded.size, self.mesh.p.shape[1])) if fits else None
        for start in range(0, loaded.size, BLOCK):
            block = loaded[start:start + BLOCK]
            rhs = np.zeros((self.free.size, block.size))
            rhs[pos[block], np.arange(block.size)] = 1.0
            solved = self.factor.solve(rhs)
            cols[keep, start:start + block.size] = solved[pos[keep]]
            if thermal is not None:
                thermal[start:start + block.size] = (self._B_free.T @ solved).T
        self.thermal_operator = thermal
        C = np.full((2 * nc, 2 * nc), np.nan)
        C[:, loaded] = cols
        C[loaded, :] = cols.T
        return C

    def stress(self, u: np.ndarray, T: np.ndarray | None) -> dict[str, np.ndarray]:
        """Nodal stresses (Pa): the six components and von Mises (lumped L2 projection)."""
        n = self.mesh.p.shape[1]
        dT = np.zeros(n) if T is None else np.asarray(T, dtype=float) - self.T0
        c = self.constants
        return hex8.nodal_stress(self.mesh.p, self.mesh.t, u, dT, c["lam"], c["mu"], c["beta"])


@register
class StructuralComponent3D(StructuralComponent):
    """Slider and base of the 3D half model in penalty contact (see the module docstring).

    side_faces: ``"free"`` (the paper's half model) or ``"plane-strain"`` (``u_z = 0`` on the
    outer z faces too). solver: ``solver.sparse`` (``auto`` | ``pardiso`` | ``superlu``). Other
    arguments as :class:`StructuralComponent`. Forces are those of the half model (N).
    """

    role, kind = "structural", "fe-3d"
    dimensions = (3,)
    scenario_keys = (
        StructuralComponent.scenario_keys[0],
        Key("structural.side_faces", str, "free", "",
            "fe-3d: the outer z faces of both bodies: 'free' (the half model) or 'plane-strain' "
            "(u_z = 0: the 3D model of the 2D plane-strain scene)", choices=SIDE_FACES),
        SOLVER_KEY,
    )

    @classmethod
    def from_scenario(cls, ctx: BuildContext) -> "StructuralComponent3D":
        g = ctx.scenario.get
        return cls(**structural_arguments(ctx),
                   thermal_operator_bytes=1e6 * g("structural.thermal_operator_mb"),
                   side_faces=g("structural.side_faces"), solver_method=g("solver.sparse"))

    def __init__(self, *args, side_faces: str = "free", solver_method: str = "auto", **kwargs):
        if side_faces not in SIDE_FACES:
            raise ValueError(f"structural.side_faces = {side_faces!r}; expected one of {SIDE_FACES}")
        self.side_faces, self.solver = side_faces, solver(solver_method)
        side = {"side": (2,)} if side_faces == "plane-strain" else {}
        self.slider_constraints = {"top": (0, 1, 2), "symmetry": (2,), **side}
        self.base_constraints = {"bottom": (0, 1, 2), "symmetry": (2,), **side}
        super().__init__(*args, **kwargs)
        self.outputs = per_depth_to_total(self.outputs)

    def make_body(self, mesh, materials, constraints, T0, thermal_operator_bytes,
                  **options) -> ElasticBody3D:
        return ElasticBody3D(mesh, materials, constraints, T0,
                             thermal_operator_bytes=thermal_operator_bytes, solver=self.solver,
                             **options)

    @functools.cached_property
    def face_grid(self) -> FaceGrid:
        """The base's contact nodes as an (x, z) grid."""
        return FaceGrid(self.contact_coordinates("base")[:, [0, 2]])

    def interface_map(self, X: float) -> InterfaceMap3D:
        return InterfaceMap3D(self.face_grid, self.contact_coordinates("slider")[:, [0, 2]], X)

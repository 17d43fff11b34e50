"""Heat that leaves a body: convection to an ambient temperature and held temperatures on named
faces (docs/components.md, thermal section; docs/design.md section 6 for the heat audit).

Every face of a body is insulated unless a scenario key says otherwise:

- ``thermal.<body>.convection = { face = h, ... }`` (W/(m^2 K)): the Robin condition
  ``-k dT/dn = h (T - T_ambient)`` on each named face, ``T_ambient`` from ``thermal.T_ambient`` (K);
- ``thermal.<body>.held = { face = T, ... }`` (K): the face is held at ``T`` (a holder, a clamp:
  a Dirichlet condition, applied from the first step on; the initial field is ``loading.T0``).

Faces are named as the meshes of both dimensions name them
(:func:`components.bodies.geometry.build_meshes`, :func:`components.bodies.solid_geometry.build_meshes_3d`):
``top`` (slider, the face away from the contact), ``bottom`` (base, likewise), ``left``
(x = -L/2), ``right`` (x = +L/2), and in 3D ``side`` (the outer z face, both of them in the full model). The contact face is heated by friction, and the 3D
symmetry plane z = 0 is insulated by symmetry: neither takes a condition.

In the discrete form (linear elements) the convection adds ``H_ij = integral over the faces of h
phi_i phi_j`` to the conduction operator and ``H 1 T_ambient`` to the load; a step of ``dt`` loses
``dt 1^T H (T_{n+1} - T_ambient)`` through it. A held node's equation is replaced by its value;
the heat its face draws out over the step is minus the residual of its own row,
``-(A T_{n+1} - b)_held``, so the stored heat, the frictional heat and both losses balance to
round-off (:meth:`components.thermal.fe.HeatBody.step`).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

import numpy as np

from ..keys import Key

BODY_FAR = {"slider": "top", "base": "bottom"}  # the face of each body away from the contact
SHARED_FACES = ("left", "right")
SOLID_FACES = ("side",)  # 3D only
INSULATED = ("contact", "surface", "symmetry")  # faces that take no condition

T_AMBIENT_KEY = Key("thermal.T_ambient", float, 293.15, "K",
                    "fe: ambient temperature of the convection faces (thermal.<body>.convection; "
                    "1 to 5000 K, as loading.T0)", min=1.0, max=5000.0)
BOUNDARY_KEYS = (T_AMBIENT_KEY,) + tuple(
    key for body, far in BODY_FAR.items() for key in (
        Key(f"thermal.{body}.convection", dict[str, float], {}, "W/(m^2 K)",
            f"fe: convection coefficient h >= 0 by face of the {body} to thermal.T_ambient, e.g. "
            f"{{ {far} = 25.0 }}; faces: {far}, left, right (and side in 3D); the rest insulated"),
        Key(f"thermal.{body}.held", dict[str, float], {}, "K",
            f"fe: temperature (> 0) held on faces of the {body} (a holder, a clamp), e.g. "
            f"{{ {far} = 293.15 }}; faces as for convection, each face one condition")))


def faces_of(body: str, dim: int) -> tuple[str, ...]:
    """The faces of ``body`` (``slider``/``base``) that may take a condition in ``dim`` D."""
    return (BODY_FAR[body],) + SHARED_FACES + (SOLID_FACES if dim == 3 else ())


@dataclasses.dataclass(frozen=True)
class HeatBoundary:
    """The conditions of one body: ``convection`` face -> h (W/(m^2 K)) to ``T_ambient`` (K),
    ``held`` face -> T (K). Empty: insulated."""

    convection: Mapping[str, float] = dataclasses.field(default_factory=dict)
    held: Mapping[str, float] = dataclasses.field(default_factory=dict)
    T_ambient: float = 293.15

    def robin(self, mesh) -> Any:
        """``H`` (W/K per node pair; W/(m K) in 2D): the convection faces' ``h`` boundary mass on
        ``mesh``, or None without convection."""
        from skfem import BilinearForm, FacetBasis

        from ..discretisation.fe import scalar_element

        H = None
        for face, h in self.convection.items():
            _check_face(mesh, face)
            basis = FacetBasis(mesh, scalar_element(mesh), facets=mesh.boundaries[face])
            term = BilinearForm(lambda u, v, w: u * v).assemble(basis) * float(h)
            H = term if H is None else H + term
        return H

    def held_values(self, mesh) -> tuple[np.ndarray, np.ndarray]:
        """Held nodes of ``mesh`` and their temperatures (K); a node on two held faces takes the
        face named last."""
        T = np.full(mesh.p.shape[1], np.nan)
        for face, value in self.held.items():
            _check_face(mesh, face)
            T[np.unique(mesh.facets[:, mesh.boundaries[face]])] = float(value)
        nodes = np.flatnonzero(np.isfinite(T))
        return nodes, T[nodes]


def _check_face(mesh, face: str) -> None:
    if face not in mesh.boundaries or face in INSULATED:
        names = sorted(set(mesh.boundaries) - set(INSULATED))
        raise ValueError(f"no face {face!r} for a heat condition on this mesh (faces: {names})")


def boundary_of(get, body: str) -> HeatBoundary:
    """The conditions of ``body`` from a validated scenario's ``get``."""
    return HeatBoundary(dict(get(f"thermal.{body}.convection")), dict(get(f"thermal.{body}.held")),
                        float(get("thermal.T_ambient")))


def boundary_checks(v: Mapping[str, Any]) -> list[str]:
    """Messages (empty if all hold) naming key and value for: a face the body does not have in
    ``geometry.dimension`` (or one that takes no condition), h < 0, a held T <= 0, a face with
    two conditions, and conditions in a scene without the ``fe`` thermal kind (they would be
    ignored)."""
    errors: list[str] = []
    dim = v["geometry.dimension"]
    chosen = False
    for body in BODY_FAR:
        allowed = faces_of(body, dim)
        conv, held = v[f"thermal.{body}.convection"], v[f"thermal.{body}.held"]
        chosen = chosen or bool(conv) or bool(held)
        for what, table, ok, bound in (  # h up to 1e7 (boiling water is ~1e5), T as loading.T0
                ("convection", conv, lambda x: 0 <= x <= 1e7, "in [0, 1e7] W/(m^2 K)"),
                ("held", held, lambda x: 1.0 <= x <= 5000.0, "in [1, 5000] K")):
            for face, value in table.items():
                key = f"thermal.{body}.{what}.{face}"
                if face not in allowed:
                    errors.append(f"{key} = {value}: the {body} has no face {face!r} for a heat "
                                  f"condition in {dim}D (faces: {', '.join(allowed)})")
                elif not ok(value):
                    errors.append(f"{key} = {value} must be {bound}")
        for face in sorted(set(conv) & set(held)):
            errors.append(f"thermal.{body}.convection.{face} and thermal.{body}.held.{face}: "
                          f"one condition per face")
    if chosen and not (v["physics.thermal"] and v["components.thermal"] == "fe"):
        errors.append(f"thermal.<body>.convection/held are set but physics.thermal = "
                      f"{str(v['physics.thermal']).lower()}, components.thermal = "
                      f"{v['components.thermal']!r}: only the 'fe' thermal kind takes them")
    return errors

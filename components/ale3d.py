"""ALE wear front of a hexahedral body of the 3D half model (:class:`AleMesh3D`).

As in 2D (:mod:`components.ale`): the worn contact face recedes along y by the recession ``h``
(the slider's up, the base's down), every node moves along y only, interior nodes follow by
harmonic extension, and the far face (slider ``top``, base ``bottom``) is held. In 3D the base's
top face outside the contact footprint is held too (it never wears and keeps its shape); the
side, end and symmetry faces keep their planes (their nodes move within them, along y).

With x and z fixed, each hexahedron's volume is linear in its nodes' y-displacements
(:func:`components.hex8.volume_gradient`), so the swept volume is exactly the gradient times the
displacement, and it equals ``integral of h dA`` over the bilinear contact faces to round-off.
Units: m, m^3 (the half model's volumes), m/s.
"""

from __future__ import annotations

import numpy as np

from . import hex8
from .ale import AleMesh
from .fe import boundary_weights
from .structural3d import per_depth_to_total


class AleMesh3D(AleMesh):
    """Mesh motion of one hexahedral body; outputs ``swept_area``/``worn_area`` are volumes
    (m^3) here (the port names are the 2D ones). Arguments as :class:`AleMesh`."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.outputs = per_depth_to_total(self.outputs)

    def contact_weights(self) -> np.ndarray:
        """Weights (m^2 per contact node): the worn volume integrates h's bilinear interpolant
        over the whole top face (h = 0 outside the contact footprint: the facets around the
        footprint move too)."""
        return boundary_weights(self.mesh, self.nodes, "surface")

    def held_nodes(self, far: str) -> np.ndarray:
        """The far face's nodes and the top face's nodes outside the contact footprint."""
        b = self.mesh.boundaries
        faces = [b[far]] + ([b["surface"]] if "surface" in b else [])
        return np.unique(np.concatenate([self.mesh.facets[:, f].ravel() for f in faces]))

    def signed_measures(self, coords: np.ndarray) -> np.ndarray:
        """Signed volume (m^3) of every hexahedron at ``coords`` (m)."""
        return hex8.signed_volumes(coords, self.mesh.t)

    def corner_jacobians(self, coords: np.ndarray) -> np.ndarray:
        """det J at the 8 corners of every hexahedron at ``coords``, (8, elements)."""
        return hex8.corner_jacobians(coords, self.mesh.t)

    def measure_gradient(self) -> np.ndarray:
        """d(mesh volume)/d(y_k) (m^2): exact, each hexahedron's volume is linear in its nodes' y."""
        return hex8.volume_gradient(self.mesh.p, self.mesh.t)

    def contact_facet_measures(self, corners: np.ndarray) -> np.ndarray:
        """Area (m^2) of each contact face (an x-z rectangle) given by its corner nodes."""
        p = self.mesh.p
        return np.ptp(p[0, corners], axis=0) * np.ptp(p[2, corners], axis=0)

"""The wear front of the 3D half model (kind ``ale-3d``): the 2D kind's post stage
(:class:`components.wear_front.WearFront`) on hexahedral bodies (:class:`components.ale3d.AleMesh3D`).

Outputs per worn body ``swept_<body>`` and ``worn_<body>`` are volumes of the half model (m^3),
``reassemblies`` a count. The Laplace operators are factorised by ``solver.sparse``.
"""

from __future__ import annotations

from .ale3d import AleMesh3D
from .registry import register
from .roles import BuildContext
from .solvers import solver
from .structural3d import SOLVER_KEY, per_depth_to_total
from .wear_front import WearFront


@register
class WearFront3D(WearFront):
    """ALE of the worn hexahedral bodies (see :class:`WearFront`); ``solver_method``:
    ``auto`` | ``pardiso`` | ``superlu``."""

    role, kind = "wear_front", "ale-3d"
    dimensions = (3,)
    scenario_keys = (*WearFront.scenario_keys, SOLVER_KEY)

    @classmethod
    def from_scenario(cls, ctx: BuildContext, bodies: tuple[str, ...], structural,
                      thermal) -> "WearFront3D":
        g = ctx.scenario.get
        return cls({b: ctx.meshes[b] for b in bodies}, structural, thermal,
                   threshold=g("ale.reassembly_threshold"), solver_method=g("solver.sparse"))

    def __init__(self, *args, solver_method: str = "auto", **kwargs):
        self.solver = solver(solver_method)
        super().__init__(*args, **kwargs)
        self.outputs = per_depth_to_total(self.outputs)

    def make_ale(self, mesh, body: str, threshold: float, remesh_quality: float) -> AleMesh3D:
        """The hexahedral body's mesh motion; no re-meshing in 3D (``ale.remesh_quality`` is the
        2D kind's: the base's columns outside the contact footprint end on the held top face)."""
        return AleMesh3D(mesh, body, threshold, 0.0, solver=self.solver)

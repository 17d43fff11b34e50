"""Mapping between the slider's and the base's contact nodes at the sliding offset X(t).

The slider's contact node at ``x`` (its own frame, m) lies over the base surface
at ``x + X``. ``P`` interpolates base nodal values linearly at those points:

- consistent (fields: temperature, recession, displacement): ``f_s = P f_b``;
- conservative (nodal forces, nodal heat rates): ``F_b = P^T F_s``.

Every row of ``P`` sums to one, so the conservative map keeps totals exactly
(``sum(P^T F) = sum(F)``). 2D (contact lines along x).
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.sparse as sp


class InterfaceMap:
    """Linear interpolation matrix from base contact nodes to slider contact nodes."""

    def __init__(self, base_x: np.ndarray, slider_x: np.ndarray, offset: float):
        base_x = np.asarray(base_x, dtype=float)
        points = np.asarray(slider_x, dtype=float) + float(offset)
        if np.any(np.diff(base_x) <= 0):
            raise ValueError("base contact nodes must be sorted by x without repeats")
        tol = 1e-9 * (base_x[-1] - base_x[0])
        if points.min() < base_x[0] - tol or points.max() > base_x[-1] + tol:
            raise ValueError(
                f"slider contact at offset X = {offset:.6g} m spans [{points.min():.6g}, "
                f"{points.max():.6g}] m, outside the base surface [{base_x[0]:.6g}, {base_x[-1]:.6g}] m")
        points = np.clip(points, base_x[0], base_x[-1])
        seg = np.clip(np.searchsorted(base_x, points, side="right") - 1, 0, base_x.size - 2)
        self.offset = float(offset)
        self.points = points
        self.segment = seg  # base segment [seg, seg + 1] under each slider node
        self.t = (points - base_x[seg]) / (base_x[seg + 1] - base_x[seg])  # position in it
        self.n_base = base_x.size

    @functools.cached_property
    def P(self) -> sp.csr_matrix:
        """The interpolation matrix (slider nodes x base nodes)."""
        n = self.segment.size
        rows = np.repeat(np.arange(n), 2)
        cols = np.column_stack([self.segment, self.segment + 1]).ravel()
        vals = np.column_stack([1.0 - self.t, self.t]).ravel()
        return sp.csr_matrix((vals, (rows, cols)), shape=(n, self.n_base))

    def to_slider(self, base_values: np.ndarray) -> np.ndarray:
        """Consistent map of a base nodal field onto the slider's contact nodes."""
        f = np.asarray(base_values)
        return (1.0 - self.t) * f[self.segment] + self.t * f[self.segment + 1]

    def to_base(self, slider_loads: np.ndarray) -> np.ndarray:
        """Conservative map of slider nodal loads (N/m, W/m) onto the base's contact nodes."""
        F = np.asarray(slider_loads)
        return (np.bincount(self.segment, (1.0 - self.t) * F, self.n_base)
                + np.bincount(self.segment + 1, self.t * F, self.n_base))

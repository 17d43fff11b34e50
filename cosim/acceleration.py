"""Fixed-point acceleration for the coupling iterations of one time window.

The master iterates ``x -> H(x)`` on the scaled coupling vector ``x`` (each
field divided by its magnitude, so Pa, K and m weigh alike) and asks the
acceleration for the next iterate from the current one and its image
``H(x)``. The residual is ``r = H(x) - x``.

- ``constant``: ``x+ = x + omega r`` (under-relaxation).
- ``aitken``: dynamic relaxation, ``omega_k = -omega_{k-1} r_{k-1}.(r_k - r_{k-1}) / |r_k - r_{k-1}|^2``,
  restarted from ``omega`` at every window (Küttler & Wall 2008).
- ``iqn-ils``: interface quasi-Newton with inverse Jacobian from least squares
  (Degroote et al. 2009): ``x+ = H(x) + W alpha``, ``alpha = argmin |V alpha + r|``
  with ``V``, ``W`` the differences of residuals and of images. Columns of the
  last ``reuse`` windows are kept; a QR filter drops columns whose ``|R_ii|`` is
  below ``qr_filter`` times the largest, so the least-squares problem stays
  well conditioned.
"""

from __future__ import annotations

from collections import deque

import numpy as np

SCHEMES = ("constant", "aitken", "iqn-ils")


class Acceleration:
    """Constant under-relaxation; the base of the other schemes."""

    def __init__(self, relaxation: float = 0.5):
        if not 0 < relaxation <= 1:
            raise ValueError(f"coupling.relaxation = {relaxation} must be in (0, 1]")
        self.relaxation = relaxation

    def start_window(self) -> None:
        """Forget this window's iterates (called before its first iteration)."""
        self._x = self._H = None

    def next(self, x: np.ndarray, H: np.ndarray) -> np.ndarray:
        """Next iterate from the current one ``x`` and its image ``H``."""
        return x + self.relaxation * (H - x)

    def end_window(self) -> None:
        """The window converged; keep what later windows reuse."""

    def past(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """What later windows reuse (a checkpoint saves it): none here."""
        return []

    def load_past(self, past: list[tuple[np.ndarray, np.ndarray]]) -> None:
        """Take a :meth:`past` back (resuming from a checkpoint)."""


class Aitken(Acceleration):
    def start_window(self) -> None:
        self._r_prev = None
        self._omega = self.relaxation

    def next(self, x, H):
        r = H - x
        if self._r_prev is not None:
            dr = r - self._r_prev
            denom = float(dr @ dr)
            if denom > 0:
                self._omega = -self._omega * float(self._r_prev @ dr) / denom
        self._r_prev = r
        return x + self._omega * r


class IQNILS(Acceleration):
    def __init__(self, relaxation: float = 0.5, reuse: int = 8, qr_filter: float = 1e-8):
        super().__init__(relaxation)
        if reuse < 0:
            raise ValueError(f"coupling.reuse = {reuse} must be >= 0")
        if not qr_filter > 0:
            raise ValueError(f"coupling.qr_filter = {qr_filter} must be > 0")
        self.qr_filter = qr_filter
        self._past: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=reuse)

    def start_window(self) -> None:
        self._r_prev = self._H_prev = None
        self._V: list[np.ndarray] = []
        self._W: list[np.ndarray] = []

    def next(self, x, H):
        r = H - x
        if self._r_prev is not None:
            self._V.insert(0, r - self._r_prev)
            self._W.insert(0, H - self._H_prev)
        self._r_prev, self._H_prev = r, H
        V = self._V + [col for past_V, _ in self._past for col in past_V.T]
        W = self._W + [col for _, past_W in self._past for col in past_W.T]
        if not V or V[0].shape != r.shape:
            return x + self.relaxation * r
        V, W = np.column_stack(V), np.column_stack(W)
        keep = self._filter(V)
        if keep.size == 0:
            return x + self.relaxation * r
        Q, R = np.linalg.qr(V[:, keep])
        alpha = np.linalg.solve(R, -(Q.T @ r))
        return H + W[:, keep] @ alpha

    def _filter(self, V: np.ndarray) -> np.ndarray:
        """Indices of the columns kept by the QR filter (newest first)."""
        keep = list(range(min(V.shape)))  # at most as many columns as rows: R stays square
        while keep:
            R = np.linalg.qr(V[:, keep], mode="r")
            diag = np.abs(np.diag(R))
            bad = np.flatnonzero(diag <= self.qr_filter * diag.max())
            if bad.size == 0:
                break
            del keep[bad[0]]
        return np.array(keep, dtype=int)

    def end_window(self) -> None:
        if self._V and self._past.maxlen:
            self._past.appendleft((np.column_stack(self._V), np.column_stack(self._W)))

    def past(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The (V, W) column blocks of the reused windows, newest first."""
        return [(V.copy(), W.copy()) for V, W in self._past]

    def load_past(self, past) -> None:
        self._past.clear()
        self._past.extend((np.array(V), np.array(W)) for V, W in past)

    def reset(self) -> None:
        """Drop reused columns (after a step-size change the old differences no longer fit)."""
        self._past.clear()


def make(name: str, relaxation: float = 0.5, reuse: int = 8, qr_filter: float = 1e-8) -> Acceleration:
    """The acceleration named ``name`` (one of SCHEMES)."""
    if name == "constant":
        return Acceleration(relaxation)
    if name == "aitken":
        return Aitken(relaxation)
    if name == "iqn-ils":
        return IQNILS(relaxation, reuse, qr_filter)
    raise ValueError(f"coupling.acceleration = {name!r}; expected one of {SCHEMES}")

"""Coulomb friction with stick and slip on the condensed contact interface (docs/design.md section 3b).

Unknowns at the slider's contact nodes: the pressure ``p`` and the shear traction ``tau`` (Pa,
on the slider along x), and under force control the vertical offset ``Y`` (m). With the
condensed operators ``A_ab`` (m/Pa: relative displacement of slider and base in direction
``a`` at the slider's nodes per traction in direction ``b``, both bodies and the contact
weights included), the normal gap and the relative tangential displacement are

    g_n = g_n0 + Y + A_nn p + A_nt tau,        g_t = g_t0 + A_tn p + A_tt tau,

(``g_t0``: the rigid sliding offset X plus any thermal displacement). Contact is a normal
penalty, friction a tangential penalty with return mapping (the elastoplastic analogy of
friction): each node keeps the plastic (slipped) part ``g_pl`` of its tangential displacement;

- open (``p_trial = -eps_n g_n <= 0``): ``p = tau = 0``;
- stick (``|tau_trial| <= mu p``, ``tau_trial = -eps_t (g_t - g_pl)``): ``tau = tau_trial``;
- slip: ``tau = mu p sign(tau_trial)``, and the node slips: ``g_pl <- g_t + tau / eps_t``.

The local slip of a window is the change of ``g_pl`` (rigid stroke plus elastic deformation,
in the slipping zone only); over the window's length it is the slip speed the wear laws get.

Solution: a semi-smooth Newton (primal-dual active set) on the node states. For fixed states
the equations are linear and are solved exactly; the iteration stops when the solution
reproduces the states (a cycle of states is an error: the master then cuts the step). The
solution depends only on the states it settles on, so two things that only save work are kept:
the LU factors of the linear system per set of node states on the operator
(:attr:`InterfaceOperator.factors`: a window's coupling iterations and the next cycles meet the
same operator and states again), and the caller may pass the states of an earlier solution as
the first guess (``guess``). Units: m, Pa, N/m (forces per unit depth).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

OPEN, STICK, SLIP_POS, SLIP_NEG = 0, 1, 2, 3
FRESH_STICK = 4  # in a factorisation's key: a fresh node that sticks (its row is tau_i = 0)
FACTORS_KEPT = 8  # LU factorisations kept per operator, the most recently used


class StickSlipError(RuntimeError):
    """The stick-slip iteration did not settle; the message says how far it got."""


@dataclass(frozen=True)
class InterfaceOperator:
    """The condensed relative-displacement operators (m/Pa) on the slider's contact nodes, and
    the LU factors of the stick-slip systems solved with them (key: the node states and the
    problem's constants, :meth:`StickSlip.system`; at most :data:`FACTORS_KEPT`)."""

    nn: np.ndarray
    nt: np.ndarray
    tn: np.ndarray
    tt: np.ndarray
    factors: dict = dataclasses.field(default_factory=dict, compare=False, repr=False)

    @functools.cached_property
    def tt_diagonal(self) -> np.ndarray:
        """The diagonal of ``tt`` (m/Pa): each node's own tangential compliance."""
        return np.diag(self.tt).copy()

    @property
    def nbytes(self) -> int:
        """Memory held (bytes): the four blocks and the kept factorisations."""
        return (sum(a.nbytes for a in (self.nn, self.nt, self.tn, self.tt))
                + sum(s.lu.nbytes for s in self.factors.values()))


@dataclass(frozen=True)
class LinearSystem:
    """The linear equations of fixed node states, factorised: the contact nodes ``C``, the
    sticking nodes with a tangential spring ``S`` and their rows, the LU factors
    (LAPACK ``dgetrf``) and the force row's scale (m, the mean contact weight)."""

    C: np.ndarray
    S: np.ndarray
    s_rows: np.ndarray
    lu: np.ndarray
    piv: np.ndarray
    scale: float


@dataclass(frozen=True)
class Solution:
    """One step's solution: pressure ``p`` and shear traction ``tau`` (Pa), offset ``Y`` (m),
    the semi-smooth Newton's iterations, the node states it settled on and the gaps (m) they
    give (normal ``gn``, relative tangential displacement ``gt``)."""

    p: np.ndarray
    tau: np.ndarray
    Y: float
    iterations: int
    state: np.ndarray
    gn: np.ndarray
    gt: np.ndarray


@dataclass(frozen=True)
class StickSlip:
    """The problem of one step: the operator, the rigid gaps (m), the plastic slips at the
    step's start (m), the friction coefficient, the penalties (Pa/m), the contact weights (m),
    the normal force (N/m, None: Y given) and which nodes were open at the step's start
    (``fresh``: a node that touches down during the step carries no shear in it, its
    tangential spring starting from where it lands; else it would have to stick against the
    whole step's relative motion).
    """

    op: InterfaceOperator
    gn0: np.ndarray
    gt0: np.ndarray
    g_pl: np.ndarray
    mu: float
    eps_n: float
    eps_t: float
    weights: np.ndarray
    load: float | None
    fresh: np.ndarray | None = None
    damping: float = 0.3

    def reference(self, gt: np.ndarray) -> np.ndarray:
        """The plastic slips (m) the tangential springs are measured from: the step's start
        values, and for fresh nodes the present relative displacement ``gt`` (m)."""
        return self.g_pl if self.fresh is None else np.where(self.fresh, gt, self.g_pl)

    def gaps(self, p: np.ndarray, tau: np.ndarray, Y: float) -> tuple[np.ndarray, np.ndarray]:
        """Normal gap and relative tangential displacement (m) for tractions p, tau and offset Y."""
        op = self.op
        return self.gn0 + Y + op.nn @ p + op.nt @ tau, self.gt0 + op.tn @ p + op.tt @ tau

    @property
    def c_t(self) -> np.ndarray:
        """Per node, the stiffness (Pa/m) of the tangential state update: ``damping`` times the
        bodies' own tangential stiffness 1/A_tt[i, i], at most eps_t (which the penalty would
        give)."""
        return np.minimum(self.eps_t, self.damping / np.maximum(self.op.tt_diagonal, 1e-300))

    def states(self, p: np.ndarray, tau: np.ndarray, Y: float,
               gaps: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Node states (OPEN, STICK, SLIP_POS, SLIP_NEG) that the solution (p, tau, Y) implies.

        A node sticks if ``tau - c_t s`` lies within the friction cone, ``s = g_t - g_pl +
        tau/eps_t`` being the slip the solution implies (0 when its stick is consistent); the
        semi-smooth Newton converges to the same solution for any ``c_t > 0``, and ``c_t`` of
        the bodies' own stiffness rather than the stiff penalty keeps it from cycling.
        ``gaps``: :meth:`gaps` of (p, tau, Y) where already known."""
        gn, gt = self.gaps(p, tau, Y) if gaps is None else gaps
        p_trial = -self.eps_n * gn
        tau_trial = tau - self.c_t * (gt - self.reference(gt) + tau / self.eps_t)
        state = np.where(tau_trial >= 0, SLIP_POS, SLIP_NEG)
        state[np.abs(tau_trial) <= self.mu * p_trial] = STICK
        state[p_trial <= 0] = OPEN
        if self.load is not None and not np.any(state != OPEN):  # force control needs contact
            i = int(np.argmin(gn))
            state[i] = STICK if abs(tau_trial[i]) <= self.mu * max(p_trial[i], 0.0) else (
                SLIP_POS if tau_trial[i] >= 0 else SLIP_NEG)
        return state

    def system(self, state: np.ndarray) -> LinearSystem:
        """The factorised equations for fixed node states: from the operator's kept factors when
        the same states (fresh sticking nodes told apart) and constants met it before, else
        assembled, factorised and kept (the least recently used beyond :data:`FACTORS_KEPT`
        dropped)."""
        code = state if self.fresh is None else np.where(self.fresh & (state == STICK),
                                                        FRESH_STICK, state)
        key = (code.astype(np.int8).tobytes(), self.mu, self.eps_n, self.eps_t,
               self.load is not None, self.weights.tobytes())
        factors = self.op.factors
        found = factors.pop(key, None)  # re-inserted below: the most recently used last
        if found is None:
            found = self._factorise(state)
        factors[key] = found
        while len(factors) > FACTORS_KEPT:
            del factors[next(iter(factors))]
        return found

    def _factorise(self, state: np.ndarray) -> LinearSystem:
        """Assemble and LU-factorise the equations of fixed node states (:meth:`solve_states`)."""
        op, en, et = self.op, self.eps_n, self.eps_t
        C = np.flatnonzero(state != OPEN)
        S = np.flatnonzero(state == STICK)
        if self.fresh is not None:  # a fresh node sticks without shear: its row is tau_i = 0
            S = S[~self.fresh[S]]
        n = C.size
        pos = np.full(self.gn0.size, -1)
        pos[C] = np.arange(n)
        force = self.load is not None
        scale = float(np.mean(self.weights[C])) if force and n else 1.0
        s_rows = n + pos[S]
        if n == 0:  # no contact: nothing to solve
            return LinearSystem(C, S, s_rows, np.zeros((0, 0)), np.zeros(0, np.int32), scale)
        size = 2 * n + force
        J = np.zeros((size, size))
        # normal rows: p_i + eps_n (A_nn p + A_nt tau + Y)_i = -eps_n gn0_i
        J[:n, :n] = en * op.nn[np.ix_(C, C)] + np.eye(n)
        J[:n, n:2 * n] = en * op.nt[np.ix_(C, C)]
        if force:  # Y scaled as eps_n Y (Pa), the force row by the mean contact weight
            J[:n, 2 * n] = 1.0
            J[2 * n, :n] = self.weights[C] / scale
        # tangential rows: stick: tau_i + eps_t (A_tn p + A_tt tau)_i = -eps_t (gt0 - g_pl)_i;
        # slip: tau_i -+ mu p_i = 0
        rows = n + np.arange(n)
        J[rows, n + np.arange(n)] = 1.0
        if S.size:
            J[np.ix_(s_rows, np.arange(n))] += et * op.tn[np.ix_(S, C)]
            J[np.ix_(s_rows, n + np.arange(n))] += et * op.tt[np.ix_(S, C)]
        for code, sign in ((SLIP_POS, 1.0), (SLIP_NEG, -1.0)):
            K = np.flatnonzero(state == code)
            J[n + pos[K], pos[K]] = -sign * self.mu
        lu, piv, info = lapack.dgetrf(J)  # what scipy.linalg.lu_factor calls
        if info:
            raise np.linalg.LinAlgError(f"Singular matrix (LAPACK dgetrf info = {info})")
        return LinearSystem(C, S, s_rows, lu, piv, scale)

    def solve_states(self, state: np.ndarray, Y: float) -> tuple[np.ndarray, np.ndarray, float]:
        """The exact solution (p, tau, Y) for fixed node states."""
        system = self.system(state)
        C, S, n = system.C, system.S, system.C.size
        p, tau = np.zeros(self.gn0.size), np.zeros(self.gn0.size)
        if n == 0:
            return p, tau, Y
        force = self.load is not None
        r = np.zeros(2 * n + force)
        r[:n] = -self.eps_n * self.gn0[C]
        if force:
            r[2 * n] = self.load / system.scale
        else:
            r[:n] -= self.eps_n * Y
        r[system.s_rows] = -self.eps_t * (self.gt0[S] - self.g_pl[S])
        full, _ = lapack.dgetrs(system.lu, system.piv, r)  # scipy.linalg.lu_solve's call
        p[C], tau[C] = full[:n], full[n:2 * n]
        if force:
            Y = full[2 * n] / self.eps_n
        return p, tau, Y


DAMPINGS = (0.3, 3.0, np.inf)  # the state update's stiffness, in 1/A_tt[i, i]; inf: eps_t


def solve_stick_slip(problem: StickSlip, p0: np.ndarray, tau0: np.ndarray, Y0: float,
                     max_iterations: int = 60, guess: np.ndarray | None = None) -> Solution:
    """The :class:`Solution` of one step from the start values p0, tau0 (Pa), Y0 (m) (the last
    solution: a warm start). Raises :class:`StickSlipError`.

    guess: node states to try first (those of an earlier solution at the same offset: a
    window's coupling iterations, the same point of the last cycle); where they do not reproduce
    themselves, the iteration goes on from the solution they gave. The result is the same either
    way (the states it settles on define it); the guess saves iterations.

    The state update starts with the stiffness 0.3/A_tt[i, i]: with the penalty eps_t itself
    the states cycle at the first step of a fretting stroke (the whole contact flips between
    stick and slip). Should they cycle still (a node at the contact edge flipping between stick
    and open, the damped update never offering it slip), the iteration goes on from where it
    is with the stiffer updates of :data:`DAMPINGS` (measured on McColl's fretting case and the
    Cattaneo-Mindlin cylinder, tests/test_coulomb.py)."""
    p, tau, Y = p0, tau0, Y0
    it = 0
    for damping in DAMPINGS:
        problem = dataclasses.replace(problem, damping=damping)
        state = problem.states(p, tau, Y) if guess is None else guess
        guess = None
        seen = {state.tobytes()}
        while it < max_iterations:
            it += 1
            p, tau, Y = problem.solve_states(state, Y)
            gaps = problem.gaps(p, tau, Y)
            new = problem.states(p, tau, Y, gaps)
            if np.array_equal(new, state):
                return Solution(p, tau, Y, it, state, *gaps)
            if new.tobytes() in seen:
                break  # a cycle: try the next update stiffness
            seen.add(new.tobytes())
            state = new
    raise StickSlipError(f"the node states cycle or still change after {it} iterations with "
                         f"every state-update stiffness {DAMPINGS}")


def plastic_slip(problem: StickSlip, solution: Solution) -> tuple[np.ndarray, np.ndarray]:
    """The plastic slips (m) after the step of ``solution``, and the local slip (m) of the step.

    The plastic slip stays where the node sticks, becomes ``g_t + tau/eps_t`` where it slips
    and follows ``g_t`` where it is open (no tangential spring is kept out of contact). The
    local slip is its change at the nodes in contact; zero at open nodes and at fresh ones (a
    node that has just touched down has not slid over the other surface)."""
    state, gt = solution.state, solution.gt
    g_pl = np.where(state == STICK, problem.reference(gt), gt + solution.tau / problem.eps_t)
    slip = np.where(state == OPEN, 0.0, g_pl - problem.reference(gt))
    return g_pl, slip

"""Linearisation of the derived open-loop model at the upright equilibrium.

The plant is :func:`models.dynamics.functions` ``.f_min`` (minimal state
``x7 = (x, y, psi, theta, v, psid, thetad)``, input ``u = (F, tau)``), generated
from the Lagrange--d'Alembert derivation.  Its equilibria with the pendulum
upright are ``theta = 0``, all velocities zero, ``u = 0``, at *any*
``(x, y, psi)``.  This module provides

* :func:`linearize` -- exact Jacobians by CasADi AD (``jac_min``) at such a
  point, a python-control :class:`control.StateSpace`, and a central
  finite-difference cross-check;
* :func:`controllability` -- rank of the controllability matrix, the PBH test
  at every eigenvalue, and an orthonormal basis of the uncontrollable
  directions (the left null space of the controllability matrix);
* :func:`physical_transform` / :func:`controllable_decomposition` -- the
  controllable/uncontrollable split, both in an SVD basis and in physical
  coordinates ``z = (p, e_psi, theta, v, psid, thetad | w)`` with
  ``p = x cos psi0 + y sin psi0`` (along the heading) and
  ``w = -x sin psi0 + y cos psi0`` (sideways);
* :func:`brockett_gap` -- a numerical illustration of why Brockett's necessary
  condition fails.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.optimize import least_squares

from analysis.config.names import CONTROLLABLE_COORDS
from analysis.numerics.lazy import lazy_module
from models import dynamics as dyn
from models.dynamics import MINIMAL_STATE
from models.parameters import ReducedParams

control = lazy_module("control")
"""python-control, loaded on first use (a command that reads a cached design does not pay
for importing it)."""

UNCONTROLLABLE_COORDS = ("w",)
"""The sideways offset ``w = -x sin psi0 + y cos psi0``."""
FORWARD = (0, 2, 3, 5)
"""Indices of the forward cart-pendulum ``(p, theta, v, thetad)`` in ``z``."""
HEADING = (1, 4)
"""Indices of the heading loop ``(e_psi, psid)`` in ``z``."""
RANK_TOL = 1e-9
"""Relative singular-value threshold for numerical ranks."""


def equilibrium(heading: float = 0.0, x: float = 0.0, y: float = 0.0) -> np.ndarray:
    """The upright equilibrium ``x7 = (x, y, heading, 0, 0, 0, 0)``."""
    return np.array([x, y, heading, 0.0, 0.0, 0.0, 0.0])


@dataclass
class Linearization:
    """Linear model ``d(dx)/dt = A dx + B du`` at an upright equilibrium.

    Attributes
    ----------
    A, B : numpy.ndarray
        Exact Jacobians (AD), shapes (7, 7) and (7, 2).
    x0, u0 : numpy.ndarray
        The linearisation point.
    heading : float
        ``psi0`` [rad].
    sys : control.StateSpace
        ``(A, B, I, 0)`` with state names of :data:`models.dynamics.MINIMAL_STATE`.
    A_fd, B_fd : numpy.ndarray
        Central finite-difference Jacobians.
    fd_step : float
    fd_error : float
        ``max(|A - A_fd|, |B - B_fd|)``.
    equilibrium_residual : float
        ``|f(x0, u0)|_inf`` (zero at an equilibrium).
    """

    A: np.ndarray
    B: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    heading: float
    sys: control.StateSpace
    A_fd: np.ndarray
    B_fd: np.ndarray
    fd_step: float
    fd_error: float
    equilibrium_residual: float


def finite_difference_jacobians(params: ReducedParams, x0: np.ndarray, u0: np.ndarray,
                                step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central finite-difference Jacobians of ``f_min`` (all columns in one mapped call).

    Parameters
    ----------
    params : ReducedParams
    x0, u0 : numpy.ndarray
        Point, shapes (7,) and (2,).
    step : float
        Absolute perturbation ``h``; the error is ``O(h^2)`` plus round-off ``O(eps/h)``.

    Returns
    -------
    A_fd, B_fd : numpy.ndarray
    """
    f = dyn.functions().f_min
    p = dyn.params_vector(params)
    n, m = 7, 2
    X = np.repeat(np.asarray(x0, float)[:, None], 2 * (n + m), axis=1)
    U = np.repeat(np.asarray(u0, float)[:, None], 2 * (n + m), axis=1)
    for j in range(n):
        X[j, 2 * j] += step
        X[j, 2 * j + 1] -= step
    for j in range(m):
        U[j, 2 * (n + j)] += step
        U[j, 2 * (n + j) + 1] -= step
    out = np.asarray(f.map(2 * (n + m))(X, U, np.repeat(p[:, None], 2 * (n + m), axis=1)))
    D = (out[:, 0::2] - out[:, 1::2]) / (2 * step)
    return D[:, :n], D[:, n:]


def linearize(params: ReducedParams, heading: float = 0.0, x: float = 0.0, y: float = 0.0,
              fd_step: float = 1e-6) -> Linearization:
    """Linearise the derived model at the upright equilibrium by AD, with an FD check.

    Parameters
    ----------
    params : ReducedParams
    heading, x, y : float
        The equilibrium's heading ``psi0`` [rad] and position [m] (any value).
    fd_step : float
        Step of the central finite differences.

    Returns
    -------
    Linearization
    """
    fn = dyn.functions()
    p = dyn.params_vector(params)
    x0 = equilibrium(heading, x, y)
    u0 = np.zeros(2)
    A, B = (np.asarray(M, dtype=float) for M in fn.jac_min(x0, u0, p))
    A_fd, B_fd = finite_difference_jacobians(params, x0, u0, fd_step)
    err = float(max(np.max(np.abs(A - A_fd)), np.max(np.abs(B - B_fd))))
    res = float(np.max(np.abs(np.asarray(fn.f_min(x0, u0, p)))))
    sys = control.ss(A, B, np.eye(7), np.zeros((7, 2)), states=list(MINIMAL_STATE),
                     inputs=["F", "tau"], outputs=list(MINIMAL_STATE))
    return Linearization(A, B, x0, u0, float(heading), sys, A_fd, B_fd, fd_step, err, res)


@dataclass
class PBHEntry:
    """PBH test at one eigenvalue: ``rank [lambda I - A, B]``."""

    eigenvalue: complex
    multiplicity: int
    rank: int
    controllable: bool
    left_null_vectors: list[list[float]] = field(default_factory=list)


@dataclass
class Controllability:
    """Controllability of ``(A, B)``.

    Attributes
    ----------
    rank : int
        Numerical rank of ``[B, AB, ..., A^{n-1}B]``.
    n : int
        State dimension.
    singular_values : numpy.ndarray
        Singular values of the (column-scaled) controllability matrix.
    pbh : list of PBHEntry
        One entry per distinct eigenvalue of ``A``.
    controllable_basis : numpy.ndarray
        Orthonormal basis of the controllable subspace (n x rank).
    uncontrollable_basis : numpy.ndarray
        Orthonormal basis of its orthogonal complement (n x (n - rank)): the
        directions no input can move the linearised state along.
    """

    rank: int
    n: int
    singular_values: np.ndarray
    pbh: list[PBHEntry]
    controllable_basis: np.ndarray
    uncontrollable_basis: np.ndarray


def _distinct_eigenvalues(A: np.ndarray, tol: float = 1e-6) -> list[tuple[complex, int]]:
    lam = np.linalg.eigvals(A)
    out: list[list] = []
    for val in lam:
        for entry in out:
            if abs(entry[0] - val) <= tol * max(1.0, abs(val)):
                entry[1] += 1
                break
        else:
            out.append([complex(val), 1])
    # snap tiny parts (multiple eigenvalues spread by round-off)
    return [(complex(round(v.real, 12), round(v.imag, 12)), k) for v, k in out]


def controllability(A: np.ndarray, B: np.ndarray, tol: float = RANK_TOL) -> Controllability:
    """Kalman rank and PBH test of ``(A, B)``.

    Parameters
    ----------
    A, B : numpy.ndarray
    tol : float
        A singular value counts as zero below ``tol * s_max``.

    Returns
    -------
    Controllability
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    n = A.shape[0]
    C = np.asarray(control.ctrb(A, B))
    # scale the blocks so that large A powers do not swamp the rank decision
    Cs = C / np.maximum(np.linalg.norm(C, axis=0, keepdims=True), 1e-300)
    U, sv, _ = np.linalg.svd(Cs)
    rank = int(np.sum(sv > tol * sv[0]))
    pbh = []
    for lam, mult in _distinct_eigenvalues(A):
        Mx = np.hstack([lam * np.eye(n) - A, B.astype(complex)])
        Ul, s, _ = np.linalg.svd(Mx)
        r = int(np.sum(s > tol * max(s[0], 1.0)))
        null = Ul[:, r:]
        vecs = []
        for k in range(null.shape[1]):
            v = null[:, k]
            v = v / v[np.argmax(np.abs(v))]  # real up to a phase for real eigenvalues
            v = v / np.linalg.norm(v)
            vecs.append(np.real_if_close(v).real.tolist() if np.allclose(v.imag, 0, atol=1e-9)
                        else [complex(c) for c in v])
        pbh.append(PBHEntry(lam, mult, r, r == n, vecs))
    return Controllability(rank, n, sv, pbh, U[:, :rank], U[:, rank:])


def lateral_direction(heading: float) -> np.ndarray:
    """The sideways direction ``(-sin psi0, cos psi0, 0, 0, 0, 0, 0)`` in the 7-state."""
    v = np.zeros(7)
    v[0], v[1] = -np.sin(heading), np.cos(heading)
    return v


def physical_transform(heading: float) -> np.ndarray:
    """Orthogonal ``T`` with ``z = T (x7 - x_eq)``, ``z = (p, e_psi, theta, v, psid, thetad, w)``.

    ``p = x cos psi0 + y sin psi0`` is the position along the heading, ``w`` the
    sideways offset; the first six are :data:`CONTROLLABLE_COORDS`.
    """
    c, s = np.cos(heading), np.sin(heading)
    T = np.zeros((7, 7))
    T[0, 0], T[0, 1] = c, s          # p
    T[1, 2] = 1.0                    # e_psi
    T[2, 3] = 1.0                    # theta
    T[3, 4] = 1.0                    # v
    T[4, 5] = 1.0                    # psid
    T[5, 6] = 1.0                    # thetad
    T[6, 0], T[6, 1] = -s, c         # w
    return T


@dataclass
class Decomposition:
    """Kalman controllable decomposition of ``(A, B)``.

    Attributes
    ----------
    T : numpy.ndarray
        Orthogonal 7x7 (rows: the six physical controllable coordinates, then ``w``).
    Ac, Bc : numpy.ndarray
        Controllable part (6x6, 6x2) in :data:`CONTROLLABLE_COORDS`.
    A12, Auc : numpy.ndarray
        Coupling into and dynamics of the uncontrollable part.
    lower_block_norm : float
        ``|A21| + |B2|`` in the transformed system; zero for a valid decomposition.
    svd_subspace_angle : float
        Largest principal angle [rad] between the physical controllable
        subspace and the SVD-based one of :func:`controllability`.
    controllable_rank : int
        Rank of the controllability matrix of ``(Ac, Bc)`` (should be 6).
    sys : control.StateSpace
        ``(Ac, Bc, I, 0)`` with the state names :data:`CONTROLLABLE_COORDS`.
    """

    T: np.ndarray
    Ac: np.ndarray
    Bc: np.ndarray
    A12: np.ndarray
    Auc: np.ndarray
    lower_block_norm: float
    svd_subspace_angle: float
    controllable_rank: int
    sys: control.StateSpace | None = None


def controllable_decomposition(lin: Linearization, ctrb: Controllability | None = None
                               ) -> Decomposition:
    """Split the linearisation into controllable part and sideways offset.

    Parameters
    ----------
    lin : Linearization
    ctrb : Controllability, optional
        Reused if given.

    Returns
    -------
    Decomposition
    """
    ctrb = ctrb or controllability(lin.A, lin.B)
    T = physical_transform(lin.heading)
    At = T @ lin.A @ T.T
    Bt = T @ lin.B
    r = 6
    lower = float(np.abs(At[r:, :r]).sum() + np.abs(Bt[r:, :]).sum())
    Vp = T.T[:, :r]
    Vs = ctrb.controllable_basis
    if Vs.shape[1] == r:
        # sin of the largest principal angle = |(I - Vp Vp^T) Vs|_2 (accurate near 0)
        angle = float(np.arcsin(min(1.0, np.linalg.norm(Vs - Vp @ (Vp.T @ Vs), 2))))
    else:
        angle = float("nan")
    Ac, Bc = At[:r, :r], Bt[:r, :]
    rank_c = controllability(Ac, Bc).rank
    sys = control.ss(Ac, Bc, np.eye(r), np.zeros((r, 2)), states=list(CONTROLLABLE_COORDS),
                     inputs=["F", "tau"], outputs=list(CONTROLLABLE_COORDS))
    return Decomposition(T, Ac, Bc, At[:r, r:], At[r:, r:], lower, angle, rank_c, sys)


@dataclass
class BrockettGap:
    """Numerical illustration of Brockett's condition.

    Attributes
    ----------
    eta : float
        Size of the target velocity ``eta * (-sin psi0, cos psi0, 0, ..., 0)``.
    radius : float
        Half-width of the box neighbourhood of ``(x_eq, 0)`` searched.
    min_distance : float
        Smallest ``|f(x, u) - target|`` found (seeded multi-start bounded
        least squares with exact Jacobians).
    bound : float
        Analytic lower bound ``eta * cos(radius)`` (valid for ``radius < pi/2``).
    minimiser : dict
        The state and input attaining ``min_distance``.
    n_starts : int
    """

    eta: float
    radius: float
    min_distance: float
    bound: float
    minimiser: dict
    n_starts: int


def brockett_gap(params: ReducedParams, heading: float = 0.0, eta: float = 1e-2,
                 radius: float = 0.5, n_starts: int = 20, seed: int = 1) -> BrockettGap:
    """How close ``f(x, u)`` near the equilibrium gets to a small sideways velocity.

    Brockett's necessary condition for continuous time-invariant stabilisation
    requires the image of ``(x, u) -> f(x, u)`` over any neighbourhood of the
    equilibrium to contain a neighbourhood of ``0``.  With ``xdot = v cos psi``,
    ``ydot = v sin psi``, the rate ``eta * (-sin psi0, cos psi0)`` with all
    other rates zero needs ``v cos(psi - psi0) = 0`` and
    ``v sin(psi - psi0) = eta``: impossible for ``|psi - psi0| < pi/2``; the
    distance is at least ``eta cos(psi - psi0) >= eta cos(radius)``.  This
    minimises the distance over the box (bounded least squares, seeded starts)
    to show that the gap is attained and positive.
    """
    fn = dyn.functions()
    p = dyn.params_vector(params)
    x0 = equilibrium(heading)
    target = eta * lateral_direction(heading)
    lo = np.concatenate([x0 - radius, -10 * radius * np.ones(2)])
    hi = np.concatenate([x0 + radius, 10 * radius * np.ones(2)])

    def res(z):
        return np.asarray(fn.f_min(z[:7], z[7:], p)).ravel() - target

    def jac(z):
        A, B = fn.jac_min(z[:7], z[7:], p)
        return np.hstack([np.asarray(A), np.asarray(B)])

    rng = np.random.default_rng(seed)
    best = None
    for _ in range(n_starts):
        z0 = rng.uniform(lo, hi)
        sol = least_squares(res, z0, jac=jac, bounds=(lo, hi), xtol=1e-14, ftol=1e-14,
                            gtol=1e-14)
        d = float(np.linalg.norm(res(sol.x)))
        if best is None or d < best[0]:
            best = (d, sol.x)
    d, z = best
    minimiser = dict(zip(MINIMAL_STATE, z[:7].tolist(), strict=True)) | {
        "F": float(z[7]), "tau": float(z[8])}
    return BrockettGap(eta, radius, d, float(eta * np.cos(radius)), minimiser, n_starts)


@lru_cache(maxsize=32)
def _cached_linearize(params: ReducedParams, heading: float) -> Linearization:
    return linearize(params, heading)


def cached_linearize(params: ReducedParams, heading: float = 0.0) -> Linearization:
    """:func:`linearize` memoised on ``(params, heading)`` (do not mutate the result)."""
    return _cached_linearize(params, float(heading))

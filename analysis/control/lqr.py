"""Catch phase: the LQR at the upright equilibrium (design and the law on the minimal state).

The linearisation (:mod:`analysis.control.linearize`) has one uncontrollable
direction at every upright equilibrium: the sideways offset
``w = -x sin psi0 + y cos psi0``.  The LQR is therefore designed on the
controllable part in the physical coordinates
``z = (p, e_psi, theta, v, psid, thetad)`` (:data:`analysis.config.names.CONTROLLABLE_COORDS`) with
``control.lqr``; these dynamics do not depend on ``psi0`` (the plant is
invariant under planar rotations and translations), so one gain serves every
heading.  The catch law on the minimal state (:func:`law_function`) has the LQR's
linearisation: ``F = -K[0] z_c`` and a yaw torque that compensates the yaw equation's
inertia and Coriolis terms, with ``z_c`` the coordinates ``p = x cos psi_ref + y sin psi_ref``,
``e_psi = wrap(psi - psi_ref)`` and ``s(theta)`` (``= sin theta`` on ``cos theta >= 0``)
in place of ``theta``; ``V = z_c^T P z_c``.  The study around the design (controllability
at several headings, parameter errors, Brockett) is :mod:`analysis.studies.lqr`.
"""

from __future__ import annotations

import importlib.metadata
import inspect
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np
import scipy
import sympy as sp
from scipy.linalg import solve_continuous_are

from analysis.config.sections.lqr import LQRSettings
from analysis.control import linearize as lin_mod
from analysis.control.linearize import FORWARD, HEADING
from analysis.numerics.disk_cache import content_key, pickled
from analysis.numerics.lazy import lazy_module
from models import derivation, dynamics
from models import symbols as s
from models.dynamics import functions
from models.parameters import ReducedParams

control = lazy_module("control")
"""python-control, loaded on first use (a command that reads a cached design does not pay
for importing it)."""

INPUT_NAMES = ("F", "tau")
"""The inputs ``u = (F, tau)``: forward force [N] and yaw torque [N m]."""



# ----------------------------------------------------------------------------- design
@dataclass
class LoopMargin:
    """Stability margins of the loop broken at one input (other loop closed).

    ``gain_margin`` is python-control's (the factor at the phase crossover; a
    value below 1 is a gain-*reduction* margin, as for an open-loop unstable
    plant); ``gain_margins_all`` lists every crossover.
    """

    input: str
    gain_margin: float
    phase_margin_deg: float
    gain_crossover: float
    phase_crossover: float
    gain_margins_all: list[float]
    phase_margins_all: list[float]
    return_difference_min: float


@dataclass
class LQRDesign:
    """The catch-phase LQR.

    Attributes
    ----------
    Q, R : numpy.ndarray
        Weights (6x6 on ``z``, 2x2 on ``u``).
    K : numpy.ndarray
        Gain on ``z`` (2x6): ``u = -K z`` (rounded by :func:`canonical`).
    P : numpy.ndarray
        Riccati solution (6x6, symmetric, rounded by :func:`canonical`); ``V = z^T P z``.
    Ac, Bc : numpy.ndarray
        Controllable part of the linearisation.
    eigenvalues : numpy.ndarray
        Closed-loop eigenvalues of ``Ac - Bc K``.
    riccati_residual : float
        ``|Ac^T P + P Ac - P Bc R^-1 Bc^T P + Q|_F`` of the Riccati solution before
        :func:`canonical` rounds it (the solver's accuracy; the rounding moves ``P`` by
        ~1e-9 relative, and the SOS certificates are for the rounded ``P``).
    riccati_residual_relative : float
        The same divided by ``|Q|_F + |P Bc R^-1 Bc^T P|_F``.
    scipy_difference : float
        ``max |P - P_scipy|`` with :func:`scipy.linalg.solve_continuous_are`.
    margins : list of LoopMargin
    """

    Q: np.ndarray
    R: np.ndarray
    K: np.ndarray
    P: np.ndarray
    Ac: np.ndarray
    Bc: np.ndarray
    eigenvalues: np.ndarray
    riccati_residual: float
    riccati_residual_relative: float
    scipy_difference: float
    margins: list[LoopMargin] = field(default_factory=list)

    def gain_on_minimal(self, heading: float) -> np.ndarray:
        """The gain on the 7-state deviation at heading ``psi0`` (zero on ``w``)."""
        return self.K @ lin_mod.physical_transform(heading)[:6, :]

    def forward(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K_f, P_f)`` of the forward cart-pendulum ``(p, theta, v, thetad)``."""
        idx = np.array(FORWARD)
        return self.K[0, idx], self.P[np.ix_(idx, idx)]

    def heading_loop(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K_h, P_h)`` of the heading loop ``(e_psi, psid)``."""
        idx = np.array(HEADING)
        return self.K[1, idx], self.P[np.ix_(idx, idx)]


def riccati_residual(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
                     P: np.ndarray) -> tuple[float, float]:
    """Absolute and relative Frobenius residual of the continuous algebraic Riccati equation."""
    G = P @ B @ np.linalg.solve(R, B.T) @ P
    res = A.T @ P + P @ A - G + Q
    absr = float(np.linalg.norm(res))
    return absr, absr / max(float(np.linalg.norm(Q) + np.linalg.norm(G)), 1e-300)


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``control.lqr`` returning plain arrays ``(K, P, eigenvalues)``.

    When ``(A, B)`` and the (diagonal) weights decouple exactly into the forward
    coordinates driven by ``F`` and the heading coordinates driven by ``tau``
    (:data:`FORWARD`, :data:`HEADING`: structural zeros of the linearisation at the upright
    equilibrium), each block is solved on its own, so ``K`` and ``P`` have exact zeros
    across the blocks (one joint solve leaves round-off there, ~1e-16) -- the symmetry the
    region-of-attraction certificate uses.
    """
    F, H = list(FORWARD), list(HEADING)
    n = A.shape[0]
    decoupled = (n == 6 and B.shape[1] == 2 and not np.any(A[np.ix_(F, H)])
                 and not np.any(A[np.ix_(H, F)]) and not np.any(B[F, 1]) and not np.any(B[H, 0])
                 and not np.any(Q - np.diag(np.diag(Q))) and not np.any(R - np.diag(np.diag(R))))
    if not decoupled:
        K, P, E = control.lqr(A, B, Q, R)
        return np.asarray(K, float), np.asarray(P, float), np.asarray(E)
    K, P = np.zeros((2, n)), np.zeros((n, n))
    eigs = []
    for idx, u in ((F, 0), (H, 1)):
        Kb, Pb, Eb = control.lqr(A[np.ix_(idx, idx)], B[np.ix_(idx, [u])],
                                 Q[np.ix_(idx, idx)], R[np.ix_([u], [u])])
        K[u, idx] = np.asarray(Kb, float).ravel()
        P[np.ix_(idx, idx)] = np.asarray(Pb, float)
        eigs.append(np.asarray(Eb))
    return K, P, np.concatenate(eigs)


def loop_margins(A: np.ndarray, B: np.ndarray, K: np.ndarray,
                 names: tuple[str, ...] = INPUT_NAMES) -> list[LoopMargin]:
    """Margins of ``L_i = K_i (sI - A + B_j K_j)^-1 B_i`` (loop broken at input ``i``).

    Parameters
    ----------
    A, B, K : numpy.ndarray
        Plant and state feedback ``u = -K x``.
    names : tuple of str
        Input names.
    """
    out = []
    m = B.shape[1]
    w = np.logspace(-3, 4, 4000)
    for i in range(m):
        others = [j for j in range(m) if j != i]
        Acl = A - B[:, others] @ K[others, :]
        L = control.ss(Acl, B[:, [i]], K[[i], :], np.zeros((1, 1)))
        gm, pm, wg, wp = control.stability_margins(L, returnall=False)[:4]
        gms, pms = control.stability_margins(L, returnall=True)[:2]
        resp = np.asarray(L(1j * w)).ravel()
        out.append(LoopMargin(names[i], float(gm), float(pm), float(wp), float(wg),
                              [float(g) for g in np.atleast_1d(gms)],
                              [float(p) for p in np.atleast_1d(pms)],
                              float(np.min(np.abs(1 + resp)))))
    return out


CANONICAL_BITS = 30
"""``K`` and ``P`` keep this many significant bits (relative rounding ~1e-9)."""


def canonical(a: np.ndarray, bits: int = CANONICAL_BITS) -> np.ndarray:
    """``a`` with every entry rounded to ``bits`` significant bits.

    The Riccati solution differs in its last bits between BLAS kernels (~1e-14 relative:
    ``OPENBLAS_CORETYPE``, another CPU); everything downstream (the SOS certificate's data,
    the switch set, the simulations) uses ``K`` and ``P``, so they are rounded once here and
    every machine starts from the same design (a difference survives only when an entry lies
    within ~1e-14 of a rounding boundary: odds ~1e-5 per entry).
    """
    m, e = np.frexp(np.asarray(a, float))
    return np.ldexp(np.round(np.ldexp(m, bits)), e - bits)


def design(params: ReducedParams, settings: LQRSettings | None = None) -> LQRDesign:
    """Design the catch LQR on the controllable part of the linearisation.

    Parameters
    ----------
    params : ReducedParams
    settings : LQRSettings, optional

    Returns
    -------
    LQRDesign
    """
    st = settings or LQRSettings()
    lin = lin_mod.cached_linearize(params, st.heading)
    dec = lin_mod.controllable_decomposition(lin)
    Q, R = np.diag(st.Q), np.diag(st.R)
    K, P, E = lqr_gain(dec.Ac, dec.Bc, Q, R)
    absr, relr = riccati_residual(dec.Ac, dec.Bc, Q, R, P)  # the solve's accuracy, before
    K, P = canonical(K), canonical(0.5 * (P + P.T))         # the 30-bit rounding (~1e-9)
    P_sp = solve_continuous_are(dec.Ac, dec.Bc, Q, R)
    diff = float(np.max(np.abs(P - P_sp)))
    margins = loop_margins(dec.Ac, dec.Bc, K)
    return LQRDesign(Q, R, K, P, dec.Ac, dec.Bc, np.sort_complex(E), absr, relr, diff, margins)


CACHE_DIR = Path("build") / "lqr_design"
"""On-disk cache of :func:`cached_design`, under the working directory's ``build/``."""
_SOURCES = (__file__, *(inspect.getfile(m) for m in (lin_mod, dynamics, derivation)))
"""Files of the code :func:`design` runs (the key of :data:`CACHE_DIR`)."""


@lru_cache(maxsize=16)
def _cached_design(params: ReducedParams, settings: LQRSettings) -> LQRDesign:
    key = content_key((sorted(params.as_dict().items()), repr(settings), np.__version__,
                       scipy.__version__, importlib.metadata.version("control"),
                       ca.__version__), _SOURCES)
    return pickled(CACHE_DIR / f"{key}.pkl", LQRDesign, lambda: design(params, settings))


def cached_design(params: ReducedParams, settings: LQRSettings | None = None) -> LQRDesign:
    """:func:`design` memoised on ``(params, settings)`` in memory and on disk under
    :data:`CACHE_DIR`, keyed by the parameters, the settings, the library versions and the
    source of the code that computes it (do not mutate the result)."""
    return _cached_design(params, settings or LQRSettings())


# ----------------------------------------------------------------------- law (CasADi)
def catch_angle(theta):
    """The catch law's angle coordinate ``s(theta)`` (CasADi expression).

    ``s = sin theta`` where ``cos theta >= 0`` and ``s = sign(theta_w) (2 - |sin theta|)``
    beyond (``theta_w`` wrapped to ``(-pi, pi]``): continuous, odd, increasing on
    ``(-pi, pi)`` and ``s = theta + O(theta^3)``, so the law has the LQR's linearisation.
    On the catch region (``cos theta >= 0``, where the region-of-attraction certificate of
    :mod:`analysis.studies.roa.sos` lives) ``s = sin theta`` exactly and the closed loop is
    polynomial in ``(sin theta, cos theta)``.
    """
    sn, cs = ca.sin(theta), ca.cos(theta)
    tw = ca.atan2(sn, cs)
    return ca.if_else(cs >= 0, sn, ca.sign(tw) * (2 - ca.fabs(sn)))


def physical_state(X, psi_ref):
    """CasADi expression of the catch coordinates ``z_c`` from a 7-state:
    ``(x cos psi_ref + y sin psi_ref, wrap(psi - psi_ref), s(theta), v, psid, thetad)``
    with ``s`` = :func:`catch_angle` (the linearisation's ``theta`` coordinate, see
    :data:`CONTROLLABLE_COORDS`, to first order)."""
    c, s = ca.cos(psi_ref), ca.sin(psi_ref)
    wrap = lambda a: ca.atan2(ca.sin(a), ca.cos(a))  # noqa: E731
    return ca.vertcat(X[0] * c + X[1] * s, wrap(X[2] - psi_ref), catch_angle(X[3]), X[4], X[5],
                      X[6])


@lru_cache(maxsize=1)
def yaw_terms() -> ca.Function:
    """CasADi ``(x7, p) -> (D_y, b_y, D_y0)`` of the derived yaw equation
    ``D_y(theta) psidd = tau + b_y(x)`` (``D_y0 = D_y(0)``), from
    :func:`models.derivation.reduced_model` (never retyped)."""
    red = derivation.reduced_model()
    if any(sp.simplify(red.mass_nu[1, k]) != 0 for k in (0, 2)):
        raise RuntimeError("the yaw equation couples to the forward accelerations")
    D = red.mass_nu[1, 1]
    b = sp.expand(red.rhs_nu[1] - s.tau)
    if s.tau in b.free_symbols:
        raise RuntimeError("the yaw torque does not enter the yaw equation additively")
    X = ca.SX.sym("x", 7)
    P = ca.SX.sym("p", 5)
    syms = [s.theta, s.v, s.psid, s.thetad, s.M, s.m, s.J, s.l, s.g]
    sx = [X[3], X[4], X[5], X[6], P[0], P[1], P[2], P[3], P[4]]
    out = dynamics.sympy_to_casadi([D, b, D.subs(s.theta, 0)], syms, sx)
    return ca.Function("yaw_terms", [X, P], [out[0], out[1], out[2]], ["x", "p"],
                       ["D_y", "b_y", "D_y0"])


@lru_cache(maxsize=1)
def law_function() -> ca.Function:
    """CasADi ``(x7, psi_ref, K[2x6], p) -> u = (F, tau)``: the catch law.

    ``F = -K[0] z_c`` and ``tau = (D_y / D_y0) (-K[1] z_c) - b_y``, with ``z_c`` =
    :func:`physical_state` and the yaw terms of :func:`yaw_terms`: the yaw loop's
    inertia and Coriolis terms are compensated, so that ``psidd = -K[1] z_c / D_y0``.
    The law has the LQR's linearisation ``u = -K z`` (``s(theta) = theta + O(theta^3)``,
    ``D_y = D_y0 + O(theta^2)``, ``b_y = O(|z|^2)``) and is polynomial in
    ``(sin theta, cos theta)`` on ``cos theta >= 0``: the closed loop whose region of
    attraction :mod:`analysis.studies.roa.sos` certifies, and the one the hybrid uses.
    """
    X = ca.SX.sym("x", 7)
    pr = ca.SX.sym("psi_ref")
    K = ca.SX.sym("K", 2, 6)
    P = ca.SX.sym("p", 5)
    z = physical_state(X, pr)
    D, b, D0 = yaw_terms()(X, P)
    u = ca.vertcat(-K[0, :] @ z, D / D0 * (-K[1, :] @ z) - b)
    return ca.Function("lqr_law", [X, pr, K, P], [u], ["x", "psi_ref", "K", "p"], ["u"])


@lru_cache(maxsize=1)
def closed_loop_function() -> ca.Function:
    """CasADi ``(x7, psi_ref, K, p) -> x7dot`` of the derived plant under the catch law."""
    X = ca.SX.sym("x", 7)
    pr = ca.SX.sym("psi_ref")
    K = ca.SX.sym("K", 2, 6)
    P = ca.SX.sym("p", 5)
    u = law_function()(X, pr, K, P)
    return ca.Function("lqr_closed_loop", [X, pr, K, P], [functions().f_min(X, u, P)],
                       ["x", "psi_ref", "K", "p"], ["xdot"])

"""The catch's closed loop in ``z`` for the region-of-attraction study: ``V``, ``Vdot``, subsystems.

``z = (p, e_psi, theta, v, psid, thetad)`` (:data:`analysis.config.names.CONTROLLABLE_COORDS`)
under the catch law of :mod:`analysis.control.lqr` on the nonlinear derived plant, with
``V = z_c^T P z_c`` (``z_c``: ``s(theta)``, = ``sin theta`` on ``cos theta >= 0``, in place
of ``theta``, :func:`catch_coordinates`).  :class:`Subsystem` selects the forward cart-pendulum
``z_f = (p, theta, v, thetad)`` (heading at its reference, ``psid = 0``: an invariant
manifold) or the coupled loop (all of ``z``); :func:`level_points` maps unit vectors to
level sets of ``V``; :func:`simulate_batch` integrates many starts at once on the compiled
batch simulator.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from analysis.config.names import CONTROLLABLE_COORDS
from analysis.control import lqr as lqr_mod
from analysis.control.linearize import FORWARD
from analysis.simulation import batch
from models import dynamics as dyn
from models.parameters import ReducedParams

FORWARD_COORDS = tuple(CONTROLLABLE_COORDS[i] for i in FORWARD)
"""The forward coordinates ``(p, theta, v, thetad)``."""
CONVERGED_FRACTION = 1e-6
"""A simulated start has converged if ``V(T) <= CONVERGED_FRACTION * V(0)``."""


def catch_angle(theta: np.ndarray) -> np.ndarray:
    """:func:`analysis.control.lqr.catch_angle` on arrays: ``s(theta)`` (``sin theta`` on
    ``cos theta >= 0``, continued monotonically to ``+-2`` at ``theta = +-pi``)."""
    th = np.arctan2(np.sin(theta), np.cos(theta))
    sn = np.sin(th)
    return np.where(np.cos(th) >= 0, sn, np.where(th >= 0, 1.0, -1.0) * (2 - np.abs(sn)))


def angle_of(s_: np.ndarray) -> np.ndarray:
    """Inverse of :func:`catch_angle` on ``[-2, 2]`` (clipped there): ``theta`` in
    ``[-pi, pi]``."""
    a = np.clip(np.asarray(s_, float), -2.0, 2.0)
    inner = np.arcsin(np.clip(a, -1.0, 1.0))
    outer = np.sign(a) * (np.pi - np.arcsin(np.clip(2 - np.abs(a), 0.0, 1.0)))
    return np.where(np.abs(a) <= 1.0, inner, outer)


def catch_coordinates(Z: np.ndarray) -> np.ndarray:
    """``z_c`` of ``z`` (6 x N): ``theta`` replaced by :func:`catch_angle`."""
    Zc = np.array(Z, float, copy=True)
    Zc[2] = catch_angle(Zc[2])
    return Zc


def theta_coordinates(Zc: np.ndarray) -> np.ndarray:
    """``z`` of ``z_c`` (6 x N), the inverse of :func:`catch_coordinates` (see
    :func:`angle_of`)."""
    Z = np.array(Zc, float, copy=True)
    Z[2] = angle_of(Z[2])
    return Z


def catch_value(Z: np.ndarray, Pm: np.ndarray) -> np.ndarray:
    """``V = z_c^T P z_c`` at the columns of ``z`` (6 x N)."""
    Zc = catch_coordinates(Z)
    return np.einsum("in,ij,jn->n", Zc, Pm, Zc)


@lru_cache(maxsize=1)
def z_functions() -> ca.Function:
    """CasADi ``(z6, K[2x6], Pm[6x6], p) -> (V, Vdot, zdot)`` of the catch loop in ``z``.

    ``z6 = (p, e_psi, theta, v, psid, thetad)`` maps to the minimal state at
    ``psi_ref = 0`` and zero sideways offset (the ``z`` dynamics do not depend on either);
    ``V = z_c^T Pm z_c`` with ``z_c`` = :func:`analysis.control.lqr.physical_state`
    (``s(theta)`` in place of ``theta``), ``Vdot`` its derivative along the closed loop.
    """
    Z = ca.SX.sym("z", 6)
    K = ca.SX.sym("K", 2, 6)
    Pm = ca.SX.sym("P", 6, 6)
    p = ca.SX.sym("p", 5)
    x7 = ca.vertcat(Z[0], 0, Z[1], Z[2], Z[3], Z[4], Z[5])
    xd = lqr_mod.closed_loop_function()(x7, 0.0, K, p)
    zd = ca.vertcat(xd[0], xd[2], xd[3], xd[4], xd[5], xd[6])
    zc = lqr_mod.physical_state(x7, 0.0)
    V = zc.T @ Pm @ zc
    Vd = ca.jtimes(V, Z, zd)
    return ca.Function("z_closed_loop", [Z, K, Pm, p], [V, Vd, zd],
                       ["z", "K", "P", "p"], ["V", "Vdot", "zdot"])


@lru_cache(maxsize=1)
def perturbed_functions() -> ca.Function:
    """CasADi ``(z6, K, Pm, p_law, p_plant) -> (V, Vdot)``: :func:`z_functions` with the catch
    law evaluated at the parameters ``p_law`` (its yaw compensation) and the plant at
    ``p_plant`` (a plant the law does not know exactly)."""
    Z = ca.SX.sym("z", 6)
    K = ca.SX.sym("K", 2, 6)
    Pm = ca.SX.sym("P", 6, 6)
    pl = ca.SX.sym("p_law", 5)
    pp = ca.SX.sym("p_plant", 5)
    x7 = ca.vertcat(Z[0], 0, Z[1], Z[2], Z[3], Z[4], Z[5])
    u = lqr_mod.law_function()(x7, 0.0, K, pl)
    xd = dyn.functions().f_min(x7, u, pp)
    zd = ca.vertcat(xd[0], xd[2], xd[3], xd[4], xd[5], xd[6])
    zc = lqr_mod.physical_state(x7, 0.0)
    V = zc.T @ Pm @ zc
    return ca.Function("z_perturbed", [Z, K, Pm, pl, pp], [V, ca.jtimes(V, Z, zd)],
                       ["z", "K", "P", "p_law", "p_plant"], ["V", "Vdot"])


def evaluate_perturbed(Z: np.ndarray, K: np.ndarray, Pm: np.ndarray, p_law: np.ndarray,
                       p_plant: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``V, Vdot`` at the columns of ``Z`` (6 x N) with the law at ``p_law`` and the plant at
    ``p_plant`` (``(M, m, J, l, g)`` arrays), in one mapped call."""
    Z = np.asarray(Z, float)
    V, Vd = _mapped_perturbed(Z.shape[1])(Z, K, Pm, np.asarray(p_law, float),
                                          np.asarray(p_plant, float))
    return np.asarray(V).ravel(), np.asarray(Vd).ravel()


@lru_cache(maxsize=4)
def _mapped_perturbed(n: int) -> ca.Function:
    return perturbed_functions().map(n, "serial")


@lru_cache(maxsize=8)
def _mapped(n: int) -> ca.Function:
    return z_functions().map(n, "serial")


@lru_cache(maxsize=1)
def _zdot_jac() -> ca.Function:
    Z = ca.SX.sym("z", 6)
    K = ca.SX.sym("K", 2, 6)
    p = ca.SX.sym("p", 5)
    _, _, zd = z_functions()(Z, K, ca.SX.zeros(6, 6), p)
    return ca.Function("zdot_jac", [Z, K, p], [zd, ca.jacobian(zd, Z)])


def evaluate(Z: np.ndarray, K: np.ndarray, Pm: np.ndarray, params: ReducedParams
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``V, Vdot, zdot`` at the columns of ``Z`` (6 x N), in one mapped call."""
    Z = np.asarray(Z, float)
    n = Z.shape[1]
    V, Vd, zd = _mapped(n)(Z, K, Pm, dyn.params_vector(params))
    return np.asarray(V).ravel(), np.asarray(Vd).ravel(), np.asarray(zd)


@dataclass(frozen=True)
class Subsystem:
    """Which part of ``z`` is analysed, and its Lyapunov matrix.

    Attributes
    ----------
    name : str
        ``"forward"`` or ``"coupled"``.
    idx : tuple of int
        Indices in ``z`` of the free coordinates (others are zero).
    P : numpy.ndarray
        ``P`` of the free coordinates.
    K : numpy.ndarray
        The LQR gain on the full ``z`` (2 x 6).
    """

    name: str
    idx: tuple[int, ...]
    P: np.ndarray
    K: np.ndarray

    @property
    def coords(self) -> tuple[str, ...]:
        return tuple(CONTROLLABLE_COORDS[i] for i in self.idx)

    def embed_P(self) -> np.ndarray:
        Pm = np.zeros((6, 6))
        ix = np.array(self.idx)
        Pm[np.ix_(ix, ix)] = self.P
        return Pm

    def embed(self, Zs: np.ndarray) -> np.ndarray:
        Z = np.zeros((6, Zs.shape[1]))
        Z[list(self.idx)] = Zs
        return Z

    def theta_extent(self, rho: float) -> float:
        """Largest ``|theta|`` of ``{V <= rho}`` on the slice where only ``theta, thetad`` vary."""
        i_th, i_w = self.coords.index("theta"), self.coords.index("thetad")
        P2 = self.P[np.ix_([i_th, i_w], [i_th, i_w])]
        return float(angle_of(math.sqrt(max(rho, 0.0) * np.linalg.inv(P2)[0, 0])))

    def theta_cap(self, theta_max: float) -> float:
        """Largest level whose sublevel set has ``|theta| <= theta_max`` (``<= pi``):
        ``s(theta_max)^2 / (P^-1)_theta,theta``; at ``pi/2`` the level where the set
        touches ``|sin theta| = 1``."""
        k = self.idx.index(CONTROLLABLE_COORDS.index("theta"))
        return float(catch_angle(np.asarray(theta_max)) ** 2 / np.linalg.inv(self.P)[k, k])


def subsystems(dsg: lqr_mod.LQRDesign) -> dict[str, Subsystem]:
    """The ``"forward"`` and ``"coupled"`` subsystems of the design ``dsg``."""
    _, Pf = dsg.forward()
    return {"forward": Subsystem("forward", FORWARD, Pf, dsg.K),
            "coupled": Subsystem("coupled", tuple(range(6)), dsg.P, dsg.K)}


def level_points(sub: Subsystem, rho: float, U: np.ndarray) -> np.ndarray:
    """Points ``z`` with ``z_c = sqrt(rho) L^-T u``, ``P = L L^T`` (``V = rho |u|^2``),
    embedded in 6-D (``theta`` = :func:`angle_of` of the ``s`` coordinate; a point beyond
    ``|s| = 2`` is clipped to ``theta = +-pi``, where ``V`` is then below ``rho |u|^2``)."""
    L = np.linalg.cholesky(sub.P)
    Z = sub.embed(math.sqrt(rho) * np.linalg.solve(L.T, U))
    Z[2] = angle_of(Z[2])
    return Z


def unit_sphere(rng: np.random.Generator, dim: int, n: int) -> np.ndarray:
    """``n`` seeded uniform unit vectors in ``dim`` dimensions (columns)."""
    X = rng.standard_normal((dim, n))
    return X / np.linalg.norm(X, axis=0, keepdims=True)


# ------------------------------------------------------------------ 3. simulation
@dataclass
class SimulationBatch:
    """Simulation of many starts of the ``z`` closed loop (:func:`simulate_batch`)."""

    Z0: np.ndarray
    ZT: np.ndarray
    V0: np.ndarray
    VT: np.ndarray
    converged: np.ndarray
    t_final: float
    nfev: int
    seconds: float
    trajectories: list[np.ndarray] = field(default_factory=list)
    times: np.ndarray | None = None
    failed: np.ndarray | None = None
    """Starts whose integration failed (counted as not converged); ``None``: none failed."""
    note: str = ""
    """Starts the simulator could not finish (empty if none)."""
    statuses: tuple[str, ...] = ()
    """Each start's simulator status (:data:`~analysis.simulation.batch.STATUS_NAMES`)."""

    def outcome_counts(self) -> dict[str, int]:
        """The starts by outcome: ``converged`` (ran the horizon with ``V(T) <=
        CONVERGED_FRACTION * V(0)``), ``not_converged`` (ran the horizon, ``V`` not down),
        ``diverged`` (stopped at the simulator's divergence bound on ``V``), ``numerical``
        (step budget or step size: undecided)."""
        st = np.asarray(self.statuses)
        ran = st == "horizon"
        bound = np.isin(st, ("diverged", "singular"))
        return {"converged": int(np.sum(ran & self.converged)),
                "not_converged": int(np.sum(ran & ~self.converged)),
                "diverged": int(np.sum(bound)), "numerical": int(np.sum(~ran & ~bound))}


def linear_jacobian(sub: Subsystem, params: ReducedParams) -> np.ndarray:
    """Jacobian of the closed loop of ``sub`` at ``z = 0`` (AD, CasADi), on ``sub.idx``."""
    J = np.asarray(_zdot_jac()(np.zeros(6), sub.K, dyn.params_vector(params))[1])
    ix = list(sub.idx)
    return J[np.ix_(ix, ix)]


def linear_max_real(sub: Subsystem, params: ReducedParams) -> float:
    """Largest real part of the eigenvalues of :func:`linear_jacobian`."""
    return float(np.max(np.linalg.eigvals(linear_jacobian(sub, params)).real))


def settling_time(sub: Subsystem, params: ReducedParams) -> float:
    """Time for ``V`` of the *linearised* closed loop of ``sub`` to fall by
    ``CONVERGED_FRACTION``, times 1.5: ``1.5 ln(1/CONVERGED_FRACTION) / (2 alpha)`` with
    ``alpha`` the smallest decay rate ``-Re lambda`` (``inf`` if not Hurwitz)."""
    alpha = -linear_max_real(sub, params)
    return float("inf") if alpha <= 0 else 1.5 * math.log(1 / CONVERGED_FRACTION) / (2 * alpha)


MAX_HORIZON_FACTOR = 4.0
""":func:`simulate_batch` lengthens a horizon to the settling time, at most this factor."""


def simulate_batch(sub: Subsystem, params: ReducedParams, Z0: np.ndarray, t_final: float,
                   keep: int = 0, rtol: float = 1e-6, atol: float = 1e-9) -> SimulationBatch:
    """Integrate all columns of ``Z0`` (6 x N) under the catch law on the compiled batch
    simulator (:func:`analysis.simulation.batch.simulate_catch_loop`, RK45).

    A start has converged if it ran the whole horizon with ``V(T) <= CONVERGED_FRACTION *
    V(0)``; one stopped by the simulator's divergence bounds has not; one that failed
    (step budget, step size) is recorded in ``failed``.  The horizon is lengthened to
    :func:`settling_time` (at most :data:`MAX_HORIZON_FACTOR` times ``t_final``) so that a
    slow but stable design is not read as diverging; the batch's ``t_final`` is the horizon
    used.  ``keep > 0``: the first ``keep`` trajectories are also returned, sampled at 201
    times (each integrated on its own by ``solve_ivp`` DOP853 on the same CasADi closed loop,
    for the figure; a trajectory ends where ``V`` reaches the simulator's divergence bound
    ``DIVERGE_FACTOR * V(0)``, NaN after).
    """
    t0 = time.perf_counter()
    ts = settling_time(sub, params)
    if math.isfinite(ts):
        t_final = max(t_final, min(ts, MAX_HORIZON_FACTOR * t_final))
    Pm = sub.embed_P()
    mask = np.zeros((6, 1))
    mask[list(sub.idx)] = 1.0
    Z0 = np.asarray(Z0, float) * mask
    res = batch.simulate_catch_loop(Z0, sub.K, Pm, params, t_final, rtol=rtol, atol=atol)
    names = res.status_names()
    ran = np.array([nm == "horizon" for nm in names])
    stopped = np.array([nm in ("horizon", "diverged", "singular") for nm in names])
    V0, VT = res.V0, res.VT
    conv = ran & np.isfinite(VT) & (VT <= CONVERGED_FRACTION * V0)
    failed = None if stopped.all() else ~stopped
    note = "" if failed is None else (f"{int((~stopped).sum())} starts ended by the step "
                                      f"budget or step size (counted as not converged)")
    trajs, times = [], None
    if keep:
        times = np.linspace(0, t_final, 201)
        pv = dyn.params_vector(params)
        for j in range(min(keep, Z0.shape[1])):
            def rhs1(_t, z):
                return (np.asarray(_zdot_jac()(z, sub.K, pv)[0]) * mask).ravel()

            def away(_t, z, j=j):  # the simulator's divergence bound on V, as an event
                return batch.DIVERGE_FACTOR * V0[j] - catch_value(z[:, None], Pm)[0]
            away.terminal = True
            with np.errstate(all="ignore"):
                s1 = solve_ivp(rhs1, (0.0, t_final), Z0[:, j], method="DOP853", rtol=1e-8,
                               atol=1e-10, t_eval=times, events=away)
            Y = np.full((6, times.size), np.nan)
            Y[:, : s1.y.shape[1]] = s1.y
            trajs.append(Y)
    return SimulationBatch(Z0, res.ZT, V0, VT, conv, t_final, int(res.nfev.sum()),
                           time.perf_counter() - t0, trajs, times, failed, note, tuple(names))

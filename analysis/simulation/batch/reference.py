"""Checks of the compiled batch simulator against its reference path, and its raw cost.

* :func:`compiled_rhs`, :func:`catch_value`: the compiled closed-loop RHS and
  catch value at one state (for checks against CasADi);
* :func:`compiled_rhs_callable`, :func:`rhs_cost`, :func:`rhs_cost_states`,
  :func:`rhs_cost_lanes`: the compiled RHS as a Python callable and its measured cost, scalar
  and over the lanes (benchmark baselines);
* :func:`casadi_rhs`, :func:`reference_run`: the reference path -- ``solve_ivp``
  on the CasADi closed loop with the same terminal events.
"""

from __future__ import annotations

import ctypes
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from analysis.control import laws
from analysis.control import lqr as lqr_mod
from analysis.simulation.batch.build import build_library, load_library, ptr
from analysis.simulation.batch.layout import NX
from analysis.simulation.batch.run import Bounds, CatchSpec, pack_inputs
from analysis.simulation.batch.vector import LANES


def compiled_rhs(x, params, gains, *, law: str = "corrected", lqr: tuple | None = None,
                 e_ref: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The compiled closed-loop RHS at one state (for checks against CasADi).

    ``lqr = (psi_ref, K)`` evaluates the LQR closed loop instead of the swing-up law.
    Returns ``(xdot, u)``.
    """
    catch = None
    if lqr is not None:
        catch = CatchSpec(K=lqr[1], P=np.eye(6), rho_in=1.0, rho_out=2.0, catch_level=0.0)
    X0, prm, opt = pack_inputs(np.asarray(x, float)[None], params, gains,
                               controller=law if lqr is None else "lqr", catch=catch,
                               e_ref=e_ref)
    lib = load_library()
    xd = np.zeros(NX)
    u = np.zeros(2)
    mode = 0 if lqr is None else 1
    psi_ref = 0.0 if lqr is None else float(lqr[0])
    lib.wmr_rhs(ptr(X0[0]), ptr(prm[0]), ptr(opt), mode, psi_ref, ptr(xd), ptr(u))
    return xd, u


def compiled_rhs_lanes(X, params, gains, *, law: str = "corrected", lqr: tuple | None = None,
                       e_ref: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The *lane* RHS the integrator's stages use, at :data:`LANES` states ``X`` at once
    (for checks against CasADi); ``lqr = (psi_ref, K)`` as :func:`compiled_rhs`.

    Returns ``(xdot (LANES, 7), u (LANES, 2))``.
    """
    X = np.ascontiguousarray(np.asarray(X, float))
    if X.shape != (LANES, NX):
        raise ValueError(f"compiled_rhs_lanes: X must have shape ({LANES}, {NX}), got {X.shape}")
    catch = None
    if lqr is not None:
        catch = CatchSpec(K=lqr[1], P=np.eye(6), rho_in=1.0, rho_out=2.0, catch_level=0.0)
    _, prm, opt = pack_inputs(X[:1], params, gains, controller=law if lqr is None else "lqr",
                              catch=catch, e_ref=e_ref)
    lib = load_library()
    xd = np.zeros((LANES, NX))
    u = np.zeros((LANES, 2))
    lib.wmr_rhs_lanes(ptr(X), ptr(np.ascontiguousarray(prm[0])), ptr(opt),
                      0 if lqr is None else 1, 0.0 if lqr is None else float(lqr[0]), ptr(xd),
                      ptr(u))
    return xd, u


def compiled_rhs_callable(params, gains, *, law: str = "corrected", e_ref: float = 0.0
                          ) -> Callable:
    """A Python ``f(t, x) -> xdot`` calling the compiled closed-loop RHS through ctypes.

    The fastest RHS a Python-driven integrator can use (a benchmark baseline: it
    isolates what compiling the integrator loop itself buys).
    """
    X0, prm, opt = pack_inputs(np.zeros((1, NX)), params, gains, controller=law, e_ref=e_ref)
    load_library()
    lib = ctypes.CDLL(str(build_library()))  # own handle: raw-address argtypes (less overhead)
    fn = lib.wmr_rhs
    vp = ctypes.c_void_p
    fn.argtypes = [vp, vp, vp, ctypes.c_int, ctypes.c_double, vp, vp]
    fn.restype = ctypes.c_int
    prm0 = np.ascontiguousarray(prm[0])
    xd = np.zeros(NX)
    u = np.zeros(2)
    a_prm, a_opt, a_xd, a_u = prm0.ctypes.data, opt.ctypes.data, xd.ctypes.data, u.ctypes.data
    keep = (prm0, opt, lib)

    def rhs(t, x):
        xc = np.ascontiguousarray(x, dtype=np.float64)
        fn(xc.ctypes.data, a_prm, a_opt, 0, 0.0, a_xd, a_u)
        return xd.copy()

    rhs._keep = keep  # keep the buffers alive with the closure
    return rhs


def rhs_cost(x, params, gains, *, law: str = "corrected", reps: int = 1_000_000) -> float:
    """Measured seconds per compiled closed-loop RHS evaluation (single thread)."""
    X0, prm, opt = pack_inputs(np.asarray(x, float)[None], params, gains, controller=law)
    lib = load_library()
    lib.wmr_rhs_bench(1000, ptr(X0[0]), ptr(prm[0]), ptr(opt), 0)
    t0 = time.perf_counter()
    lib.wmr_rhs_bench(int(reps), ptr(X0[0]), ptr(prm[0]), ptr(opt), 0)
    return (time.perf_counter() - t0) / reps


def rhs_cost_states(X, params, gains, *, law: str = "corrected", reps: int = 200) -> float:
    """Measured seconds per compiled RHS evaluation over the distinct states ``X`` (m, 7),
    cycled ``reps`` times (single thread; arguments vary as along trajectories, unlike
    :func:`rhs_cost`, which drifts around one state)."""
    X = np.ascontiguousarray(np.atleast_2d(np.asarray(X, float)))
    _, prm, opt = pack_inputs(X[:1], params, gains, controller=law)
    lib = load_library()
    lib.wmr_rhs_bench_states(1, X.shape[0], ptr(X), ptr(prm[0]), ptr(opt), 0)
    t0 = time.perf_counter()
    lib.wmr_rhs_bench_states(int(reps), X.shape[0], ptr(X), ptr(prm[0]), ptr(opt), 0)
    return (time.perf_counter() - t0) / (reps * X.shape[0])


def rhs_cost_lanes(X, params, gains, *, law: str = "corrected", reps: int = 200) -> float:
    """Measured seconds per trajectory-evaluation of the *lane* RHS the integrator uses
    (:data:`~analysis.simulation.batch.vector.LANES` states per call, packing included)
    over the distinct states ``X`` (m, 7; m rounded down to a multiple of the lanes)."""
    X = np.ascontiguousarray(np.atleast_2d(np.asarray(X, float)))
    m = (X.shape[0] // LANES) * LANES
    if m == 0:
        raise ValueError(f"rhs_cost_lanes: needs at least {LANES} states")
    _, prm, opt = pack_inputs(X[:1], params, gains, controller=law)
    lib = load_library()
    lib.wmr_rhs_bench_lanes(1, m, ptr(X), ptr(prm[0]), ptr(opt))
    t0 = time.perf_counter()
    lib.wmr_rhs_bench_lanes(int(reps), m, ptr(X), ptr(prm[0]), ptr(opt))
    return (time.perf_counter() - t0) / (reps * m)


def catch_value(x, psi_ref: float, P) -> float:
    """The compiled catch value ``V(x; psi_ref) = z' P z`` at one state (P: 6x6)."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    Pf = np.ascontiguousarray(np.asarray(P, float).ravel(order="F"))  # CasADi is column-major
    return float(load_library().wmr_catch_value(ptr(x), float(psi_ref), ptr(Pf)))


def casadi_rhs(controller: str = "corrected") -> Callable:
    """Python RHS of a closed loop via the CasADi Functions (the reference path).

    ``controller`` in ``printed``/``corrected``: ``f(t, x, p, k, e_ref)``;
    ``lqr``: ``f(t, x, p, psi_ref, K)``.  Not the compiled code.
    """
    if controller == "lqr":
        g = lqr_mod.closed_loop_function()

        def rhs_lqr(t, x, p, psi_ref, K):
            return np.asarray(g(x, psi_ref, K, p)).ravel()

        return rhs_lqr
    f = laws.closed_loop(controller, "derived")

    def rhs(t, x, p, k, e_ref=0.0):
        return np.asarray(f(x, p, k, e_ref)).ravel()

    return rhs


@dataclass
class ReferenceRun:
    """One trajectory by :func:`scipy.integrate.solve_ivp` (see :func:`reference_run`)."""

    t_end: float
    x_final: np.ndarray
    status: str
    nfev: int


def reference_run(x0, params, gains, *, controller: str = "corrected", t_final: float = 20.0,
                  method: str = "DOP853", rtol: float = 1e-12, atol: float = 1e-12,
                  bounds: Bounds | None = None, K=None, psi_ref: float | None = None
                  ) -> ReferenceRun:
    """The reference path: ``solve_ivp`` on the CasADi closed loop with the same terminal events.

    Divergence and (for the swing-up laws) the heading singularity are
    ``solve_ivp`` events (terminal, brentq on the dense output); no catch or
    switch events.  ``controller="lqr"`` needs ``K`` (2x6); ``psi_ref``
    defaults to the initial heading.
    """
    b = bounds or Bounds()
    x0 = np.asarray(x0, float)
    p = np.asarray(params, float)
    rhs = casadi_rhs(controller)
    if controller == "lqr":
        args = (p, float(x0[2] if psi_ref is None else psi_ref), np.asarray(K, float))
    else:
        args = (p, np.asarray(gains, float), 0.0)

    def div(t, x, *a):
        g = max(abs(x[0]) / b.position_bound, abs(x[1]) / b.position_bound,
                abs(x[4]) / b.speed_bound, abs(x[5]) / b.rate_bound, abs(x[6]) / b.rate_bound)
        return 1.0 - g if np.isfinite(g) else -1.0

    def sing(t, x, *a):
        return x[0] ** 2 + x[1] ** 2 - b.singular_radius ** 2

    div.terminal = sing.terminal = True
    events = [div] if controller == "lqr" else [div, sing]
    sol = solve_ivp(rhs, (0.0, t_final), x0, method=method, rtol=rtol, atol=atol, args=args,
                    events=events)
    if sol.status == -1:
        raise RuntimeError(f"reference solve_ivp failed: {sol.message}")
    status = "horizon"
    if sol.status == 1:
        status = "diverged" if len(sol.t_events[0]) else "singular"
    return ReferenceRun(float(sol.t[-1]), sol.y[:, -1].copy(), status, int(sol.nfev))

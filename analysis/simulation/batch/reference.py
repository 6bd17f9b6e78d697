"""Checks of the compiled batch simulator against its reference path, and its raw cost.

* :func:`compiled_rhs`, :func:`catch_value`: the compiled closed-loop RHS and
  catch value at one state (for checks against CasADi);
* :func:`compiled_rhs_callable`, :func:`rhs_cost`, :func:`rhs_cost_states`,
  :func:`rhs_cost_lanes`: the compiled RHS as a Python callable and its measured cost, scalar
  and over the lanes (benchmark baselines);
* :func:`casadi_rhs`, :func:`reference_run`: the reference path -- ``solve_ivp``
  on the CasADi closed loop with the same terminal events;
* :func:`reference_hybrid`: the reference of a sampled hybrid run -- the swing-up / LQR
  catch by ``solve_ivp`` with terminal switch events and a restart at each switch (the
  former simulation path of :func:`analysis.simulation.hybrid.simulate_hybrid`, kept only to
  check the compiled batch simulator).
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
from analysis.control.hybrid import CATCH, SWING, HybridLaw, Levels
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


def compiled_rhs_callable(params, gains, *, law: str = "corrected", e_ref: float = 0.0,
                          lqr: tuple | None = None) -> Callable:
    """A Python ``f(t, x) -> xdot`` calling the compiled closed-loop RHS through ctypes.

    The fastest RHS a Python-driven integrator can use (a benchmark baseline: it
    isolates what compiling the integrator loop itself buys).  ``lqr = (psi_ref, K)``: the
    closed loop of the catch LQR instead of the swing-up law ``law``, as in
    :func:`compiled_rhs`.
    """
    catch = None
    if lqr is not None:
        catch = CatchSpec(K=lqr[1], P=np.eye(6), rho_in=1.0, rho_out=2.0, catch_level=0.0)
    X0, prm, opt = pack_inputs(np.zeros((1, NX)), params, gains,
                               controller=law if lqr is None else "lqr", catch=catch,
                               e_ref=e_ref)
    mode = 0 if lqr is None else 1
    psi_ref = 0.0 if lqr is None else float(lqr[0])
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
        fn(xc.ctypes.data, a_prm, a_opt, mode, psi_ref, a_xd, a_u)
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


@dataclass
class ReferenceHybrid:
    """A hybrid run by :func:`scipy.integrate.solve_ivp` (see :func:`reference_hybrid`).

    ``t, x, mode, psi_ref``: the samples (the grid points the run reached, plus the state at
    each switch -- before and after it -- and at a terminal event); ``switches``:
    ``(t, kind, x, psi_ref)`` per switch; ``status`` one of ``completed``, ``diverged``,
    ``singular``, ``chattering``.
    """

    status: str
    message: str
    t: np.ndarray
    x: np.ndarray
    mode: np.ndarray
    psi_ref: np.ndarray
    switches: list[tuple[float, str, np.ndarray, float]]
    nfev: int


def reference_hybrid(hl: HybridLaw, levels: Levels, x0, *, t_final: float, t_eval,
                     bounds: Bounds, method: str = "DOP853", rtol: float = 1e-10,
                     atol: float = 1e-10, max_switches: int = 20,
                     start_mode: str | None = None, psi_ref: float | None = None
                     ) -> ReferenceHybrid:
    """The hybrid swing-up / LQR catch by ``solve_ivp`` on the CasADi closed loops.

    Switches are terminal ``solve_ivp`` events with a direction (catch: ``V_c`` falls
    through ``rho_in``; release: ``V(x; psi_ref)`` rises through ``rho_out``); the
    integration restarts at each switch.  Terminal events also end the run: the divergence
    bounds of ``bounds`` (positions, speed, rates and, when finite, ``|F|``, ``|tau|``) and,
    under swing-up, the heading singularity ``x^2 + y^2 = singular_radius^2``.  Released
    inside the catch region: caught again at once (a switch).  More than ``max_switches``
    switches: ``chattering``.  ``start_mode="lqr"``: the LQR alone (``psi_ref``, default
    the initial heading; no release); ``"swing"``: swing-up first even inside the catch
    region; default: caught at ``t = 0`` when ``V_c(x0) <= rho_in``.
    """
    x0 = np.asarray(x0, float)
    te_all = np.asarray(t_eval, float)
    bnd = np.array([bounds.position_bound, bounds.position_bound, bounds.speed_bound,
                    bounds.rate_bound, bounds.rate_bound, bounds.force_bound,
                    bounds.torque_bound])
    nfev = [0]

    def bound_metric(x, mode, pr):
        u = hl.inputs(x, mode, pr)
        q = np.abs(np.array([x[0], x[1], x[4], x[5], x[6], u[0], u[1]]))
        return float(np.max(q / bnd) - 1.0)

    mode = CATCH if start_mode == "lqr" else SWING
    pr = float(x0[2] if psi_ref is None else psi_ref)
    no_release = start_mode == "lqr"
    switches: list[tuple[float, str, np.ndarray, float]] = []
    if start_mode is None and hl.catches(x0, levels):
        mode, pr = CATCH, float(x0[2])
        switches.append((0.0, "catch", x0.copy(), pr))
    t0, y0 = 0.0, x0.copy()
    T_all, Y_all, M_all, R_all = [], [], [], []
    status, message = "completed", f"reached t_final = {t_final:g} s"
    while True:
        if mode == SWING and switches and hl.catches(y0, levels):
            if len(switches) >= max_switches:
                status = "chattering"
                message = f"more than {max_switches} switches (last at t = {t0:.6g} s)"
                break
            pr = float(y0[2])
            switches.append((t0, "catch", y0.copy(), pr))
            mode = CATCH
        if mode == SWING:
            def rhs(_t, y):
                nfev[0] += 1
                return hl.rhs(y, SWING, 0.0)

            def ev_switch(_t, y):
                return hl.switch_value(y, SWING, 0.0, levels)

            def ev_sing(_t, y):
                return y[0] ** 2 + y[1] ** 2 - bounds.singular_radius ** 2

            ev_switch.terminal, ev_switch.direction = True, -1
            ev_sing.terminal, ev_sing.direction = True, -1
            events = [ev_switch, ev_sing]
        else:
            def rhs(_t, y, pr_seg=pr):
                nfev[0] += 1
                return hl.rhs(y, CATCH, pr_seg)

            def ev_switch(_t, y, pr_seg=pr):
                return hl.switch_value(y, CATCH, pr_seg, levels)

            ev_switch.terminal, ev_switch.direction = True, +1
            events = [ev_switch] if not no_release else []

        def ev_bound(_t, y, mode=mode, pr=pr):
            return bound_metric(y, mode, pr)

        ev_bound.terminal, ev_bound.direction = True, +1
        events.append(ev_bound)
        te = te_all[(te_all > t0) & (te_all <= t_final)]
        sol = solve_ivp(rhs, (t0, t_final), y0, method=method, rtol=rtol, atol=atol,
                        events=events, t_eval=np.concatenate([[t0], te]), dense_output=True)
        hit = None
        for j, tev in enumerate(sol.t_events):
            if len(tev) and (hit is None or tev[0] < hit[1]):
                hit = (j, float(tev[0]), sol.y_events[j][0])
        t_end = hit[1] if hit else float(sol.t[-1])
        keep = sol.t <= t_end
        T_all.append(sol.t[keep])
        Y_all.append(sol.y[:, keep].T)
        M_all.append(np.full(int(keep.sum()), mode))
        R_all.append(np.full(int(keep.sum()), pr))
        if hit is not None and (len(T_all[-1]) == 0 or T_all[-1][-1] < t_end):
            T_all.append(np.array([t_end]))
            Y_all.append(hit[2][None, :])
            M_all.append(np.array([mode]))
            R_all.append(np.array([pr]))
        if sol.status == -1:
            status = "diverged"
            message = f"integrator failed at t = {sol.t[-1]:.6g} s: {sol.message}"
            break
        if hit is None:
            break
        j, te_, ye = hit
        ev_name = events[j].__name__
        if ev_name == "ev_bound":
            status = "diverged"
            message = f"a state or input reached its bound at t = {te_:.6g} s"
            break
        if ev_name == "ev_sing":
            status = "singular"
            message = f"the singular radius was reached at t = {te_:.6g} s"
            break
        if len(switches) >= max_switches:
            status = "chattering"
            message = f"more than {max_switches} switches (last at t = {te_:.6g} s)"
            break
        if mode == SWING:
            pr = float(ye[2])
            switches.append((te_, "catch", ye.copy(), pr))
            mode = CATCH
        else:
            switches.append((te_, "release", ye.copy(), pr))
            mode = SWING
        t0, y0 = te_, ye.copy()
        if t0 >= t_final:
            break
    return ReferenceHybrid(status, message, np.concatenate(T_all), np.vstack(Y_all),
                           np.concatenate(M_all).astype(int), np.concatenate(R_all), switches,
                           nfev[0])

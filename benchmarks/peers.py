"""The peers a user would pick instead of the batch simulator, on the identical vector field.

Each peer integrates every start of a :class:`~benchmarks.workloads.Workload`
over the spans of the batch run (see there), without events, and returns the
final states (NaN rows: the peer failed on that start) and its RHS evaluations:

* :func:`solve_ivp_run` -- SciPy ``solve_ivp``, RHS the CasADi Function from
  Python or the compiled C RHS through ctypes (the accuracy reference: DOP853 at
  rtol = atol = 1e-12 on the compiled RHS, checked against CasADi by :func:`rhs_agreement`);
* :func:`python_control_run` -- python-control ``input_output_response``, defaults;
* :func:`cvodes_run` -- CasADi ``integrator`` (SUNDIALS CVODES, Adams / functional
  iteration: the non-stiff choice) mapped over the starts (``Function.map``,
  serial); the per-start span enters as a time scaling ``dx/ds = T f(x)``, ``s`` in [0, 1];
* :class:`DiffraxPeer` -- diffrax ``Dopri5`` / ``Dopri8`` with a PID step-size
  controller, ``jax.vmap`` over the starts, chunked, jit-compiled once per chunk
  size (compile time reported apart, steady-state time the minimum of repetitions
  after a warm-up); its RHS is written by hand in JAX as a diffrax user would
  (:mod:`benchmarks.handwritten`, the default) or the CasADi graph replayed in
  ``jax.numpy`` (:mod:`benchmarks.jax_rhs`), either checked against the reference first.
"""

from __future__ import annotations

import time

import numpy as np

from analysis.simulation import batch


def _swing_law(wl) -> str:
    """The swing-up law of ``wl`` (its controller, or the hybrid's swing-up law)."""
    return wl.sim_kwargs.get("swing_law", "corrected") if wl.hybrid else wl.sim_kwargs["controller"]


def _swing(wl):
    f = batch.casadi_rhs(_swing_law(wl))
    P, G = wl.params, wl.gains
    return lambda t, x: f(t, x, P, G, 0.0)


def _lqr_factory(wl):
    g = batch.casadi_rhs("lqr")
    K, P = wl.catch.K, wl.params
    return lambda psi: (lambda t, x: g(t, x, P, psi, K))


def _swing_compiled(wl):
    return batch.compiled_rhs_callable(wl.params, wl.gains, law=_swing_law(wl))


def _lqr_factory_compiled(wl):
    return lambda psi: batch.compiled_rhs_callable(wl.params, wl.gains, lqr=(psi, wl.catch.K))


def rhs_agreement(wl, n: int = 1000) -> float:
    """Worst relative difference of the compiled and the CasADi RHS of ``wl`` (swing-up law
    and, for the hybrid, the LQR at a seeded heading) at ``n`` seeded states; raises
    :class:`benchmarks.jax_rhs.RhsMismatch` above its tolerance."""
    from benchmarks import jax_rhs

    pairs = [(_swing_compiled(wl), _swing(wl))]
    if wl.hybrid:
        pairs.append((_lqr_factory_compiled(wl)(0.7), _lqr_factory(wl)(0.7)))
    return max(jax_rhs.check_agreement(lambda x, f=f: f(0.0, x), lambda x, g=g: g(0.0, x),
                                       name=f"{wl.key} compiled vs CasADi RHS", n=n)
               for f, g in pairs)


def _piecewise(integrate, wl, i, swing, lqr_factory):
    """Integrate start ``i`` of ``wl`` over its span(s); ``integrate(rhs, t0, t1, x0)``
    returns ``(x1 or None, nfev)``."""
    x0, T = wl.X[i], float(wl.T[i])
    ts = np.nan if wl.t_switch is None else float(wl.t_switch[i])
    if not np.isfinite(ts):
        return integrate(swing, 0.0, T, x0)
    y1, n1 = integrate(swing, 0.0, ts, x0)
    if y1 is None:
        return None, n1
    y2, n2 = integrate(lqr_factory(float(y1[2])), ts, T, y1)
    return y2, n1 + n2


def solve_ivp_run(wl, method: str, rtol: float, atol: float, rhs_kind: str = "casadi"):
    """``solve_ivp`` per start (single thread, no events)."""
    from scipy.integrate import solve_ivp

    if rhs_kind == "casadi":
        swing = _swing(wl)
        lqr = _lqr_factory(wl) if wl.hybrid else None
    else:
        swing = _swing_compiled(wl)
        lqr = _lqr_factory_compiled(wl) if wl.hybrid else None

    def integ(rhs, t0, t1, x0):
        sol = solve_ivp(rhs, (t0, t1), x0, method=method, rtol=rtol, atol=atol)
        return (sol.y[:, -1].copy() if sol.status == 0 else None), sol.nfev

    out = np.full_like(wl.X, np.nan)
    nfev = 0
    for i in range(len(wl.X)):
        y, nf = _piecewise(integ, wl, i, swing, lqr)
        nfev += nf
        if y is not None:
            out[i] = y
    return out, nfev


def python_control_run(wl):
    """python-control ``input_output_response`` per start, its defaults (RK45 rtol 1e-3)."""
    import control

    if wl.hybrid:
        raise ValueError("python-control peer: swing-up workloads only")
    swing = _swing(wl)

    def upd(t, x, u, params):
        return swing(t, x)

    sys_ = control.nlsys(upd, None, inputs=0, states=7, outputs=7, name="closed_loop")
    out = np.full_like(wl.X, np.nan)
    for i, x in enumerate(wl.X):
        resp = control.input_output_response(sys_, [0.0, wl.T[i]], 0.0, x, ignore_errors=True)
        if resp.success:
            out[i] = np.asarray(resp.states)[:, -1]
    return out, None


def cvodes_function(wl, rtol: float, atol: float, n: int):
    """CasADi CVODES integrator (time-scaled to the per-start span) mapped over ``n`` starts."""
    import casadi as ca

    from analysis.control import laws

    if wl.hybrid:
        raise ValueError("CVODES peer: swing-up workloads only")
    f = laws.closed_loop(wl.sim_kwargs["controller"], "derived")
    x = ca.SX.sym("x", 7)
    T = ca.SX.sym("T")
    ode = T * f(x, wl.params, wl.gains, 0.0)
    opts = {"abstol": atol, "reltol": rtol, "linear_multistep_method": "adams",
            "nonlinear_solver_iteration": "functional", "max_num_steps": 1_000_000,
            "error_on_fail": False}
    F = ca.integrator("F", "cvodes", {"x": x, "p": T, "ode": ode}, 0.0, 1.0, opts)
    return F, (F.map(n, "serial") if n > 1 else F)


def cvodes_run(wl, rtol: float, atol: float, count_nfev: bool = False):
    """Final states by the mapped CVODES integrator; with ``count_nfev`` the RHS
    evaluations are counted per start (unmapped calls, not timed)."""
    n = len(wl.X)
    F, Fm = cvodes_function(wl, rtol, atol, n)
    res = Fm(x0=wl.X.T, p=np.asarray(wl.T, float)[None, :])
    Y = np.asarray(res["xf"]).reshape(7, n).T.copy()
    Y[~np.all(np.isfinite(Y), axis=1)] = np.nan
    nfev = None
    if count_nfev:
        nfev = 0
        for i in range(n):
            F(x0=wl.X[i], p=float(wl.T[i]))
            nfev += int(F.stats().get("nfevals", 0))
    return Y, nfev


DIFFRAX_RHS = ("handwritten", "replay")
"""The diffrax peer's vector fields: written by hand in JAX (:mod:`benchmarks.handwritten`,
what a diffrax user writes), or the CasADi graph replayed op by op (:mod:`benchmarks.jax_rhs`)."""


def _diffrax_fields(law: str, rhs: str):
    """``(swing-up closed loop (x, p, k, e_ref), catch closed loop (x, psi_ref, K, p))`` in JAX."""
    import jax.numpy as jnp

    from analysis.control import laws
    from analysis.control import lqr as lqr_mod
    from benchmarks import handwritten, jax_rhs

    if rhs == "handwritten":
        if law != "corrected":
            raise ValueError(f"hand-written diffrax RHS: only the corrected law, got {law!r}")
        return handwritten.corrected(jnp), handwritten.lqr(jnp)
    if rhs == "replay":
        return (jax_rhs.to_jax(laws.closed_loop(law, "derived")),
                jax_rhs.to_jax(lqr_mod.closed_loop_function()))
    raise ValueError(f"diffrax rhs: one of {DIFFRAX_RHS}, got {rhs!r}")


class DiffraxPeer:
    """diffrax ``solver`` (``"Dopri5"`` or ``"Dopri8"``) over the starts of a workload, with
    the vector field ``rhs`` (:data:`DIFFRAX_RHS`)."""

    MAX_STEPS = 200_000

    def __init__(self, wl, solver: str, rtol: float, atol: float, rhs: str = "handwritten"):
        import diffrax as dfx
        import jax
        import jax.numpy as jnp

        from benchmarks import jax_rhs

        self.wl, self.name, self.rtol, self.atol, self.rhs = wl, solver, rtol, atol, rhs
        law = wl.sim_kwargs.get("swing_law", "corrected") if wl.hybrid else \
            wl.sim_kwargs["controller"]
        fsw, flq = _diffrax_fields(law, rhs)
        P, G = jnp.asarray(wl.params), jnp.asarray(wl.gains)
        # the identical vector field, or no comparison at all
        fsw_j = jax.jit(fsw)
        ref = batch.casadi_rhs(law)
        self.agreement = {"swing": jax_rhs.check_agreement(
            lambda x: fsw_j(x, P, G, 0.0), lambda x: ref(0.0, x, wl.params, wl.gains, 0.0),
            name=f"diffrax {solver} ({rhs}) swing-up RHS")}
        hybrid = wl.hybrid
        if hybrid:
            K = jnp.asarray(wl.catch.K)
            flq_j = jax.jit(flq)
            rl = batch.casadi_rhs("lqr")
            self.agreement["lqr"] = jax_rhs.check_agreement(
                lambda x: flq_j(x, 0.3, K, P), lambda x: rl(0.0, x, wl.params, 0.3, wl.catch.K),
                name=f"diffrax {solver} ({rhs}) LQR RHS")
        sv = getattr(dfx, solver)()
        tab = sv.tableau
        self.stages = len(tab.c) + 1
        self.evals_per_step = self.stages - (1 if getattr(tab, "fsal", False) else 0)
        sw = dfx.ODETerm(lambda t, y, a: fsw(y, P, G, 0.0))
        lq = dfx.ODETerm(lambda t, y, a: flq(y, a, K, P)) if hybrid else None
        ok_code = dfx.RESULTS.successful
        max_steps = self.MAX_STEPS

        def seg(term, t0, t1, y0, args, ctrl):
            s = dfx.diffeqsolve(term, sv, t0, t1, None, y0, args=args, stepsize_controller=ctrl,
                                saveat=dfx.SaveAt(t1=True), max_steps=max_steps, throw=False)
            return s.ys[-1], s.stats["num_steps"], s.result == ok_code

        def one(x0, T, ts, rtol, atol):  # tolerances traced: no recompile per tolerance
            ctrl = dfx.PIDController(rtol=rtol, atol=atol)
            if not hybrid:
                return seg(sw, 0.0, T, x0, None, ctrl)
            y1, n1, ok1 = seg(sw, 0.0, ts, x0, None, ctrl)
            y2, n2, ok2 = seg(lq, ts, T, y1, y1[2], ctrl)
            return y2, n1 + n2, ok1 & ok2

        self._fn = jax.jit(jax.vmap(one, in_axes=(0, 0, 0, None, None)))
        self._compiled: dict[int, float] = {}

    def _call(self, X, T, ts):
        y, ns, ok = self._fn(X, T, ts, float(self.rtol), float(self.atol))
        y = np.asarray(y)  # blocks until ready
        return y, np.asarray(ns), np.asarray(ok)

    def compile(self, chunk: int) -> float:
        """Compile (and run once) for chunks of ``chunk`` starts; seconds of the first call."""
        if chunk not in self._compiled:
            X, T, ts = self._chunk_inputs(np.arange(min(chunk, len(self.wl.X))), chunk)
            t0 = time.perf_counter()
            self._call(X, T, ts)
            self._compiled[chunk] = time.perf_counter() - t0
        return self._compiled[chunk]

    def steady(self, chunk: int, reps: int):
        """:meth:`run` after the warm-up :meth:`compile`, ``reps`` times: ``(result of the
        last run, minimum wall seconds, minimum CPU seconds)`` (steady state, compile apart)."""
        self.compile(chunk)
        walls, cpus, out = [], [], None
        for _ in range(max(1, reps)):
            c0, t0 = time.process_time(), time.perf_counter()
            out = self.run(chunk)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        return out, min(walls), min(cpus)

    def _chunk_inputs(self, idx, chunk):
        wl = self.wl
        pad = np.concatenate([idx, np.full(chunk - len(idx), idx[-1])]) if len(idx) < chunk \
            else idx
        ts = np.full(len(pad), np.nan) if wl.t_switch is None else wl.t_switch[pad]
        return wl.X[pad], np.asarray(wl.T, float)[pad], ts

    def run(self, chunk: int, idx=None):
        """Final states, RHS evaluations (estimated from the steps) and lockstep evaluations
        (what the vmapped chunk really computed: the slowest start's steps x the chunk)."""
        n_all = len(self.wl.X)
        idx = np.arange(n_all) if idx is None else np.asarray(idx)
        Y = np.full((len(idx), 7), np.nan)
        nfev, lock = 0, 0
        for s in range(0, len(idx), chunk):
            part = idx[s:s + chunk]
            X, T, ts = self._chunk_inputs(part, chunk)
            y, ns, ok = self._call(X, T, ts)
            m = len(part)
            good = ok[:m] & np.all(np.isfinite(y[:m]), axis=1)
            Y[s:s + m][good] = y[:m][good]
            nfev += int(np.sum(ns[:m])) * self.evals_per_step + 2 * m
            lock += int(np.max(ns)) * self.evals_per_step * chunk
        return Y, nfev, lock

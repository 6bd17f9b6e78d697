"""Periodic orbits, monodromy matrices and Floquet multipliers (generic machinery).

The vector field is a CasADi :class:`casadi.Function` ``f(x) -> xdot``
(autonomous) or ``f(t, x) -> xdot`` (non-autonomous, period known).  A
:class:`Flow` wraps it once: time is rescaled to ``tau = (t - t0)/T`` in
``[0, 1]`` so that the period ``T`` is a parameter of the integration, and the
variational equations

.. math::

    x' = T f,\\qquad \\Phi' = T\\,\\frac{\\partial f}{\\partial x}\\,\\Phi,\\qquad
    I' = T\\,\\operatorname{tr}\\frac{\\partial f}{\\partial x}

(with the exact CasADi Jacobian) are integrated with CVODES together with the
state.  From these:

* :func:`find_periodic_orbit` -- shooting with the period as an unknown and a
  phase condition (a Poincare section through the guess, normal to the flow,
  or a fixed coordinate), solved by :func:`scipy.optimize.root` from a stated
  guess; failure raises :class:`NoPeriodicOrbitError`.
* :func:`monodromy` -- the monodromy matrix ``Phi(T)`` and the integrated trace.
* :func:`floquet` -- multipliers, the trivial multiplier and its defect
  ``|mu_trivial - 1|``, Liouville's identity ``prod(mu) = exp(int tr J dt)`` as a
  built-in accuracy check, a central finite-difference cross-check of the
  monodromy, and a verdict ``stable`` / ``unstable`` / ``inconclusive``.

Tolerances are stated in the results (``rtol``, ``atol`` of the integration,
the shooting tolerance, the finite-difference step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import scipy.optimize

VERDICTS = ("stable", "unstable", "inconclusive")


class NoPeriodicOrbitError(ValueError):
    """Shooting did not find a periodic orbit near the guess (the message says why)."""


class IntegrationError(RuntimeError):
    """The CVODES integration failed (blow-up, too many steps, non-finite values)."""


# ------------------------------------------------------------------ flow
class Flow:
    """Integrators of ``xdot = f`` and of its variational equations, built once.

    Parameters
    ----------
    f : casadi.Function
        ``f(x) -> xdot`` (autonomous) or ``f(t, x) -> xdot``; ``x`` a column of
        length ``n``.
    rtol, atol : float
        CVODES relative and absolute tolerances (default 1e-12).
    max_num_steps : int
        CVODES step limit per integration.
    name : str
        Used in messages.
    jac : casadi.Function, optional
        ``jac(x)`` (or ``jac(t, x)``) -> ``df/dx`` used in the variational
        equations; default (and normal use): the exact AD Jacobian of ``f``.
        Supplying one is meant for mutation tests of the cross-checks.
    """

    def __init__(self, f: ca.Function, rtol: float = 1e-12, atol: float = 1e-12,
                 max_num_steps: int = 200000, name: str = "f",
                 jac: ca.Function | None = None) -> None:
        if not isinstance(f, ca.Function):
            raise TypeError(f"f: must be a casadi.Function, got {type(f).__name__}")
        if f.n_in() not in (1, 2) or f.n_out() != 1:
            raise ValueError(f"f: must map (x) or (t, x) to xdot, got {f.n_in()} inputs "
                             f"and {f.n_out()} outputs")
        if not (0 < rtol < 1 and 0 < atol < 1):
            raise ValueError(f"rtol, atol: must be in (0, 1), got {rtol!r}, {atol!r}")
        self.autonomous = f.n_in() == 1
        self.n = int(f.size1_in(0 if self.autonomous else 1))
        self.rtol, self.atol, self.name = float(rtol), float(atol), name
        self._opts = {"abstol": self.atol, "reltol": self.rtol,
                      "max_num_steps": int(max_num_steps), "show_eval_warnings": False}
        n = self.n
        x = ca.SX.sym("x", n)
        tau = ca.SX.sym("tau")
        pT = ca.SX.sym("pT", 2)  # (T, t0)
        T, t0 = pT[0], pT[1]
        if f.is_a("MXFunction"):
            f = f.expand()
        targs = [x] if self.autonomous else [t0 + T * tau, x]
        fx_t = ca.SX(f(*targs))
        if jac is None:
            jac = ca.jacobian(fx_t, x)
        else:
            jac = ca.SX(jac(*targs))
        phi = ca.SX.sym("phi", n, n)
        self._f = ca.Function("f_num", [tau, x, pT], [fx_t])
        self._jac = ca.Function("jac_num", [tau, x, pT], [jac])
        plain = {"x": x, "p": pT, "t": tau, "ode": T * fx_t}
        aug = ca.vertcat(fx_t, ca.vec(jac @ phi), ca.trace(jac))
        var = {"x": ca.vertcat(x, ca.vec(phi), ca.SX.sym("itr")), "p": pT, "t": tau,
               "ode": T * aug}
        self._plain = ca.integrator(f"{name}_flow", "cvodes", plain, 0.0, 1.0, self._opts)
        self._var = ca.integrator(f"{name}_var", "cvodes", var, 0.0, 1.0, self._opts)
        self._plain_dae = plain
        self._grids: dict[int, ca.Function] = {}
        self._maps: dict[int, ca.Function] = {}

    # -- evaluation helpers -------------------------------------------------
    def rhs(self, x: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``f(t, x)`` as a flat array."""
        return np.asarray(self._f(0.0, np.asarray(x, float), [1.0, t])).ravel()

    def jacobian(self, x: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Exact ``df/dx`` at ``(t, x)``."""
        return np.asarray(self._jac(0.0, np.asarray(x, float), [1.0, t]))

    def flow(self, x0: np.ndarray, T: float, t0: float = 0.0) -> np.ndarray:
        """``phi_T(x0)``: the state after time ``T`` from ``x0`` at ``t0``."""
        try:
            r = self._plain(x0=np.asarray(x0, float), p=[T, t0])
        except RuntimeError as exc:
            raise IntegrationError(f"integration of {self.name} failed from x0={_fmt(x0)} "
                                   f"over T={T:.6g}: {str(exc).splitlines()[-1][:160]}") from None
        out = np.asarray(r["xf"]).ravel()
        if not np.all(np.isfinite(out)):
            raise IntegrationError(f"integration of {self.name} gave non-finite values")
        return out

    def flow_many(self, x0s: np.ndarray, T: float, t0: float = 0.0) -> np.ndarray:
        """``phi_T`` of many initial states (columns of ``x0s``, shape (n, N)), in bulk."""
        x0s = np.asarray(x0s, float)
        N = x0s.shape[1]
        if N not in self._maps:
            self._maps[N] = self._plain.map(N)
        try:
            r = self._maps[N](x0=x0s, p=np.tile(np.array([[T], [t0]]), (1, N)))
        except RuntimeError as exc:
            raise IntegrationError(f"bulk integration of {self.name} failed: "
                                   f"{str(exc).splitlines()[-1][:160]}") from None
        return np.asarray(r["xf"])

    def variational(self, x0: np.ndarray, T: float,
                    t0: float = 0.0) -> tuple[np.ndarray, np.ndarray, float]:
        """``(phi_T(x0), Phi(T), int_0^T tr J dt)`` from the variational equations."""
        n = self.n
        z0 = np.concatenate([np.asarray(x0, float).ravel(), np.eye(n).ravel(order="F"), [0.0]])
        try:
            r = self._var(x0=z0, p=[T, t0])
        except RuntimeError as exc:
            raise IntegrationError(f"variational integration of {self.name} failed from "
                                   f"x0={_fmt(x0)} over T={T:.6g}: "
                                   f"{str(exc).splitlines()[-1][:160]}") from None
        z = np.asarray(r["xf"]).ravel()
        if not np.all(np.isfinite(z)):
            raise IntegrationError(f"variational integration of {self.name} gave non-finite "
                                   f"values")
        return z[:n], z[n:n + n * n].reshape((n, n), order="F"), float(z[-1])

    def trajectory(self, x0: np.ndarray, T: float, n_points: int = 201,
                   t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """States on a uniform time grid of ``n_points`` over ``[t0, t0 + T]``.

        Returns ``(t, X)`` with ``X`` of shape ``(n, n_points)``.
        """
        if n_points not in self._grids:
            grid = np.linspace(0.0, 1.0, n_points)
            self._grids[n_points] = ca.integrator(f"{self.name}_grid", "cvodes",
                                                  self._plain_dae, 0.0, grid[1:].tolist(),
                                                  self._opts)
        try:
            r = self._grids[n_points](x0=np.asarray(x0, float), p=[T, t0])
        except RuntimeError as exc:
            raise IntegrationError(f"integration of {self.name} failed: "
                                   f"{str(exc).splitlines()[-1][:160]}") from None
        X = np.hstack([np.asarray(x0, float).reshape(-1, 1), np.asarray(r["xf"])])
        return t0 + T * np.linspace(0.0, 1.0, n_points), X


def _fmt(x) -> str:
    return np.array2string(np.asarray(x, float).ravel(), precision=6, separator=", ")


# ------------------------------------------------------------------ shooting
@dataclass
class PeriodicOrbit:
    """A periodic orbit found by shooting (compare :class:`scipy.optimize.OptimizeResult`).

    Attributes
    ----------
    x0 : numpy.ndarray
        The point of the orbit on the phase condition.
    period : float
        The period [time units of ``f``].
    residual : float
        ``max |phi_T(x0) - x0|`` and phase/extra conditions at the solution.
    closure : float
        ``|phi_T(x0) - x0 - shift|`` (2-norm).
    guess_x0, guess_period : numpy.ndarray, float
        The stated initial guess.
    phase : str
        The phase condition used.
    iterations : int
        Residual evaluations used by the root finder.
    method : str
        :func:`scipy.optimize.root` method.
    tol : float
        Shooting tolerance the residual was checked against.
    rtol, atol : float
        Integration tolerances.
    min_return_ratio : float
        ``min |x(t) - x0| / size(orbit)`` over ``t`` in ``[0.05 T, 0.95 T]`` on a
        401-point grid: near zero means ``T`` may be a multiple of the minimal
        period (then ``period_multiple`` is True and a note says so).
    period_multiple : bool
    shift : numpy.ndarray
        The lattice vector of the periodicity (zeros for closed orbits).
    notes : list of str
    """

    x0: np.ndarray
    period: float
    residual: float
    closure: float
    guess_x0: np.ndarray
    guess_period: float
    phase: str
    iterations: int
    method: str
    tol: float
    rtol: float
    atol: float
    min_return_ratio: float = float("nan")
    period_multiple: bool = False
    shift: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)


def find_periodic_orbit(flow: Flow, x_guess, period_guess: float, *,
                        phase_index: int | None = None, phase_value: float | None = None,
                        extra: ca.Function | None = None, tol: float = 1e-10,
                        method: str = "lm", max_evaluations: int = 200,
                        min_period: float | None = None,
                        max_period: float | None = None,
                        max_distance: float | None = None,
                        shift=None) -> PeriodicOrbit:
    """Find a periodic orbit of an autonomous flow by shooting from a stated guess.

    Unknowns ``(x0, T)``; equations ``phi_T(x0) - x0 = 0`` plus a phase condition
    (and optional extra conditions ``extra(x0) = 0``, e.g. an energy level that
    selects one orbit of a conservative family).  The Jacobian is exact:
    ``[Phi(T) - I, f(phi_T(x0))]`` from the variational equations.

    Parameters
    ----------
    flow : Flow
        Must be autonomous.
    x_guess : array_like, shape (n,)
    period_guess : float
        > 0.
    phase_index, phase_value : int, float, optional
        Phase condition ``x0[phase_index] = phase_value`` (default value: the
        guess's).  If ``phase_index`` is None the condition is the Poincare
        section through the guess normal to the flow,
        ``f(x_guess) . (x0 - x_guess) = 0``.
    extra : casadi.Function, optional
        ``g(x) -> r`` (column); appended conditions ``g(x0) = 0``.
    tol : float
        Required ``max |residual|`` (scaled by ``1 + max|x0|``).
    method : str
        :func:`scipy.optimize.root` method: ``"lm"`` (Levenberg-Marquardt, also
        for rank-deficient families and extra conditions) or ``"hybr"``.
    max_evaluations : int
    min_period, max_period : float, optional
        Admissible period range (default ``[0.05, 20] * period_guess``).
    max_distance : float, optional
        Largest admissible ``max |x0 - x_guess|`` (default ``10 (1 + max|x_guess|)``).
    shift : array_like, optional
        Periodicity modulo a lattice vector: solve ``phi_T(x0) = x0 + shift``
        (e.g. ``2 pi`` in an angle for rotating orbits).  Default 0.

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    NoPeriodicOrbitError
        "no periodic orbit found near the guess ...": the root finder did not
        converge, the period left its range, the solution ran away from the
        guess, the integration blew up, or the solution is an equilibrium (or a
        trajectory too small to be told apart from one).
    """
    if not flow.autonomous:
        raise ValueError("flow: shooting for the period needs an autonomous vector field")
    xg = np.asarray(x_guess, float).ravel()
    n = flow.n
    if xg.shape != (n,) or not np.all(np.isfinite(xg)):
        raise ValueError(f"x_guess: must be {n} finite numbers, got {x_guess!r}")
    if not (math.isfinite(period_guess) and period_guess > 0):
        raise ValueError(f"period_guess: must be > 0, got {period_guess!r}")
    if method not in ("lm", "hybr"):
        raise ValueError(f"method: must be 'lm' or 'hybr', got {method!r}")
    sh = np.zeros(n) if shift is None else np.asarray(shift, float).ravel()
    if sh.shape != (n,) or not np.all(np.isfinite(sh)):
        raise ValueError(f"shift: must be {n} finite numbers, got {shift!r}")
    t_lo = 0.05 * period_guess if min_period is None else float(min_period)
    t_hi = 20.0 * period_guess if max_period is None else float(max_period)
    f_guess = flow.rhs(xg)
    if phase_index is None:
        nrm = f_guess / max(np.linalg.norm(f_guess), 1e-300)
        phase_desc = "Poincare section through the guess, normal to f(x_guess)"

        def phase(x):
            return float(nrm @ (x - xg)), nrm
    else:
        if not 0 <= phase_index < n:
            raise ValueError(f"phase_index: must be in [0, {n - 1}], got {phase_index!r}")
        val = xg[phase_index] if phase_value is None else float(phase_value)
        e = np.zeros(n)
        e[phase_index] = 1.0
        phase_desc = f"x[{phase_index}] = {val:.12g}"

        def phase(x):
            return float(x[phase_index] - val), e

    extra_jac = None
    if extra is not None:
        xs = ca.SX.sym("x", n)
        gx = ca.SX(extra(xs))
        extra_jac = ca.Function("extra_jac", [xs], [gx, ca.jacobian(gx, xs)])
    n_extra = 0 if extra is None else int(extra.size1_out(0))
    if method == "hybr" and n_extra:
        raise ValueError("method: 'hybr' needs a square system; use 'lm' with extra conditions")
    scale = 1.0 + float(np.max(np.abs(xg)))
    count = {"n": 0}
    last: dict[str, Any] = {}

    def fun(z):
        count["n"] += 1
        x0, T = z[:n], float(z[n])
        if not (t_lo <= T <= t_hi) or not np.all(np.isfinite(x0)):
            # outside the admissible range: a large residual pushing back
            pen = 1e3 * scale * (1.0 + abs(T - np.clip(T, t_lo, t_hi)))
            r = np.full(n + 1 + n_extra, pen)
            jac = last.get("jac", np.eye(n + 1 + n_extra, n + 1))
            return r, jac
        try:
            xT, Phi, _ = flow.variational(x0, T)
        except IntegrationError:
            r = np.full(n + 1 + n_extra, 1e3 * scale)
            return r, last.get("jac", np.eye(n + 1 + n_extra, n + 1))
        ph, dph = phase(x0)
        rows = [np.concatenate([xT - x0 - sh, [ph]])]
        jac = np.zeros((n + 1 + n_extra, n + 1))
        jac[:n, :n] = Phi - np.eye(n)
        jac[:n, n] = flow.rhs(xT)
        jac[n, :n] = dph
        if extra_jac is not None:
            gv, gj = extra_jac(x0)
            rows.append(np.asarray(gv).ravel())
            jac[n + 1:, :n] = np.asarray(gj)
        r = np.concatenate(rows)
        last["jac"] = jac
        return r, jac

    z0 = np.concatenate([xg, [period_guess]])
    if method == "lm":
        opts = {"xtol": 1e-15, "ftol": 1e-15, "gtol": 0.0, "maxiter": max_evaluations}
    else:
        opts = {"xtol": 1e-14, "maxfev": max_evaluations}
    sol = scipy.optimize.root(fun, z0, jac=True, method=method, options=opts)
    z = np.asarray(sol.x, float)
    x0, T = z[:n], float(z[n])
    where = (f"near the guess x0={_fmt(xg)}, T={period_guess:.6g}")
    if not (t_lo <= T <= t_hi) or not np.all(np.isfinite(z)):
        raise NoPeriodicOrbitError(
            f"no periodic orbit found {where}: the period left the admissible range "
            f"[{t_lo:.4g}, {t_hi:.4g}] (last T={T:.6g})")
    r, _ = fun(z)
    res = float(np.max(np.abs(r)))
    if not res <= tol * scale:
        raise NoPeriodicOrbitError(
            f"no periodic orbit found {where}: the shooting residual is {res:.3e} > "
            f"{tol * scale:.1e} after {count['n']} evaluations ({sol.message.strip()})")
    dist = float(np.max(np.abs(x0 - xg)))
    dmax = 10.0 * scale if max_distance is None else float(max_distance)
    if not dist <= dmax:
        raise NoPeriodicOrbitError(
            f"no periodic orbit found {where}: the solution ran away from the guess "
            f"(max |x0 - x_guess| = {dist:.3e} > {dmax:.3e}; ended at x0={_fmt(x0)})")
    speed = float(np.linalg.norm(flow.rhs(x0)))
    if speed <= 1e-8 * scale:
        raise NoPeriodicOrbitError(
            f"no periodic orbit found {where}: converged to an equilibrium x={_fmt(x0)} "
            f"(|f| = {speed:.2e}), not a periodic orbit")
    _, X = flow.trajectory(x0, T, 401)
    diam = float(np.max(np.linalg.norm(X - X.mean(axis=1, keepdims=True), axis=0)))
    if not diam >= max(1e3 * res, 1e-6 * scale):
        raise NoPeriodicOrbitError(
            f"no periodic orbit found {where}: the closed trajectory found at x0={_fmt(x0)} "
            f"has size {diam:.2e}, not distinguishable from an equilibrium (residual "
            f"{res:.1e})")
    xT = flow.flow(x0, T)
    orbit = PeriodicOrbit(x0=x0, period=T, residual=res,
                          closure=float(np.linalg.norm(xT - x0 - sh)),
                          guess_x0=xg, guess_period=float(period_guess), phase=phase_desc,
                          iterations=count["n"], method=method, tol=tol, rtol=flow.rtol,
                          atol=flow.atol)
    inner = X[:, 20:381]
    ratio = float(np.min(np.linalg.norm(inner - x0[:, None], axis=0)) / max(diam, 1e-300))
    orbit.shift = sh
    orbit.min_return_ratio = ratio
    if ratio < 1e-3:
        orbit.period_multiple = True
        orbit.notes.append(f"the trajectory returns to x0 within the period (min distance "
                           f"{ratio:.1e} of the orbit size): T may be a multiple of the "
                           f"minimal period")
    return orbit


# ------------------------------------------------------------------ monodromy / Floquet
@dataclass
class Monodromy:
    """The monodromy matrix of a (periodic) trajectory.

    Attributes
    ----------
    x0 : numpy.ndarray
    period : float
    t0 : float
    matrix : numpy.ndarray
        ``Phi(t0 + T, t0)``, shape (n, n), from the variational equations.
    x_end : numpy.ndarray
        ``phi_T(x0)``.
    trace_integral : float
        ``int_{t0}^{t0+T} tr(df/dx) dt``.
    rtol, atol : float
    """

    x0: np.ndarray
    period: float
    t0: float
    matrix: np.ndarray
    x_end: np.ndarray
    trace_integral: float
    rtol: float
    atol: float


def monodromy(flow: Flow, x0, period: float, t0: float = 0.0) -> Monodromy:
    """Monodromy matrix ``Phi(T)`` and integrated trace from the variational equations."""
    x0 = np.asarray(x0, float).ravel()
    if x0.shape != (flow.n,):
        raise ValueError(f"x0: must have {flow.n} entries, got shape {x0.shape}")
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f"period: must be > 0, got {period!r}")
    xT, Phi, itr = flow.variational(x0, period, t0)
    return Monodromy(x0, float(period), float(t0), Phi, xT, itr, flow.rtol, flow.atol)


def fd_monodromy(flow: Flow, x0, period: float, t0: float = 0.0,
                 step: float = 1e-5) -> np.ndarray:
    """Central finite differences of the flow map, ``(phi(x0 + h e_j) - phi(x0 - h e_j))/2h``.

    Step ``h_j = step * (1 + |x0_j|)``; all ``2n`` integrations run in bulk.
    """
    x0 = np.asarray(x0, float).ravel()
    n = flow.n
    h = step * (1.0 + np.abs(x0))
    X = np.hstack([x0[:, None] + np.diag(h), x0[:, None] - np.diag(h)])
    Y = flow.flow_many(X, period, t0)
    return (Y[:, :n] - Y[:, n:]) / (2.0 * h[None, :])


@dataclass
class FloquetResult:
    """Floquet multipliers of a periodic orbit with accuracy checks and a verdict.

    Attributes
    ----------
    multipliers : numpy.ndarray (complex)
        Eigenvalues of the monodromy matrix, by decreasing modulus.
    trivial_index : int or None
        Index (into ``multipliers``) of the trivial multiplier (autonomous
        systems): the one whose eigenvector is best aligned with ``f(x0)``.
    trivial_multiplier : complex or None
    trivial_defect : float
        ``|mu_trivial - 1|`` (nan for non-autonomous systems).
    trivial_alignment : float
        ``|cos|`` of the angle between that eigenvector and ``f(x0)``.
    flow_defect : float
        ``|Phi f(x0) - f(x_end)| / |f(x0)|`` (autonomous).
    nontrivial : numpy.ndarray (complex)
        The other multipliers.
    max_nontrivial_modulus : float
    trace_integral : float
        ``int tr J dt`` over the period.
    log_abs_product : float
        ``sum log |mu|``.
    liouville_residual : float
        ``|prod(mu) / exp(int tr J dt) - 1|``.
    fd_error : float
        ``max |Phi_FD - Phi| / max(1, max |Phi|)`` (nan if not computed).
    fd_step : float
    error_estimate : float
        The largest of the accuracy measures above.
    margin : float
        Required distance of ``max |mu_nontrivial|`` from 1 (beyond
        ``10 * error_estimate``).
    verdict : str
        ``stable`` / ``unstable`` / ``inconclusive``.
    reasons : list of str
        Why the verdict.
    monodromy : Monodromy
    tolerances : dict
        The thresholds used for the accuracy checks.
    """

    multipliers: np.ndarray
    trivial_index: int | None
    trivial_multiplier: complex | None
    trivial_defect: float
    trivial_alignment: float
    flow_defect: float
    nontrivial: np.ndarray
    max_nontrivial_modulus: float
    trace_integral: float
    log_abs_product: float
    liouville_residual: float
    fd_error: float
    fd_step: float
    error_estimate: float
    margin: float
    verdict: str
    reasons: list[str]
    monodromy: Monodromy
    tolerances: dict[str, float]

    def multiplier_pairs(self) -> list[list[float]]:
        """Multipliers as ``[re, im]`` pairs (JSON)."""
        return [[float(m.real), float(m.imag)] for m in self.multipliers]


DEFAULT_TOLERANCES = {"trivial": 1e-6, "liouville": 1e-6, "fd": 1e-5}


def liouville_residual(multipliers: np.ndarray, trace_integral: float) -> tuple[float, float]:
    """``(|prod(mu)/exp(I) - 1|, sum log|mu|)``, evaluated in logarithms (no under/overflow)."""
    mu = np.asarray(multipliers, complex)
    if np.any(mu == 0):
        return float("inf"), float("-inf")
    log_abs = float(np.sum(np.log(np.abs(mu))))
    phase = complex(np.prod(mu / np.abs(mu)))
    ratio = phase * math.exp(min(log_abs - trace_integral, 700.0))
    return float(abs(ratio - 1.0)), log_abs


def floquet(flow: Flow, x0, period: float, *, t0: float = 0.0, fd_check: bool = True,
            fd_step: float = 1e-5, margin: float = 1e-4,
            tolerances: dict[str, float] | None = None) -> FloquetResult:
    """Floquet multipliers of the periodic trajectory through ``x0`` with period ``period``.

    Parameters
    ----------
    flow : Flow
    x0 : array_like
        A point of the periodic orbit (for autonomous systems, e.g.
        :attr:`PeriodicOrbit.x0`).
    period : float
    t0 : float
        Initial time (non-autonomous systems).
    fd_check : bool
        Cross-check the monodromy against central finite differences.
    fd_step : float
        Relative finite-difference step.
    margin : float
        Stability margin: stable needs ``max |mu_nt| < 1 - max(margin, 10 err)``,
        unstable ``> 1 + max(margin, 10 err)``, where ``err`` is
        :attr:`FloquetResult.error_estimate`.
    tolerances : dict, optional
        Thresholds ``trivial``, ``liouville``, ``fd`` of the accuracy checks
        (default :data:`DEFAULT_TOLERANCES`); a failed check makes the verdict
        ``inconclusive``.

    Returns
    -------
    FloquetResult
    """
    tol = dict(DEFAULT_TOLERANCES)
    if tolerances:
        unknown = set(tolerances) - set(tol)
        if unknown:
            raise ValueError(f"tolerances: unknown keys {sorted(unknown)}; allowed {sorted(tol)}")
        tol.update({k: float(v) for k, v in tolerances.items()})
    mono = monodromy(flow, x0, period, t0)
    Phi = mono.matrix
    w, V = np.linalg.eig(Phi)
    order = np.argsort(-np.abs(w), kind="stable")
    w, V = w[order], V[:, order]
    reasons: list[str] = []
    triv_idx: int | None = None
    triv_mu: complex | None = None
    triv_defect = float("nan")
    align = float("nan")
    flow_defect = float("nan")
    if flow.autonomous:
        f0 = flow.rhs(mono.x0)
        fT = flow.rhs(mono.x_end)
        nf = float(np.linalg.norm(f0))
        if nf == 0:
            raise ValueError("x0: is an equilibrium (f(x0) = 0); it has no trivial multiplier")
        cos = np.abs(V.conj().T @ f0) / (np.linalg.norm(V, axis=0) * nf)
        triv_idx = int(np.argmax(cos))
        align = float(cos[triv_idx])
        triv_mu = complex(w[triv_idx])
        triv_defect = float(abs(triv_mu - 1.0))
        flow_defect = float(np.linalg.norm(Phi @ f0 - fT) / nf)
        nontriv = np.delete(w, triv_idx)
    else:
        nontriv = w.copy()
    lres, log_abs = liouville_residual(w, mono.trace_integral)
    fd_err = float("nan")
    if fd_check:
        Pfd = fd_monodromy(flow, mono.x0, period, t0, fd_step)
        fd_err = float(np.max(np.abs(Pfd - Phi)) / max(1.0, float(np.max(np.abs(Phi)))))
    checks = {"trivial": triv_defect, "liouville": lres, "fd": fd_err}
    ok = True
    for k, v in checks.items():
        if math.isnan(v):
            continue
        if not v <= tol[k]:
            ok = False
            reasons.append(f"accuracy check '{k}' failed: {v:.2e} > {tol[k]:.0e}")
    err = max([v for v in checks.values() if not math.isnan(v)] + [0.0])
    rho = float(np.max(np.abs(nontriv))) if nontriv.size else float("nan")
    need = max(margin, 10.0 * err)
    if not ok:
        verdict = "inconclusive"
    elif math.isnan(rho):
        verdict = "inconclusive"
        reasons.append("no nontrivial multiplier")
    elif rho < 1.0 - need:
        verdict = "stable"
        reasons.append(f"max |mu_nontrivial| = {rho:.6g} < 1 - {need:.1e}")
    elif rho > 1.0 + need:
        verdict = "unstable"
        reasons.append(f"max |mu_nontrivial| = {rho:.6g} > 1 + {need:.1e}")
    else:
        verdict = "inconclusive"
        reasons.append(f"max |mu_nontrivial| = {rho:.6g} is within {need:.1e} of 1 "
                       f"(margin below the error)")
    return FloquetResult(
        multipliers=w, trivial_index=triv_idx, trivial_multiplier=triv_mu,
        trivial_defect=triv_defect, trivial_alignment=align, flow_defect=flow_defect,
        nontrivial=nontriv, max_nontrivial_modulus=rho, trace_integral=mono.trace_integral,
        log_abs_product=log_abs, liouville_residual=lres, fd_error=fd_err, fd_step=fd_step,
        error_estimate=err, margin=margin, verdict=verdict, reasons=reasons, monodromy=mono,
        tolerances=tol)

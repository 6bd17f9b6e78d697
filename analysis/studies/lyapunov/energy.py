"""The paper's stability claims (Sections 3 and 5), computed numerically.

One function per claim of :mod:`analysis.claims.lyapunov`, each returning a typed
result, for the printed or the corrected control law (:mod:`analysis.control.laws`)
on the derived model:

* the energy derivative (21)-(25) and ``V_E`` (26)-(27): the printed closed
  forms against the AD derivative along the closed loop, and the sign of
  ``V_E dot`` on a box of states;
* the domain D (28), the set S (29) and its LaSalle argument;
* the heading errors (34)-(35), ``V_psi`` (36)-(37), the torque (38) and
  the set (39) with its LaSalle argument;
* the PD-gain requirement before (40) against the paper's gains;
* the steady-state argument (43)-(51);
* the consistency of the AD derivatives along the Section 4 run.

Derivatives of Lyapunov functions are taken by automatic differentiation along the
closed-loop vector field (:mod:`analysis.studies.lyapunov.context`); sign claims
are decided on the ``[lyapunov]`` box by seeded Sobol sampling and local
maximisation (:func:`analysis.numerics.signcheck.sign_check`); LaSalle sets by
:func:`analysis.numerics.lasalle.largest_invariant_subset`.  Every study is cached in
its :class:`~analysis.studies.lyapunov.context.Context`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from analysis.config.names import GAIN_NAMES
from analysis.numerics import lasalle as ls
from analysis.numerics import signcheck as sc
from analysis.numerics.signcheck import SignCheckResult
from analysis.simulation.single import simulate
from analysis.studies.lyapunov.context import STATE, Context
from models import printed as pr
from models import symbols as s
from models.dynamics import functions as model_functions

TRAJ_TOL = 1e-4
"""Allowed relative difference between AD Vdot and the finite differences along the run."""


# --------------------------------------------------------------------------- energy
@dataclass(frozen=True)
class ResidualStudy:
    """An identity checked against the AD value, with an alternative form.

    Attributes
    ----------
    residual : SignCheckResult
        The printed form against AD (``sense "==0"``).
    alternative : SignCheckResult or None
        The corrected / explained form against AD.
    """

    residual: SignCheckResult
    alternative: SignCheckResult | None = None


def study_eq21(ctx: Context) -> ResidualStudy:
    """(21) against the AD ``Edot`` along the closed loop."""
    return ResidualStudy(ctx.check("eq21", ctx.difference("Edot", "eq21"), sense="==0",
                                   claim="Edot_AD - (21) == 0"))


def study_eq22(ctx: Context) -> ResidualStudy:
    """(22) at the closed-loop accelerations; alternative: with the centripetal force."""
    r = ctx.check("eq22", ctx.fn("eq22"), sense="==0",
                  claim="(22) residual at the closed-loop accelerations")
    # the missing term: -m l psid^2 sin(theta)
    x = ca.SX.sym("x", 7)
    m_, l_ = ctx.p[1], ctx.p[3]
    fix = ca.Function("fix", [x], [ctx.fn("eq22")(x) - m_ * l_ * x[5]**2 * ca.sin(x[3])])
    r2 = ctx.check("eq22_corr", fix, sense="==0",
                   claim="(22) residual - m l psid^2 sin theta == 0")
    return ResidualStudy(r, r2)


def study_eq23(ctx: Context) -> ResidualStudy:
    """(23) against the AD ``Edot``; alternative: (23) with its sign flipped."""
    r = ctx.check("eq23", ctx.difference("Edot", "eq23"), sense="==0",
                  claim="Edot_AD - (23) == 0")
    rc = ctx.check("eq23c", ctx.difference("Edot", "eq23_corr"), sense="==0",
                   claim="Edot_AD + (23) == 0 (sign flipped)")
    return ResidualStudy(r, rc)


@dataclass(frozen=True)
class Eq25Study:
    """(25) under F of (30) (k_p = k_v = 0).

    Attributes
    ----------
    residual, with_factor_E, sign_Edot : SignCheckResult
        (25) vs AD, the form with the factor E vs AD, and ``Edot <= 0``.
    E_initial : float
        [J] E at the config's initial state.
    gains : dict
        The gains of the check.
    """

    residual: SignCheckResult
    with_factor_E: SignCheckResult
    sign_Edot: SignCheckResult
    E_initial: float
    gains: dict[str, float]


def study_eq25(ctx: Context) -> Eq25Study:
    """(25) with F of (30): printed form, the form with the factor E, and its sign."""
    k0 = ctx.k_swing
    r = ctx.check("eq25", ctx.difference("Edot", "eq25", k0), sense="==0",
                  claim="Edot_AD - (25) == 0, k_p = k_v = 0")
    rc = ctx.check("eq25c", ctx.difference("Edot", "eq25_corr", k0), sense="==0",
                   claim="Edot_AD + m l k_E E thetadot^2 cos^2 theta == 0, k_p = k_v = 0")
    rs = ctx.check("eq25_sign", ctx.fn("Edot", k0), V=ctx.fn("E"),
                   claim="Edot <= 0 (the sign (25) states), k_p = k_v = 0")
    x0 = np.asarray(model_functions().paper_to_min(ctx.config.initial_state))
    E0 = float(ctx.fn("E")(x0))
    return Eq25Study(r, rc, rs, E0, dict(zip(GAIN_NAMES, k0.tolist(), strict=True)))


def study_eq30(ctx: Context) -> ResidualStudy:
    """``vdot = a_d`` under F of (30); alternative: the gap minus the centripetal force."""
    k0 = ctx.k_swing
    r = ctx.check("eq30", ctx.difference("vd", "a_d", k0), sense="==0",
                  claim="vdot (derived closed loop) - a_d == 0, k_p = k_v = 0")
    x = ca.SX.sym("x", 7)
    M_, m_, l_ = ctx.p[0], ctx.p[1], ctx.p[3]
    gap = ctx.fn("vd", k0)(x) - ctx.fn("a_d", k0)(x)
    centripetal = m_ * l_ * x[5]**2 * ca.sin(x[3]) / (M_ + m_ * ca.sin(x[3])**2)
    rc = ctx.check("eq30_explained", ca.Function("g", [x], [gap - centripetal]), sense="==0",
                   claim="vdot - a_d - m l psid^2 sin theta / (M + m sin^2 theta) == 0")
    return ResidualStudy(r, rc)


@dataclass(frozen=True)
class Eq26Study:
    """Zeros of ``V_E`` on the homoclinic curve E = 0 away from the upright.

    Attributes
    ----------
    n_zeros : int
        Sampled states of the curve checked.
    max_abs_V_E : float
        Largest ``|V_E|`` on them.
    witness : dict
        The exact state ``theta = pi/3``, ``thetadot = sqrt(g/l)`` (E = 0 there) and V there
        (sympy, the parameters as exact decimals).
    exact_zero : bool
        Whether V vanishes exactly at the witness.
    m, l, g : float
        Parameters used.
    """

    n_zeros: int
    max_abs_V_E: float
    witness: dict[str, Any]
    exact_zero: bool
    m: float
    l: float  # noqa: E741
    g: float


def exact(v: float) -> sp.Rational:
    """A float as the exact decimal it prints as."""
    return sp.Rational(repr(float(v)))


def params_exact(ctx: Context) -> dict:
    """The reduced parameters and gains as exact decimals (sympy symbols -> Rational)."""
    out = {q: exact(v) for q, v in zip(s.REDUCED_PARAMS, ctx.p, strict=True)}
    out.update({q: exact(v) for q, v in zip(pr.GAIN_SYMBOLS, ctx.k, strict=True)})
    return out


def study_eq26(ctx: Context, V: sp.Expr = pr.LAW26.expr) -> Eq26Study:
    """``V`` (default (26)) on E = 0: exactly at theta = pi/3, and sampled along the curve."""
    m_, l_, g_ = ctx.p[1], ctx.p[3], ctx.p[4]
    th = np.linspace(-np.pi, np.pi, 25)
    thd = np.sqrt(2 * g_ * (1 - np.cos(th)) / l_)
    inside = (thd <= ctx.box.upper[6]) & (np.abs(th) > 1e-9)
    X = np.zeros((int(inside.sum()), 7))
    X[:, 0], X[:, 1] = 5.0, 5.0
    X[:, 3], X[:, 6] = th[inside], thd[inside]
    VE = sc.evaluate(ctx.fn("V_E"), X)
    pe = params_exact(ctx)
    th_w, thd_w = sp.pi / 3, sp.sqrt(pe[s.g] / pe[s.l])
    V_exact = sp.sympify(V).subs(pr.E_sw, pr.LAW20.expr).subs(pe).subs(
        {s.theta: th_w, s.thetad: thd_w})
    V_exact = sp.nsimplify(sp.expand(V_exact)) if V_exact.free_symbols == set() else V_exact
    w = {"theta_exact": th_w, "thetad_exact": thd_w, "V_exact": V_exact,
         "theta": float(th_w), "thetad": float(thd_w)}
    return Eq26Study(int(X.shape[0]), float(np.max(np.abs(VE))) if X.size else float("nan"), w,
                     bool(V_exact == 0), m_, l_, g_)


@dataclass(frozen=True)
class Eq27Study:
    """``V_E dot <= 0`` (27).

    Attributes
    ----------
    sign : SignCheckResult
        ``V_E dot <= 0`` under F of (30) (k_p = k_v = 0), with named terms.
    closed_form : SignCheckResult
        (27) against AD.
    with_pd : SignCheckResult
        ``V_E dot <= 0`` with the PD terms of (40).
    """

    sign: SignCheckResult
    closed_form: SignCheckResult
    with_pd: SignCheckResult


def eq27_sign(ctx: Context) -> SignCheckResult:
    """``V_E dot <= 0`` under F of (30), split into the k_E term and the gain-free rest."""
    k0 = ctx.k_swing
    # V_E dot is affine in (k_E, k_p, k_v): k_E term + gain-free rest (exact split)
    x = ca.SX.sym("x", 7)
    vd0, vk = ctx.fn("VE_dot", k0), ctx.fn("VE_dot_kE", k0)
    terms = {"energy shaping (k_E term)": vk,
             "gain-free part (centripetal / nu_1 terms)":
                 ca.Function("g0", [x], [vd0(x) - vk(x)])}
    return ctx.check("eq27_sign", vd0, V=ctx.fn("V_E"), terms=terms,
                     claim="V_E dot <= 0 under F of (30) (k_p = k_v = 0)")


def study_eq27(ctx: Context) -> Eq27Study:
    """Sign and closed form of ``V_E dot`` under (30), and its sign with the PD terms."""
    k0 = ctx.k_swing
    r = eq27_sign(ctx)
    rc = ctx.check("eq27_form", ctx.difference("VE_dot", "eq27", k0), sense="==0",
                   claim="V_E dot (AD) - (27) == 0, k_p = k_v = 0")
    x = ca.SX.sym("x", 7)
    vdk, vkk, vpd = ctx.fn("VE_dot"), ctx.fn("VE_dot_kE"), ctx.fn("VE_dot_pd")
    terms_pd = {"energy shaping (k_E term)": vkk, "PD terms (k_p, k_v)": vpd,
                "gain-free part (centripetal / nu_1 terms)":
                    ca.Function("g1", [x], [vdk(x) - vkk(x) - vpd(x)])}
    rpd = ctx.check("eq27_pd", vdk, V=ctx.fn("V_E"), terms=terms_pd,
                    claim="V_E dot <= 0 under F of (40) (with the PD terms)")
    return Eq27Study(r, rc, rpd)


# --------------------------------------------------------------------------- D, S
@dataclass(frozen=True)
class Eq28Study:
    """The initial condition against D (28), and the swing-up runs of (30) from it.

    Attributes
    ----------
    theta0, thetad0 : float
        The config's initial (theta, thetadot).
    in_D : bool
        Exact membership (sympy) of the initial condition in D.
    swing_up_runs : dict
        Law -> ``t_final``, ``status``, ``E0``, ``E_end``, ``max_abs_E_last_quarter``.
    """

    theta0: float
    thetad0: float
    in_D: bool
    swing_up_runs: dict[str, dict[str, Any]]


def swing_simulation(ctx: Context, t_final: float) -> dict[str, Any]:
    """The closed loop of (30) (k_p = k_v = 0) from the config's initial state (cached)."""
    def make():
        f = ctx.fn("field", ctx.k_swing)
        Ef = ctx.fn("E", ctx.k_swing)
        x0 = np.asarray(model_functions().paper_to_min(ctx.config.initial_state)).ravel()
        sol = solve_ivp(lambda t, z: np.asarray(f(z)).ravel(), (0.0, t_final), x0,
                        method="DOP853", rtol=1e-9, atol=1e-10, dense_output=False,
                        t_eval=np.linspace(0, t_final, 201))
        Ev = sc.evaluate(Ef, sol.y.T) if sol.y.size else np.array([np.nan])
        return {"t_final": float(sol.t[-1]), "status": int(sol.status),
                "E0": float(Ev[0]), "E_end": float(Ev[-1]),
                "max_abs_E_last_quarter": float(np.max(np.abs(Ev[3 * len(Ev) // 4:])))}
    return ctx.cached(f"swing_sim:{t_final}", make)


def study_eq28(ctx: Context, others: tuple[Context, ...] = ()) -> Eq28Study:
    """Exact membership of the initial condition in D, and the swing-up runs from it."""
    x8 = ctx.config.initial_state
    th0, thd0 = float(x8[6]), float(x8[7])
    member = pr.STAB28.expr.subs({s.theta: exact(th0), s.thetad: exact(thd0)})
    runs = {c.law: swing_simulation(c, c.st.swing_t_final) for c in (ctx, *others)}
    return Eq28Study(th0, thd0, bool(member), runs)


def lasalle_S(ctx: Context) -> ls.LaSalleResult:
    """LaSalle on ``{V_E dot = 0}`` for the closed loop of (30) (cached)."""
    def make():
        k0 = ctx.k_swing
        st = ctx.st
        box = ctx.box
        cand = box.sample(4 * st.lasalle_starts, st.seed + 7)
        cand = cand[cand[:, 0]**2 + cand[:, 1]**2 >= (5 * st.min_radius)**2][:st.lasalle_starts]
        # explicit starts on the three pieces of {V_E dot = 0}: thetad = 0, cos theta = 0, E = 0
        n3 = max(2, st.lasalle_starts // 6)
        rng = np.random.default_rng(st.seed)
        extra = cand[:3 * n3].copy()
        extra[:n3, 6] = 0.0
        extra[n3:2 * n3, 3] = np.pi / 2 * rng.choice([-1, 1], n3)
        l_, g_ = ctx.p[3], ctx.p[4]
        th = rng.uniform(-2.0, 2.0, n3)
        extra[2 * n3:, 3] = th
        extra[2 * n3:, 6] = np.sqrt(2 * g_ * (1 - np.cos(th)) / l_) * rng.choice([-1, 1], n3)
        return ls.largest_invariant_subset(
            ctx.fn("field", k0), ctx.fn("VE_dot", k0), box, n_seeds=st.lasalle_seeds,
            n_starts=0, seed=st.seed, band=st.lasalle_band, t_max=st.lasalle_t_max,
            periodic=("psi", "theta"), starts=np.vstack([cand, extra]), set_tol=1e-12,
            region=ctx.radius_constraint(0.5))
    return ctx.cached("lasalle_S", make)


@dataclass(frozen=True)
class Eq29Study:
    """The set S (29) against D (28) and against the zero set of V_E dot (27), exactly.

    Attributes
    ----------
    points : list of dict
        Exact test points ``(theta, thetadot)`` (strings) with ``in_S``, ``in_D``,
        ``vdot_zero`` (V_E dot of (27) vanishes there exactly).
    S_not_in_D, zeros_outside_S, S_with_nonzero_vdot : list of dict
        The points that break ``S subset D``, ``{V_E dot = 0} subset S`` and
        ``S subset {V_E dot = 0}``.
    n_points : int
    """

    points: list[dict[str, Any]]
    S_not_in_D: list[dict[str, Any]]
    zeros_outside_S: list[dict[str, Any]]
    S_with_nonzero_vdot: list[dict[str, Any]]
    n_points: int


def _show(v: sp.Expr) -> str:
    """An exact number as text: symbolic forms as they are, long decimals as floats."""
    return f"{float(v):.6g}" if isinstance(v, sp.Rational) and v.q > 1000 else str(v)


def study_eq29(ctx: Context, S: Any = pr.STAB29.expr, D: Any = pr.STAB28.expr,
               vdot: sp.Expr = pr.LAW27.expr) -> Eq29Study:
    """S, D and ``{vdot = 0}`` at exact points: the initial condition (theta0, 0), one point
    on each piece of the zero set (thetadot = 0, cos theta = 0, E = 0) and off it."""
    pe = params_exact(ctx)
    th0 = exact(float(ctx.config.initial_state[6]))
    cand = [(th0, sp.Integer(0)), (sp.Integer(0), sp.Integer(0)), (sp.pi / 2, sp.Integer(1)),
            (sp.pi / 3, sp.sqrt(pe[s.g] / pe[s.l])), (sp.pi / 4, sp.Integer(1)),
            (sp.pi, sp.Integer(1))]
    vd = sp.sympify(vdot).subs(pr.E_sw, pr.LAW20.expr).subs(pe)
    S, D = (sp.sympify(c).subs(pr.E_sw, pr.LAW20.expr).subs(pe) for c in (S, D))
    pts = []
    for th, thd in cand:
        at = {s.theta: th, s.thetad: thd}
        val = sp.nsimplify(sp.expand(vd.subs(at)))
        pts.append({"theta": _show(th), "thetadot": _show(thd), "in_S": bool(S.subs(at)),
                    "in_D": bool(D.subs(at)), "vdot_zero": bool(val == 0),
                    "E": str(sp.nsimplify(sp.expand(pr.LAW20.expr.subs(pe).subs(at))))})
    return Eq29Study(pts, [p for p in pts if p["in_S"] and not p["in_D"]],
                     [p for p in pts if p["vdot_zero"] and not p["in_S"]],
                     [p for p in pts if p["in_S"] and not p["vdot_zero"]], len(pts))


@dataclass(frozen=True)
class Eq29LaSalleStudy:
    """LaSalle on ``{V_E dot = 0}``.

    Attributes
    ----------
    lasalle : LaSalleResult
    stayed_abs_E : list of float
        ``|E|`` of the non-equilibrium starts that stayed.
    sign : SignCheckResult
        The prerequisite ``V_E dot <= 0`` (the check of (27)).
    equilibrium_theta_abs : list of float
        ``|theta|`` of the equilibria found (wrapped, rounded to 1e-6).
    n_left : int
        Moving starts that left the set.
    """

    lasalle: ls.LaSalleResult
    stayed_abs_E: list[float]
    sign: SignCheckResult
    equilibrium_theta_abs: list[float]
    n_left: int


def study_eq29_lasalle(ctx: Context) -> Eq29LaSalleStudy:
    """The largest invariant subset of ``{V_E dot = 0}`` and the prerequisite sign."""
    res = lasalle_S(ctx)
    Ef = ctx.fn("E")
    E_st = [abs(float(Ef(np.array([d[n] for n in STATE])))) for d in res.stayed]
    ths = sorted({round(abs(math.remainder(e["theta"], 2 * math.pi)), 6)
                  for e in res.equilibria})
    moving = [r for r in res.records if not r.is_equilibrium]
    n_left = len([r for r in moving if r.t_leave is not None])
    return Eq29LaSalleStudy(res, E_st, eq27_sign(ctx), ths, n_left)


# --------------------------------------------------------------------------- trajectory
@dataclass(frozen=True)
class TrajectorySeries:
    """One Lyapunov function along the run.

    Attributes
    ----------
    V : numpy.ndarray
        V at the comparison times.
    Vdot_ad, Vdot_fd, t_fd : numpy.ndarray
        AD derivative, central differences, and their times.
    max_rel_error, max_abs_error : float
    agrees : bool
        ``max_rel_error <= TRAJ_TOL``.
    method : str
    """

    V: np.ndarray
    Vdot_ad: np.ndarray
    Vdot_fd: np.ndarray
    t_fd: np.ndarray
    max_rel_error: float
    max_abs_error: float
    agrees: bool
    method: str


@dataclass(frozen=True)
class TrajectoryStudy:
    """The Section 4 run of one law with V, Vdot (AD) and finite differences along it.

    Attributes
    ----------
    law : str
    t : numpy.ndarray
        Comparison times [s].
    status, stop : str
        The run's status and stop message.
    t_requested : float
        [s] the horizon asked for.
    source : str
        How the run was made.
    reintegration_max_rel_difference : float
        Largest scaled state difference between the run and the dense re-integration.
    series : dict
        ``V_E``, ``Vunit``, ``V36`` -> :class:`TrajectorySeries`.
    final : dict
        At the last time: ``abs_e_psi``, ``abs_cross``, ``r``, ``E``, ``theta``, ``t``.
    min_radius_along : float
        [m] smallest distance from the origin along the run.
    """

    law: str
    t: np.ndarray
    status: str
    stop: str
    t_requested: float
    source: str
    reintegration_max_rel_difference: float
    series: dict[str, TrajectorySeries]
    final: dict[str, float]
    min_radius_along: float


def trajectory(ctx: Context) -> TrajectoryStudy | None:
    """The Section 4 run of this law: V, Vdot (AD) and finite differences along it (cached).

    The run is :func:`analysis.simulation.single.simulate` (horizon ``ctx.st.t_final``; it
    stops where that module's bounds stop it).  For the finite differences the same closed
    loop is integrated again up to the same end time with dense output (DOP853, the
    config's tolerances), and ``dV/dt`` is the central difference
    ``(V(x(t+h)) - V(x(t-h)))/2h`` on it.  ``None`` if the run or the re-integration failed.
    """
    def make():
        t_final = float(ctx.st.t_final)
        gains = dict(zip(GAIN_NAMES, ctx.k.tolist(), strict=True))
        run = simulate(ctx.config, ctx.law, t_final=t_final, gains=gains)
        f = ctx.fn("field")
        sol = solve_ivp(lambda t, z: np.asarray(f(z)).ravel(), (0.0, run.t_end), run.x_min[0],
                        method="DOP853", rtol=run.rtol, atol=run.atol, dense_output=True)
        if sol.sol is None or run.t.size < 3:
            return None
        scale = 1.0 + np.max(np.abs(run.x_min), axis=0)
        agree = float(np.max(np.abs(np.asarray(sol.sol(run.t)).T - run.x_min) / scale))
        t_eval = np.linspace(0.0, float(sol.t[-1]), ctx.st.trajectory_points)
        Xt = np.asarray(sol.sol(t_eval)).T
        series = {}
        for vname, dname in (("V_E", "VE_dot"), ("Vunit", "Vunit_dot"), ("V36", "V36_dot")):
            tc = sc.trajectory_consistency(ctx.fn(vname), ctx.fn(dname), t_eval,
                                           solution=sol.sol, h=1e-5, tolerance=TRAJ_TOL)
            series[vname] = TrajectorySeries(
                sc.evaluate(ctx.fn(vname), Xt), tc.vdot_ad, tc.vdot_fd, tc.t,
                tc.max_rel_error, tc.max_abs_error, tc.agrees, tc.method)
        xe = Xt[-1]
        final = {"abs_e_psi": abs(float(ctx.fn("e_psi")(xe))),
                 "abs_cross": abs(xe[4] * (math.cos(xe[2]) * xe[1] - math.sin(xe[2]) * xe[0])),
                 "r": math.hypot(xe[0], xe[1]), "E": float(ctx.fn("E")(xe)),
                 "theta": float(xe[3]), "t": float(t_eval[-1])}
        return TrajectoryStudy(
            ctx.law, t_eval, run.status, run.message, t_final,
            f"analysis.simulation.single.simulate (law {ctx.law}, derived plant, rtol "
            f"{run.rtol:g}, atol {run.atol:g}); dense re-integration DOP853",
            agree, series, final, float(np.min(np.hypot(Xt[:, 0], Xt[:, 1]))))
    return ctx.cached("trajectory", make)


# --------------------------------------------------------------------------- sign maps
@dataclass(frozen=True)
class SignSlice:
    """A quantity on a 2-D slice through a check's worst counterexample.

    Attributes
    ----------
    i, j : int
        The slice coordinates (indices into ``STATE``).
    grid : dict
        :func:`analysis.numerics.signcheck.sign_map` output (axes, values, names, center).
    check : SignCheckResult
        The failing check the slice goes through.
    """

    i: int
    j: int
    grid: dict[str, Any]
    check: SignCheckResult


def _slice_axes(quantity: ca.Function, x0: np.ndarray, ctx: Context) -> tuple[int, int]:
    """The two coordinates along which ``quantity`` varies most at ``x0`` (scaled)."""
    x = ca.SX.sym("x", 7)
    g = np.abs(np.asarray(ca.Function("g", [x], [ca.gradient(quantity(x), x)])(x0)).ravel())
    g = np.where(np.isfinite(g), g, 0.0) * (ctx.box.upper - ctx.box.lower)
    i, j = np.argsort(-g)[:2]
    return int(min(i, j)), int(max(i, j))


def sign_slice(ctx: Context, check: SignCheckResult, quantity: str,
               swing: bool = False) -> SignSlice | None:
    """``quantity`` (gains of (30) if ``swing``) on the slice of its steepest two coordinates.

    ``None`` unless ``check`` failed (no counterexample to go through).
    """
    if check.verdict != sc.FAILS:
        return None
    q = ctx.fn(quantity, ctx.k_swing if swing else None)
    x0 = check.counterexample_array(ctx.box)
    i, j = _slice_axes(q, x0, ctx)
    b = ctx.box
    grid = sc.sign_map(q, x0, STATE, i, j, b.lower[i], b.upper[i], b.lower[j], b.upper[j],
                       n=ctx.st.sign_map_n)
    return SignSlice(i, j, grid, check)

"""Symbolic computations that the paper's prose claims need (no study had them yet).

Each function returns a small frozen record with the exact (sympy) result and the numbers
derived from it; the verdicts are decided in :mod:`analysis.claims.prose.abstract`.

* :func:`separatrix_time` -- the time to reach the upright state on a level set of the
  swing-up energy (20): the leading exponent ``p`` of ``thetadot ~ c theta^p`` on the level,
  the closed-form antiderivative and its limit at ``theta -> 0`` (finite-time claim, l.131);
* :func:`pendulum_loop` / :func:`equilibrium_spectrum` -- the pendulum acceleration under a
  law with ``k_p = k_v = 0`` and the exact Jacobian of ``(theta, thetadot)`` at the bottom or
  the upright equilibrium (almost-all-initial-conditions claim l.151, instability of the
  upright state under the energy law, l.33);
* :func:`translation_equivariance` -- the plant contains ``x, y`` only through their rates
  (goal at the origin without loss of generality, l.126);
* :func:`forward_acceleration_identity` -- ``vdot = xddot cos psi + yddot sin psi`` on the
  constraint (9) (l.146);
* :func:`lateral_offset_rate` -- the rate of the sideways offset does not contain ``F``
  (l.181);
* :func:`radial_error_terms` -- ``e_p = r cos(psi - phi)``, ``e_v = v`` (l.221);
* :func:`heading_lyapunov_rate` -- the rate of (36) under the closed heading loop (l.200);
* :func:`critical_crossing` -- a critically damped PD motion that crosses the origin with
  nonzero speed (l.214);
* :func:`law_time_invariance` -- the law's expressions contain no time (abstract).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp
from scipy.integrate import quad

from analysis.control import laws
from analysis.control.corrected import derive_corrected, reduce_trig
from models import derivation
from models import printed as pr
from models import symbols as s

T_SYM = sp.Symbol("t", real=True)
"""Time, for the closed forms (and to check that no law expression contains it)."""


def _is_zero(expr: sp.Expr) -> bool:
    """Exact zero test: expand, rewrite trigonometric atoms as polynomial ones, cancel."""
    return reduce_trig(sp.expand(expr)) == 0


# ---------------------------------------------------------------- finite time on E = 0
@dataclass(frozen=True)
class SeparatrixTime:
    """Time to reach ``theta = 0`` along a level of the swing-up energy.

    Attributes
    ----------
    energy : str
        The energy expression whose zero level is followed.
    speed : str
        ``thetadot(theta) >= 0`` on the level (sympy).
    on_level_residual : str
        ``energy`` evaluated on the branch (``"0"`` when the branch lies on the level).
    exponent : float
        ``p`` with ``thetadot ~ c theta^p`` as ``theta -> 0+``; the time is finite iff p < 1.
    antiderivative : str
        A closed form ``T(theta)`` with ``dT/dtheta = 1/thetadot`` (empty when none checked).
    antiderivative_ok : bool
        ``dT/dtheta - 1/thetadot`` is exactly 0.
    limit_at_upright : str
        ``lim_{theta -> 0+} T(theta)`` (``"-oo"``: the time diverges).
    finite_time : bool
    theta0 : float
    times : dict[str, float]
        ``eps -> `` time from ``theta0`` to ``eps`` [s] (numbers of the closed form).
    """

    energy: str
    speed: str
    on_level_residual: str
    exponent: float
    antiderivative: str
    antiderivative_ok: bool
    limit_at_upright: str
    finite_time: bool
    theta0: float
    times: dict[str, float]


@lru_cache(maxsize=8)
def separatrix_time(params, energy: sp.Expr | None = None, theta0: float = math.pi / 2,
                    eps: tuple[float, ...] = (1e-2, 1e-4, 1e-8)) -> SeparatrixTime:
    """On ``energy = 0`` (default: (20)), how long does ``theta0 -> 0`` take?

    Memoised by its arguments (two prose claims ask for the same level).

    The branch ``thetadot(theta) > 0`` of the level is solved exactly; the exponent of its
    leading term at ``theta = 0+`` decides finiteness (``int theta^-p`` converges iff
    ``p < 1``).  For (20) the closed form ``T = sqrt(l/g) ln tan(theta/4)`` is checked by
    differentiation and its limit taken.  ``params`` supplies ``l, g, m`` for the numbers.
    """
    th, thd = s.theta, s.thetad
    E = pr.LAW20.expr if energy is None else energy
    sols = [r for r in sp.solve(sp.Eq(E, 0), thd) if r != 0]
    # the branch that is positive just above theta = 0
    u = sp.Symbol("u", positive=True)
    speed = next((r for r in sols if (r.subs(th, sp.Rational(1, 10)).subs(
        {s.l: 1, s.g: 1, s.m: 1})).is_positive), sols[0])
    speed = sp.simplify(speed.subs(th, u)).subs(u, th)  # positive branch on 0 < theta < pi
    resid = sp.expand(E.subs(thd, speed).rewrite(sp.cos))
    resid_zero = _is_zero(sp.expand_trig(resid.subs(th, 2 * u)))
    expo = sp.limit(u * sp.diff(speed.subs(th, u), u) / speed.subs(th, u), u, 0, "+")
    exponent = float(expo)
    anti, anti_ok, lim = "", False, ""
    if energy is None:
        T = sp.sqrt(s.l / s.g) * sp.log(sp.tan(th / 4))
        d = sp.diff(T, th) - 1 / (2 * sp.sqrt(s.g / s.l) * sp.sin(th / 2))
        anti_ok = _is_zero(sp.expand_trig(sp.together(d.subs(th, 4 * u))).rewrite(sp.cos)) \
            or sp.simplify(d.subs(th, 4 * u)) == 0
        anti = sp.sstr(T)
        lim = sp.sstr(sp.limit(T.subs(th, u), u, 0, "+"))
    vals = {s.l: params.l, s.g: params.g, s.m: params.m}
    times = {}
    if energy is None:
        Tn = sp.lambdify(th, T.subs(vals), "math")
        times = {f"{e:g}": float(Tn(theta0) - Tn(e)) for e in eps}
    else:
        f = sp.lambdify(th, (1 / speed).subs(vals), "math")
        times = {f"{e:g}": float(quad(f, e, theta0, limit=200)[0]) for e in eps}
    finite = exponent < 1 and (energy is not None or lim not in ("-oo", "oo"))
    return SeparatrixTime(sp.sstr(E), sp.sstr(speed), "0" if resid_zero else sp.sstr(resid),
                          exponent, anti, bool(anti_ok), lim, bool(finite), float(theta0),
                          times)


# ---------------------------------------------------------------- pendulum under a law
@dataclass(frozen=True)
class PendulumLoop:
    """The pendulum acceleration under a law with ``k_p = k_v = 0`` (sympy)."""

    law: str
    thetadd: sp.Expr
    depends_on: tuple[str, ...]
    autonomous: bool


def _law_force(law: str) -> sp.Expr:
    """``F`` of ``law`` with ``k_p = k_v = 0``, in the state symbols (``E`` substituted)."""
    E = pr.LAW20.expr
    if law == "printed":
        a_d = pr.LAW30_AD.expr.subs(pr.E_sw, E)
        nu_1 = pr.LAW30_NU1.expr
        return (s.M + s.m * sp.sin(s.theta)**2) * a_d + nu_1
    der = derive_corrected()
    return der.force_coefficient * der.a_d.subs(pr.E_sw, E) + der.nu_1


def pendulum_loop(law: str) -> PendulumLoop:
    """``thetaddot`` along the derived model under ``law`` with ``k_p = k_v = 0``.

    ``autonomous``: ``thetaddot`` depends on ``(theta, thetadot)`` only (exactly: its
    derivatives with respect to every other state symbol are identically 0), so
    ``(theta, thetadot)`` is a closed 2-state system.
    """
    laws.check_law(law)
    der = derive_corrected()
    thdd = der.thetadd_of_F.subs(s.F, _law_force(law))
    others = [q for q in (s.x, s.y, s.psi, s.v, s.psid) if q in thdd.free_symbols]
    dep = tuple(str(q) for q in others if not _is_zero(sp.diff(thdd, q)))
    return PendulumLoop(law, thdd, dep, not dep)


@dataclass(frozen=True)
class EquilibriumSpectrum:
    """Exact Jacobian of ``(theta, thetadot)`` at an equilibrium with ``v = psidot = 0``.

    Attributes
    ----------
    law, where : str
        ``where`` is ``"bottom"`` (theta = pi) or ``"upright"`` (theta = 0).
    jacobian : list of list of str
    eigenvalues : list of complex
    max_real, min_real : float
    coupling_zero : bool
        ``d thetaddot / d(v, psidot)`` vanish at the equilibrium (the block is decoupled
        to first order, so its eigenvalues are eigenvalues of the full linearisation).
    kind : str
        ``"repelling"`` (all Re > 0), ``"attracting"`` (all Re < 0), ``"saddle"`` or
        ``"center"``.
    """

    law: str
    where: str
    jacobian: list[list[str]]
    eigenvalues: list[complex]
    max_real: float
    min_real: float
    coupling_zero: bool
    kind: str


def equilibrium_spectrum(law: str, params, gains: dict[str, float],
                         where: str = "bottom") -> EquilibriumSpectrum:
    """Linearise ``(theta, thetadot)`` of :func:`pendulum_loop` at the bottom or upright.

    Parameters and gains enter as exact rationals of the given floats; the Jacobian is
    exact (sympy), the eigenvalues are the roots of its characteristic polynomial.
    """
    th_eq = {"bottom": sp.pi, "upright": sp.Integer(0)}[where]
    loop = pendulum_loop(law)
    vals = {sym: sp.nsimplify(float(val), rational=True) for sym, val in zip(
        s.REDUCED_PARAMS, (params.M, params.m, params.J, params.l, params.g), strict=True)}
    vals.update({sym: sp.nsimplify(float(gains[n]), rational=True)
                 for sym, n in zip(pr.GAIN_SYMBOLS, ("k_E", "k_p", "k_v", "k_psi", "k_psidot"),
                                   strict=True)})
    at = {s.theta: th_eq, s.thetad: 0, s.v: 0, s.psid: 0}
    f = loop.thetadd.subs(vals)
    J = sp.Matrix([[0, 1], [sp.diff(f, s.theta).subs(at), sp.diff(f, s.thetad).subs(at)]])
    J = J.applyfunc(sp.nsimplify)
    coupling = all(sp.simplify(sp.diff(f, q).subs(at)) == 0 for q in (s.v, s.psid))
    lam = sp.Symbol("lambda")
    roots = sp.Poly(J.charpoly(lam).as_expr(), lam).all_roots() if all(
        e.is_rational for e in J) else sp.solve(J.charpoly(lam).as_expr(), lam)
    ev = [complex(sp.N(r, 30)) for r in roots]
    re = [e.real for e in ev]
    tol = 1e-12
    kind = ("repelling" if min(re) > tol else "attracting" if max(re) < -tol
            else "saddle" if min(re) < -tol < tol < max(re) else "center")
    return EquilibriumSpectrum(law, where, [[sp.sstr(e) for e in row] for row in J.tolist()],
                               ev, max(re), min(re), bool(coupling), kind)


# ---------------------------------------------------------------- identities on the model
@dataclass(frozen=True)
class SymbolicCheck:
    """One exact check: the residual expressions and whether each is identically 0."""

    name: str
    residuals: dict[str, str]
    zero: dict[str, bool]
    facts: dict[str, str] = field(default_factory=dict)

    @property
    def holds(self) -> bool:
        return bool(self.zero) and all(self.zero.values())


def translation_equivariance(mass=None, rhs=None) -> SymbolicCheck:
    """The projected equations ``mass_nu nud = rhs_nu`` contain no ``x`` or ``y``.

    Then ``(x, y) -> (x - x_d, y - y_d)`` maps solutions to solutions, and a law written in
    the shifted coordinates puts the goal at ``(x_d, y_d)``: the origin is no loss of
    generality.  ``mass``, ``rhs`` default to :func:`models.derivation.reduced_model`.
    """
    red = derivation.reduced_model()
    mass = red.mass_nu if mass is None else mass
    rhs = red.rhs_nu if rhs is None else rhs
    res, zero = {}, {}
    for q in (s.x, s.y):
        d = sp.Matrix.hstack(sp.Matrix(mass).diff(q), sp.Matrix(rhs).diff(q))
        res[f"d/d{q}"] = sp.sstr(d.applyfunc(lambda e: reduce_trig(sp.expand(e))))
        zero[f"d/d{q}"] = all(_is_zero(e) for e in d)
    return SymbolicCheck("translation", res, zero)


def forward_acceleration_identity(a_l: sp.Expr | None = None) -> SymbolicCheck:
    """``d/dt (xdot cos psi + ydot sin psi) - a_l = psidot * (constraint (9))``.

    ``a_l`` defaults to the printed ``xddot cos psi + yddot sin psi``.  Zero residual: the
    forward acceleration is ``a_l`` on the constraint manifold (not off it).
    """
    a_l = s.xdd * sp.cos(s.psi) + s.ydd * sp.sin(s.psi) if a_l is None else a_l
    v_expr = s.xd * sp.cos(s.psi) + s.yd * sp.sin(s.psi)
    constraint = -s.xd * sp.sin(s.psi) + s.yd * sp.cos(s.psi)
    vdot = s.time_derivative(v_expr, s.Q_RED, s.QD_RED, s.QDD_RED)
    r = sp.expand(vdot - a_l - s.psid * constraint)
    off = sp.expand(vdot - a_l)
    return SymbolicCheck("a_l", {"vdot - a_l - psidot*(9)": sp.sstr(r)},
                         {"vdot - a_l - psidot*(9)": _is_zero(r)},
                         {"off_manifold": sp.sstr(off)})


def lateral_offset_rate(constraint: sp.Expr | None = None) -> SymbolicCheck:
    """``d/dt w + psidot e_p`` with ``w = -x sin psi + y cos psi`` is the constraint (9).

    On the constraint the rate of the sideways offset is ``-psidot e_p``: no ``F`` in it, so
    with ``psidot = 0`` the offset of the heading line from the origin is constant.
    ``constraint`` defaults to (9); the residual ``rate + psidot e_p - constraint`` is 0.
    """
    c9 = -s.xd * sp.sin(s.psi) + s.yd * sp.cos(s.psi)
    constraint = c9 if constraint is None else constraint
    w = -s.x * sp.sin(s.psi) + s.y * sp.cos(s.psi)
    e_p = s.x * sp.cos(s.psi) + s.y * sp.sin(s.psi)
    rate = s.time_derivative(w, s.Q_RED, s.QD_RED, s.QDD_RED)
    r = sp.expand(rate + s.psid * e_p - constraint)
    return SymbolicCheck("lateral", {"wdot + psidot e_p - (9)": sp.sstr(r)},
                         {"wdot + psidot e_p - (9)": _is_zero(r)},
                         {"F_in_rate": str(s.F in rate.free_symbols)})


def radial_error_terms() -> SymbolicCheck:
    """Polar coordinates ``x = r cos phi, y = r sin phi``, ``xdot = v cos psi``...

    Residuals (each exactly 0): ``e_p - r cos(psi - phi)``; ``e_v - v`` on the constraint;
    ``rdot - v cos(psi - phi)``; so on ``psi = phi`` ``e_p = r`` and ``e_v = rdot``.
    """
    r, phi = sp.symbols("r phi", positive=True)
    pol = {s.x: r * sp.cos(phi), s.y: r * sp.sin(phi), s.xd: s.v * sp.cos(s.psi),
           s.yd: s.v * sp.sin(s.psi)}
    e_p = pr.LAW42.expr.subs(pol)
    e_v = pr.LAW41.expr.subs(pol)
    rdot = ((s.x * s.xd + s.y * s.yd) / r).subs(pol)
    out = {"e_p - r cos(psi - phi)": sp.expand_trig(e_p - r * sp.cos(s.psi - phi)),
           "e_v - v": e_v - s.v,
           "rdot - v cos(psi - phi)": sp.expand_trig(rdot - s.v * sp.cos(s.psi - phi))}
    return SymbolicCheck("radial", {k: sp.sstr(sp.expand(v)) for k, v in out.items()},
                         {k: bool(sp.expand(v) == 0 or _is_zero(v)) for k, v in out.items()},
                         {"on_aligned_ray": "e_p = r, e_v = rdot (psi = phi)",
                          "arctan_branch": "psi = phi + pi gives e_p = -r"})


@dataclass(frozen=True)
class HeadingRate:
    """``V dot`` of ``V = 1/2 k_psi e^2 + 1/2 w e'^2`` under ``e'' = -k_psi e - k_psidot e'``.

    Attributes
    ----------
    weight : str
        ``"k_psidot"`` (36 as printed) or ``"1"`` (the weight (37) differentiates).
    vdot : str
        The quadratic form in ``(e, e')`` at the given gains.
    cross, square : float
        Coefficients of ``e e'`` and ``e'^2``.
    nsd : bool
        Negative semidefinite (cross coefficient 0 and square coefficient <= 0).
    witness : dict
        A point ``(e, e')`` with ``V dot > 0`` (when not nsd), and the exact expression.
    positive_definite_V : bool
        ``V`` is positive definite for the given (positive) gains.
    """

    weight: str
    vdot: str
    cross: float
    square: float
    nsd: bool
    witness: dict
    positive_definite_V: bool
    expr: sp.Expr = field(repr=False, default=sp.Integer(0))


def heading_lyapunov_rate(gains: dict[str, float], weight: str = "k_psidot") -> HeadingRate:
    """Exact ``V dot`` of the heading Lyapunov function (36) (or its unit-weight form)."""
    e, ed = sp.symbols("e e_dot", real=True)
    kp_, kd_ = (sp.nsimplify(float(gains[k]), rational=True) for k in ("k_psi", "k_psidot"))
    w = kd_ if weight == "k_psidot" else sp.Integer(1)
    edd = -kp_ * e - kd_ * ed
    V = kp_ * e**2 / 2 + w * ed**2 / 2
    Vdot = sp.expand(sp.diff(V, e) * ed + sp.diff(V, ed) * edd)
    poly = sp.Poly(Vdot, e, ed)
    cross = float(poly.coeff_monomial(e * ed))
    square = float(poly.coeff_monomial(ed**2))
    nsd = cross == 0 and square <= 0 and float(poly.coeff_monomial(e**2)) <= 0
    witness = {}
    if not nsd:
        # V dot = c e e' + q e'^2: take e' = 1, e = sign(c) (2|q|/|c| + 1)
        ee = (2 * abs(square) / abs(cross) + 1.0) * (1 if cross > 0 else -1) if cross else 0.0
        witness = {"e": ee, "e_dot": 1.0, "vdot": float(Vdot.subs({e: ee, ed: 1.0}))}
    pd_v = kp_ > 0 and w > 0
    return HeadingRate(weight, sp.sstr(Vdot), cross, square, bool(nsd), witness, bool(pd_v),
                       Vdot)


HEADING_SYMBOLS = sp.symbols("e e_dot", real=True)
"""The symbols of :attr:`HeadingRate.expr` (for the high-precision re-evaluation)."""


# ---------------------------------------------------------------- critical damping
@dataclass(frozen=True)
class CriticalCrossing:
    """The critically damped motion ``s'' + 2 lam s' + lam^2 s = 0`` from ``(s0, s0')``.

    Attributes
    ----------
    lam : float
        ``sqrt(k_p / M_eff)`` [1/s].
    solution_ok : bool
        ``(s0 + (s0' + lam s0) t) e^{-lam t}`` solves the ODE (exact residual 0).
    crossings : list of dict
        Per start ``(s0, s0')``: crossing time ``t*`` (or ``None``) and speed ``s'(t*)``.
    speed_expr : sympy.Expr
        ``s'(t)`` in ``(t, lam, s0, s0d)``.
    """

    lam: float
    solution_ok: bool
    crossings: list[dict]
    speed_expr: sp.Expr = field(repr=False)


CROSS_SYMBOLS = sp.symbols("t lam s0 s0d", real=True)


def critical_crossing(k_p: float, m_eff: float,
                      starts: tuple[tuple[float, float], ...] = ((1.0, -3.0),)
                      ) -> CriticalCrossing:
    """Does critical damping prevent reaching ``s = 0`` with nonzero speed?

    ``starts`` give ``(s0, s0' / lam)``; a start crosses once iff ``s0' < -lam s0``
    (``s0 > 0``), at ``t* = -s0 / (s0' + lam s0)`` with speed ``s'(t*) != 0``.
    """
    t, lam, s0, s0d = CROSS_SYMBOLS
    sol = (s0 + (s0d + lam * s0) * t) * sp.exp(-lam * t)
    resid = sp.simplify(sp.diff(sol, t, 2) + 2 * lam * sp.diff(sol, t) + lam**2 * sol)
    speed = sp.diff(sol, t)
    lam_n = math.sqrt(k_p / m_eff)
    out = []
    for a, b in starts:
        sd = b * lam_n
        denom = sd + lam_n * a
        tstar = -a / denom if denom != 0 and -a / denom > 0 else None
        rec = {"s0": a, "s0_dot": sd, "t_cross": tstar, "speed_at_cross": None}
        if tstar is not None:
            rec["speed_at_cross"] = float(speed.subs({t: tstar, lam: lam_n, s0: a, s0d: sd}))
        out.append(rec)
    return CriticalCrossing(lam_n, resid == 0, out, speed)


# ---------------------------------------------------------------- time invariance
@dataclass(frozen=True)
class TimeInvariance:
    """Free symbols of every equation of a law, and whether time or a clock appears."""

    law: str
    symbols: list[str]
    time_free: bool
    psi_d_limits: dict[str, float]
    continuous_at_goal: bool


def law_time_invariance(law: str, records=None) -> TimeInvariance:
    """The law's records contain no time symbol; ``psi_d`` has no limit at the goal.

    ``records`` default to :func:`analysis.control.laws.law_records`; the limits of
    ``psi_d = atan2(y, x)`` along the positive x and y axes are compared (a continuous law
    at the goal would need them equal).
    """
    recs = laws.law_records(law) if records is None else records
    syms = sorted({str(q) for r in recs for q in sp.sympify(r.expr).free_symbols})
    tfree = all(T_SYM not in sp.sympify(r.expr).free_symbols
                and not any(str(q) in ("t", "time") for q in sp.sympify(r.expr).free_symbols)
                for r in recs)
    e = sp.Symbol("epsilon", positive=True)
    lim_x = float(sp.limit(sp.atan2(0, e), e, 0, "+"))
    lim_y = float(sp.limit(sp.atan2(e, 0), e, 0, "+"))
    return TimeInvariance(law, syms, bool(tfree), {"along +x": lim_x, "along +y": lim_y},
                          lim_x == lim_y)

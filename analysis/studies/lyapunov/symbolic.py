"""Exact (sympy) forms of the stability study: closed loops, identities, 50-digit values.

The identities the stability claims rest on (the energy rate (21), the derivation of (23),
the closed-form rates (25)/(27) of the corrected law, the forward acceleration of (30),
the heading derivatives (32)-(35), the derivative (37) and the heading Lyapunov rate of
the corrected torque) are checked here exactly: every expression is a rational function
of the state, the parameters, the gains and sin/cos of theta and psi, and
:func:`analysis.control.corrected.reduce_trig` decides whether it vanishes identically
(trig written as symbols, one fraction, remainder modulo ``s^2 + c^2 - 1``; no heuristic
``simplify``).  The heading error ``e_psi`` is an independent symbol (its wrap to
``(-pi, pi]`` is the identity away from the jumps), so an identity in ``(state, e_psi)``
holds on the whole domain ``x^2 + y^2 > 0``.

:func:`closed_loop` builds the law's force and torque from its equation records
(:func:`analysis.control.laws.law_records`, or a mutated copy) on the derived model
(:func:`models.derivation.reduced_model`); :func:`high_precision` re-evaluates an exact
expression at a counterexample state in 50 digits
(:func:`analysis.numerics.highprec.reevaluate`).

Both exact results are deterministic and slow (the corrected closed loop takes seconds, the
zero test of its heading rate more), so :func:`closed_loop` and :func:`is_identity` are
cached on disk under :data:`CACHE_DIR`, keyed by the content of the law's records or of the
expression (``sympy.srepr``), the sympy/mpmath versions and the source of the code that
computes them (:func:`analysis.numerics.disk_cache.content_key`).
"""

from __future__ import annotations

import inspect
import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import mpmath
import numpy as np
import sympy as sp

from analysis.control import corrected, laws
from analysis.control.corrected import reduce_trig
from analysis.numerics.disk_cache import content_key, pickled
from analysis.numerics.highprec import reevaluate
from models import derivation
from models import printed as pr
from models import symbols as s

CACHE_DIR = Path("build") / "symbolic"
"""On-disk cache of :func:`closed_loop` and :func:`is_identity`, under the working
directory's ``build/``."""
_SOURCES = (__file__, *(inspect.getfile(m) for m in (corrected, derivation, pr, s)))
"""Files of the code the cached results run (part of their keys)."""
_VERSIONS = (sp.__version__, mpmath.__version__)

STATE_SYMBOLS = (s.x, s.y, s.psi, s.theta, s.v, s.psid, s.thetad)
"""The minimal state ``(x, y, psi, theta, v, psid, thetad)`` as sympy symbols."""

EQ21 = s.m * s.l**2 * s.thetadd * s.thetad - s.m * s.g * s.l * sp.sin(s.theta) * s.thetad
"""(21) as printed: ``Edot = (m l^2 thetaddot - m g l sin theta) thetadot``."""


def nonzero_somewhere(expr: sp.Expr, points: int = 2, digits: int = 50) -> bool:
    """Whether ``expr`` is clearly nonzero at one of a few seeded rational points (evaluated
    with ``digits`` digits): a cheap disproof of an identity before the exact test."""
    syms = sorted(expr.free_symbols, key=str)
    f = sp.lambdify(syms, expr, modules="mpmath")
    rng = random.Random(20261215)
    with mpmath.workdps(digits):
        for _ in range(points):
            vals = [mpmath.mpf(rng.randint(101, 997)) / rng.randint(101, 997) for _ in syms]
            try:
                v = f(*vals)
            except (ZeroDivisionError, ValueError):
                continue
            if abs(v) > mpmath.mpf(10) ** (-(digits // 2)):
                return True
    return False


def decide_identity(expr: sp.Expr) -> bool:
    """Whether ``expr`` vanishes identically: exact (:func:`reduce_trig` returns 0).

    A value clearly nonzero at a seeded point (50 digits, :func:`nonzero_somewhere`) settles
    ``False`` first; ``True`` is only ever the exact zero test.
    """
    expr = sp.sympify(expr)
    if expr.free_symbols and nonzero_somewhere(expr):
        return False
    return reduce_trig(expr) == 0


def is_identity(expr: sp.Expr) -> bool:
    """:func:`decide_identity`, cached on disk under :data:`CACHE_DIR` by the expression's
    ``srepr``, the library versions and the source of the code that decides it."""
    expr = sp.sympify(expr)
    key = content_key(("identity", sp.srepr(expr), _VERSIONS), _SOURCES)
    return pickled(CACHE_DIR / f"identity-{key}.pkl", bool, lambda: decide_identity(expr))


@dataclass(frozen=True)
class SymLoop:
    """One law on the derived model, in exact form.

    Attributes
    ----------
    law : str
    F, tau : sympy.Expr
        The law's inputs in the state, parameters, gains and the atom ``e_psi``.
    vd, psidd, thetadd : sympy.Expr
        Closed-loop accelerations.
    a_d, E : sympy.Expr
        The law's commanded forward acceleration and its energy (e_ref = 0).
    e_psidot, psi_d_ddot : sympy.Expr
        ``psidot - psi_d dot`` and ``d/dt psi_d dot`` along the closed loop.
    """

    law: str
    F: sp.Expr
    tau: sp.Expr
    vd: sp.Expr
    psidd: sp.Expr
    thetadd: sp.Expr
    a_d: sp.Expr
    E: sp.Expr
    e_psidot: sp.Expr
    psi_d_ddot: sp.Expr


def on_manifold() -> dict:
    """``xd, yd`` in minimal coordinates, ``xdd, ydd`` in ``(v, psi, psid, vd)``."""
    return derivation.reduced_model().on_manifold()


def psi_d_dot_exact() -> sp.Expr:
    """``d/dt atan2(y, x)`` in minimal coordinates (exact, by differentiation)."""
    sub = on_manifold()
    pd = sp.atan2(s.y, s.x)
    return sp.cancel(sp.diff(pd, s.x) * sub[s.xd] + sp.diff(pd, s.y) * sub[s.yd])


def along(expr: sp.Expr, vd: sp.Expr) -> sp.Expr:
    """``d/dt expr(x, y, psi, v)`` along ``xd = v cos psi``, ``yd = v sin psi``, ``vdot = vd``
    (with psidot free: the chain rule in minimal coordinates)."""
    rates = {s.x: s.v * sp.cos(s.psi), s.y: s.v * sp.sin(s.psi), s.psi: s.psid, s.v: vd}
    return sum((sp.diff(expr, q) * r for q, r in rates.items()), sp.Integer(0))


def _chain(records: Sequence) -> dict:
    """Evaluate ``defines = expr`` records in order (``psi_d`` and ``e_psi`` stay atoms)."""
    sub = on_manifold()
    values: dict = {s.xd: sub[s.xd], s.yd: sub[s.yd]}
    for rec in records:
        if rec.defines in (pr.psi_d_s, pr.e_psi_s):
            continue
        values[rec.defines] = sp.sympify(rec.expr).xreplace(values)
    return values


def closed_loop_of(law: str, records: Sequence) -> SymLoop:
    """The exact closed loop of the law given by ``records`` on the derived model."""
    vals = _chain(records)
    F, tau = vals[s.F], vals[s.tau]
    red = derivation.reduced_model()
    Mn, rn = red.mass_nu, red.rhs_nu
    vd, psidd, thdd = s.NUD
    rows = [((Mn[i, :] * sp.Matrix(s.NUD))[0] - rn[i]).subs({s.F: F, s.tau: tau})
            for i in range(3)]
    sol = sp.solve([rows[0], rows[2]], [vd, thdd], dict=True)[0]
    vd_cl, thdd_cl = sp.together(sol[vd]), sp.together(sol[thdd])
    (psidd_cl,) = sp.solve([rows[1]], [psidd], dict=True)[0].values()
    pdd = psi_d_dot_exact()
    pddd = along(pdd, vd_cl)
    return SymLoop(law, F, tau, vd_cl, sp.together(psidd_cl), thdd_cl, vals[pr.a_d_s],
                   vals[pr.E_sw], s.psid - pdd, pddd)


@lru_cache(maxsize=4)
def closed_loop(law: str) -> SymLoop:
    """:func:`closed_loop_of` the law's own records, cached in memory and on disk under
    :data:`CACHE_DIR` (keyed by the records' ``srepr``, the library versions and the source
    of the code that builds the loop)."""
    records = laws.law_records(law)
    content = [(sp.srepr(r.defines), sp.srepr(sp.sympify(r.expr))) for r in records]
    key = content_key(("closed_loop", law, content, _VERSIONS), _SOURCES)
    return pickled(CACHE_DIR / f"loop-{law}-{key}.pkl", SymLoop,
                   lambda: closed_loop_of(law, records))


def no_pd(expr: sp.Expr) -> sp.Expr:
    """``expr`` with ``k_p = k_v = 0`` (the law (30))."""
    return expr.subs({pr.k_p: 0, pr.k_v: 0})


def energy_rate(loop: SymLoop) -> sp.Expr:
    """``Edot`` along the closed loop (chain rule on E (20))."""
    E = pr.LAW20.expr
    return sp.diff(E, s.theta) * s.thetad + sp.diff(E, s.thetad) * loop.thetadd


def unit_heading_rate(loop: SymLoop) -> sp.Expr:
    """``d/dt (1/2 k_psi e^2 + 1/2 e'^2)`` along the loop (``e' = e_psidot``)."""
    e, ed = pr.e_psi_s, loop.e_psidot
    return pr.k_psi * e * ed + ed * (loop.psidd - loop.psi_d_ddot)


def v36_rate(loop: SymLoop) -> sp.Expr:
    """``d/dt V_psi (36)`` along the loop."""
    e, ed = pr.e_psi_s, loop.e_psidot
    return pr.k_psi * e * ed + pr.k_psidot * ed * (loop.psidd - loop.psi_d_ddot)


# --------------------------------------------------------------------------- values
def numeric_point(state: Mapping[str, float], p: Sequence[float], k: Sequence[float],
                  e_psi: float | None = None) -> dict[sp.Symbol, float]:
    """A sympy point: the named minimal state, parameters ``p``, gains ``k`` (and e_psi)."""
    point = {sym: float(state[sym.name]) for sym in STATE_SYMBOLS}
    point.update(zip(s.REDUCED_PARAMS, map(float, p), strict=True))
    point.update(zip(pr.GAIN_SYMBOLS, map(float, k), strict=True))
    if e_psi is None:
        dpsi = point[s.psi] - float(np.arctan2(point[s.y], point[s.x]))
        e_psi = float(dpsi - 2 * np.pi * np.ceil((dpsi - np.pi) / (2 * np.pi)))
    point[pr.e_psi_s] = e_psi
    return point


def high_precision(expr: sp.Expr, state: Mapping[str, float] | None, p: Sequence[float],
                   k: Sequence[float], sense: str, *, double: float | None = None,
                   extra: Mapping[sp.Symbol, float] | None = None) -> dict[str, Any] | None:
    """50-digit value of ``expr`` at ``state`` as the record a claim carries (None: no state).

    ``xdot``, ``ydot`` are read in minimal coordinates; only the symbols ``expr`` uses are
    passed; ``extra`` adds values of other atoms.
    """
    if not state:
        return None
    point = numeric_point(state, p, k)
    if extra:
        point.update(extra)
    sub = on_manifold()
    expr = sp.sympify(expr).xreplace({s.xd: sub[s.xd], s.yd: sub[s.yd]})
    used = {q: point[q] for q in sp.sympify(expr).free_symbols}
    rec = reevaluate(expr, used, double=double).record(sense)
    rec["state"] = dict(state)
    return rec


# --------------------------------------------------------------------------- claim identities
@dataclass(frozen=True)
class Identity:
    """An exact identity ``residual == 0`` and whether it is proved.

    Attributes
    ----------
    text : str
        The identity in words, with its domain.
    residual : sympy.Expr
        The expression that vanishes when the identity holds.
    proved : bool
        ``reduce_trig(residual) == 0`` (an exact zero test, a proof).
    """

    text: str
    residual: sp.Expr
    proved: bool


def identity(text: str, residual: sp.Expr) -> Identity:
    """:class:`Identity` of ``residual`` (the exact zero test run here)."""
    return Identity(text, residual, is_identity(residual))


def with_loop(expr: sp.Expr, loop: SymLoop) -> sp.Expr:
    """``expr`` with the accelerations and the energy atom of ``loop`` substituted."""
    sub = on_manifold()
    acc = {s.xdd: sub[s.xdd].subs(s.vd, loop.vd), s.ydd: sub[s.ydd].subs(s.vd, loop.vd)}
    return sp.sympify(expr).xreplace({**acc, s.vd: loop.vd, s.thetadd: loop.thetadd,
                                      s.psidd: loop.psidd, pr.E_sw: pr.LAW20.expr,
                                      pr.a_l_s: loop.vd, pr.psi_d_ddot_s: loop.psi_d_ddot,
                                      pr.e_psidot_s: loop.e_psidot, s.xd: sub[s.xd],
                                      s.yd: sub[s.yd]})


@lru_cache(maxsize=8)
def eq21(printed: sp.Expr = EQ21) -> Identity:
    """``d/dt E (20) == (21)`` for every thetaddot (chain rule)."""
    E = pr.LAW20.expr
    dE = sp.diff(E, s.theta) * s.thetad + sp.diff(E, s.thetad) * s.thetadd
    return identity("d/dt E(theta, thetadot) of (20) minus (21), thetaddot free", dE - printed)


def thetadd_from(eq: sp.Expr) -> sp.Expr:
    """thetaddot solved from a pendulum equation (residual form, linear in thetaddot)."""
    a, b = sp.diff(eq, s.thetadd), eq.subs(s.thetadd, 0)
    return sp.cancel(-b / a)


@lru_cache(maxsize=8)
def eq22_derivation(eq18: sp.Expr = pr.EQ18.expr, eq23: sp.Expr = pr.LAW23.expr
                    ) -> tuple[Identity, Identity, bool]:
    """The step (21) -> (23): (21) with thetaddot from the printed (18), minus (23).

    Returns the printed step, the step with the overall sign of (23) flipped, and whether
    the result depends on F (i.e. whether (22) enters at all).
    """
    a_l = s.xdd * sp.cos(s.psi) + s.ydd * sp.sin(s.psi)
    e21 = EQ21.subs(s.thetadd, thetadd_from(eq18))
    e23 = sp.sympify(eq23).subs(pr.a_l_s, a_l)
    return (identity("(21) with thetaddot from the printed (18), minus the printed (23)",
                     e21 - e23),
            identity("(21) with thetaddot from the printed (18), plus (23) (sign flipped)",
                     e21 + e23),
            bool(e21.has(s.F)))


@lru_cache(maxsize=8)
def eq23(eq23_expr: sp.Expr = pr.LAW23.expr) -> tuple[Identity, Identity]:
    """(23) along the derived model for any input: printed and sign-flipped."""
    red = derivation.reduced_model()
    row2 = (red.mass_nu[2, :] * sp.Matrix(s.NUD))[0] - red.rhs_nu[2]
    e21 = EQ21.subs(s.thetadd, thetadd_from(row2))
    e23 = sp.sympify(eq23_expr).subs(pr.a_l_s, s.vd)
    return (identity("derived Edot (21)+(18 derived), a_l = vdot free, minus (23)", e21 - e23),
            identity("derived Edot plus (23) (overall sign flipped)", e21 + e23))


@lru_cache(maxsize=8)
def eq25(law: str, printed: sp.Expr = pr.LAW25.expr) -> tuple[Identity, Identity]:
    """Edot under F of (30) (k_p = k_v = 0) against (25) and against (25) with the factor E."""
    loop = closed_loop(law)
    Ed = no_pd(energy_rate(loop))
    E = pr.LAW20.expr
    return (identity(f"Edot ({law} law, k_p = k_v = 0) minus (25)", Ed - printed),
            identity(f"Edot ({law} law, k_p = k_v = 0) minus E (25)",
                     Ed - (E * printed).subs(pr.E_sw, E)))


@lru_cache(maxsize=8)
def eq27(law: str, printed: sp.Expr = pr.LAW27.expr) -> Identity:
    """``V_E dot = E Edot`` under F of (30) against (27)."""
    loop = closed_loop(law)
    E = pr.LAW20.expr
    return identity(f"V_E dot = E Edot ({law} law, k_p = k_v = 0) minus (27)",
                    E * no_pd(energy_rate(loop)) - sp.sympify(printed).subs(pr.E_sw, E))


def eq27_sign_factor() -> tuple[sp.Expr, sp.Expr]:
    """(27) as ``-c * w^2``: the coefficient ``c = m l k_E`` and ``w = E thetadot cos theta``."""
    c, w = s.m * s.l * pr.k_E, pr.E_sw * s.thetad * sp.cos(s.theta)
    if sp.expand(pr.LAW27.expr + c * w**2) != 0:
        raise RuntimeError("(27) is not -m l k_E (E thetadot cos theta)^2")
    return c, w


@lru_cache(maxsize=8)
def eq30(law: str) -> Identity:
    """``vdot - a_d`` under F of (30) (k_p = k_v = 0)."""
    loop = closed_loop(law)
    return identity(f"vdot - a_d ({law} law, k_p = k_v = 0)", no_pd(loop.vd - loop.a_d))


@lru_cache(maxsize=8)
def eq32_33(eq32: sp.Expr = pr.LAW32.expr, eq33: sp.Expr = pr.LAW33.expr
            ) -> tuple[Identity, Identity]:
    """(32) = d/dt atan2(y, x), (33) = d/dt (32), with xdot, ydot, xddot, yddot free."""
    pd = sp.atan2(s.y, s.x)
    d1 = sp.diff(pd, s.x) * s.xd + sp.diff(pd, s.y) * s.yd
    d2 = sum((sp.diff(pr.LAW32.expr, q) * r for q, r in
              ((s.x, s.xd), (s.y, s.yd), (s.xd, s.xdd), (s.yd, s.ydd))), sp.Integer(0))
    return (identity("d/dt atan2(y, x) minus (32), x^2 + y^2 > 0", d1 - eq32),
            identity("d/dt (32) minus (33), x^2 + y^2 > 0", d2 - eq33))


@lru_cache(maxsize=8)
def eq35(eq35_expr: sp.Expr = pr.LAW35.expr) -> Identity:
    """d/dt (psi - atan2(y, x)) = (35) with psi_d dot of (32) (proved by :func:`eq32_33`)."""
    pd = sp.atan2(s.y, s.x)
    rate = s.psid + sp.diff(-pd, s.x) * s.xd + sp.diff(-pd, s.y) * s.yd
    return identity("d/dt e_psi (34) minus e_psidot (35), psi_d dot = (32), x^2 + y^2 > 0",
                    rate - sp.sympify(eq35_expr).subs(pr.psi_d_dot_s, pr.LAW32.expr))


@lru_cache(maxsize=8)
def eq37(k_psidot: float, eq37_expr: sp.Expr = pr.LAW37.expr) -> tuple[Identity, Identity]:
    """(37) against d/dt (36) (at the configured k_psidot) and d/dt of the unit-weight V.

    ``e' = e_psidot`` (:func:`eq35`), ``e'' = psiddot - psi_d ddot``; psiddot free.
    """
    e, ed = pr.e_psi_s, pr.e_psidot_s
    edd = s.psidd - pr.psi_d_ddot_s
    kd = sp.nsimplify(k_psidot)
    d36 = pr.k_psi * e * ed + kd * ed * edd
    dunit = pr.k_psi * e * ed + ed * edd
    return (identity(f"d/dt (36) (k_psidot = {k_psidot:g}) minus (37)", d36 - eq37_expr),
            identity("d/dt (1/2 k_psi e^2 + 1/2 e'^2) minus (37)", dunit - eq37_expr))


@lru_cache(maxsize=4)
def eq38_unit(law: str) -> Identity:
    """``d/dt (1/2 k_psi e^2 + 1/2 e'^2) + k_psidot e'^2`` along the closed loop of ``law``."""
    loop = closed_loop(law)
    return identity(f"unit-weight V_psi dot + k_psidot e_psidot^2 ({law} law)",
                    unit_heading_rate(loop) + pr.k_psidot * loop.e_psidot**2)


def eq51_residual(expr: sp.Expr, law: str = "printed") -> sp.Expr:
    """(51) (or a hypothesis) on the ray, in the state: xdd from the closed loop, k = y/x."""
    loop = closed_loop(law)
    sub = on_manifold()
    ray = {s.xdd: (sub[s.xdd].subs(s.vd, loop.vd)), s.xd: sub[s.xd], pr.k_ray: s.y / s.x,
           pr.E_sw: pr.LAW20.expr}
    return sp.sympify(expr).xreplace(ray).subs({s.psid: 0, pr.e_psi_s: 0})


@lru_cache(maxsize=16)
def ray_identity(text: str, expr: sp.Expr) -> Identity:
    """``expr`` on the ray ``psi = atan2(y, x)`` (``cos psi = x/r``, ``sin psi = y/r``) with
    ``xdot = v cos psi``, ``ydot = v sin psi``; domain ``x^2 + y^2 > 0``."""
    r = sp.sqrt(s.x**2 + s.y**2)
    e = sp.sympify(expr).xreplace({s.xd: s.v * sp.cos(s.psi), s.yd: s.v * sp.sin(s.psi)})
    e = e.xreplace({sp.cos(s.psi): s.x / r, sp.sin(s.psi): s.y / r})
    return identity(text, e)


def coefficient_value(expr: sp.Expr, p: Sequence[float], k: Sequence[float]) -> float:
    """``expr`` in the parameters and gains, evaluated at ``p``, ``k``."""
    vals = dict(zip(s.REDUCED_PARAMS, map(float, p), strict=True))
    vals.update(zip(pr.GAIN_SYMBOLS, map(float, k), strict=True))
    return float(sp.sympify(expr).subs(vals))

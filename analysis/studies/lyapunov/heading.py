"""The paper's Section 5 stability claims, computed: heading (31)-(39), PD (40), (43)-(51).

Companion of :mod:`analysis.studies.lyapunov.energy` (same context, same conventions):
the heading claims exclude the disc ``x^2 + y^2 < min_radius^2`` around the
singular origin of ``psi_d = atan2(y, x)``; the steady-state claims use seeded
states on a ray ``psi = atan2(y, x)``, ``psidot = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp

from analysis.numerics import lasalle as ls
from analysis.numerics import signcheck as sc
from analysis.numerics.signcheck import SignCheckResult
from analysis.studies.lyapunov.context import STATE, Context
from analysis.studies.lyapunov.energy import ResidualStudy, TrajectoryStudy, trajectory
from models import printed as pr
from models import symbols as s


# --------------------------------------------------------------------------- heading
def study_eq32_33(ctx: Context) -> ResidualStudy:
    """(32) against AD ``d/dt atan2(y, x)``; alternative: (33) against the second derivative."""
    r1 = ctx.check("eq32", ctx.difference("psi_d_dot", "eq32"), sense="==0",
                   claim="AD d/dt atan2(y, x) - (32) == 0", heading=True)
    r2 = ctx.check("eq33", ctx.difference("psi_d_ddot", "eq33"), sense="==0",
                   claim="AD d^2/dt^2 atan2(y, x) - (33) == 0", heading=True)
    return ResidualStudy(r1, r2)


@dataclass(frozen=True)
class Eq35Study:
    """(34)-(35): the rate of e_psi, and the reading of (31) with the principal arctan.

    Attributes
    ----------
    rate : SignCheckResult
        AD ``d/dt e_psi - e_psidot``.
    fraction_towards_origin : float
        Box states where ``psi_d = arctan(y/x)`` points at the origin.
    """

    rate: SignCheckResult
    fraction_towards_origin: float


def study_eq34_35(ctx: Context) -> Eq35Study:
    """The rate identity (35) and the fraction of the box where arctan(y/x) aims inwards."""
    r = ctx.check("eq35", ctx.difference("e_psi_rate", "e_psidot"), sense="==0",
                  claim="AD d/dt e_psi - e_psidot == 0", heading=True)
    # reading tan psi_d = y/x with the principal arctan: aims at the origin where x < 0
    X = ctx.box.sample(ctx.st.n_samples, ctx.st.seed)
    X = X[X[:, 0]**2 + X[:, 1]**2 >= ctx.st.min_radius**2]
    psi_p = np.arctan(X[:, 1] / X[:, 0])
    ep = X[:, 0] * np.cos(psi_p) + X[:, 1] * np.sin(psi_p)
    return Eq35Study(r, float(np.mean(ep < 0)))


@dataclass(frozen=True)
class Eq37Study:
    """(37) against the AD rates of (36) and of the unit-weight V.

    Attributes
    ----------
    vs_36, vs_unit_weight : SignCheckResult
    k_psidot : float
    """

    vs_36: SignCheckResult
    vs_unit_weight: SignCheckResult
    k_psidot: float


def study_eq36_37(ctx: Context) -> Eq37Study:
    """(37) vs AD d/dt (36) and vs AD d/dt (1/2 k_psi e^2 + 1/2 e'^2)."""
    r = ctx.check("eq37", ctx.difference("V36_dot", "eq37"), sense="==0",
                  claim="AD d/dt (36) - (37) == 0", heading=True)
    ru = ctx.check("eq37u", ctx.difference("Vunit_dot", "eq37"), sense="==0",
                   claim="AD d/dt (unit-weight V) - (37) == 0", heading=True)
    return Eq37Study(r, ru, float(ctx.k[4]))


def _heading_terms(ctx: Context, tag: str) -> dict[str, ca.Function]:
    return ctx.named({
        "k_psi e_psi e_psidot (position part of V)": f"T{tag}_position",
        "commanded feedback w e_psidot (-k_psi e_psi - k_psidot e_psidot)": f"T{tag}_feedback",
        "unmodelled yaw coupling w e_psidot (psidd_derived - psidd_printed_plant)":
            f"T{tag}_coupling",
        "feedforward error w e_psidot (psidd_printed_plant + k_psi e + k_psidot e' - "
        "psi_d_ddot)": f"T{tag}_feedforward"})


def vunit_sign(ctx: Context) -> SignCheckResult:
    """``d/dt (1/2 k_psi e^2 + 1/2 e'^2) <= 0`` (what (37) differentiates), with terms."""
    return ctx.check("Vunit", ctx.fn("Vunit_dot"), V=ctx.fn("Vunit"),
                     terms=_heading_terms(ctx, "unit"),
                     claim="d/dt (1/2 k_psi e^2 + 1/2 e'^2) <= 0", heading=True)


def v36_sign(ctx: Context) -> SignCheckResult:
    """``d/dt V_psi (36) <= 0``, with terms."""
    return ctx.check("V36", ctx.fn("V36_dot"), V=ctx.fn("V36"), terms=_heading_terms(ctx, "36"),
                     claim="d/dt V_psi (36) <= 0", heading=True)


@dataclass(frozen=True)
class Eq38Study:
    """The sign of V_psi dot under the torque (38).

    Attributes
    ----------
    V36, V_unit_weight : SignCheckResult
    """

    V36: SignCheckResult
    V_unit_weight: SignCheckResult


def study_eq38(ctx: Context) -> Eq38Study:
    """``Vdot <= 0`` for V_psi (36) and for the unit-weight V."""
    return Eq38Study(v36_sign(ctx), vunit_sign(ctx))


def lasalle_S1(ctx: Context) -> tuple[ls.LaSalleResult, ls.LaSalleResult]:
    """LaSalle on S^1 = ``{e_psidot = 0}`` and on ``{V_psi dot = 0}`` (cached)."""
    def make():
        st = ctx.st
        box = ctx.box
        cand = box.sample(4 * st.lasalle_starts, st.seed + 11)
        cand = cand[cand[:, 0]**2 + cand[:, 1]**2 >= (5 * st.min_radius)**2][:st.lasalle_starts]
        # explicit starts on psi = psi_d (and psidot = psi_d dot = 0 there): the claimed
        # invariant part
        n_al = max(2, st.lasalle_starts // 4)
        al = cand[:n_al].copy()
        al[:, 2] = np.arctan2(al[:, 1], al[:, 0])
        al[:, 5] = 0.0
        field_fun = ctx.fn("field")
        r_set = ls.largest_invariant_subset(
            field_fun, ctx.fn("e_psidot"), box, n_seeds=st.lasalle_seeds // 2, n_starts=0,
            seed=st.seed, band=st.lasalle_band, t_max=st.lasalle_t_max,
            periodic=("psi", "theta"), starts=np.vstack([cand, al]), set_tol=1e-12,
            region=ctx.radius_constraint(0.5))
        r_vdot = ls.largest_invariant_subset(
            field_fun, ctx.fn("Vunit_dot"), box, n_seeds=0, n_starts=0, seed=st.seed,
            band=st.lasalle_band, t_max=min(st.lasalle_t_max, 1.0),
            periodic=("psi", "theta"), starts=cand, set_tol=1e-12,
            region=ctx.radius_constraint(0.5))
        return r_set, r_vdot
    return ctx.cached("lasalle_S1", make)


@dataclass(frozen=True)
class Eq39Study:
    """LaSalle on S^1 (39).

    Attributes
    ----------
    on_set : LaSalleResult
        Starts on ``{e_psidot = 0}``.
    on_vdot_zero : LaSalleResult
        Starts on ``{V_psi dot = 0}``.
    stayed_abs_e_psi : list of float
        ``|e_psi|`` of the starts that stayed on S^1.
    n_aligned, n_aligned_left : int
        Starts with psi = psi_d, and those that left S^1.
    aligned_exit_times : list of float
        [s] when aligned starts reached the origin disc.
    zeros_outside_S1 : list of dict
        Zeros of V_psi dot with ``|e_psidot| > 1e-3``.
    first_outside_e_psidot : float or None
        ``e_psidot`` of the first of them.
    prerequisite : SignCheckResult
        ``V_psi dot <= 0`` (unit weight).
    """

    on_set: ls.LaSalleResult
    on_vdot_zero: ls.LaSalleResult
    stayed_abs_e_psi: list[float]
    n_aligned: int
    n_aligned_left: int
    aligned_exit_times: list[float]
    zeros_outside_S1: list[dict[str, float]]
    first_outside_e_psidot: float | None
    prerequisite: SignCheckResult


def study_eq39(ctx: Context) -> Eq39Study:
    """Leave times from S^1, the aligned starts, and zeros of V_psi dot outside S^1."""
    r_set, r_vdot = lasalle_S1(ctx)
    ef = ctx.fn("e_psi")
    edf = ctx.fn("e_psidot")

    def arr(d):
        return np.array([d[n] for n in STATE])

    stayed_e = [abs(float(ef(arr(d)))) for d in r_set.stayed]
    aligned = [r for r in r_set.records if abs(float(ef(arr(r.start)))) < 1e-9]
    left_aligned = [r for r in aligned if r.t_leave is not None]
    exits = [r.t_exit_region for r in aligned if r.t_exit_region is not None]
    # {Vdot = 0} vs S^1: projected zeros of the unit-weight Vdot with e_psidot != 0
    extra = [r.start for r in r_vdot.records if abs(float(edf(arr(r.start)))) > 1e-3]
    first = float(edf(arr(extra[0]))) if extra else None
    return Eq39Study(r_set, r_vdot, stayed_e, len(aligned), len(left_aligned), exits, extra,
                     first, vunit_sign(ctx))


# --------------------------------------------------------------------------- PD damping
def damping_ratio(k_p: float, k_v: float, M_eff: float) -> dict[str, Any]:
    """Damping of ``s'' + (k_v/M_eff) s' + (k_p/M_eff) s = 0``: closed form and eigenvalues.

    Returns
    -------
    dict
        ``M_eff``, ``zeta`` (closed form; inf for k_p = 0), ``zeta_from_eigenvalues``,
        ``omega_n`` and ``eigenvalues`` (``[re, im]`` pairs).
    """
    if M_eff <= 0:
        raise ValueError(f"M_eff: must be > 0 kg, got {M_eff}")
    A = np.array([[0.0, 1.0], [-k_p / M_eff, -k_v / M_eff]])
    lam = np.linalg.eigvals(A)
    zeta_eig = float(-lam[0].real / abs(lam[0])) if abs(lam[0]) > 0 else float("nan")
    zeta = k_v / (2 * math.sqrt(k_p * M_eff)) if k_p > 0 else float("inf")
    return {"M_eff": M_eff, "zeta": zeta, "zeta_from_eigenvalues": zeta_eig,
            "omega_n": math.sqrt(k_p / M_eff), "eigenvalues": [[float(z.real), float(z.imag)]
                                                               for z in lam]}


@dataclass(frozen=True)
class PDStudy:
    """The damping of the PD channel of (40) for M_eff in [M, M + m].

    Attributes
    ----------
    k_p, k_v, M, m : float
    at_M, at_M_plus_m : dict
        :func:`damping_ratio` at both ends.
    zeta_min : float
    k_v_required : float
        [N s/m] the k_v for zeta = 1 at M + m.
    M_eff_AD_range : list of float
        AD effective mass over the sampled states.
    M_eff_AD_max_error : float
        Largest difference to ``M + m sin^2 theta``.
    """

    k_p: float
    k_v: float
    M: float
    m: float
    at_M: dict[str, Any]
    at_M_plus_m: dict[str, Any]
    zeta_min: float
    k_v_required: float
    M_eff_AD_range: list[float]
    M_eff_AD_max_error: float


def study_pd_damping(ctx: Context) -> PDStudy:
    """Damping ratios at M and M + m; the effective mass by AD (``d vd / d k_p = -e_p/M_eff``)."""
    M_, m_ = ctx.p[0], ctx.p[1]
    k_p, k_v = float(ctx.k[1]), float(ctx.k[2])
    lo = damping_ratio(k_p, k_v, M_)
    hi = damping_ratio(k_p, k_v, M_ + m_)
    X = ctx.box.sample(min(ctx.st.n_samples, 4096), ctx.st.seed + 3)
    inv = sc.evaluate(ctx.fn("M_eff_inv"), X)
    ep = sc.evaluate(ctx.fn("e_p"), X)
    good = np.abs(ep) > 1e-3
    M_eff = 1.0 / inv[good]
    pred = M_ + m_ * np.sin(X[good, 3])**2
    return PDStudy(k_p, k_v, float(M_), float(m_), lo, hi, min(lo["zeta"], hi["zeta"]),
                   2 * math.sqrt(k_p * (M_ + m_)), [float(M_eff.min()), float(M_eff.max())],
                   float(np.max(np.abs(M_eff - pred))))


# --------------------------------------------------------------------------- steady state
def ray_states(ctx: Context, n: int) -> np.ndarray:
    """Seeded states on a ray: psi = atan2(y, x), psidot = 0 (so psi = psi_d, e_psidot = 0)."""
    X = ctx.box.sample(n, ctx.st.seed + 5)
    X = X[X[:, 0]**2 + X[:, 1]**2 >= ctx.st.min_radius**2]
    X[:, 2] = np.arctan2(X[:, 1], X[:, 0])
    X[:, 5] = 0.0
    return X


@dataclass(frozen=True)
class Eq43Study:
    """(43)-(46) on the invariant ray.

    Attributes
    ----------
    residual_43, residual_44, residual_46 : float
    max_psi_d_dot, max_psi_d_ddot, max_psiddot_on_ray : float
    max_psi_d_ddot_off_ray : float
        With psi = psi_d but psidot = 0.5 rad/s.
    n_states : int
    tolerance : float
    trajectory : TrajectoryStudy or None
        The Section 4 run.
    expressions : dict
        The residual forms checked (keys ``"43"``, ``"44"``, ``"46"``).
    worst_states : dict
        Key -> the ray state of the largest residual.
    """

    residual_43: float
    residual_44: float
    residual_46: float
    max_psi_d_dot: float
    max_psi_d_ddot: float
    max_psiddot_on_ray: float
    max_psi_d_ddot_off_ray: float
    n_states: int
    tolerance: float
    trajectory: TrajectoryStudy | None
    expressions: dict[str, sp.Expr]
    worst_states: dict[str, dict[str, float] | None]


STAB_43_46 = {"43": pr.STAB43.expr, "44": pr.STAB44.expr, "46": pr.STAB46.expr}
"""The residual forms of (43), (44), (46) checked on the ray (mutable in tests)."""


def study_eq43_46(ctx: Context, exprs: dict[str, sp.Expr] | None = None) -> Eq43Study:
    """Residuals of (43), (44), (46) and the heading rates on seeded ray states."""
    ex = {**STAB_43_46, **(exprs or {})}
    X = ray_states(ctx, ctx.st.ray_states)
    xx, yy, ps, vv = X[:, 0], X[:, 1], X[:, 2], X[:, 4]
    xd, yd = vv * np.cos(ps), vv * np.sin(ps)
    vals = {s.x: xx, s.y: yy, s.psi: ps, s.xd: xd, s.yd: yd}

    def ev(e):
        syms = sorted(e.free_symbols, key=lambda q: q.name)
        out = sp.lambdify(syms, e, "numpy")(*[vals[q] for q in syms])
        return np.broadcast_to(np.abs(np.asarray(out, dtype=float)), xx.shape)

    res = {k: ev(e) for k, e in ex.items()}
    worst = {k: dict(zip(STATE, X[int(np.argmax(r))].tolist(), strict=True)) if r.size else None
             for k, r in res.items()}
    r43, r44, r46 = (float(res[k].max()) if res[k].size else float("nan")
                     for k in ("43", "44", "46"))
    pdot = np.abs(sc.evaluate(ctx.fn("psi_d_dot"), X))
    pddot = np.abs(sc.evaluate(ctx.fn("psi_d_ddot"), X))
    psidd = np.abs(sc.evaluate(ctx.fn("psidd"), X))
    # off the ray: psi = psi_d but psidot != 0 -> psi_d ddot = v psidot / r != 0
    X2 = X.copy()
    X2[:, 5] = 0.5
    pdd_off = np.abs(sc.evaluate(ctx.fn("psi_d_ddot"), X2))

    def mx(a):
        return float(a.max()) if a.size else float("nan")

    return Eq43Study(r43, r44, r46, mx(pdot), mx(pddot), mx(psidd), mx(pdd_off),
                     int(X.shape[0]), 1e-9, trajectory(ctx), ex, worst)


@dataclass(frozen=True)
class Eq51Study:
    """(51) against the closed loop on seeded ray states.

    Attributes
    ----------
    max_abs_residual_printed : float
    max_abs_residual_corrections : list of float
        One per hypothesis of ``models.printed.EQ51.corrections``.
    matching : list of int
        Hypotheses with residual < 1e-9.
    n_states : int
    M_eff_range : list of float
    witness : dict
        The state of the largest printed residual.
    expr : sympy.Expr
        The form of (51) checked (the printed one unless mutated).
    """

    max_abs_residual_printed: float
    max_abs_residual_corrections: list[float]
    matching: list[int]
    n_states: int
    M_eff_range: list[float]
    witness: dict[str, Any]
    expr: sp.Expr


def study_eq51(ctx: Context, expr: sp.Expr = pr.EQ51.expr) -> Eq51Study:
    """(51) (or ``expr``) and its hypotheses at ray states (xddot from the derived loop)."""
    X = ray_states(ctx, ctx.st.ray_states)
    X = X[np.abs(np.cos(X[:, 2])) > 1e-3]  # tan psi finite (the paper's assumption)
    xx, yy, ps, th, vv, thd = X[:, 0], X[:, 1], X[:, 2], X[:, 3], X[:, 4], X[:, 6]
    vd = sc.evaluate(ctx.fn("vd"), X)
    E = sc.evaluate(ctx.fn("E"), X)
    xd = vv * np.cos(ps)
    xdd = vd * np.cos(ps)  # psidot = 0 on the ray
    kk = yy / xx
    vals = {s.x: xx, s.xd: xd, s.xdd: xdd, pr.k_ray: kk, pr.E_sw: E, s.theta: th,
            s.thetad: thd, s.psi: ps}
    vals.update(zip(s.REDUCED_PARAMS, ctx.p, strict=True))
    vals.update(zip(pr.GAIN_SYMBOLS, ctx.k, strict=True))

    def ev(e):
        syms = sorted(e.free_symbols, key=lambda q: q.name)
        return np.asarray(sp.lambdify(syms, e, "numpy")(*[vals[q] for q in syms]), dtype=float)

    res = np.broadcast_to(ev(expr), X[:, 0].shape)
    corr = [float(np.max(np.abs(ev(c.expr)))) for c in pr.EQ51.corrections]
    i = int(np.argmax(np.abs(res)))
    M_, m_ = ctx.p[0], ctx.p[1]
    Meff = M_ + m_ * np.sin(th)**2
    witness = {"state": dict(zip(STATE, X[i].tolist(), strict=True)), "k": float(kk[i]),
               "xddot_closed_loop": float(xdd[i]), "residual_51": float(res[i])}
    return Eq51Study(float(np.max(np.abs(res))), corr,
                     [j for j, c in enumerate(corr) if c < 1e-9], int(X.shape[0]),
                     [float(Meff.min()), float(Meff.max())], witness, expr)

"""Self-checks of the derived model: the reduction, the cart-pole limit, energy conservation.

These do not read the paper's printed equations: they check that the suite's own
derivation (:mod:`models.derivation`, :mod:`models.dynamics`) is right, so that
the equation audit (:mod:`analysis.studies.audit`) compares the paper with a
trustworthy reference.  Each function returns a typed result; the verdicts are
decided in :mod:`analysis.claims.audit`.  The long zero-input integration of
:func:`energy_drift` is cached on disk under :data:`CACHE_DIR`, keyed by the serialised
CasADi functions it integrates and evaluates, its inputs and the library versions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import scipy
import sympy as sp
from scipy.integrate import solve_ivp

from analysis.numerics.disk_cache import content_key, pickled
from analysis.numerics.highprec import HighPrecisionValue, reevaluate
from analysis.studies.equation_compare import canonical
from models import derivation, dynamics
from models import symbols as s
from models.parameters import PAPER_PARAMS

CACHE_DIR = Path("build") / "model_checks"
"""On-disk cache of :func:`energy_drift`, under the working directory's ``build/``."""


def exact_zero(expr: sp.Expr) -> bool:
    """Exact zero test of a rational function of sines and cosines: the numerator of
    ``together(expr)`` has the normal form 0 (:func:`canonical`; no heuristic simplify)."""
    num, _ = sp.fraction(sp.together(sp.sympify(expr)))
    return canonical(num) == 0


def _largest_component(exprs, point: dict) -> tuple[int, HighPrecisionValue] | None:
    """The component of ``exprs`` largest at ``point``, re-evaluated with 50 digits."""
    vals = [(k, reevaluate(e, {q: point[q] for q in e.free_symbols}))
            for k, e in enumerate(exprs) if not exact_zero(e)]
    return max(vals, key=lambda kv: abs(kv[1].double)) if vals else None


@dataclass(frozen=True)
class ReductionCheck:
    """Full differential-drive model with the wheels eliminated against the reduced model.

    Attributes
    ----------
    symbolic_zero : bool
        :func:`models.derivation.reduction_difference` simplifies to 0.
    max_err : float
        Max relative difference of the accelerations ``(vdot, psiddot, thetaddot)``.
    max_lateral_err : float
        Max |lateral acceleration - v psid| of the full model (constraint (9) kept).
    n, seed : int
        Number and seed of the random states, parameters and wheel torques.
    tolerance : float
        Bound on ``max_err`` for agreement.
    M, J, F, tau : sympy.Expr
        The parameter map ``(M, J)`` and input map ``(F, tau)`` checked (the derived ones
        unless others were passed).
    difference : list of str
        The symbolic difference (full projected minus reduced equations, per row).
    witness : dict or None
        The random state of the largest acceleration difference (state, wheel parameters,
        torques and the full model's accelerations).
    high_precision : HighPrecisionValue or None
        When the symbolic difference is nonzero: its largest row at the witness, with the
        full model's accelerations, in 50 digits (sense ``"==0"``).
    high_precision_row : int or None
    """

    symbolic_zero: bool
    max_err: float
    max_lateral_err: float
    n: int
    seed: int
    tolerance: float
    M: sp.Expr
    J: sp.Expr
    F: sp.Expr
    tau: sp.Expr
    difference: tuple[str, ...] = ()
    witness: dict | None = None
    high_precision: HighPrecisionValue | None = None
    high_precision_row: int | None = None


def reduction_difference(parameter_map: tuple[sp.Expr, sp.Expr] | None = None,
                         input_map: tuple[sp.Expr, sp.Expr] | None = None) -> sp.Matrix:
    """Full projected equations minus the reduced ones after the parameter and input maps.

    ``(mass_full nud - rhs_full) - (mass_red nud - rhs_red)`` with ``M, J`` replaced by
    ``parameter_map``, ``F, tau`` by ``input_map`` (default the derived maps of
    :mod:`models.derivation`) and ``m`` by ``m_p``; zero iff the reduction is exact.
    """
    full, red = derivation.full_model(), derivation.reduced_model()
    M_expr, J_expr = parameter_map or derivation.wheel_to_reduced_map()
    F_expr, tau_expr = input_map or derivation.input_map()
    nud = sp.Matrix(s.NUD)
    lhs_full = full.mass_nu * nud - full.rhs_nu
    lhs_red = (red.mass_nu * nud - red.rhs_nu).subs(
        {s.M: M_expr, s.J: J_expr, s.m: s.m_p, s.F: F_expr, s.tau: tau_expr})
    return (lhs_full - lhs_red).applyfunc(sp.expand)


def reduction_check(n: int = 50, seed: int = 1, tolerance: float = 1e-12,
                    parameter_map: tuple[sp.Expr, sp.Expr] | None = None,
                    input_map: tuple[sp.Expr, sp.Expr] | None = None) -> ReductionCheck:
    """Full differential-drive model with wheels eliminated == reduced model.

    Symbolic: :func:`reduction_difference` is exactly zero (:func:`exact_zero`).
    Numeric: the full model's KKT accelerations (6 coordinates, 3 multipliers)
    against the reduced model's (CasADi), at ``n`` random states and wheel
    torques, with the parameter and input maps.

    Parameters
    ----------
    n, seed : int
        Number and seed of the random states.
    tolerance : float
        Bound on the relative acceleration difference for agreement.
    parameter_map, input_map : pair of sympy.Expr, optional
        ``(M, J)`` and ``(F, tau)`` in wheel-level quantities (default the derived maps);
        a test passes wrong ones.

    Returns
    -------
    ReductionCheck
    """
    M_expr, J_expr = parameter_map or derivation.wheel_to_reduced_map()
    F_expr, tau_expr = input_map or derivation.input_map()
    sym_diff = reduction_difference((M_expr, J_expr), (F_expr, tau_expr))
    sym_zero = all(exact_zero(e) for e in sym_diff)
    rng = np.random.default_rng(seed)
    full_acc = dynamics.full_model_accelerations()
    f = dynamics.functions()
    errs, lam_errs, points = [], [], []
    for _ in range(n):
        wp = dict(zip([q.name for q in s.WHEEL_PARAMS],
                      [rng.uniform(0.5, 3), rng.uniform(0.05, 0.5), rng.uniform(1e-3, 1e-2),
                       rng.uniform(1e-3, 1e-2), rng.uniform(0.005, 0.5), rng.uniform(0.1, 0.5),
                       rng.uniform(0.03, 0.2), rng.uniform(0.3, 3), rng.uniform(0.05, 1), 9.81],
                      strict=True))
        subs = {q: wp[q.name] for q in s.WHEEL_PARAMS}
        Mv, Jv = float(M_expr.subs(subs)), float(J_expr.subs(subs))
        p = np.array([Mv, wp["m_p"], Jv, wp["l"], wp["g"]])
        x7 = np.array([*rng.uniform(-5, 5, 2), *rng.uniform(-np.pi, np.pi, 2),
                       *rng.uniform(-2, 2, 3)])
        tl, tr = rng.uniform(-1, 1, 2)
        Fv = float(F_expr.subs({**subs, s.tau_l: tl, s.tau_r: tr}))
        tv = float(tau_expr.subs({**subs, s.tau_l: tl, s.tau_r: tr}))
        xx, yy, ps, th, vv, psd, thd = x7
        q6 = [xx, yy, ps, 0.3, -0.2, th]
        qd6 = [vv * np.cos(ps), vv * np.sin(ps), psd, (vv + wp["d"] * psd) / wp["R"],
               (vv - wp["d"] * psd) / wp["R"], thd]
        qdd6, lam3 = full_acc(q6, qd6, [tl, tr], [wp[q.name] for q in s.WHEEL_PARAMS])
        qdd6 = np.asarray(qdd6).ravel()
        xdot7 = np.asarray(f.f_min(x7, [Fv, tv], p)).ravel()
        vd_full = qdd6[0] * np.cos(ps) + qdd6[1] * np.sin(ps)
        full_nud = np.array([vd_full, qdd6[2], qdd6[5]])
        scale = 1 + np.abs(xdot7[4:]).max()
        errs.append(float(np.abs(full_nud - xdot7[4:]).max() / scale))
        lam_errs.append(float(abs(qdd6[0] * -np.sin(ps) + qdd6[1] * np.cos(ps) - vv * psd)))
        points.append({**subs, s.x: xx, s.y: yy, s.psi: ps, s.theta: th, s.phi_r: 0.3,
                       s.phi_l: -0.2, s.v: vv, s.psid: psd, s.thetad: thd, s.tau_l: tl,
                       s.tau_r: tr, **dict(zip(s.NUD, full_nud.tolist(), strict=True))})
    worst = int(np.argmax(errs))
    witness = {q.name: float(v) for q, v in points[worst].items()}
    hp = None if sym_zero else _largest_component(list(sym_diff), points[worst])
    return ReductionCheck(sym_zero, max(errs), max(lam_errs), n, seed, tolerance,
                          M_expr, J_expr, F_expr, tau_expr, tuple(str(e) for e in sym_diff),
                          witness, hp[1] if hp else None, hp[0] if hp else None)


@dataclass
class DriftResult:
    """Zero-input energy and constraint drift of one state form."""

    form: str
    t: np.ndarray
    rel_energy_drift: np.ndarray
    lateral_velocity: np.ndarray
    max_rel_drift: float
    max_lateral: float
    nfev: int


def energy_drift(form: str, t_final: float = 20.0, rtol: float = 1e-13,
                 atol: float = 1e-13, x0_min: np.ndarray | None = None,
                 params=None) -> DriftResult:
    """Integrate the unforced model (DOP853) and measure energy and constraint drift.

    Parameters
    ----------
    form : {"minimal", "paper"}
        The 7-state minimal form or the paper's 8-state form.
    t_final, rtol, atol : float
        Horizon [s] and tolerances of the integration.
    x0_min : numpy.ndarray, optional
        Minimal initial state (default a fixed state with all rates non-zero).
    params : ReducedParams, optional
        Default :data:`models.parameters.PAPER_PARAMS`.

    Returns
    -------
    DriftResult

    Raises
    ------
    ValueError
        For an unknown ``form``.
    RuntimeError
        If the integration fails.
    """
    if form not in ("minimal", "paper"):
        raise ValueError(f"form: must be 'minimal' or 'paper', got {form!r}")
    f = dynamics.functions()
    p = np.asarray(dynamics.params_vector(params or PAPER_PARAMS), dtype=float)
    x0 = np.array([1.0, -2.0, 0.4, 2.5, 0.8, 1.2, -0.7]) if x0_min is None else x0_min
    used = ((f.f_min, f.energy_min) if form == "minimal"
            else (f.f_paper, f.energy_paper, f.min_to_paper, f.lateral_velocity))
    key = content_key((form, float(t_final), float(rtol), float(atol),
                       np.asarray(x0, dtype=float).tolist(), p.tolist(),
                       [fn.serialize() for fn in used], np.__version__, scipy.__version__,
                       ca.__version__), (__file__,))
    return pickled(CACHE_DIR / f"drift-{form}-{key}.pkl", DriftResult,
                   lambda: _energy_drift(f, form, t_final, rtol, atol, x0, p))


def _energy_drift(f, form: str, t_final: float, rtol: float, atol: float, x0: np.ndarray,
                  p: np.ndarray) -> DriftResult:
    """:func:`energy_drift` computed with the model functions ``f``."""
    zero_u = np.zeros(2)
    if form == "minimal":
        fun = lambda t, x: np.asarray(f.f_min(x, zero_u, p)).ravel()  # noqa: E731
        y0 = x0
        energy = lambda X: np.asarray(f.energy_min(X, p)).ravel()  # noqa: E731
        lateral = lambda X: np.zeros(X.shape[1])  # noqa: E731
    else:
        fun = lambda t, x: np.asarray(f.f_paper(x, zero_u, p)).ravel()  # noqa: E731
        y0 = np.asarray(f.min_to_paper(x0)).ravel()
        energy = lambda X: np.asarray(f.energy_paper(X, p)).ravel()  # noqa: E731
        lateral = lambda X: np.asarray(f.lateral_velocity(X)).ravel()  # noqa: E731
    t_eval = np.linspace(0, t_final, 401)
    sol = solve_ivp(fun, (0, t_final), y0, method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
    if not sol.success:
        raise RuntimeError(f"energy-drift integration failed: {sol.message}")
    E = energy(sol.y)
    rel = (E - E[0]) / abs(E[0])
    lat = lateral(sol.y)
    return DriftResult(form, sol.t, rel, lat, float(np.abs(rel).max()), float(np.abs(lat).max()),
                       int(sol.nfev))


@dataclass
class EnergyCheck:
    """Zero-input energy conservation of both state forms (minimal, then paper)."""

    runs: list[DriftResult]
    t_final: float
    rtol: float
    atol: float
    method: str
    tolerance: float


def energy_conservation_check(t_final: float = 20.0, rtol: float = 1e-13, atol: float = 1e-13,
                              tolerance: float = 1e-9) -> EnergyCheck:
    """:func:`energy_drift` of the minimal and the paper form.

    Returns
    -------
    EnergyCheck
        ``runs[0]`` the minimal form, ``runs[1]`` the paper form; ``tolerance`` bounds
        the relative drift and the lateral velocity for agreement.
    """
    runs = [energy_drift(form, t_final, rtol, atol) for form in ("minimal", "paper")]
    return EnergyCheck(runs, t_final, rtol, atol, "DOP853", tolerance)


@dataclass(frozen=True)
class CartpoleCheck:
    """The derived (v, theta) equations at psid = 0 against the classical cart-pole.

    ``witness``: the random state of the largest acceleration difference;
    ``high_precision``: when the symbolic difference is nonzero, its largest entry
    (cart-pole minus model equations at the model's accelerations) there in 50 digits.
    """

    symbolic_zero: bool
    yaw_decoupled: bool
    max_err: float
    n: int
    seed: int
    tolerance: float
    witness: dict | None = None
    high_precision: HighPrecisionValue | None = None


CART_SYMBOLS = sp.symbols("s_c sd_c sdd_c", real=True)
"""Cart position, velocity and acceleration of the independent cart-pole."""


def cartpole_lagrangian() -> tuple[sp.Expr, sp.Expr]:
    """``(T, V)`` of the classical cart-pole in :data:`CART_SYMBOLS` and theta (0 upright)."""
    _, sd, _ = CART_SYMBOLS
    T = (sp.Rational(1, 2) * (s.M + s.m) * sd**2 + s.m * s.l * sd * s.thetad * sp.cos(s.theta)
         + sp.Rational(1, 2) * s.m * s.l**2 * s.thetad**2)
    return T, s.m * s.g * s.l * sp.cos(s.theta)


def cartpole_check(n: int = 30, seed: int = 2, tolerance: float = 1e-12,
                   lagrangian: tuple[sp.Expr, sp.Expr] | None = None) -> CartpoleCheck:
    """With psi frozen (psid = 0) the forward/pendulum equations are the classical cart-pole.

    The cart-pole is derived independently here from its own 1-D Lagrangian
    (cart ``s``, pendulum ``theta`` from upright) and compared symbolically and
    at ``n`` random states with the derived model's (v, theta) equations at psid = 0.

    ``lagrangian`` overrides the cart-pole's ``(T, V)`` (:func:`cartpole_lagrangian`),
    for tests.

    Returns
    -------
    CartpoleCheck
    """
    sq, sd, sdd = CART_SYMBOLS
    T, V = lagrangian or cartpole_lagrangian()
    eom = derivation.lagrange_eom(T, V, [sq, s.theta], [sd, s.thetad], [sdd, s.thetadd])
    cp_mass = eom.jacobian(sp.Matrix([sdd, s.thetadd]))
    cp_rhs = sp.Matrix([s.F, 0]) - (eom - cp_mass * sp.Matrix([sdd, s.thetadd]))
    red = derivation.reduced_model()
    idx = [0, 2]
    m_red = red.mass_nu.extract(idx, idx).subs(s.psid, 0)
    r_red = red.rhs_nu.extract(idx, [0]).subs(s.psid, 0).subs(sd, s.v)
    cp_rhs = cp_rhs.subs(sd, s.v)
    sym_zero = (all(exact_zero(e) for e in (m_red - cp_mass))
                and all(exact_zero(e) for e in (r_red - cp_rhs)))
    decoupled = exact_zero(red.mass_nu[0, 1]) and exact_zero(red.mass_nu[2, 1])
    acc_sym = sp.Matrix([s.vd, s.thetadd])
    residual = list((cp_mass - m_red) * acc_sym - (cp_rhs - r_red))
    rng = np.random.default_rng(seed)
    f = dynamics.functions()
    err, witness = -1.0, {}
    fn_m = sp.lambdify([s.theta, s.M, s.m, s.l], cp_mass)
    fn_r = sp.lambdify([s.theta, s.thetad, s.v, s.F, s.M, s.m, s.l, s.g], cp_rhs)
    for _ in range(n):
        p = np.array([rng.uniform(0.5, 3), rng.uniform(0.05, 1), rng.uniform(0.01, 1),
                      rng.uniform(0.3, 3), 9.81])
        th, thd, vv, Fv = rng.uniform(-np.pi, np.pi), *rng.uniform(-3, 3, 2), rng.uniform(-5, 5)
        acc = np.linalg.solve(np.array(fn_m(th, p[0], p[1], p[3]), dtype=float),
                              np.array(fn_r(th, thd, vv, Fv, p[0], p[1], p[3], p[4]),
                                       dtype=float).ravel())
        x7 = np.array([0.3, 0.2, rng.uniform(-np.pi, np.pi), th, vv, 0.0, thd])
        xd = np.asarray(f.f_min(x7, [Fv, 0.0], p)).ravel()
        e = float(np.abs(xd[[4, 6]] - acc).max() / (1 + np.abs(acc).max()))
        if e > err:
            err = e
            witness = {s.theta: th, s.thetad: thd, s.v: vv, s.F: Fv, s.M: p[0], s.m: p[1],
                       s.l: p[3], s.g: p[4], s.vd: xd[4], s.thetadd: xd[6]}
    hp = None if sym_zero else _largest_component(residual, witness)
    return CartpoleCheck(bool(sym_zero), bool(decoupled), err, n, seed, tolerance,
                         {q.name: float(v) for q, v in witness.items()}, hp[1] if hp else None)

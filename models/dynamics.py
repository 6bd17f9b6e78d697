"""CasADi dynamics generated from the symbolic derivation (never retyped).

.. rubric:: State forms

* minimal: ``(x, y, psi, theta, v, psid, thetad)`` with ``xdot = v cos psi``,
  ``ydot = v sin psi`` (the constraint (9) holds by construction);
* paper (8-state): ``[x, y, psi, xdot, ydot, psidot, theta, thetadot]``; the
  accelerations and the multiplier come from the index-1 DAE
  ``M(q) qdd + h = Q + a^T lambda``, ``a qdd + adot qd = 0``, so the lateral
  velocity ``-xdot sin psi + ydot cos psi`` is a first integral (zero if it
  starts at zero).

Inputs ``u = (F, tau)``; parameters ``p = (M, m, J, l, g)``.

All functions are built once (:func:`functions`) and cached; call them in bulk
(``.map``) where speed matters.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
import sympy as sp

from models import derivation
from models import symbols as s

MINIMAL_STATE = ("x", "y", "psi", "theta", "v", "psid", "thetad")
PAPER_STATE = ("x", "y", "psi", "xdot", "ydot", "psidot", "theta", "thetadot")
INPUTS = ("F", "tau")
PARAMS = ("M", "m", "J", "l", "g")

_CASADI_MODULE = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "sqrt": ca.sqrt, "exp": ca.exp,
    "log": ca.log, "atan2": ca.atan2, "Abs": ca.fabs, "pi": np.pi,
}


def sympy_to_casadi(exprs, args: list, sx_args: list):
    """Evaluate sympy expressions on CasADi symbols (code generation by lambdify)."""
    f = sp.lambdify(args, list(exprs), modules=[_CASADI_MODULE, "math"])
    out = f(*sx_args)
    return ca.vertcat(*[ca.SX(o) if not isinstance(o, ca.SX) else o for o in out])


def sympy_expr_on(expr: sp.Expr, values: dict):
    """One sympy expression evaluated on CasADi values given for its free symbols."""
    syms = sorted(expr.free_symbols, key=lambda q: q.name)
    missing = [q for q in syms if q not in values]
    if missing:
        raise RuntimeError(f"no value for {missing} in {expr}")
    return sympy_to_casadi([expr], syms, [values[q] for q in syms])[0]


@dataclass(frozen=True)
class ModelFunctions:
    """CasADi functions of the reduced model.

    Attributes
    ----------
    f_min : ca.Function
        ``(x7, u, p) -> x7dot``.
    f_paper : ca.Function
        ``(x8, u, p) -> x8dot``.
    jac_min, jac_paper : ca.Function
        ``(x, u, p) -> (df/dx, df/du)``, exact (AD).
    lambda_min : ca.Function
        ``(x7, u, p) -> lambda``, the lateral constraint force.
    nud_min : ca.Function
        ``(x7, u, p) -> (vdot, psidd, thetadd)``.
    energy_min, energy_paper : ca.Function
        Total energy ``T + V`` (``V = m g l cos theta``).
    swing_up_min : ca.Function
        Swing-up energy (20) ``E(x7, p)``.
    min_to_paper, paper_to_min : ca.Function
        State conversions.
    lateral_velocity : ca.Function
        ``-xdot sin psi + ydot cos psi`` of an 8-state.
    """

    f_min: ca.Function
    f_paper: ca.Function
    jac_min: ca.Function
    jac_paper: ca.Function
    lambda_min: ca.Function
    nud_min: ca.Function
    energy_min: ca.Function
    energy_paper: ca.Function
    swing_up_min: ca.Function
    min_to_paper: ca.Function
    paper_to_min: ca.Function
    lateral_velocity: ca.Function


@derivation.disk_cached_with(__file__, salt=f"casadi {ca.__version__}")
def functions() -> ModelFunctions:
    """Build (once) the CasADi functions from :func:`models.derivation.reduced_model`.

    Cached in memory and on disk with the derivation (pickled CasADi functions), keyed by
    this module's and the derivation's source and the sympy and CasADi versions.
    """
    red = derivation.reduced_model()
    X = ca.SX.sym("x7", 7)
    U = ca.SX.sym("u", 2)
    P = ca.SX.sym("p", 5)
    xx, yy, ps, th, vv, psd, thd = ca.vertsplit(X)
    args_min = [s.x, s.y, s.psi, s.theta, s.v, s.psid, s.thetad, s.F, s.tau,
                s.M, s.m, s.J, s.l, s.g]
    sx_min = [xx, yy, ps, th, vv, psd, thd, U[0], U[1], P[0], P[1], P[2], P[3], P[4]]

    mass = sympy_to_casadi(list(red.mass_nu), args_min, sx_min)
    mass = ca.reshape(mass, 3, 3).T  # sympy Matrix iterates row-major
    rhs = sympy_to_casadi(list(red.rhs_nu), args_min, sx_min)
    nud = ca.solve(mass, rhs)
    xdot_min = ca.vertcat(vv * ca.cos(ps), vv * ca.sin(ps), psd, thd, nud[0], nud[1], nud[2])
    f_min = ca.Function("f_min", [X, U, P], [xdot_min], ["x", "u", "p"], ["xdot"])
    jac_min = ca.Function("jac_min", [X, U, P],
                          [ca.jacobian(xdot_min, X), ca.jacobian(xdot_min, U)],
                          ["x", "u", "p"], ["A", "B"])
    nud_min = ca.Function("nud_min", [X, U, P], [nud], ["x", "u", "p"], ["nud"])

    lam_expr = derivation.reduced_lambda()  # contains psidd
    lam_args = args_min + [s.psidd]
    lam_sx = sympy_to_casadi([lam_expr], lam_args, sx_min + [nud[1]])
    lambda_min = ca.Function("lambda_min", [X, U, P], [lam_sx], ["x", "u", "p"], ["lambda"])

    # 8-state (paper) form: KKT solve of the index-1 DAE in q = (x, y, psi, theta)
    X8 = ca.SX.sym("x8", 8)
    x8, y8, ps8, xd8, yd8, psd8, th8, thd8 = ca.vertsplit(X8)
    args8 = [s.x, s.y, s.psi, s.theta, s.xd, s.yd, s.psid, s.thetad,
             s.xdd, s.ydd, s.psidd, s.thetadd, s.F, s.tau, s.lam,
             s.M, s.m, s.J, s.l, s.g]
    qdd_sym = ca.SX.sym("qdd", 4)
    lam_sym = ca.SX.sym("lam")
    sx8 = [x8, y8, ps8, th8, xd8, yd8, psd8, thd8, qdd_sym[0], qdd_sym[1], qdd_sym[2],
           qdd_sym[3], U[0], U[1], lam_sym, P[0], P[1], P[2], P[3], P[4]]
    res = sympy_to_casadi(list(red.residual), args8, sx8)  # eom - Q - a^T lam
    constraint = sympy_to_casadi(list(red.A * sp.Matrix(red.qd)), args8, sx8)
    qd8 = ca.vertcat(xd8, yd8, psd8, thd8)
    q8 = ca.vertcat(x8, y8, ps8, th8)
    # acceleration-level constraint: d/dt (a(q) qd) = a qdd + (d a/dq qd) qd
    c_acc = ca.jtimes(constraint, q8, qd8) + ca.jtimes(constraint, qd8, qdd_sym)
    unknowns = ca.vertcat(qdd_sym, lam_sym)
    eqs = ca.vertcat(res, c_acc)
    K = ca.jacobian(eqs, unknowns)
    b = -ca.substitute(eqs, unknowns, ca.DM.zeros(5))
    sol = ca.solve(K, b)
    xdot8 = ca.vertcat(xd8, yd8, psd8, sol[0], sol[1], sol[2], thd8, sol[3])
    f_paper = ca.Function("f_paper", [X8, U, P], [xdot8], ["x", "u", "p"], ["xdot"])
    jac_paper = ca.Function("jac_paper", [X8, U, P],
                            [ca.jacobian(xdot8, X8), ca.jacobian(xdot8, U)],
                            ["x", "u", "p"], ["A", "B"])

    en = derivation.energies()
    e_tot = sympy_to_casadi([en["total"]], args_min, sx_min)
    e_sw = sympy_to_casadi([en["swing_up"]], args_min, sx_min)
    energy_min = ca.Function("energy_min", [X, P], [e_tot], ["x", "p"], ["E_total"])
    swing_up_min = ca.Function("swing_up_min", [X, P], [e_sw], ["x", "p"], ["E"])

    to_paper = ca.vertcat(xx, yy, ps, vv * ca.cos(ps), vv * ca.sin(ps), psd, th, thd)
    min_to_paper = ca.Function("min_to_paper", [X], [to_paper], ["x7"], ["x8"])
    to_min = ca.vertcat(x8, y8, ps8, th8, xd8 * ca.cos(ps8) + yd8 * ca.sin(ps8), psd8, thd8)
    paper_to_min = ca.Function("paper_to_min", [X8], [to_min], ["x8"], ["x7"])
    lat = ca.Function("lateral_velocity", [X8], [-xd8 * ca.sin(ps8) + yd8 * ca.cos(ps8)],
                      ["x8"], ["w"])
    energy_paper = ca.Function("energy_paper", [X8, P], [energy_min(to_min, P)],
                               ["x", "p"], ["E_total"])
    return ModelFunctions(f_min, f_paper, jac_min, jac_paper, lambda_min, nud_min, energy_min,
                          energy_paper, swing_up_min, min_to_paper, paper_to_min, lat)


@lru_cache(maxsize=1)
def full_model_accelerations() -> ca.Function:
    """``(q6, qd6, [tau_l, tau_r], wheel_params) -> (qdd6, lambda3)`` of the full model.

    Solves the full differential-drive DAE (6 coordinates, 3 multipliers) by
    its KKT system; used to check the reduction numerically.  Wheel parameters
    in the order of :data:`models.symbols.WHEEL_PARAMS`.
    """
    full = derivation.full_model()
    q = ca.SX.sym("q", 6)
    qd = ca.SX.sym("qd", 6)
    qdd = ca.SX.sym("qdd", 6)
    lam = ca.SX.sym("lam", 3)
    u = ca.SX.sym("u", 2)
    wp = ca.SX.sym("wp", 10)
    args = (list(s.Q_FULL) + list(s.QD_FULL) + list(s.QDD_FULL) + [s.lam1, s.lam2, s.lam3]
            + [s.tau_l, s.tau_r] + list(s.WHEEL_PARAMS) + [s.h])
    sx = (ca.vertsplit(q) + ca.vertsplit(qd) + ca.vertsplit(qdd) + ca.vertsplit(lam)
          + ca.vertsplit(u) + ca.vertsplit(wp) + [ca.SX(0.0)])
    res = sympy_to_casadi(list(full.residual), args, sx)
    constraint = sympy_to_casadi(list(full.A * sp.Matrix(full.qd)), args, sx)
    c_acc = ca.jtimes(constraint, q, qd) + ca.jtimes(constraint, qd, qdd)
    unknowns = ca.vertcat(qdd, lam)
    eqs = ca.vertcat(res, c_acc)
    K = ca.jacobian(eqs, unknowns)
    b = -ca.substitute(eqs, unknowns, ca.DM.zeros(9))
    sol = ca.solve(K, b)
    return ca.Function("full_accelerations", [q, qd, u, wp], [sol[:6], sol[6:]],
                       ["q", "qd", "tau_lr", "wheel_params"], ["qdd", "lambda"])


def params_vector(params) -> np.ndarray:
    """``(M, m, J, l, g)`` of a :class:`~models.parameters.ReducedParams` as an array."""
    return np.asarray(params.as_tuple(), dtype=float)


def minimal_to_paper(x7: np.ndarray) -> np.ndarray:
    """Convert minimal states (shape (7,) or (7, N)) to the paper's 8-state form."""
    return np.asarray(functions().min_to_paper(np.asarray(x7, dtype=float)))


def paper_to_minimal(x8: np.ndarray) -> np.ndarray:
    """Convert paper 8-states to minimal ones (the lateral velocity is dropped)."""
    return np.asarray(functions().paper_to_min(np.asarray(x8, dtype=float)))

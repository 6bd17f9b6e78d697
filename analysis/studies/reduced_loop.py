"""The reduced 1-D closed loop of Section 5, eq. (51): vector fields and the exact orbits.

Section 5 of the paper reduces the closed loop, after the heading has
converged, to the 1-D equation (51) on the ray ``y = k x``.  This module builds
the 4-state reduced closed loop ``z = (s, sd, theta, thetad)`` (:data:`STATE`;
``s`` the signed distance along the heading ``psi`` of the ray, ``sd`` its
rate, ``x = s cos psi``, ``y = s sin psi``) in two ways (:data:`MODELS`):

``printed51``
    (51) exactly as printed (:data:`models.printed.EQ51`), solved for
    ``s_ddot`` on a ray with heading ``psi`` (``x = s cos psi``,
    ``k = tan psi``), completed by the pendulum equation on the ray, (18) with
    ``psidot = 0`` (:data:`models.printed.EQ51_PENDULUM`) -- (51) has no
    pendulum equation.  (51) has no ``k_E`` (it is not completed: the paper's
    ``k_E = 1``); ``E`` is replaced by ``E - e_ref`` like in the laws.
``reduction``
    The suite's reduction of the full closed loop: the minimal state
    ``x7 = (s cos psi, s sin psi, psi, theta, sd, 0, thetad)`` with the
    force ``F`` of the law (:func:`analysis.control.laws.law_function`) and the
    derived plant (:func:`models.dynamics.functions` ``f_min``) with
    ``tau = 0``.  :func:`analysis.studies.eq51.check_reduction` verifies, at
    seeded random states, that this equals :func:`analysis.control.laws.closed_loop`
    on the ray (for ``s > 0``) and that the ray is invariant there.  For ``s < 0``,
    ``psi_d = atan2(y, x)`` is ``psi + pi``: the heading controller turns the robot
    round and the ray is *not* invariant; the 1-D system on the whole line is the
    continuation with ``tan psi_d = y/x`` read modulo ``pi`` (as (31) is printed).
    Its periodic orbits have ``s = 0``: they sit at the origin, where ``psi_d``
    (31)-(33) is undefined.

The paper's target ``E = 0`` is a homoclinic orbit (no finite period); the laws
use ``E - e_ref``, so ``e_ref < 0`` gives swinging and ``e_ref > 0`` rotating
periodic orbits: the cart at rest at ``s = 0`` and the free pendulum on the
energy level ``e_ref`` (:func:`orbit_guess`, :func:`elliptic_period`).

State names: the reduced state is spelled ``(s, sd, theta, thetad)`` (one spelling
per quantity, like ``psid``/``thetad`` of the minimal state; it was ``s_dot``,
``theta_dot``).  All quantities are SI; ``e_ref`` is in joules.
"""

from __future__ import annotations

import math
from functools import cache, lru_cache
from pathlib import Path

import casadi as ca
import numpy as np
import sympy as sp
from scipy.special import ellipk

from analysis.config.sections.floquet import FloquetInputError
from analysis.control import laws
from analysis.numerics.disk_cache import content_key, pickled
from analysis.numerics.flow import Flow
from models import printed as pr
from models import symbols as sy
from models.dynamics import functions as model_functions
from models.dynamics import params_vector, sympy_to_casadi

MODELS: tuple[str, ...] = ("reduction", "printed51")
STATE: tuple[str, ...] = ("s", "sd", "theta", "thetad")
"""The reduced state ``z``: distance along the ray [m], its rate [m/s], the pendulum
angle [rad] (0 upright) and rate [rad/s]."""
Q_NAMES: tuple[str, ...] = ("M", "m", "J", "l", "g", "k_E", "k_p", "k_v", "k_psi", "k_psidot",
                            "e_ref", "ray_angle")
"""Parameters ``q`` of the reduced vector fields ``(z[4], q[12]) -> z_dot``."""
E_REF_MIN_MGL = 1e-9
E_REF_MAX_MGL = 1e3
CACHE_DIR = Path("build") / "reduced_loop"
"""On-disk cache of the solved (51) (:func:`printed51_exprs`), under the working directory's
``build/``."""


def check_model(model: str) -> str:
    """Validate a reduced-model name (:data:`MODELS`); raises :class:`FloquetInputError`."""
    if model not in MODELS:
        raise FloquetInputError(f"model: unknown reduced model {model!r}; allowed models are "
                                f"{list(MODELS)}")
    return model


# ------------------------------------------------------------------ reduced vector fields
@lru_cache(maxsize=1)
def printed51_exprs() -> tuple:
    """:func:`solve_printed51`, cached on disk under :data:`CACHE_DIR` (keyed by the printed
    equations' ``srepr``, the sympy version and the source of this module and the symbols)."""
    content = [sp.srepr(e) for e in (pr.EQ51.expr, pr.EQ51_PENDULUM.expr, pr.LAW20.expr)]
    key = content_key((content, sp.__version__), (__file__, pr.__file__, sy.__file__))
    return pickled(CACHE_DIR / f"printed51-{key}.pkl", tuple, solve_printed51)


def solve_printed51() -> tuple:
    """(51) solved for s_ddot on a ray of heading ``a``, and (18) with psidot = 0 for thetadd:
    ``(s_ddot, theta_ddot, argument symbols)``."""
    s_, sd_, sdd_, a, e_ref = sp.symbols("s sd s_ddot a e_ref", real=True)
    on_ray = {sy.x: s_ * sp.cos(a), sy.xd: sd_ * sp.cos(a), sy.xdd: sdd_ * sp.cos(a),
              pr.k_ray: sp.tan(a)}
    res = pr.EQ51.expr.subs(on_ray).subs(pr.E_sw, pr.LAW20.expr - e_ref)
    sol = sp.solve(res, sdd_, dict=True)
    if len(sol) != 1:
        raise RuntimeError(f"(51) is not uniquely solvable for s_ddot: {sol}")
    sdd = sol[0][sdd_]
    pend = pr.EQ51_PENDULUM.expr.subs({sy.xdd: sdd_ * sp.cos(a), sy.ydd: sdd_ * sp.sin(a),
                                       sy.psi: a})
    sol = sp.solve(pend, sy.thetadd, dict=True)
    if len(sol) != 1:
        raise RuntimeError(f"(18) on the ray is not uniquely solvable for thetadd: {sol}")
    thdd = sol[0][sy.thetadd].subs(sdd_, sdd)
    args = [s_, sd_, sy.theta, sy.thetad, *sy.REDUCED_PARAMS, *pr.GAIN_SYMBOLS, e_ref, a]
    return sdd, thdd, args


@cache
def reduced_function(model: str, law: str = "printed") -> ca.Function:
    """The reduced 1-D closed loop ``(z[4], q[12]) -> z_dot`` (``q`` as :data:`Q_NAMES`).

    Parameters
    ----------
    model : {"reduction", "printed51"}
        See the module docstring; ``printed51`` does not depend on ``law``.
    law : {"printed", "corrected"}
    """
    check_model(model)
    laws.check_law(law)
    z = ca.SX.sym("z", 4)
    q = ca.SX.sym("q", len(Q_NAMES))
    s_, sd_, th, thd = ca.vertsplit(z)
    P, K, er, a = q[0:5], q[5:10], q[10], q[11]
    if model == "printed51":
        sdd, thdd, args = printed51_exprs()
        vals = [s_, sd_, th, thd, *ca.vertsplit(P), *ca.vertsplit(K), er, a]
        out = sympy_to_casadi([sdd, thdd], args, vals)
        zd = ca.vertcat(sd_, out[0], thd, out[1])
    else:
        x7 = ca.vertcat(s_ * ca.cos(a), s_ * ca.sin(a), a, th, sd_, 0, thd)
        F = laws.law_function(law)(x7, P, K, er)[0]
        xdot = model_functions().f_min(x7, ca.vertcat(F, 0), P)
        zd = ca.vertcat(sd_, xdot[4], thd, xdot[6])
    name = f"reduced_{model}" + ("" if model == "printed51" else f"_{law}")
    return ca.Function(name, [z, q], [zd], ["z", "q"], ["z_dot"])


@cache
def reduced_flow(model: str, law: str, rtol: float, atol: float) -> Flow:
    """A parametrised :class:`~analysis.numerics.flow.Flow` of :func:`reduced_function` (cached)."""
    return Flow(reduced_function(model, law), rtol=rtol, atol=atol, params=True,
                name=f"{model}_{law}")


def q_vector(params, gains: dict[str, float], e_ref: float, ray_angle: float) -> np.ndarray:
    """``q`` of the reduced fields from parameters, a gains mapping, ``e_ref`` [J], ray angle."""
    return np.concatenate([params_vector(params), laws.gains_vector(gains),
                           [float(e_ref), float(ray_angle)]])


# ------------------------------------------------------------------ the exact orbit
def mgl(params) -> float:
    """``m g l`` [J]: the swing-up energy scale (E = -2 m g l hanging at rest)."""
    return params.m * params.g * params.l


def check_e_ref(e_ref: float, params) -> float:
    """Validate an energy reference [J]; raises :class:`FloquetInputError`."""
    try:
        e = float(e_ref)
    except (TypeError, ValueError):
        raise FloquetInputError(f"--e-ref: must be a number of joules, got {e_ref!r}") from None
    scale = mgl(params)
    lo = -2.0 * scale
    if not math.isfinite(e):
        raise FloquetInputError(f"--e-ref: must be finite, got {e!r}")
    if abs(e) < E_REF_MIN_MGL * scale:
        raise FloquetInputError(
            f"--e-ref: {e!r} J is the homoclinic level E = 0 of the paper's target: it has no "
            f"finite period and Floquet theory does not apply; allowed: "
            f"{E_REF_MIN_MGL:g} m g l <= |e_ref| (m g l = {scale:.6g} J)")
    if e <= lo + 1e-9 * scale:
        raise FloquetInputError(
            f"--e-ref: {e!r} J is at or below the minimum of the swing-up energy, -2 m g l = "
            f"{lo:.6g} J (pendulum hanging at rest): no periodic orbit; allowed range "
            f"(-2 m g l, 0) or (0, {E_REF_MAX_MGL:g} m g l] with m g l = {scale:.6g} J")
    if e > E_REF_MAX_MGL * scale:
        raise FloquetInputError(f"--e-ref: {e!r} J exceeds {E_REF_MAX_MGL:g} m g l = "
                                f"{E_REF_MAX_MGL * scale:.6g} J")
    return e


def elliptic_period(e_ref: float, params) -> float:
    """Period of the free pendulum on the swing-up energy level ``e_ref`` [s].

    With ``k^2 = 1 + e_ref / (2 m g l)``: swinging (``e_ref < 0``)
    ``T = 4 sqrt(l/g) K(k^2)``; rotating (``e_ref > 0``, one revolution)
    ``T = 2 sqrt(l/g) K(1/k^2) / k`` (``K`` the complete elliptic integral of
    the first kind, parameter convention of :func:`scipy.special.ellipk`).
    """
    k2 = 1.0 + e_ref / (2.0 * mgl(params))
    w = math.sqrt(params.l / params.g)
    if e_ref < 0:
        return 4.0 * w * float(ellipk(k2))
    return 2.0 * w * float(ellipk(1.0 / k2)) / math.sqrt(k2)


def orbit_guess(e_ref: float, params) -> tuple[np.ndarray, float, np.ndarray | None]:
    """The stated initial guess: cart at rest at ``s = 0``, pendulum at the bottom
    (``theta = pi``) with the speed of the level ``e_ref``; the elliptic period;
    the lattice shift (``2 pi`` in ``theta`` for rotating orbits)."""
    thd = math.sqrt(2.0 * (e_ref + 2.0 * mgl(params)) / (params.m * params.l**2))
    shift = None if e_ref < 0 else np.array([0.0, 0.0, 2.0 * math.pi, 0.0])
    return np.array([0.0, 0.0, math.pi, thd]), elliptic_period(e_ref, params), shift


def segments_for(e_ref: float, params) -> int:
    """Shooting segments: one per decade of ``m g l / |e_ref|`` (at least 1).

    The one-period flow map amplifies integration errors like ``m g l/|e_ref|``
    near the homoclinic orbit; segments keep each map well conditioned.
    """
    return max(1, math.ceil(math.log10(mgl(params) / abs(e_ref)) - 1e-12))




# ------------------------------------------------------------------ the target level
@cache
def _reduced_jacobian(law: str) -> ca.Function:
    """``d z_dot / d z`` of the reduction of ``law``: ``(z[4], q[12]) -> J[4x4]``."""
    f = reduced_function("reduction", law)
    z = ca.SX.sym("z", 4)
    q = ca.SX.sym("q", len(Q_NAMES))
    return ca.Function(f"jac_reduced_{law}", [z, q], [ca.jacobian(f(z, q), z)])


def target_level(e_target: float, params, gains: dict[str, float], ray_angle: float,
                 law: str = "printed") -> dict:
    """Is the level ``E = e_target`` a periodic orbit, or homoclinic (Floquet needs a period)?

    Computed facts: the swing-up energy (20) at the upright rest state, exactly (sympy:
    ``E(theta = 0, thetadot = 0)``); whether the reduced closed loop of ``law`` has an
    equilibrium there (``z = 0``, ``z_dot`` evaluated) and its Jacobian's eigenvalues (a
    real eigenvalue > 0: a saddle); the elliptic period of the level (closed form,
    infinite on the level of the saddle).  The level is ``homoclinic`` when it contains
    that saddle: an orbit on it other than the equilibrium takes infinite time to reach
    it, so there is no periodic orbit on the level to apply Floquet theory to.

    Returns
    -------
    dict
        ``e_target`` [J], ``e_target_mgl``, ``energy_upright_exact`` (str),
        ``contains_upright``, ``max_abs_zdot_upright``, ``upright_eigenvalues`` ([re, im]),
        ``saddle``, ``homoclinic``, ``period`` [s] (None if infinite), ``period_finite``.
    """
    laws.check_law(law)
    e_up = pr.LAW20.expr.subs({sy.theta: 0, sy.thetad: 0})  # exact (cos 0 = 1)
    e_up_value = float(e_up.subs(dict(zip(sy.REDUCED_PARAMS, params_vector(params),
                                          strict=True))))
    q = q_vector(params, gains, e_target, ray_angle)
    z0 = np.zeros(4)
    zdot = np.asarray(reduced_function("reduction", law)(z0, q)).ravel()
    eig = np.linalg.eigvals(np.asarray(_reduced_jacobian(law)(z0, q)))
    contains = float(e_target) == e_up_value
    saddle = bool(np.max(np.abs(zdot)) == 0.0 and np.any((eig.real > 0)
                                                         & (np.abs(eig.imag) == 0)))
    if contains:
        T = math.inf
    else:
        T = elliptic_period(float(e_target), params) if float(e_target) > -2 * mgl(params) \
            else math.nan
    return {"e_target": float(e_target), "e_target_mgl": float(e_target) / mgl(params),
            "energy_upright_exact": sp.sstr(e_up), "contains_upright": bool(contains),
            "max_abs_zdot_upright": float(np.max(np.abs(zdot))),
            "upright_eigenvalues": [[float(v.real), float(v.imag)] for v in eig],
            "saddle": saddle, "homoclinic": bool(contains and saddle),
            "period": T if math.isfinite(T) else None, "period_finite": bool(math.isfinite(T)),
            "law": law}

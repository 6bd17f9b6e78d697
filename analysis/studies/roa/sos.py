"""SOS certificates of the catch's region of attraction: forward and coupled closed loop.

The catch law (:func:`analysis.control.lqr.law_function`) is polynomial in
``(sin theta, cos theta)`` on ``cos theta >= 0``, and ``V = z_c^T P z_c`` with
``z_c = (p, e_psi, S, v, psid, thetad)``, ``S = sin theta``.  The polynomial variables
are the scaled ``p, e_psi, S, U = 1 - cos theta, v, psid, thetad`` (the forward
subsystem drops ``e_psi`` and ``psid``), tied by the exact identity ``S^2 - 2U + U^2 = 0``
(``sin^2 + cos^2 = 1``) and the inequality ``1 - U >= 0`` (``cos theta >= 0``); the
rational dynamics are multiplied by the positive forward mass-matrix determinant
``det_hat = det(M_f) / (m l^2)``.  The yaw loop is polynomial under the catch law
(its inertia and Coriolis terms are compensated: ``psidd = -K[1] z_c / D_y0``), and the
bob's coupling through the yaw rate (the ``psid^2`` terms of the forward equations) is
kept.  ``p`` moves as ``pdot = v cos(e_psi)``: ``Vdot`` is affine in ``c = cos(e_psi)``,
and ``1 - e_psi^2/2 <= c <= 1`` for every ``e_psi``, so the coupled certificate is two SOS
programs, one at each end of that interval (both must hold at the level).

Each program (:mod:`analysis.numerics.sos`, cvxpy + Clarabel, restricted to multipliers
invariant under the closed loop's symmetries ``z -> -z`` and ``(e_psi, psid) ->
-(e_psi, psid)``, every Gram matrix split by symmetry class, every Gram basis capped at
degree 1 in ``U`` (``U^2 = 2U - S^2`` on the identity) and at degree ``[roa]
sos_yaw_degree`` in ``(e_psi, psid)``) proves
``Vdot < 0`` on ``{V <= rho, cos theta >= 0}``; the level is *certified* when the
solution passes the exact-arithmetic check of :mod:`analysis.numerics.sos_verify`.  Levels
stay below the one where ``{V <= rho}`` reaches ``|sin theta| = 1``, so the set is the
component of the upright equilibrium and is invariant.  The polynomial model is built from
:func:`models.derivation.reduced_model` (never retyped) and checked against the CasADi
model at random states.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from analysis.config.io import progress
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.roa import ROASettings
from analysis.control import lqr as lqr_mod
from analysis.control.lqr import cached_design
from analysis.numerics import blas_env, exact, sos, sos_level, sos_program, sos_store, sos_verify
from analysis.numerics.disk_cache import pickled
from analysis.studies.roa.loop import Subsystem, evaluate, level_points, subsystems, unit_sphere
from models import derivation
from models import symbols as s
from models.parameters import ReducedParams

POLY_NAMES = {"p": ("p",), "e_psi": ("e_psi",), "theta": ("S", "U"), "v": ("v",),
              "psid": ("psid",), "thetad": ("thetad",)}
"""Polynomial variables of each coordinate of ``z``: ``S = sin theta``,
``U = 1 - cos theta``."""
YAW_NAMES = ("e_psi", "psid")
COS_E_ENDS = ("cos e_psi -> 1", "cos e_psi -> 1 - e_psi^2/2")
"""The two ends of ``cos(e_psi)`` in ``pdot = v cos(e_psi)`` (coupled loop only)."""
LEVEL_FRACTION_OF_CAP = 0.999
"""Levels are searched in ``(0, LEVEL_FRACTION_OF_CAP * cap]`` (``cap``: ``{V <= cap}``
touches ``|sin theta| = 1``)."""


@dataclass
class PolynomialModel:
    """One SOS program's data (scaled variables; ``V`` divided by ``rho_scale``)."""

    variables: tuple[str, ...]
    vdot: sos.Poly
    V: sos.Poly
    scales: np.ndarray
    rho_scale: float
    inequalities: list[sos.Poly]
    equalities: list[sos.Poly]
    exact: dict[str, Any]
    cos_e: str
    texts: dict[str, str] = field(default_factory=dict)


def _exact(x: float) -> sp.Rational:
    """The exact rational value of the double ``x``."""
    f = Fraction(float(x))
    return sp.Rational(f.numerator, f.denominator)


@lru_cache(maxsize=1)
def _closed_loop_symbolic():
    """``(det_hat, (num_v, num_thetad), psidd(u_y))`` from the derived model.

    ``(vd, thetadd) = num / det_hat`` (``F`` and ``psid`` kept as symbols) and the yaw
    acceleration under the catch law's compensated torque
    ``tau = D_y / D_y(0) u_y - b_y``, simplified (it must be ``u_y / D_y(0)``).
    """
    red = derivation.reduced_model()
    M, rhs = red.mass_nu, red.rhs_nu
    if any(sp.simplify(M[i, j]) != 0 for i, j in ((0, 1), (1, 0), (1, 2), (2, 1))):
        raise RuntimeError("the mass matrix couples yaw and forward accelerations")
    Mf = M.extract([0, 2], [0, 2])
    scale = s.m * s.l**2
    det_hat = sp.simplify(Mf.det() / scale)
    nums = (Mf.adjugate() * rhs.extract([0, 2], [0]) / scale).applyfunc(sp.expand)
    D = M[1, 1]
    b = sp.expand(rhs[1] - s.tau)
    u_y = sp.Symbol("u_y", real=True)
    tau_law = D / D.subs(s.theta, 0) * u_y - b
    psidd = sp.cancel(sp.expand_trig((tau_law + b) / D))
    if psidd.has(s.theta):
        raise RuntimeError(f"the compensated yaw loop is not polynomial: psidd = {psidd}")
    return det_hat, nums, psidd, u_y


def polynomial_model(sub: Subsystem, params: ReducedParams, rho_scale: float,
                     cos_e: str = COS_E_ENDS[0]) -> PolynomialModel:
    """The SOS data of ``sub`` (see the module docstring) at one end of ``cos(e_psi)``.

    Parameters
    ----------
    sub : Subsystem
    params : ReducedParams
    rho_scale : float
        Levels are expressed relative to this (for conditioning).
    cos_e : str
        One of :data:`COS_E_ENDS` (ignored by the forward subsystem, where ``e_psi = 0``).
    """
    det_hat, nums, psidd, u_y = _closed_loop_symbolic()
    coords = sub.coords
    names = tuple(n for c in coords for n in POLY_NAMES[c])
    hat = {n: sp.Symbol(n + "_h", real=True) for n in names}
    Pi = np.linalg.inv(sub.P)
    dz = dict(zip(coords, np.sqrt(rho_scale * np.diag(Pi)), strict=True))
    s_scale = min(dz["theta"], 1.0)
    scales = np.array([s_scale**2 if n == "U" else s_scale if n == "S" else dz[n]
                       for n in names])
    R = _exact
    phys = {n: R(c) * hat[n] for n, c in zip(names, scales, strict=True)}
    zero = sp.Integer(0)
    zc = [phys.get("p"), phys.get("e_psi", zero), phys["S"], phys["v"],
          phys.get("psid", zero), phys["thetad"]]
    Kz = [[R(k) for k in row] for row in sub.K]
    F_expr = -sum(k * z for k, z in zip(Kz[0], zc, strict=True))
    uy_expr = -sum(k * z for k, z in zip(Kz[1], zc, strict=True))
    vals = {s.M: R(params.M), s.m: R(params.m), s.J: R(params.J), s.l: R(params.l),
            s.g: R(params.g)}
    C_ = 1 - phys["U"]
    trig = {sp.sin(s.theta): phys["S"], sp.cos(s.theta): C_}

    def to_poly(e):
        e = sp.expand(sp.expand_trig(e)).subs(trig)
        e = e.subs({s.v: phys["v"], s.thetad: phys["thetad"], s.psid: zc[4]})
        e = sp.expand(e.subs(vals).subs({s.F: F_expr, u_y: uy_expr}))
        if e.has(s.theta):
            raise RuntimeError(f"theta left after the trig substitution: {e}")
        return e

    if cos_e not in COS_E_ENDS:
        raise ValueError(f"cos_e: must be one of {COS_E_ENDS}, got {cos_e!r}")
    den = to_poly(det_hat)
    c_e = 1 if cos_e == COS_E_ENDS[0] else 1 - zc[1] ** 2 / 2
    # z_c dynamics times det_hat: pdot = v cos(e_psi), e_psi dot = psid, S dot = C thetad
    zdot = [phys["v"] * c_e * den, zc[4] * den, C_ * phys["thetad"] * den,
            to_poly(nums[0]), to_poly(psidd) * den, to_poly(nums[1])]
    full = np.zeros((6, 6))
    ix = list(sub.idx)
    full[np.ix_(ix, ix)] = sub.P
    Pm = sp.Matrix(6, 6, [R(x) for x in full.ravel()])
    zv = sp.Matrix(zc)
    Vexpr = sp.expand((zv.T * Pm * zv)[0] / R(rho_scale))
    vdot = sp.expand((2 * zv.T * Pm * sp.Matrix(zdot))[0] / R(rho_scale))
    X = [hat[n] for n in names]
    ineq = [sp.expand(C_)]                                          # cos theta >= 0
    eqs = [sp.expand((phys["S"] ** 2 - 2 * phys["U"] + phys["U"] ** 2) / R(s_scale) ** 2)]
    ex = {"vdot": sos.from_sympy_exact(vdot, X), "V": sos.from_sympy_exact(Vexpr, X),
          "inequalities": [sos.from_sympy_exact(g, X) for g in ineq],
          "equalities": [sos.from_sympy_exact(h, X) for h in eqs]}
    flt = lambda d: {m: float(c) for m, c in d.items()}  # noqa: E731
    texts = {"det_hat": sp.sstr(det_hat), "numerator_vd": sp.sstr(sp.factor_terms(nums[0])),
             "numerator_thetadd": sp.sstr(sp.factor_terms(nums[1])),
             "psidd": sp.sstr(psidd)}
    return PolynomialModel(names, flt(ex["vdot"]), flt(ex["V"]), scales, rho_scale,
                           [flt(g) for g in ex["inequalities"]],
                           [flt(h) for h in ex["equalities"]], ex, cos_e, texts)


def model_error(pm: PolynomialModel, sub: Subsystem, params: ReducedParams,
                seed: int = 7, n: int = 400) -> float:
    """Relative difference of the polynomial ``det_hat * Vdot`` and the CasADi ``Vdot`` times
    ``det_hat`` at seeded states of ``{V <= rho_scale}`` with ``e_psi = 0`` (where both ends
    of ``cos(e_psi)`` are exact)."""
    rng = np.random.default_rng(seed)
    Z = level_points(sub, pm.rho_scale, unit_sphere(rng, len(sub.idx), n)
                     * rng.uniform(0, 1, n) ** 0.25)
    if "e_psi" in sub.coords:
        Z[1] = 0.0
    _, Vd, _ = evaluate(Z, sub.K, sub.embed_P(), params)
    th = Z[2]
    col = {"p": Z[0], "e_psi": Z[1], "S": np.sin(th), "U": 1 - np.cos(th), "v": Z[3],
           "psid": Z[4], "thetad": Z[5]}
    Xh = np.vstack([col[nm] for nm in pm.variables]) / pm.scales[:, None]
    det_num = params.M + params.m * np.sin(th) ** 2
    vp = sos.poly_eval(pm.vdot, Xh) * pm.rho_scale
    ref = det_num * Vd
    return float(np.max(np.abs(vp - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def _blocks(names: tuple[str, ...], degree: int, yaw_degree: int) -> list[list[tuple]]:
    """Gram bases of ``sigma_0`` split by the symmetries: monomials of degree
    ``1..degree`` with ``U``-degree ``<= 1`` (``U^2 = 2U - S^2`` on the identity) and
    ``(e_psi, psid)``-degree ``<= yaw_degree``, grouped by the parity of their degree in
    the odd variables and of their degree in ``(e_psi, psid)``.

    (A yaw degree of half ``vdot``'s, the Newton-polytope bound of a plain SOS, is too
    small here: the multiplier terms cancel higher yaw terms of ``sigma_0``.  For the
    default design, at ``yaw_degree = 1`` Clarabel accepts coupled levels up to about 0.69,
    0.6 of the true level 1.16; at 2 up to 1.157, and the rigorous check passes at 1.1525.)"""
    iu = names.index("U")
    iy = [names.index(n) for n in YAW_NAMES if n in names]
    groups: dict[tuple[int, int], list[tuple]] = {}
    for m in sos.monomial_basis(len(names), degree, 1):
        dy = sum(m[i] for i in iy)
        if m[iu] > 1 or dy > yaw_degree:
            continue
        odd = sum(m) - m[iu]
        groups.setdefault((odd % 2, dy % 2), []).append(m)
    return [groups[k] for k in sorted(groups)]


def level_problem(pm: PolynomialModel, st: ROASettings, description: str) -> sos.LevelProblem:
    """The :class:`~analysis.numerics.sos.LevelProblem` of ``pm`` (degrees from the data;
    every Gram basis -- ``sigma_0``'s and the multipliers' -- capped at degree 1 in ``U``
    and at ``st.sos_yaw_degree`` in ``(e_psi, psid)``, where the subsystem has them)."""
    n = len(pm.variables)
    d0 = max(st.sos_degree, math.ceil(sos.degree(pm.vdot) / 2))
    iy = [pm.variables.index(v) for v in YAW_NAMES if v in pm.variables]
    margin_poly: sos.Poly = {}
    for i, nm in enumerate(pm.variables):
        if nm != "U":
            e = [0] * n
            e[i] = 2
            margin_poly[tuple(e)] = st.margin
    iu = pm.variables.index("U")
    odd = tuple(i for i in range(n) if i != iu)
    groups = (odd, tuple(iy)) if iy else (odd,)
    caps = ((iu,), 1), *(((tuple(iy), st.sos_yaw_degree),) if iy else ())
    return sos.LevelProblem(pm.variables, pm.vdot, pm.V, margin_poly, pm.inequalities,
                            pm.equalities, degree=d0,
                            multiplier_degree=d0 - 1,
                            basis0_blocks=_blocks(pm.variables, d0, st.sos_yaw_degree),
                            parity_groups=groups, multiplier_caps=caps,
                            description=description, exact=pm.exact)


@dataclass
class Certificate:
    """The SOS certificate of one subsystem.

    Attributes
    ----------
    subsystem : str
    rho : float
        Rigorously certified level of ``V`` (every program's exact check passed there);
        0 if there is no certificate (then :attr:`reason` says why; reports print
        "no certificate", never 0).
    certified : bool
    rho_numerical : float
        Smallest over the programs of the largest level Clarabel accepted (not a proof).
    reason : str
    rho_cap : float
        Level at which ``{V <= rho}`` touches ``|sin theta| = 1``.
    levels : list of sos.LevelCertificate
        One per program (levels in units of ``rho_cap``).
    programs : list of str
        What each program assumes (``cos e_psi`` end).
    model_error : float
    margin : float
    degree, multiplier_degree : int
    det_hat : str
    psd_tol, residual_tol : float
    seconds : float
    """

    subsystem: str
    rho: float
    certified: bool
    rho_numerical: float
    reason: str
    rho_cap: float
    levels: list[sos.LevelCertificate]
    programs: list[str]
    model_error: float
    margin: float
    degree: int
    multiplier_degree: int
    det_hat: str
    psd_tol: float
    residual_tol: float
    seconds: float

    @property
    def level(self) -> sos.LevelCertificate:
        """The deciding program's result (the one with the smallest level)."""
        return min(self.levels, key=lambda lv: (lv.rho if lv.certified else -1.0))


CERTIFICATE_DIR = Path(__file__).resolve().parents[2] / "data" / "certificates"
"""The certificates that ship with the package (``make certify`` writes them)."""
CERTIFICATE_DIRS: list[Path] = [CERTIFICATE_DIR]
"""Folders searched for a stored certificate, in order (:func:`sos_certificate`)."""


def search_settings(st: ROASettings) -> dict[str, Any]:
    """The settings of the level search that choose the level (part of a stored
    certificate's fingerprint; the SCS cross-solve is reported only and is left out)."""
    return {"method": "sos_level.grid_level", "rho_cap": 1.0, "level_grid": st.level_grid,
            "fraction_of_cap": LEVEL_FRACTION_OF_CAP, "psd_tol": st.psd_tol,
            "residual_tol": st.residual_tol, "environment": dict(blas_env.PIN)}


def programs(sub: Subsystem, params: ReducedParams, st: ROASettings
             ) -> list[tuple[str, sos.LevelProblem, PolynomialModel, float]]:
    """The SOS programs of ``sub``, one per ``cos(e_psi)`` end: ``(end, problem, model,
    model error)`` (``RuntimeError`` if the polynomial model disagrees with CasADi's)."""
    cap = sub.theta_cap(math.pi / 2)
    ends = COS_E_ENDS if "e_psi" in sub.coords else COS_E_ENDS[:1]
    out = []
    for end in ends:
        pm = polynomial_model(sub, params, cap, end)
        e = model_error(pm, sub, params)
        if e > 1e-8:
            raise RuntimeError(f"polynomial model disagrees with the CasADi model "
                               f"(relative error {e:.2e})")
        prob = level_problem(pm, st, f"{sub.name} catch loop ({end})" if len(ends) > 1
                             else f"{sub.name} catch loop")
        out.append((end, prob, pm, e))
    return out


def about(sub: Subsystem, params: ReducedParams, st: ROASettings, end: str) -> dict[str, Any]:
    """What a stored certificate certifies, in readable form (its fingerprint is the exact
    program data, :func:`analysis.numerics.sos_store.digest`)."""
    return {"subsystem": sub.name, "program": end, "params": params.as_dict(),
            "K": np.asarray(sub.K).tolist(), "P": np.asarray(sub.P).tolist(),
            "coordinates": list(sub.coords), "rho_cap": sub.theta_cap(math.pi / 2),
            "settings": {"sos_degree": st.sos_degree, "sos_yaw_degree": st.sos_yaw_degree,
                         "margin": st.margin,
                         "quick": st.quick} | search_settings(st)}


def sos_certificate(sub: Subsystem, params: ReducedParams, st: ROASettings,
                    stored: bool = True) -> Certificate:
    """Largest certified level of ``V`` for ``sub``: per program, a stored certificate whose
    fingerprint matches, checked exactly on load with no solver
    (:func:`analysis.numerics.sos_store.load_level`, folders :data:`CERTIFICATE_DIRS`;
    skipped when ``stored`` is false), else the largest multiple of ``rho_cap / level_grid``
    the rigorous check passes (:func:`analysis.numerics.sos_level.grid_level`, progress on
    stderr), searched in the pinned numerical environment of
    :func:`analysis.numerics.blas_env.call` (a subprocess with one OpenBLAS kernel and one
    thread: the searched level does not depend on the kernel this machine's CPU would pick;
    the environment is recorded in the level's ``environment``); the certificate is the
    smallest."""
    cap = sub.theta_cap(math.pi / 2)
    ends = COS_E_ENDS if "e_psi" in sub.coords else COS_E_ENDS[:1]
    levels, err, degs, det_text = [], 0.0, (0, 0), ""
    for _end, prob, pm, e in programs(sub, params, st):
        err = max(err, e)
        degs, det_text = (prob.degree, prob.multiplier_degree), pm.texts["det_hat"]
        lev, why = (sos_store.load_level(prob, search_settings(st), CERTIFICATE_DIRS)
                    if stored else (None, "stored certificates not used"))
        if lev is None:
            progress(f"[roa] {prob.description}: {why}; searching the level grid "
                     f"(1/{st.level_grid} of rho_cap) ...")
            lev, env = blas_env.call(sos_level.grid_level, prob, 1.0, st.level_grid,
                                     LEVEL_FRACTION_OF_CAP, psd_tol=st.psd_tol,
                                     residual_tol=st.residual_tol, cross_check=st.cross_check)
            lev.environment = env
        levels.append(lev)
    certified = all(lv.certified for lv in levels)
    rho = min(lv.rho for lv in levels) * cap if certified else 0.0
    reason = ""
    for end, lv in zip(ends, levels, strict=True):
        if lv.certified:
            continue
        tried = ", ".join(f"{a.rho * cap:.4g}" for a in lv.attempts)
        reason = (f"{end}: " if len(ends) > 1 else "") + (
            f"the rigorous check failed at every level tried ({tried}): "
            f"{lv.attempts[-1].reason}" if lv.attempts else lv.reason)
        break
    return Certificate(sub.name, rho, certified,
                       min(lv.rho_numerical for lv in levels) * cap, reason, cap, levels,
                       list(ends), err, st.margin, degs[0], degs[1], det_text, st.psd_tol,
                       st.residual_tol, sum(lv.seconds for lv in levels))


CACHE_DIR = Path("build") / "catch_level"
"""On-disk cache of :func:`catch_certificate`, under the working directory's ``build/``."""
_SOURCES = (sos.__file__, sos_program.__file__, sos_verify.__file__, sos_level.__file__,
            sos_store.__file__, exact.__file__, blas_env.__file__, lqr_mod.__file__, __file__)


def cache_key(params: ReducedParams, lqr_settings: LQRSettings, settings: ROASettings,
              subsystem: str = "forward") -> str:
    """Key of a catch level: the subsystem, the parameters, the catch design (``[lqr]``),
    the settings the certificate depends on, and the source of the code that computes it
    (a code change invalidates the cache)."""
    relevant = {k: getattr(settings, k) for k in (
        "sos_degree", "sos_yaw_degree", "level_grid", "psd_tol",
        "residual_tol", "margin", "cross_check", "quick")}
    h = hashlib.sha256(repr((subsystem, sorted(params.as_dict().items()), repr(lqr_settings),
                             sorted(relevant.items()))).encode())
    for src in _SOURCES:
        h.update(Path(src).read_bytes())
    for folder in CERTIFICATE_DIRS:  # the stored certificates it may be read from
        for f in sorted(folder.glob("*.json")) if folder.is_dir() else ():
            h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()[:32]


@lru_cache(maxsize=16)
def catch_certificate(params: ReducedParams, lqr_settings: LQRSettings,
                      settings: ROASettings, subsystem: str = "forward") -> Certificate:
    """:func:`sos_certificate` of ``subsystem`` (``"forward"`` or ``"coupled"``), computed
    once per (subsystem, parameters, catch design, certificate settings): memoised
    in-process and cached on disk under :data:`CACHE_DIR` by :func:`cache_key` (shared by
    the report, ``roa`` and the hybrid)."""
    key = cache_key(params, lqr_settings, settings, subsystem)
    return pickled(CACHE_DIR / f"{subsystem}-{key}.pkl", Certificate,
                   lambda: sos_certificate(subsystems(cached_design(params, lqr_settings))[
                       subsystem], params, settings))


def forward_certificate(params: ReducedParams, lqr_settings: LQRSettings,
                        settings: ROASettings) -> Certificate:
    """:func:`catch_certificate` of the forward subsystem."""
    return catch_certificate(params, lqr_settings, settings, "forward")


def coupled_certificate(params: ReducedParams, lqr_settings: LQRSettings,
                        settings: ROASettings) -> Certificate:
    """:func:`catch_certificate` of the coupled loop (the level the hybrid switches in)."""
    return catch_certificate(params, lqr_settings, settings, "coupled")

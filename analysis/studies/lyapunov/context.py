"""The symbolic core and the per-law context of the stability study.

:func:`symbolic` builds, once per law, CasADi functions of every quantity the
stability claims need (energies, Lyapunov functions and their derivatives by AD
along the closed loop, the paper's printed closed forms).  :class:`Context`
binds them at one parameter/gain set and caches the sign checks, LaSalle runs and
simulations computed on them, so a claim, the report and the CLI share one
computation per command.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp

from analysis.config import Config
from analysis.config.sections.lyapunov import LyapunovSettings
from analysis.control import laws
from analysis.numerics import signcheck as sc
from analysis.numerics.signcheck import Box, SignCheckResult
from models import printed as pr
from models import symbols as s
from models.dynamics import MINIMAL_STATE, params_vector, sympy_expr_on
from models.dynamics import functions as model_functions

STATE = MINIMAL_STATE
"""The minimal state ``(x, y, psi, theta, v, psid, thetad)``: the box coordinates."""


def box_of(st: LyapunovSettings) -> Box:
    """The sampling :class:`~analysis.numerics.signcheck.Box` of the settings."""
    lo, hi = st.box_bounds()
    return Box(STATE, np.array(lo), np.array(hi))


def _cas(expr: sp.Expr, values: dict):
    """See :func:`models.dynamics.sympy_expr_on`."""
    return sympy_expr_on(expr, values)


@dataclass(frozen=True)
class Symbolic:
    """CasADi functions ``(x[7], p[5], k[5], e_ref) -> quantity`` of one law (see :func:`symbolic`).

    ``out`` maps a quantity name to its Function.
    """

    law: str
    out: dict[str, ca.Function]


@cache
def symbolic(law: str) -> Symbolic:
    """Build (once per law) every quantity the claims need, by AD along the closed loop.

    Parameters
    ----------
    law : str
        A name of :data:`analysis.control.laws.LAW_NAMES`.

    Returns
    -------
    Symbolic
        Quantities (all scalar): ``E`` (20, minus e_ref), ``V_E`` (26), ``VE_dot`` (AD),
        ``Edot`` (AD), the printed closed forms ``eq21``, ``eq22``, ``eq23``, ``eq25``,
        ``eq27`` and the corrections ``eq23_corr``, ``eq25_corr``; the gain parts
        ``VE_dot_kE``, ``VE_dot_pd``; ``psi_d``, ``psi_d_dot`` / ``psi_d_ddot`` (AD) and the
        printed ``eq32``, ``eq33``; ``e_psi``, ``e_psidot``, ``e_psi_rate`` (AD d/dt e_psi);
        ``V36``, ``Vunit`` and their AD rates, ``eq37``; heading terms ``T*_*``; ``vd``,
        ``psidd``, ``thetadd``, ``psidd_printed`` (the law on the printed plant), ``e_p``,
        ``e_v``, ``a_d``, ``M_eff_inv`` (AD ``-d vd / d k_p / e_p``), ``r2``; and ``field``,
        the closed-loop vector field.
    """
    laws.check_law(law)
    X = ca.SX.sym("x", 7)
    P = ca.SX.sym("p", 5)
    K = ca.SX.sym("k", 5)
    EREF = ca.SX.sym("e_ref")
    mf = model_functions()
    f = laws.closed_loop(law, "derived")(X, P, K, EREF)
    f_pp = laws.closed_loop(law, "printed")(X, P, K, EREF)
    internals = dict(zip(laws.INTERNALS, laws.law_internals(law)(X, P, K, EREF), strict=True))
    xx, yy, ps, th, vv, psd, thd = ca.vertsplit(X)
    k_E, k_p, k_v, k_psi, k_psid = ca.vertsplit(K)
    vd, psidd, thdd = f[4], f[5], f[6]
    E = mf.swing_up_min(X, P) - EREF
    VE = 0.5 * E**2
    VE_dot = ca.jtimes(VE, X, f)
    Edot = ca.jtimes(E, X, f)
    psi_d = internals["psi_d"]
    pdd_dot = ca.jtimes(psi_d, X, f)
    pdd_ddot = ca.jtimes(pdd_dot, X, f)
    e, ed = internals["e_psi"], internals["e_psidot"]
    e_rate = ca.jtimes(e, X, f)
    V36 = 0.5 * k_psi * e**2 + 0.5 * k_psid * ed**2
    Vunit = 0.5 * k_psi * e**2 + 0.5 * ed**2
    xd_, yd_ = vv * ca.cos(ps), vv * ca.sin(ps)
    xdd_ = vd * ca.cos(ps) - vv * psd * ca.sin(ps)
    ydd_ = vd * ca.sin(ps) + vv * psd * ca.cos(ps)
    values = {s.x: xx, s.y: yy, s.psi: ps, s.theta: th, s.v: vv, s.psid: psd, s.thetad: thd,
              s.xd: xd_, s.yd: yd_, s.xdd: xdd_, s.ydd: ydd_, s.vd: vd, s.psidd: psidd,
              s.thetadd: thdd, pr.E_sw: E, pr.a_l_s: vd, pr.psi_d_dot_s: pdd_dot,
              pr.psi_d_ddot_s: pdd_ddot, pr.e_psi_s: e, pr.e_psidot_s: ed}
    values.update(zip(s.REDUCED_PARAMS, ca.vertsplit(P), strict=True))
    values.update(zip(pr.GAIN_SYMBOLS, ca.vertsplit(K), strict=True))
    M_, m_, _, l_, g_ = ca.vertsplit(P)
    out: dict[str, Any] = {
        "E": E, "V_E": VE, "VE_dot": VE_dot, "Edot": Edot,
        "eq21": m_ * l_**2 * thd * thdd - m_ * g_ * l_ * ca.sin(th) * thd,
        "eq22": _cas(pr.EQ22.expr, {**values, s.F: internals["F"]}),
        "eq23": _cas(pr.LAW23.expr, values),
        "eq23_corr": _cas(pr.STABILITY_CORRECTIONS["23"][0].expr, values),
        "eq25": _cas(pr.LAW25.expr, values),
        "eq25_corr": _cas(pr.STABILITY_CORRECTIONS["25"][0].expr, values),
        "eq27": _cas(pr.LAW27.expr, values),
        "VE_dot_kE": k_E * ca.jacobian(VE_dot, k_E),
        "VE_dot_pd": k_p * ca.jacobian(VE_dot, k_p) + k_v * ca.jacobian(VE_dot, k_v),
        "psi_d": psi_d, "psi_d_dot": pdd_dot, "psi_d_ddot": pdd_ddot,
        "eq32": _cas(pr.LAW32.expr, values), "eq33": _cas(pr.LAW33.expr, values),
        "e_psi": e, "e_psidot": ed, "e_psi_rate": e_rate,
        "V36": V36, "Vunit": Vunit, "V36_dot": ca.jtimes(V36, X, f),
        "Vunit_dot": ca.jtimes(Vunit, X, f), "eq37": _cas(pr.LAW37.expr, values),
        "vd": vd, "psidd": psidd, "thetadd": thdd, "psidd_printed": f_pp[5],
        "e_p": internals["e_p"], "e_v": internals["e_v"], "a_d": internals["a_d"],
        "M_eff_inv": -ca.jacobian(vd, k_p) / internals["e_p"],
        "r2": xx**2 + yy**2,
    }
    for tag, w in (("36", k_psid), ("unit", 1.0)):
        out[f"T{tag}_position"] = k_psi * e * ed
        out[f"T{tag}_feedback"] = w * ed * (-k_psi * e - k_psid * ed)
        out[f"T{tag}_coupling"] = w * ed * (psidd - f_pp[5])
        out[f"T{tag}_feedforward"] = w * ed * (f_pp[5] + k_psi * e + k_psid * ed - pdd_ddot)
    funs = {name: ca.Function(f"{law}_{name}", [X, P, K, EREF], [ca.SX(expr)],
                              ["x", "p", "k", "e_ref"], [name])
            for name, expr in out.items()}
    funs["field"] = ca.Function(f"{law}_field", [X, P, K, EREF], [f], ["x", "p", "k", "e_ref"],
                                ["xdot"])
    return Symbolic(law, funs)


@dataclass
class Context:
    """One law at one parameter/gain set: bound functions ``x -> quantity``, cached checks.

    Attributes
    ----------
    law : str
    p : numpy.ndarray
        Reduced parameters ``(M, m, J, l, g)``.
    k : numpy.ndarray
        Gains ``(k_E, k_p, k_v, k_psi, k_psidot)``.
    e_ref : float
        Energy reference [J].
    st : LyapunovSettings
        The resolved settings (quick presets already applied).
    box : Box
        The sampling box of ``st``.
    config : Config
        The config (initial state and horizon of the runs).
    """

    law: str
    p: np.ndarray
    k: np.ndarray
    e_ref: float
    st: LyapunovSettings
    box: Box
    config: Config
    _bound: dict[tuple, ca.Function] = field(default_factory=dict)
    _cache: dict[str, Any] = field(default_factory=dict)

    def fn(self, name: str, k: np.ndarray | None = None) -> ca.Function:
        """Quantity ``name`` bound at this context's p, e_ref and gains ``k`` (default own)."""
        kk = self.k if k is None else np.asarray(k, dtype=float)
        key = (name, tuple(kk.tolist()))
        if key not in self._bound:
            self._bound[key] = sc.bind(symbolic(self.law).out[name], self.p, kk, [self.e_ref],
                                       name=f"{self.law}_{name}")
        return self._bound[key]

    @property
    def k_swing(self) -> np.ndarray:
        """Gains of the law (30): the paper's k_E, k_psi, k_psidot with k_p = k_v = 0."""
        k = self.k.copy()
        k[1] = k[2] = 0.0
        return k

    def radius_constraint(self, factor: float = 1.0) -> ca.Function:
        """``x -> x^2 + y^2 - (factor min_radius)^2`` (>= 0 outside the excluded disc)."""
        x = ca.SX.sym("x", 7)
        return ca.Function("radius", [x],
                           [x[0]**2 + x[1]**2 - (factor * self.st.min_radius)**2])

    def cached(self, key: str, make: Callable[[], Any]) -> Any:
        """``make()``, computed once per context under ``key``."""
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def check(self, key: str, quantity: ca.Function, *, sense: str = "<=0",
              V: ca.Function | None = None, terms: dict | None = None, claim: str = "",
              heading: bool = False) -> SignCheckResult:
        """A cached :func:`analysis.numerics.signcheck.sign_check` on the configured box.

        ``heading`` excludes the disc ``x^2 + y^2 < min_radius^2``.
        """
        def make():
            return sc.sign_check(
                quantity, self.box, n_samples=self.st.n_samples, seed=self.st.seed,
                tolerance=self.st.tolerance, sense=sense, V=V, terms=terms,
                local_starts=self.st.local_starts, claim=claim,
                constraint=self.radius_constraint() if heading else None,
                constraint_text=(f"x^2 + y^2 >= {self.st.min_radius:g}^2 m^2" if heading
                                 else ""))
        return self.cached("check:" + key, make)

    def difference(self, a: str, b: str, k: np.ndarray | None = None,
                   scale: float = 1.0) -> ca.Function:
        """``x -> scale (a(x) - b(x))`` of two bound quantities (gains ``k``)."""
        fa, fb = self.fn(a, k), self.fn(b, k)
        x = ca.SX.sym("x", 7)
        return ca.Function(f"d_{a}_{b}", [x], [scale * (fa(x) - fb(x))])

    def named(self, names: dict[str, str], k: np.ndarray | None = None) -> dict[str, ca.Function]:
        """``{label: bound quantity}`` for ``{label: quantity name}``."""
        return {label: self.fn(name, k) for label, name in names.items()}


_CONTEXTS: dict[tuple, Context] = {}


def context(config: Config, law: str, settings: LyapunovSettings,
            k: np.ndarray | None = None) -> Context:
    """The (cached) :class:`Context` of ``law`` under ``config`` and ``settings``.

    Parameters
    ----------
    config : Config
    law : str
        A name of :data:`analysis.control.laws.LAW_NAMES`.
    settings : LyapunovSettings
        Resolved ``[lyapunov]`` settings (quick presets applied by the caller).
    k : numpy.ndarray, optional
        Gains; default the config's ``[gains]``.
    """
    laws.check_law(law)
    kk = laws.gains_vector(config.gains) if k is None else np.asarray(k, dtype=float)
    p = params_vector(config.params)
    key = (law, tuple(p), tuple(kk), config.source, id(config), settings)
    if key not in _CONTEXTS:
        if len(_CONTEXTS) > 16:
            _CONTEXTS.clear()
        _CONTEXTS[key] = Context(law, p, kk, 0.0, settings, box_of(settings), config)
    return _CONTEXTS[key]

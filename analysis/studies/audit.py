"""The equation audit: every printed model equation against the derivation.

For each :class:`models.printed.PrintedEquation` the audit

1. compares it symbolically with its derived counterpart (the comparison is
   made on the constraint manifold, ``qdot = S(q) nu``, where the printed
   equations of motion live; kinematics and energies also as plain
   expressions), and lists the terms that only the printed or only the derived
   form has;
2. evaluates the residual numerically at seeded random states, parameters
   (``l != 1``, so that wrong powers of ``l`` show) and inputs, with the true
   accelerations and constraint force of the derivation, and records the worst
   state as a witness (printed and derived value side by side);
3. determines whether the difference changes the motion (a term along the
   lateral direction is absorbed by ``lambda``; one along the heading is not; a
   wrong kinetic energy changes the equations derived from it);
4. checks the physical dimension of every additive term;
5. evaluates each explicit typo hypothesis of :mod:`models.printed`.

Everything here returns typed results (:class:`EquationAudit`, :class:`AuditStudy`, ...);
the verdicts (``holds``, ``holds-after-correction``, ``fails``, ``inconclusive``)
are decided from them in :mod:`analysis.claims.audit`.  The self-checks of the
derived model are in :mod:`analysis.studies.model_checks`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi
import mpmath
import numpy as np
import scipy
import sympy as sp

import models
from analysis.config.io import progress
from analysis.config.sections.audit import AuditSettings
from analysis.numerics import highprec
from analysis.numerics.disk_cache import content_key, pickled, source_files
from analysis.numerics.highprec import HighPrecisionValue, reevaluate
from analysis.studies import equation_compare, model_checks
from analysis.studies.equation_compare import (
    Comparison,
    Counterpart,
    WitnessResidual,
    canonical,
    compare,
    derived_counterpart,
    dimension,
    dimension_check,
    evaluate,
    is_constant,
    is_zero,
    manifold_subs,
    sample_points,
    state_fields,
    to_list,
    witness_residual,
)
from analysis.studies.model_checks import (
    CartpoleCheck,
    EnergyCheck,
    ReductionCheck,
    cartpole_check,
    energy_conservation_check,
    reduction_check,
)
from models import derivation, printed
from models import symbols as s
from models.parameters import PAPER_PARAMS
from models.printed import PrintedEquation, PrintedLawEquation

BODY_MASS = {"cm": s.m_c, "right_wheel": s.m_w, "left_wheel": s.m_w, "bob": s.m_p}
_SOURCES = (__file__, *source_files(models, equation_compare, model_checks, highprec))
"""Files of the code the audit runs (its disk-cache key)."""


# ------------------------------------------------------------------ evidence for one equation
def _residual_lead_values(eq: PrintedEquation, cp: Counterpart, pt: dict, i: int):
    """Printed and derived value of the equation's lead unknown at sample ``i``."""
    lead = eq.lead
    sub = manifold_subs("residual")
    res_p = sp.sympify(eq.expr)
    coeff = sp.diff(res_p, lead)
    if coeff == 0:
        return None
    # printed value of lead: lead_true - residual / (d residual / d lead)
    one = {q: np.array([pt[q][i]]) for q in pt}
    r = evaluate(res_p, one)[0]
    c = evaluate(coeff, one)[0]
    true = float(pt[lead][i]) if lead in pt else float(evaluate(lead.subs(sub), one)[0])
    return {"unknown": lead.name, "printed": true - r / c, "derived": true}


def _effect_of_body_vector(eq: PrintedEquation, cp: Counterpart, expr=None,
                           corrected: bool = False) -> dict[str, Any]:
    """Does replacing the derived body position/velocity by the printed one change T or V?

    ``expr`` overrides the printed vector (a typo correction); with
    ``corrected`` the sibling wheel's equation is taken with its first
    correction too.
    """
    full = derivation.full_model()
    m_b = BODY_MASS[cp.body]
    vec = sp.Matrix(to_list(eq.expr if expr is None else expr))
    v_der = derivation.full_velocities()[cp.body]
    if cp.kind == "position":
        v_pr = vec.jacobian(sp.Matrix(s.Q_FULL)) * sp.Matrix(s.QD_FULL)
    else:
        v_pr = vec
    half = sp.Rational(1, 2)
    dT = half * m_b * ((v_pr.T * v_pr)[0] - (v_der.T * v_der)[0])
    dT_m = canonical(dT.subs(full.on_manifold()))
    if cp.body in ("right_wheel", "left_wheel"):
        # the two wheels enter T together; judge the pair with the sibling printed equation
        sib = {"2": "3", "3": "2", "6": "7", "7": "6"}[eq.key]
        sib_eq = printed.BY_KEY[sib]
        sib_cp = derived_counterpart(sib)
        sib_expr = (sib_eq.corrections[0].expr if corrected and sib_eq.corrections
                    else sib_eq.expr)
        v_sib = sp.Matrix(to_list(sib_expr))
        if sib_cp.kind == "position":
            v_sib = v_sib.jacobian(sp.Matrix(s.Q_FULL)) * sp.Matrix(s.QD_FULL)
        v_sd = derivation.full_velocities()[sib_cp.body]
        dT = dT + half * m_b * ((v_sib.T * v_sib)[0] - (v_sd.T * v_sd)[0])
        dT_m = canonical(dT.subs(full.on_manifold()))
    dV = sp.Integer(0)
    extra: dict[str, Any] = {}
    if cp.kind == "position" and cp.body == "bob":
        # the paper's potential (13) is built on the printed bob height with its own sign
        # (V = sign * m_p g z_bob); the motion follows from (13), so judge V that way
        z_der = derivation.full_kinematics()["bob"][2]
        sign = paper_potential_sign(vec[2])
        dV_conv = canonical(s.m_p * s.g * (vec[2] - z_der))
        dV = canonical((sign or 1) * s.m_p * s.g * vec[2] - s.m_p * s.g * z_der)
        extra = {"potential_sign_of_(13)": sign,
                 "potential_energy_difference_with_V_=_+m_p_g_z": str(dV_conv),
                 "potential_built_as_in_(13)": sign is not None}
    t_same = is_zero(dT_m)
    v_same = is_constant(dV)
    return {"kinetic_energy_unchanged": t_same, "kinetic_energy_difference": str(dT_m),
            "potential_energy_unchanged": v_same, "potential_energy_difference": str(dV),
            **extra, "changes_motion": not (t_same and v_same)}


def paper_potential_sign(z_bob: sp.Expr, eq13: PrintedEquation = printed.EQ13) -> int | None:
    """The sign ``c`` with which the printed potential (13) uses the bob height ``z_bob``.

    ``c`` in ``{-1, +1}`` such that ``V(13) - c m_p g z_bob`` does not depend on the motion
    (exact test); ``None`` if neither does.
    """
    for c in (-1, 1):
        if is_constant(sp.sympify(eq13.expr) - c * s.m_p * s.g * z_bob):
            return c
    return None


# ------------------------------------------------------------------ one equation
@dataclass(frozen=True)
class CorrectionCheck:
    """One typo hypothesis of a printed equation, compared like the equation itself.

    Attributes
    ----------
    description : str
        The hypothesis (:attr:`models.printed.Correction.description`).
    holds : bool
        The corrected equation is identical to the derivation.
    max_rel_residual : float
    remaining_difference : list of str
        Symbolic difference per component after the correction.
    changes_motion_after_correction : bool or None
        For body vectors that still differ: whether the remaining difference changes
        the kinetic or potential energy (``None`` where not evaluated).
    """

    description: str
    holds: bool
    max_rel_residual: float
    remaining_difference: list[str]
    changes_motion_after_correction: bool | None = None


@dataclass
class EquationAudit:
    """The comparison of one printed equation with its derived counterpart.

    Attributes
    ----------
    equation : PrintedEquation
    counterpart : Counterpart
    comparison : Comparison
        Symbolic and numeric comparison of the equation as printed.
    tolerance : float
        Relative residual that counts as numeric agreement.
    n_samples, seed : int
        Size and seed of the random test points.
    allow_constant : bool
        An additive constant cannot matter (potential, positions).
    dimensions : dict
        The dimension check (``consistent``, ``dimension``, ``inconsistent_terms``; for
        the input map one check per output ``F``, ``tau``).
    effect : dict
        Whether the difference changes the motion (``changes_motion``) and its
        evidence (heading/lateral components, energy differences, ...); empty when
        the equation is identical.
    corrections : list of CorrectionCheck
    witness : dict
        The worst random point: state, accelerations, parameters, printed and derived
        value (and the inputs, lambda and the lead unknown for residual equations).
    witness_residual : WitnessResidual or None
        ``printed - derived`` at the witness in 50-digit arithmetic (only when the
        equation is not symbolically identical).
    """

    equation: PrintedEquation
    counterpart: Counterpart
    comparison: Comparison
    tolerance: float
    n_samples: int
    seed: int
    allow_constant: bool
    dimensions: dict[str, Any]
    effect: dict[str, Any]
    corrections: list[CorrectionCheck]
    witness: dict[str, Any]
    witness_residual: WitnessResidual | None = None

    @property
    def numeric_agreement(self) -> bool:
        """The worst relative residual is within :attr:`tolerance`."""
        return self.comparison.max_rel_residual <= self.tolerance


def _dimensions(eq: PrintedEquation, cp: Counterpart) -> dict[str, Any]:
    """The dimension check of a printed equation (per output for a map, per component)."""
    if eq.form == "map":
        dims = [dimension_check(eq.expr[0], s.DIMENSIONS[s.F]),
                dimension_check(eq.expr[1], s.DIMENSIONS[s.tau])]
        return {"F": dims[0], "tau": dims[1], "consistent": all(d["consistent"] for d in dims)}
    if eq.form == "vector":
        comps = [dimension_check(c) for c in to_list(eq.expr) if c != 0]
        ref = dimension_check(sp.Add(*[c for c in to_list(cp.expr) if c != 0]))
        bad = [b for c in comps for b in c["inconsistent_terms"]]
        bad += [{"component": i, "dimension": c["dimension"], "expected": ref["dimension"]}
                for i, c in enumerate(comps) if c["dimension"] != ref["dimension"]]
        return {"consistent": not bad, "dimension": ref["dimension"],
                "inconsistent_terms": bad}
    expected = None
    if eq.form == "residual" and eq.lead is not None:
        expected = dimension(sp.diff(canonical(cp.expr), eq.lead) * eq.lead)
    return dimension_check(eq.expr, expected)


def _effect(eq: PrintedEquation, cp: Counterpart) -> dict[str, Any]:
    """Does the difference of a (non-identical) printed equation change the motion?"""
    if cp.mode == "vector":
        return _effect_of_body_vector(eq, cp)
    if cp.mode == "residual" and cp.pair is not None:
        other = printed.BY_KEY[cp.pair]
        ocp = derived_counterpart(cp.pair)
        sub = manifold_subs("residual")
        d_self = (sp.sympify(eq.expr) - cp.expr).subs(sub)
        d_other = (sp.sympify(other.expr) - ocp.expr).subs(sub)
        d16, d17 = (d_self, d_other) if eq.key == "16" else (d_other, d_self)
        head = canonical(sp.cos(s.psi) * d16 + sp.sin(s.psi) * d17)
        lat = canonical(-sp.sin(s.psi) * d16 + sp.cos(s.psi) * d17)
        return {"heading_component": str(head), "lateral_component": str(lat),
                "lateral_absorbed_by_lambda": True, "changes_motion": not is_zero(head)}
    if cp.mode == "residual":
        # no constraint force in the equation: any difference on the manifold moves it
        return {"changes_motion": True}
    if cp.mode == "lambda":
        # the lateral constraint force: wrong friction force, not wrong accelerations
        return {"changes_motion": False}
    if cp.mode == "kinetic":
        sub = derivation.full_model().on_manifold()
        dT = canonical((sp.sympify(eq.expr) - cp.expr).subs(sub))
        hess = sp.hessian(dT, s.NU).applyfunc(canonical)
        return {"changes_motion": not is_zero(dT), "constrained_difference": str(dT),
                "mass_matrix_difference_on_(v,psid,thetad)": str(hess.tolist())}
    if cp.mode in ("potential", "constraint"):
        return {"changes_motion": True}
    if cp.mode == "map":
        conds = {}
        for name, a, b in (("F", eq.expr[0], cp.expr[0]), ("tau", eq.expr[1], cp.expr[1])):
            sol = sp.solve(sp.together(a - b), s.R)
            conds[name] = [f"R = {r}" for r in sol] if sol else ["never"]
        return {"changes_motion": True, "printed_map_agrees_only_if": conds}
    return {}


def _witness(eq: PrintedEquation, cp: Counterpart, cmp_: Comparison, pt: dict) -> dict[str, Any]:
    """The worst random point of the comparison, with printed and derived values."""
    i = cmp_.worst_index
    state_syms = [s.x, s.y, s.psi, s.theta, s.v, s.psid, s.thetad]
    witness: dict[str, Any] = {
        "state": state_fields(pt, i, state_syms),
        "accelerations": state_fields(pt, i, [s.vd, s.psidd, s.thetadd]),
        "params": state_fields(pt, i, [s.M, s.m, s.J, s.l, s.g] if cp.mode in
                                ("residual", "lambda") else s.WHEEL_PARAMS + [s.h]),
        "printed_value": cmp_.printed_values.tolist(),
        "derived_value": cmp_.derived_values.tolist(),
    }
    if cp.mode == "residual":
        witness["inputs"] = state_fields(pt, i, [s.F, s.tau])
        witness["lambda"] = float(pt[s.lam][i])
        lead = _residual_lead_values(eq, cp, pt, i)
        if lead:
            witness["lead_unknown"] = lead
    if cp.mode == "map":
        witness["inputs"] = state_fields(pt, i, [s.tau_l, s.tau_r])
    return witness


def audit_equation(eq: PrintedEquation, n_samples: int = AuditSettings.n_samples,
                   seed: int = AuditSettings.seed, tol: float = AuditSettings.tolerance,
                   counterpart: Counterpart | None = None,
                   pt: dict | None = None) -> EquationAudit:
    """Audit one printed equation against its derived counterpart.

    Parameters
    ----------
    eq : PrintedEquation
        The equation as printed (or a mutated copy, in tests).
    n_samples, seed : int
        Number and seed of the random test points.
    tol : float
        Relative residual that counts as numeric agreement.
    counterpart : Counterpart, optional
        Override of the derived counterpart (default :func:`derived_counterpart`).
    pt : dict, optional
        Pre-computed sample points (:func:`sample_points`).

    Returns
    -------
    EquationAudit
        The symbolic difference, the terms only the printed / only the derived form
        has, the worst numeric residual and witness, whether the difference changes
        the motion, the dimension check and the evaluated typo hypotheses.
    """
    cp = counterpart or derived_counterpart(eq.key)
    pt = pt if pt is not None else sample_points(n_samples, seed)
    allow_const = cp.mode in ("potential",) or (cp.mode == "vector" and cp.kind == "position")
    allow_sign = cp.mode == "constraint"

    on_manifold = cp.mode != "vector"

    def run(expr):
        # constant offsets (datum heights, energy zero) cannot matter: compare up to a constant
        return compare(expr, cp, pt, on_manifold=on_manifold, allow_constant=allow_const,
                       allow_sign=allow_sign)

    cmp_ = run(eq.expr)
    hp = None if cmp_.zero else witness_residual(
        eq.expr, cp, cmp_.worst_index, pt, on_manifold, allow_const, allow_sign)
    corrections = []
    for corr in eq.corrections:
        c = run(corr.expr)
        after = None
        if cp.mode == "vector" and not c.zero:
            after = _effect_of_body_vector(eq, cp, expr=corr.expr, corrected=True)[
                "changes_motion"]
        corrections.append(CorrectionCheck(corr.description, c.zero, c.max_rel_residual,
                                           c.difference, after))
    return EquationAudit(
        equation=eq, counterpart=cp, comparison=cmp_, tolerance=tol, n_samples=len(pt[s.x]),
        seed=seed, allow_constant=allow_const, dimensions=_dimensions(eq, cp),
        effect={} if cmp_.zero else _effect(eq, cp), corrections=corrections,
        witness=_witness(eq, cp, cmp_, pt), witness_residual=hp)


# ------------------------------------------------------------------ consistency of the paper
def _exact(value: float) -> sp.Rational:
    """A parameter value as the exact rational of its decimal text (``0.1 -> 1/10``)."""
    return sp.Rational(repr(float(value)))


PAPER_VALUES: dict[sp.Symbol, sp.Rational] = {
    s.M: _exact(PAPER_PARAMS.M), s.m: _exact(PAPER_PARAMS.m), s.J: _exact(PAPER_PARAMS.J),
    s.l: _exact(PAPER_PARAMS.l), s.g: _exact(PAPER_PARAMS.g), s.m_p: _exact(PAPER_PARAMS.m)}
"""The paper's parameters (Section 4) as exact rationals, ``m_p = m``."""


@dataclass(frozen=True)
class Eq22Check:
    """Is the printed (22) the printed (16) cos psi + (17) sin psi?

    Attributes
    ----------
    difference : sympy.Expr
        ``(16) cos psi + (17) sin psi - (22)`` (exact normal form).
    zero : bool
        The difference is identically zero.
    max_abs_difference : float
        Largest ``|difference|`` over the sample points.
    difference_at_paper_parameters : sympy.Expr
        The difference with the paper's parameters :data:`PAPER_VALUES` (exact).
    zero_at_paper_parameters : bool
    witness : dict
        The sample point of the largest difference (state, accelerations, inputs,
        lambda, parameters).
    high_precision : HighPrecisionValue or None
        The difference at the witness in 50 digits (``None`` when identically zero).
    """

    difference: sp.Expr
    zero: bool
    max_abs_difference: float
    difference_at_paper_parameters: sp.Expr = sp.Integer(0)
    zero_at_paper_parameters: bool = True
    witness: dict[str, float] | None = None
    high_precision: HighPrecisionValue | None = None


def eq22_from_16_17(pt: dict, eq16: PrintedEquation = printed.EQ16,
                    eq17: PrintedEquation = printed.EQ17,
                    eq22: PrintedEquation = printed.EQ22) -> Eq22Check:
    """``(16) cos psi + (17) sin psi - (22)`` of the printed equations, exact and at ``pt``.

    The three equations are parameters so that a test can feed mutated ones.
    """
    comb = sp.cos(s.psi) * eq16.expr + sp.sin(s.psi) * eq17.expr
    d = canonical(comb - eq22.expr)
    vals = np.abs(evaluate(d, pt))
    i = int(np.argmax(vals))
    at_paper = canonical(d.subs(PAPER_VALUES))
    point = {q: float(pt[q][i]) for q in d.free_symbols}
    hp = None if is_zero(d) else reevaluate(d, point)
    return Eq22Check(d, is_zero(d), float(vals.max()), at_paper, at_paper == 0,
                     {q.name: v for q, v in sorted(point.items(), key=lambda kv: kv[0].name)},
                     hp)


@dataclass(frozen=True)
class SignConventionCheck:
    """(4), (13) and (20) together: the potential (13) builds on the height (4).

    Attributes
    ----------
    with_printed_sign, with_physical_sign : sympy.Expr
        ``-m_p g z_bob(4) - V_derived`` and ``+m_p g z_bob(4) - V_derived``.
    errors_cancel : bool
        ``with_printed_sign`` is a constant: the potential built as (13) builds it on the
        printed height (4) is the derived potential up to a constant.
    potential_sign_of_13 : int or None
        The sign ``c`` of ``V(13) = c m_p g z_bob(4) + const`` (``None``: neither sign).
    minus_20 : sympy.Expr
        ``-m_p g z_bob(4)`` minus the potential part of the swing-up energy (20)
        (``E`` at ``thetadot = 0``, ``m = m_p``).
    consistent_with_20 : bool
        ``minus_20`` is a constant.
    witness : dict or None
        When not consistent: ``theta`` where the derivative in ``theta`` of the
        offending difference is evaluated, with the paper's parameters.
    high_precision : HighPrecisionValue or None
        That derivative in 50 digits (sense ``"==0"``: a constant has zero derivative).
    """

    with_printed_sign: sp.Expr
    with_physical_sign: sp.Expr
    errors_cancel: bool
    potential_sign_of_13: int | None = -1
    minus_20: sp.Expr = sp.Integer(0)
    consistent_with_20: bool = True
    witness: dict[str, float] | None = None
    high_precision: HighPrecisionValue | None = None

    @property
    def holds(self) -> bool:
        """(13) is built on (4) with ``V = -m_p g z`` and that is both the derived potential
        and the potential of (20), up to constants."""
        return self.errors_cancel and self.consistent_with_20 and self.potential_sign_of_13 == -1


def potential_sign_convention(eq4: PrintedEquation = printed.EQ4,
                              eq13: PrintedEquation = printed.EQ13,
                              law20: PrintedLawEquation = printed.LAW20,
                              witness_theta: float = 1.0) -> SignConventionCheck:
    """Whether ``-m_p g z_bob(4)`` is the derived potential and the potential of (20).

    The bob height (4) has theta = 0 at the bottom in a z-up frame, while (20) has
    theta = 0 upright; (13) writes the potential as ``-m_p g z`` (a z-down frame).
    The printed equations are parameters so that a test can feed mutated ones.
    """
    z4 = eq4.expr[2]
    derived_V = derivation.full_model().V
    wrong = canonical(-s.m_p * s.g * z4 - derived_V)
    right = canonical(s.m_p * s.g * z4 - derived_V)
    sign = paper_potential_sign(z4, eq13)
    pot20 = sp.sympify(law20.expr).subs(s.thetad, 0).subs(s.m, s.m_p)
    m20 = canonical(-s.m_p * s.g * z4 - pot20)
    cancel, with20 = is_constant(wrong), is_constant(m20)
    witness = hp = None
    if not (cancel and with20 and sign == -1):
        bad = wrong if not cancel else (m20 if not with20 else
                                        canonical(sp.sympify(eq13.expr) + s.m_p * s.g * z4))
        slope = sp.diff(bad, s.theta)
        point = {q: float(PAPER_VALUES.get(q, 0.0)) for q in slope.free_symbols}
        point[s.theta] = witness_theta
        point = {q: v for q, v in point.items() if q in slope.free_symbols}
        witness = {q.name: v for q, v in point.items()}
        hp = reevaluate(slope, point)
    return SignConventionCheck(wrong, right, cancel, sign, m20, with20, witness, hp)


# ------------------------------------------------------------------ the whole audit
@dataclass
class AuditStudy:
    """The audited equations, the consistency checks and the model self-checks.

    Parts not run (a subset of equations, or ``self_checks=False``) are ``None``.
    """

    settings: AuditSettings
    equations: list[EquationAudit]
    eq22: Eq22Check | None
    sign_convention: SignConventionCheck | None
    reduction: ReductionCheck | None
    cartpole: CartpoleCheck | None
    energy: EnergyCheck | None
    seconds: float


EQUATION_KEYS: tuple[str, ...] = tuple(e.key for e in printed.ALL)
"""Keys of the printed equations the audit knows, in audit order."""


CACHE_DIR = Path("build") / "audit"
"""On-disk cache of :func:`run_audit`, under the working directory's ``build/``."""


@lru_cache(maxsize=8)
def run_audit(settings: AuditSettings, keys: tuple[str, ...] | None = None,
              self_checks: bool = True) -> AuditStudy:
    """Audit the printed equations (all, or ``keys``) and run the model self-checks.

    Cached by its arguments (the settings are a frozen dataclass), so that the
    report section and the registered claims of one process compute it once, and on disk
    under :data:`CACHE_DIR`, keyed by the arguments, the library versions and the source of
    the code it runs (:mod:`models`, this module, :mod:`~analysis.studies.equation_compare`,
    :mod:`~analysis.studies.model_checks`, :mod:`~analysis.numerics.highprec`): the audit
    does not depend on the robot's parameters (``seconds`` is that of the run that
    computed it).

    Parameters
    ----------
    settings : AuditSettings
        Number and seed of the random points, the tolerance.
    keys : tuple of str, optional
        Equation keys (:data:`EQUATION_KEYS`); ``None`` = all.  The consistency check
        of (22) runs if (22) is audited, the sign-convention check if (4) or (13) is.
    self_checks : bool
        Run the model self-checks (only with ``keys=None``).

    Returns
    -------
    AuditStudy

    Raises
    ------
    ValueError
        For an unknown equation key.
    """
    unknown = sorted(set(keys or ()) - set(EQUATION_KEYS))
    if unknown:
        raise ValueError(f"keys: unknown equation(s) {unknown}; allowed {list(EQUATION_KEYS)}")
    key = content_key((repr(settings), keys, self_checks, sp.__version__, np.__version__,
                       scipy.__version__, casadi.__version__, mpmath.__version__), _SOURCES)
    return pickled(CACHE_DIR / f"audit-{key}.pkl", AuditStudy,
                   lambda: compute_audit(settings, keys, self_checks))


def compute_audit(settings: AuditSettings, keys: tuple[str, ...] | None = None,
                  self_checks: bool = True) -> AuditStudy:
    """:func:`run_audit` computed (``keys`` already checked)."""
    t0 = time.perf_counter()
    pt = sample_points(settings.n_samples, settings.seed)
    out = []
    for eq in printed.ALL:
        if keys is not None and eq.key not in keys:
            continue
        progress(f"[audit] eq. {eq.key}")
        out.append(audit_equation(eq, settings.n_samples, settings.seed, settings.tolerance,
                                  pt=pt))
    eq22 = eq22_from_16_17(pt) if keys is None or "22" in keys else None
    sign = (potential_sign_convention() if keys is None or "4" in keys or "13" in keys
            else None)
    reduction = cartpole = energy = None
    if self_checks and keys is None:
        progress("[audit] reduction, cart-pole limit, energy conservation")
        reduction = reduction_check()
        cartpole = cartpole_check()
        energy = energy_conservation_check()
    return AuditStudy(settings, out, eq22, sign, reduction, cartpole, energy,
                      time.perf_counter() - t0)

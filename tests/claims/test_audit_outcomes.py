"""Two-outcome tests of every ``audit.*`` and ``model.*`` claim through the production code.

Each printed equation is decided as printed (the registered check) and after a mutation
of the printed equation (a ``dataclasses.replace`` of its :class:`PrintedEquation`, fed to
:func:`analysis.studies.audit.audit_equation`), which flips holds <-> fails; the pair
claims get mutated printed equations; the model self-checks a mutated derivation input
(parameter map, cart-pole Lagrangian, a dissipative model) or tolerance.  Every record
must be complete (``problems() == []``).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import pytest
import sympy as sp

from analysis.claims import audit as claims
from analysis.claims.registry import REGISTRY
from analysis.config import load
from analysis.numerics.highprec import reevaluate
from analysis.studies import audit
from analysis.studies import equation_compare as ec
from analysis.studies import model_checks as mc
from models import derivation, dynamics, printed
from models import symbols as s

CONFIG = load()
EQUATION_IDS = {claims.claim_id(e.key) for e in printed.ALL}
COVERED: set[str] = EQUATION_IDS | {
    "audit.eq22_from_16_17", "audit.eq4_eq13_sign_convention",
    "model.reduction", "model.cartpole_limit", "model.energy_conservation",
    # Section 2's statements: two outcomes each in tests/claims/test_section2_claims.py
    "audit.M_total_mass", "audit.dimensions", "audit.lagrange_dalembert"}


@pytest.fixture(scope="module")
def pt():
    return ec.sample_points(20, seed=11)


def _complete(res):
    assert res.problems() == [], (res.id, res.problems())
    return res


def _decide(eq, pt):
    return _complete(claims.decide_equation(audit.audit_equation(eq, pt=pt), CONFIG))


def _disguised(e):
    """``e`` times ``sin^2 psi + cos^2 psi``: the same function in another form (sympy does
    not fold it; dimensionless, so units are kept), which only an identity proof sees as
    equal."""
    e = sp.sympify(e)
    return e if e == 0 else e * (sp.sin(s.psi) ** 2 + sp.cos(s.psi) ** 2)


def _derived(eq):
    """The printed equation replaced by its derived counterpart restated in another form (so
    it must hold, and the comparison has to prove it: not the counterpart compared with
    itself)."""
    d = ec.derived_counterpart(eq.key).expr
    if eq.form == "vector":
        new = sp.Matrix([_disguised(c) for c in d])
    elif eq.form == "map":
        new = tuple(_disguised(c) for c in d)
    else:
        new = _disguised(d)
    assert sp.srepr(new) != sp.srepr(d)
    return dataclasses.replace(eq, expr=new, corrections=())


def _broken(eq):
    """The printed equation with its longest term's sign flipped (so it must fail)."""
    if eq.form == "vector":
        comps = list(eq.expr)
        k = max(range(len(comps)), key=lambda j: len(str(comps[j])))
        comps[k] = comps[k] + s.l * sp.sin(s.theta) * sp.cos(s.psi) if eq.key in (
            "1", "2", "3", "4") else comps[k] + s.l * s.thetad * sp.cos(s.theta)
        return dataclasses.replace(eq, expr=sp.Matrix(comps), corrections=())
    if eq.form == "map":
        return dataclasses.replace(eq, expr=(eq.expr[0], 2 * eq.expr[1]))
    e = sp.expand(eq.expr)
    victim = max(sp.Add.make_args(e), key=lambda t: len(str(t)))
    return dataclasses.replace(eq, expr=e - 2 * victim, corrections=())


def _check(cid: str):
    return _complete(REGISTRY[cid].check(CONFIG, quick=True))


# ------------------------------------------------------------------ printed equations
@pytest.mark.parametrize("key", [e.key for e in printed.ALL])
def test_equation_claim_has_two_outcomes(key, pt):
    eq = printed.BY_KEY[key]
    as_printed = _check(claims.claim_id(key))
    assert as_printed.verdict in ("holds", "fails"), (key, as_printed.summary)
    other = _decide(_broken(eq) if as_printed.verdict == "holds" else _derived(eq), pt)
    assert {as_printed.verdict, other.verdict} == {"holds", "fails"}, (key, other.summary)
    for r in (as_printed, other):
        if r.verdict == "fails":
            assert r.evidence == ["symbolic", "counterexample"]
            assert r.high_precision["digits"] == 50 and r.high_precision["sign_survives"]
            assert r.high_precision["sense"] == "==0"
            assert r.severity and r.numbers["severity_basis"]["rule"]
        else:
            assert r.evidence == ["symbolic"] and r.severity is None


def test_severity_follows_the_computed_effect(pt):
    r = {k: _check(claims.claim_id(k)) for k in ("2", "4", "6", "8", "12", "19", "lambda")}
    assert r["2"].severity == "cosmetic"  # T and V unchanged
    assert r["2"].numbers["effect_on_motion"]["changes_motion"] is False
    assert r["4"].severity == "cosmetic"  # (13) builds V = -m_p g z on it: D9
    assert "does not change the motion" in r["4"].summary
    for k in ("6", "8"):  # dimensionally inconsistent typo; motion-neutral after correction
        assert r[k].severity == "cosmetic"
        assert r[k].numbers["severity_basis"]["changes_motion_as_printed"] is True
        assert r[k].numbers["severity_basis"]["changes_motion_after_typo_correction"] is False
    assert r["12"].severity == r["19"].severity == "changes-the-motion"
    assert r["lambda"].severity == "changes-a-conclusion"
    # a mutated (2) that moves the wheel changes T: the same check says changes-the-motion
    eq2 = printed.EQ2
    moved = dataclasses.replace(eq2, expr=eq2.expr + sp.Matrix([s.d * sp.sin(s.psi), 0, 0]))
    res = _decide(moved, pt)
    assert res.verdict == "fails" and res.severity == "changes-the-motion"
    # a mutated (4) whose height is not what (13) builds on: the motion changes
    eq4 = printed.EQ4
    z = s.l - 2 * s.l * sp.cos(s.theta)
    res = _decide(dataclasses.replace(eq4, expr=sp.Matrix([*eq4.expr[:2], z])), pt)
    assert res.verdict == "fails" and res.severity == "changes-the-motion"


def test_typo_hypothesis_gives_holds_after_correction_with_its_correction(pt):
    eq6 = printed.EQ6
    good = ec.derived_counterpart("6").expr
    typo = dataclasses.replace(eq6, expr=good.subs(s.yd, s.y), corrections=(
        printed.Correction("read 'y' as 'ydot'", good),))
    res = _decide(typo, pt)
    assert res.verdict == "holds-after-correction"
    assert res.correction == {"kind": "typo", "text": "read 'y' as 'ydot'"}
    assert res.severity is None and res.evidence == ["symbolic"]
    assert _decide(dataclasses.replace(typo, corrections=()), pt).verdict == "fails"


def test_a_witness_that_vanishes_in_high_precision_is_inconclusive(pt):
    a = audit.audit_equation(printed.EQ19, pt=pt)
    zero = dataclasses.replace(a.witness_residual, value=reevaluate(sp.Integer(0), {}))
    res = _complete(claims.decide_equation(dataclasses.replace(a, witness_residual=zero),
                                           CONFIG))
    assert res.verdict == "inconclusive" and "50-digit" in res.summary


# ------------------------------------------------------------------ pair claims
def test_eq22_from_16_17_outcomes(pt):
    printed_res = _check("audit.eq22_from_16_17")
    assert printed_res.verdict == "fails" and printed_res.severity == "changes-a-conclusion"
    assert printed_res.numbers["severity_basis"]["zero_at_paper_parameters"] is True
    assert printed_res.high_precision["sign_survives"]
    comb = sp.cos(s.psi) * printed.EQ16.expr + sp.sin(s.psi) * printed.EQ17.expr
    consistent = dataclasses.replace(printed.EQ22, expr=sp.expand(comb))
    res = _complete(claims.decide_eq22(audit.eq22_from_16_17(pt, eq22=consistent), CONFIG))
    assert res.verdict == "holds" and res.evidence == ["symbolic"]
    off = dataclasses.replace(printed.EQ22, expr=printed.EQ22.expr
                              + s.m * s.thetad**2 * sp.sin(s.theta))
    res = _complete(claims.decide_eq22(audit.eq22_from_16_17(pt, eq22=off), CONFIG))
    assert res.verdict == "fails" and res.severity == "changes-the-motion"


def test_sign_convention_outcomes():
    res = _check("audit.eq4_eq13_sign_convention")
    assert res.verdict == "holds" and res.evidence == ["symbolic"]
    assert res.numbers["errors_cancel"] and res.numbers["consistent_with_20"]
    eq13 = printed.EQ13
    plus = dataclasses.replace(eq13, expr=eq13.expr + 2 * s.m_p * s.g * printed.EQ4.expr[2])
    bad = _complete(claims.decide_sign_convention(
        audit.potential_sign_convention(eq13=plus), CONFIG))
    assert bad.verdict == "fails" and bad.severity == "changes-the-motion"
    assert bad.high_precision["sign_survives"] and bad.evidence[-1] == "counterexample"
    law20 = printed.LAW20
    other20 = dataclasses.replace(law20, expr=law20.expr - 2 * s.m * s.g * s.l * sp.cos(s.theta))
    bad = _complete(claims.decide_sign_convention(
        audit.potential_sign_convention(law20=other20), CONFIG))
    assert bad.verdict == "fails" and bad.severity == "changes-a-conclusion"
    z = s.l + s.l * sp.cos(s.theta)  # (4) in the derivation's convention: (13) no longer fits
    eq4 = dataclasses.replace(printed.EQ4, expr=sp.Matrix([*printed.EQ4.expr[:2], z]))
    bad = _complete(claims.decide_sign_convention(audit.potential_sign_convention(eq4=eq4),
                                                  CONFIG))
    assert bad.verdict == "fails" and bad.severity == "changes-the-motion"


# ------------------------------------------------------------------ model self-checks
def test_reduction_outcomes():
    assert _check("model.reduction").verdict == "holds"
    M, J = derivation.wheel_to_reduced_map()
    wrong = mc.reduction_check(n=5, seed=3, parameter_map=(M - 2 * s.J_w1 / s.R**2, J))
    res = _complete(claims.decide_reduction(wrong, CONFIG))
    assert res.verdict == "fails" and res.severity == "changes-the-motion"
    assert res.high_precision["sign_survives"] and "counterexample" in res.evidence
    tight = _complete(claims.decide_reduction(mc.reduction_check(n=5, tolerance=1e-30), CONFIG))
    assert tight.verdict == "inconclusive"  # exact identity, numerics cannot reach 1e-30


def test_cartpole_outcomes():
    assert _check("model.cartpole_limit").verdict == "holds"
    T, V = mc.cartpole_lagrangian()
    res = _complete(claims.decide_cartpole(mc.cartpole_check(n=5, lagrangian=(T, -V)), CONFIG))
    assert res.verdict == "fails" and res.severity == "changes-the-motion"
    assert res.high_precision["sign_survives"]


def test_energy_conservation_outcomes(monkeypatch):
    ok = _complete(claims.decide_energy_conservation(
        mc.energy_conservation_check(t_final=5.0), CONFIG))
    assert ok.verdict == "holds" and ok.evidence == ["simulated"]
    f = dynamics.functions()
    X, U, P = ca.SX.sym("x", 7), ca.SX.sym("u", 2), ca.SX.sym("p", 5)
    friction = ca.vertcat(ca.DM.zeros(6), 0.01 * X[6])
    damped = ca.Function("f_min", [X, U, P], [f.f_min(X, U, P) - friction])
    monkeypatch.setattr(dynamics, "functions", lambda: dataclasses.replace(f, f_min=damped))
    bad = _complete(claims.decide_energy_conservation(
        mc.energy_conservation_check(t_final=5.0), CONFIG))
    assert bad.verdict == "fails" and bad.severity == "changes-the-motion"
    assert bad.witness["drifting_runs"] == ["minimal"]


def test_covered_ids_are_this_sections_claims():
    ids = {c.id for c in REGISTRY.values() if c.section == "audit"}
    assert ids == COVERED

"""The equation-audit claims: the derivation passes against itself, mutations are flagged."""

from __future__ import annotations

import dataclasses

import pytest
import sympy as sp

from analysis.claims import audit as claims
from analysis.claims.registry import REGISTRY
from analysis.config import load
from analysis.config.sections.audit import AuditSettings
from analysis.studies import audit
from analysis.studies import equation_compare as ec
from models import printed
from models import symbols as s
from models.printed import PrintedEquation

CONFIG = load()


@pytest.fixture(scope="module")
def pt():
    return ec.sample_points(30, seed=5)


def _decide(eq: PrintedEquation, pt):
    return claims.decide_equation(audit.audit_equation(eq, pt=pt), CONFIG)


def _self_equation(eq: PrintedEquation) -> PrintedEquation:
    cp = ec.derived_counterpart(eq.key)
    expr = cp.expr
    if isinstance(expr, tuple):
        expr = tuple(expr)
    return dataclasses.replace(eq, expr=expr, corrections=())


@pytest.mark.parametrize("key", [e.key for e in printed.ALL])
def test_derived_equations_pass_against_themselves(key, pt):
    res = _decide(_self_equation(printed.BY_KEY[key]), pt)
    assert res.verdict == "holds", (key, res.summary)
    assert res.numbers["max_relative_residual"] < 1e-9


def _mutate_residual(expr: sp.Expr, which: str) -> sp.Expr:
    terms = list(sp.Add.make_args(sp.expand(expr)))
    victim = max(terms, key=lambda t: len(str(t)))  # a state-dependent term
    if which == "flip":
        return sp.expand(expr) - 2 * victim
    if which == "drop":
        return sp.expand(expr) - victim
    if which == "power":
        return sp.expand(expr) - victim + victim * s.l
    raise ValueError(which)


@pytest.mark.parametrize("key", ["16", "17", "18", "19", "22", "lambda", "12", "13"])
@pytest.mark.parametrize("which", ["flip", "drop", "power"])
def test_mutated_equation_is_flagged(key, which, pt):
    eq = _self_equation(printed.BY_KEY[key])
    bad = dataclasses.replace(eq, expr=_mutate_residual(eq.expr, which))
    res = _decide(bad, pt)
    assert res.verdict == "fails", (key, which, res.summary)
    assert res.differing_terms
    assert res.problems() == [] and res.high_precision["sign_survives"]
    if which == "power":
        assert not res.numbers["dimensions"]["consistent"]


def test_known_findings_of_the_paper(pt):
    r = {k: _decide(printed.BY_KEY[k], pt) for k in
         ("13", "16", "18", "19", "22", "lambda", "input_map", "6")}
    assert r["18"].verdict == "holds"
    assert r["13"].verdict == "holds"  # up to an additive constant
    assert r["19"].verdict == "fails"
    assert [t["term"] for t in r["19"].differing_terms] == ["l*m*psid*v*sin(theta)"]
    assert [t["term"] for t in r["22"].differing_terms] == ["-l*m*psid**2*sin(theta)"]
    assert r["16"].verdict == "fails"
    assert not r["16"].numbers["dimensions"]["consistent"]
    assert r["16"].numbers["effect_on_motion"]["changes_motion"]
    assert r["lambda"].verdict == "fails"
    assert r["lambda"].numbers["effect_on_motion"]["changes_motion"] is False
    assert r["input_map"].verdict == "fails"
    assert r["6"].numbers["corrections"][0]["changes_motion_after_correction"] is False
    w = r["19"].witness
    assert w["lead_unknown"]["printed"] != pytest.approx(w["lead_unknown"]["derived"])


def test_typo_correction_gives_holds_after_correction(pt):
    """A printed equation whose only fault is a listed typo is 'holds-after-correction'."""
    good = ec.derived_counterpart("5").expr
    typo = good.subs(s.yd, s.y)
    eq = PrintedEquation("5", ("5",), "test", "vector", typo, "typo test",
                         corrections=(printed.Correction("y -> ydot", good),))
    res = _decide(eq, pt)
    assert res.verdict == "holds-after-correction"
    assert not res.numbers["dimensions"]["consistent"]
    assert res.correction == {"kind": "typo", "text": "y -> ydot"}
    assert res.problems() == []


def test_deciding_does_not_mutate_the_study(pt):
    a = audit.audit_equation(printed.BY_KEY["19"], pt=pt)
    before = (dict(a.witness), dict(a.effect))
    claims.decide_equation(a, CONFIG)
    assert (a.witness, a.effect) == before


def test_every_audit_claim_is_registered_and_its_check_decides():
    ids = {c.id for c in claims.audit_claims(
        audit.run_audit(AuditSettings(n_samples=10), keys=("4", "22")), CONFIG)}
    assert ids == {"audit.eq4", "audit.eq22", "audit.eq22_from_16_17",
                   "audit.eq4_eq13_sign_convention"}
    for key in [e.key for e in printed.ALL]:
        assert f"audit.eq{key}" in REGISTRY
    for cid in ("model.reduction", "model.cartpole_limit", "model.energy_conservation",
                "audit.eq22_from_16_17", "audit.eq4_eq13_sign_convention"):
        assert REGISTRY[cid].section == "audit"
    res = REGISTRY["audit.eq19"].check(CONFIG, quick=True)
    assert res.verdict == "fails" and res.numbers["n_samples"] == 40
    assert res.reproduce == "python -m analysis audit --json --equation 19"
    assert REGISTRY["audit.eq22_from_16_17"].check(CONFIG).verdict == "fails"


def test_audit_is_cached_on_disk_and_decides_as_a_fresh_one(tmp_path, monkeypatch):
    """``run_audit`` writes its study to disk and reads it back; the claims decided from the
    stored study equal those from a fresh computation (verdict, summary, numbers)."""
    monkeypatch.setattr(audit, "CACHE_DIR", tmp_path)
    st, keys = AuditSettings(n_samples=20), ("19", "22")

    def records(study):
        return [(c.id, c.verdict, c.summary, c.numbers) for c in claims.audit_claims(study, CONFIG)]

    audit.run_audit.cache_clear()
    try:
        first = audit.run_audit(st, keys=keys)  # computed, written
        assert len(list(tmp_path.glob("audit-*.pkl"))) == 1
        audit.run_audit.cache_clear()
        again = audit.run_audit(st, keys=keys)  # read back
        assert again is not first
        fresh = records(audit.compute_audit(st, keys=keys))
        assert records(first) == fresh and records(again) == fresh
        audit.run_audit(AuditSettings(n_samples=21), keys=("19",))  # other settings, other file
        assert len(list(tmp_path.glob("audit-*.pkl"))) == 2
    finally:
        audit.run_audit.cache_clear()

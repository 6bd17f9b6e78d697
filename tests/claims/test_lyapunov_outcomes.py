"""Two outcomes of every ``lyapunov.*`` claim, through the production checks.

Law-dependent claims (``lyapunov.<law>.<key>``) share one check function; it is driven to
two verdicts by the law (printed vs corrected) and, where the law alone does not change
the verdict, by a mutated equation, gain or box.  Law-independent claims are driven by a
mutated printed equation, gain, initial condition or box.  Quick settings throughout.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
import sympy as sp
from config_factory import make_config

from analysis import config as config_mod
from analysis.claims import lyapunov as cl
from analysis.claims.lyapunov import energy as en
from analysis.claims.lyapunov import heading as hd
from analysis.claims.lyapunov.energy import study_context
from analysis.control import laws
from analysis.studies.lyapunov import energy as st
from analysis.studies.lyapunov import heading as sh
from analysis.studies.lyapunov import symbolic as sy
from analysis.studies.lyapunov.context import context
from models import printed as pr
from models import symbols as s

COVERED: set[str] = {
    "lyapunov.eq21", "lyapunov.eq22", "lyapunov.eq23", "lyapunov.eq26", "lyapunov.eq28",
    "lyapunov.eq29", "lyapunov.eq32_33", "lyapunov.eq34_35", "lyapunov.eq36_37",
    "lyapunov.pd_damping", "lyapunov.eq51",
    *(f"lyapunov.{law}.{key}" for law in ("printed", "corrected")
      for key in ("eq25", "eq30", "eq27", "eq29_lasalle", "eq38", "eq39", "eq43_46",
                  "trajectory")),
}


@pytest.fixture(scope="module")
def cfg():
    return config_mod.load(None)


def _complete(r):
    assert r.problems() == [], (r.id, r.problems())
    return r


def _ctx(cfg, law="printed"):
    return study_context(cfg, law, quick=True)


def _flipped_gain(cfg, law: str, index: int):
    """The quick context of ``law`` with gain ``index`` of (k_E, k_p, k_v, k_psi, k_psidot)
    negated (a gain the config refuses)."""
    ctx = _ctx(cfg, law)
    k = ctx.k.copy()
    k[index] = -k[index]
    return context(cfg, law, ctx.st, k=k)


# --------------------------------------------------------------------------- law-independent
def test_eq21_proved_and_a_mutated_21_fails(cfg):
    r = _complete(cl.check("eq21", cfg, quick=True))
    assert r.verdict == "holds" and r.evidence == ["symbolic"] and "proved" in r.summary
    ctx = _ctx(cfg)
    bad = sy.EQ21 + 2 * s.m * s.g * s.l * sp.sin(s.theta) * s.thetad   # gravity sign flipped
    rb = _complete(en.decide_eq21(ctx, st.study_eq21(ctx), sy.eq21(bad)))
    assert rb.verdict == "fails" and rb.high_precision["sign_survives"]
    assert rb.severity in ("changes-the-motion", "changes-a-conclusion")


def test_eq22_derivation_step_fails_and_holds_for_the_sign_flipped_23(cfg):
    r = _complete(cl.check("eq22", cfg, quick=True))
    assert r.verdict == "fails" and r.numbers["sign_flipped_step"]["proved"]
    assert r.numbers["step_uses_22"] is False and r.high_precision["sign_survives"]
    assert abs(float(r.high_precision["value"])) > 1e-3
    ctx = _ctx(cfg)
    rm = _complete(en.decide_eq22(ctx, st.study_eq22(ctx),
                                  sy.eq22_derivation(pr.EQ18.expr, -pr.LAW23.expr)))
    assert rm.verdict == "holds"


def test_eq23_fails_and_holds_for_the_sign_flipped_form(cfg):
    r = _complete(cl.check("eq23", cfg, quick=True))
    assert r.verdict == "fails" and r.severity == "changes-the-motion"
    assert r.numbers["severity_basis"]["E_moves_away_from_0"] is True
    ctx = _ctx(cfg)
    rm = _complete(en.decide_eq23(ctx, st.study_eq23(ctx), sy.eq23(-pr.LAW23.expr)))
    assert rm.verdict == "holds" and "proved" in rm.summary


def test_eq26_exact_zero_off_upright_or_inconclusive(cfg):
    r = _complete(cl.check("eq26", cfg, quick=True))
    assert r.verdict == "fails" and r.numbers["exact_zero"]
    ctx = _ctx(cfg)
    V = pr.LAW26.expr + sp.Rational(1, 2) * s.theta**2
    rm = _complete(en.decide_eq26(ctx, st.study_eq26(ctx, V)))
    assert rm.verdict == "inconclusive"


def test_eq28_initial_condition_outside_and_inside_D(cfg):
    r = _complete(cl.check("eq28", cfg, quick=True))
    assert r.verdict == "fails" and set(r.numbers["swing_up_runs"]) == {"printed", "corrected"}
    run = r.numbers["swing_up_runs"]["corrected"]
    assert abs(run["E_end"]) < 0.1 * abs(run["E0"])
    r2 = _complete(cl.check("eq28", make_config(initial_state={"thetadot": 0.5}), quick=True))
    assert r2.verdict == "holds"


def test_eq29_fails_exactly_and_holds_for_the_corrected_sets(cfg):
    r = _complete(cl.check("eq29", cfg, quick=True))
    assert r.verdict == "fails" and r.numbers["S_not_subset_of_D"]
    assert r.numbers["zeros_of_VE_dot_outside_S"][0]["E"] == "0"
    ctx = _ctx(cfg)
    rm = _complete(en.decide_eq29(ctx, st.study_eq29(ctx, S=pr.STAB29.corrections[0].expr,
                                                     D=sp.true)))
    assert rm.verdict == "holds" and rm.evidence == ["sampled"]


def test_eq32_33_proved_and_a_mutated_32_fails(cfg):
    r = _complete(cl.check("eq32_33", cfg, quick=True))
    assert r.verdict == "holds" and r.numbers["identity_33"]["proved"]
    ctx = _ctx(cfg)
    bad = (s.x * s.yd + s.y * s.xd) / (s.x**2 + s.y**2)
    rm = _complete(hd.decide_eq32_33(ctx, sh.study_eq32_33(ctx), sy.eq32_33(bad)))
    assert rm.verdict == "fails" and rm.high_precision["sign_survives"]


def test_eq34_35_three_outcomes(cfg):
    r = _complete(cl.check("eq34_35", cfg, quick=True))
    assert r.verdict == "holds-after-correction" and r.correction["kind"] == "typo"
    r2 = _complete(cl.check("eq34_35", make_config(lyapunov={"box_x": [1.0, 30.0]}), quick=True))
    assert r2.verdict == "holds"
    ctx = _ctx(cfg)
    bad = s.psid + pr.psi_d_dot_s
    rm = _complete(hd.decide_eq34_35(ctx, sh.study_eq34_35(ctx), sy.eq35(bad)))
    assert rm.verdict == "fails"


def test_eq36_37_corrected_V_and_unit_gain(cfg):
    r = _complete(cl.check("eq36_37", cfg, quick=True))
    assert r.verdict == "holds-after-correction"
    assert r.correction["kind"] == "typo"  # the weight of the rate term (typo level)
    r2 = _complete(cl.check("eq36_37", make_config(gains={"k_psidot": 1.0}), quick=True))
    assert r2.verdict == "holds"


def test_pd_damping_exact_and_a_critical_gain(cfg):
    r = _complete(cl.check("pd_damping", cfg, quick=True))
    assert r.verdict == "fails" and r.severity == "changes-the-motion"
    kv = 2 * math.sqrt(0.8 * 1.1) + 1e-9
    damped = cl.check("pd_damping", make_config(gains={"k_v": kv}), quick=True)
    assert _complete(damped).verdict == "holds"


def test_eq51_fails_validated_and_holds_for_the_equation_that_follows(cfg):
    r = _complete(cl.check("eq51", cfg, quick=True))
    assert r.verdict == "fails" and r.law is None and r.high_precision["sign_survives"]
    ctx = _ctx(cfg)
    rm = _complete(hd.decide_eq51(ctx, sh.study_eq51(ctx, pr.EQ51.corrections[1].expr)))
    assert rm.verdict == "holds"


# --------------------------------------------------------------------------- law-dependent
@pytest.mark.parametrize("key,printed,corrected", [
    ("eq25", "fails", "holds-after-correction"),
    ("eq30", "fails", "holds-after-correction"),
    ("eq27", "fails", "holds-after-correction"),
    ("eq29_lasalle", "fails", "holds-after-correction"),
])
def test_energy_claims_by_law(cfg, key, printed, corrected):
    rp = _complete(cl.check(key, cfg, "printed", quick=True))
    rc = _complete(cl.check(key, cfg, "corrected", quick=True))
    assert (rp.verdict, rc.verdict) == (printed, corrected)
    assert rp.id == f"lyapunov.printed.{key}" and rc.id == f"lyapunov.corrected.{key}"
    assert rp.high_precision["sign_survives"]


def test_eq27_corrected_is_restricted_and_a_negative_k_E_fails(cfg):
    rc = _complete(cl.check("eq27", cfg, "corrected", quick=True))
    assert rc.correction["kind"] == "law change" and "k_p = k_v = 0" in rc.correction["text"]
    assert rc.numbers["with_pd_terms"]["verdict"] == "fails"
    assert rc.numbers["with_pd_terms_high_precision"]["sign_survives"]
    # a mutated gain (k_E < 0, which the config refuses): the same decision fails
    bad = _flipped_gain(cfg, "corrected", 0)
    rn = _complete(en.decide_eq27(bad, st.study_eq27(bad), sy.eq27("corrected")))
    assert rn.verdict == "fails" and rn.severity == "changes-a-conclusion"


@pytest.mark.slow
@pytest.mark.parametrize("key", ["eq38", "eq39"])
def test_heading_claims_by_law(cfg, key):
    rp = _complete(cl.check(key, cfg, "printed", quick=True))
    rc = _complete(cl.check(key, cfg, "corrected", quick=True))
    assert rp.verdict == "fails" and rc.verdict == "holds-after-correction"
    assert rp.high_precision["sign_survives"] and rc.numbers["violation_fraction"] == 0.0
    assert "proved" in rc.summary


@pytest.mark.parametrize("law", ["printed", "corrected"])
def test_eq43_46_fails_on_psi_d_ddot_and_holds_without_it(cfg, law):
    """The algebra on the ray is exact, but (46) does not give psi_d ddot = 0 (the witness
    prose.s5_heading_tends_to_constant fails on): fails; without that witness, holds."""
    r = _complete(cl.check("eq43_46", cfg, law, quick=True))
    assert r.verdict == "fails" and all(i["proved"] for i in r.numbers["identities"].values())
    assert r.numbers["max_psi_d_ddot_off_ray"] > r.numbers["tolerance"]
    assert "D-psi-d-ddot-46" in r.defects
    ctx = _ctx(cfg, law)
    study = sh.study_eq43_46(ctx)
    rh = _complete(hd.decide_eq43_46(ctx, dataclasses.replace(study,
                                                              max_psi_d_ddot_off_ray=0.0)))
    assert rh.verdict == "holds"
    bad = {"46": s.xd * s.y + s.yd * s.x}
    rm = _complete(hd.decide_eq43_46(ctx, sh.study_eq43_46(ctx, bad)))
    assert rm.verdict == "fails" and rm.high_precision["sign_survives"]


@pytest.mark.parametrize("law", ["printed", "corrected"])
def test_trajectory_holds_or_inconclusive_without_a_run(cfg, law):
    r = _complete(cl.check("trajectory", cfg, law, quick=True))
    assert r.verdict == "holds"
    rn = _complete(hd.decide_trajectory(_ctx(cfg, law), None))
    assert rn.verdict == "inconclusive" and rn.id == f"lyapunov.{law}.trajectory"


def test_covered_is_the_topic():
    assert COVERED == set(cl.claim_ids())


def test_empty_lasalle_sets_are_inconclusive(cfg):
    ctx = _ctx(cfg, "corrected")
    res = st.study_eq29_lasalle(ctx)
    r = _complete(en.decide_eq29_lasalle(ctx, dataclasses.replace(res, stayed_abs_E=[]),
                                         sy.eq27("corrected")))
    assert r.verdict == "inconclusive" and "not observed" in r.summary


@pytest.mark.slow
def test_empty_heading_set_is_inconclusive(cfg):
    ctx = _ctx(cfg, "corrected")
    res = sh.study_eq39(ctx)
    empty = dataclasses.replace(res.on_vdot_zero, n_on_set=0, records=[])
    r = _complete(hd.decide_eq39(ctx, dataclasses.replace(res, on_vdot_zero=empty,
                                                          zeros_outside_S1=[]),
                                 sy.eq38_unit("corrected")))
    assert r.verdict == "inconclusive" and "Inconclusive" in r.summary


# --------------------------------------------------------------------------- own second outcomes
# Each law-dependent claim below reaches a second verdict under its own id (its sibling of
# the other law is a different claim); the mutation is of the printed equation or law the
# claim is about, or of a gain the config refuses.
def test_printed_eq25_holds_when_25_is_the_printed_laws_own_rate(cfg):
    ctx = _ctx(cfg, "printed")
    own_rate = sy.no_pd(sy.energy_rate(sy.closed_loop("printed")))
    r = _complete(en.decide_eq25(ctx, st.study_eq25(ctx), sy.eq25("printed", own_rate)))
    assert r.id == "lyapunov.printed.eq25" and r.verdict == "holds"
    assert r.numbers["identity_25"]["proved"] and r.severity is None


def test_corrected_eq25_fails_for_a_sign_flipped_25(cfg):
    ctx = _ctx(cfg, "corrected")
    r = _complete(en.decide_eq25(ctx, st.study_eq25(ctx), sy.eq25("corrected", -pr.LAW25.expr)))
    assert r.id == "lyapunov.corrected.eq25" and r.verdict == "fails"
    assert r.high_precision["sign_survives"] and not r.numbers["identity_25"]["proved"]


@pytest.mark.slow
@pytest.mark.parametrize("law,sign,verdict", [("printed", -1, "holds"), ("corrected", 1, "fails")])
def test_eq30_with_the_centripetal_force_moved_in_nu_1(cfg, law, sign, verdict):
    """nu_1 of (30) shifted by sign * m l psidot^2 sin theta, the bob's centripetal force that
    (22) omits: the printed law with the force taken out realises a_d exactly (proved); the
    corrected law with it put in does not (a 50-digit counterexample)."""
    ctx = _ctx(cfg, law)
    shift = sign * s.m * s.l * s.psid**2 * sp.sin(s.theta)
    records = tuple(dataclasses.replace(r, expr=r.expr + shift) if r.defines == pr.nu_1_s
                    else r for r in laws.law_records(law))
    loop = sy.closed_loop_of(law, records)
    ident = sy.identity(f"vdot - a_d ({law} law, nu_1 shifted)", sy.no_pd(loop.vd - loop.a_d))
    r = _complete(en.decide_eq30(ctx, st.study_eq30(ctx), ident))
    assert r.id == f"lyapunov.{law}.eq30" and r.verdict == verdict
    assert ident.proved is (verdict == "holds")
    if verdict == "fails":
        assert r.high_precision["sign_survives"]


def test_printed_eq27_is_inconclusive_when_its_witness_does_not_survive(cfg):
    """The worst sampled state moved to thetadot = 0, where V_E dot = E Edot is exactly 0:
    the double-precision violation is not confirmed in 50 digits."""
    ctx = _ctx(cfg, "printed")
    res = st.study_eq27(ctx)
    at_rest = dict(res.sign.counterexample, thetad=0.0)
    moved = dataclasses.replace(res, sign=dataclasses.replace(res.sign, counterexample=at_rest))
    r = _complete(en.decide_eq27(ctx, moved, sy.eq27("printed")))
    assert _complete(en.decide_eq27(ctx, res, sy.eq27("printed"))).verdict == "fails"
    assert r.id == "lyapunov.printed.eq27" and r.verdict == "inconclusive"
    assert r.high_precision["value"] == "0.0" and not r.high_precision["sign_survives"]


@pytest.mark.slow
def test_corrected_eq38_fails_for_a_negative_k_psidot(cfg):
    """k_psidot < 0 (which the config refuses): V_psi dot = -k_psidot e_psidot^2 > 0."""
    bad = _flipped_gain(cfg, "corrected", 4)
    r = _complete(hd.decide_eq38(bad, sh.study_eq38(bad), sy.eq38_unit("corrected")))
    assert r.id == "lyapunov.corrected.eq38" and r.verdict == "fails"
    assert r.high_precision["sign_survives"] and r.severity == "changes-a-conclusion"

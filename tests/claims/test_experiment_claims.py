"""Claims of the "simulate" section: robust decisions and the registered checks
(:mod:`analysis.claims.simulate`)."""

from __future__ import annotations

from config_factory import make_config

from analysis import config as config_mod
from analysis.claims import registry
from analysis.claims import simulate as claims_ex
from analysis.simulation import outcome
from analysis.studies.simulate import robust_run

PAPER = config_mod.load()
NO_PD = {"k_p": 0.0, "k_v": 0.0}


def test_robust_decision_is_inconclusive_when_the_runs_disagree():
    cfg = make_config(gains={"k_E": 0.0, **NO_PD})
    rr = robust_run(cfg, "coast", "corrected", t_final=2.0)
    assert rr.consistent
    d, per = claims_ex.robust_decision("bounded", rr)
    assert d.verdict == "holds" and set(per.values()) == {"holds"}
    # the tight run ends at a bound, confirmed as an escape: the runs disagree
    mags = dict.fromkeys(("x", "y", "v", "psid", "thetad", "F", "tau"), 1.0)
    esc = outcome.escape_record(True, 1.0, 1.001, mags, {**mags, "v": 1e4}, {
        **mags, "v": 100.0}, "bound")
    rr.assessments["tight"].outcome = outcome.classify(
        "bound", 1.0, speed=1.0, rest_tol=0.05, continue_past=lambda: esc)
    d, per = claims_ex.robust_decision("bounded", rr)
    assert d.verdict == "inconclusive" and per["tight"] == "fails"
    assert "disagree" in d.reason


def test_registered_checks_run():
    c = registry.REGISTRY["simulate.law_change.tau.coupling"].check(config=PAPER)
    assert c.verdict == "holds" and c.numbers["n_states"] == 200
    assert c.evidence == ["symbolic", "sampled"] and c.problems() == []
    c = registry.REGISTRY["simulate.section4.corrected.bounded"].check(config=PAPER, quick=True)
    assert c.verdict == "fails" and c.numbers["status"] == "diverged"
    assert c.severity == "changes-the-motion" and c.problems() == []
    assert c.reproduce == "python -m analysis simulate --law corrected --json"


def test_every_section_claim_is_registered():
    ids = {c.id for c in registry.claims("simulate")}
    assert len(ids) == 2 * len(claims_ex.RUN_KINDS) + 4 + len(claims_ex.LAW_CHANGE_CLAIMS)
    for law in ("printed", "corrected"):
        for kind in claims_ex.RUN_KINDS:
            assert f"simulate.section4.{law}.{kind}" in ids
        assert f"simulate.swing_up_only.{law}.energy" in ids
        assert f"simulate.critically_damped.{law}.task" in ids
    # statements judged elsewhere are not registered here (duplicates D3, D5, D6, D8)
    for gone in ("simulate.pd_gains.damping", "simulate.law_change.V_psi.weight",
                 "simulate.law_change.Edot.factor_E", "simulate.section4.printed.well_posed"):
        assert gone not in ids

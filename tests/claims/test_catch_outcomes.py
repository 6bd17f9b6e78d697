"""Every catch-phase claim (``lqr.*``, ``roa.*``) driven to two outcomes by the production checks.

Mutations: the LQR gain (sign flipped; pendulum feedback removed), the plant (a holonomic
robot with a sideways actuator), the hybrid switch levels and the swing-up law.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from config_factory import make_config
from scipy.linalg import solve_continuous_are

from analysis import config as config_mod
from analysis.claims import lqr as catch_claims
from analysis.claims import roa as roa_claims
from analysis.claims.registry import REGISTRY
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.roa import ROASettings
from analysis.control import linearize as lin_mod
from analysis.control.lqr import cached_design
from analysis.studies import lqr as catch
from analysis.studies import roa
from analysis.studies.roa import loop as roa_loop
from analysis.studies.roa import slices as roa_slices
from analysis.studies.simulate import critical_gains

PAPER = config_mod.load()

COVERED: set[str] = {"lqr.linear_catch", "roa.catch_region", "roa.catch_robustness",
                     "roa.hybrid.section4", "roa.hybrid.critically_damped"}


# ------------------------------------------------------------------ lqr.linear_catch
@pytest.fixture(scope="module")
def lqr_analysis():
    return catch.analyse(PAPER)


def test_linear_catch_paper_fails_with_a_remedy(lqr_analysis):
    """Only a narrower scope (6 of 7 coordinates) holds: a fails whose remedy is the
    restricted catch (the correction rule), with its root defect."""
    r = catch_claims.decide_linear_catch(lqr_analysis, PAPER)
    assert r.verdict == "fails" and r.problems() == [] and r.correction is None
    assert r.remedy["kind"] == "restricted claim" and r.remedy["record"] == "roa.catch_region"
    assert r.defects == ["D-no-catch"] and r.evidence == ["certificate"]
    assert r.numbers["lyapunov_certificate"]["ok"]


def test_linear_catch_fails_with_a_flipped_gain(lqr_analysis):
    an = lqr_analysis
    bad = dataclasses.replace(an, design=dataclasses.replace(an.design, K=-an.design.K))
    r = catch_claims.decide_linear_catch(bad, PAPER)
    assert r.verdict == "fails" and r.severity == "changes-the-motion"
    assert r.numbers["severity_basis"]["max_real_closed_loop"] > 0
    assert r.evidence == ["counterexample"] and r.problems() == []


def test_linear_catch_holds_for_a_fully_controllable_plant(lqr_analysis):
    # a holonomic robot: a sideways actuator makes the linearisation fully controllable, and
    # a full-state LQR on it stabilises the point (the claim as stated holds)
    an = lqr_analysis
    lin = an.lin
    side = np.zeros((lin.A.shape[0], 1))
    side[:2, 0] = lin_mod.lateral_direction(an.settings.heading)[:2]
    B2 = np.hstack([lin.B, side])
    ctrb = lin_mod.controllability(lin.A, B2)
    assert ctrb.rank == lin.A.shape[0]
    P = solve_continuous_are(lin.A, B2, np.eye(7), np.eye(3))
    K7 = np.linalg.solve(np.eye(3), B2.T @ P)
    heads = [dataclasses.replace(h, rank=ctrb.rank) for h in an.headings]
    mutated = dataclasses.replace(an, lin=dataclasses.replace(lin, B=B2), ctrb=ctrb, K7=K7,
                                  headings=heads, uncontrollable_directions=[])
    r = catch_claims.decide_linear_catch(mutated, PAPER)
    assert r.verdict == "holds" and r.numbers["fully_controllable"]
    assert r.problems() == [] and r.evidence == ["certificate"]


# ------------------------------------------------------------------ roa.catch_region
def _roa_analysis(mutate_gain: bool) -> roa.ROAAnalysis:
    st = ROASettings.from_config(PAPER, quick=True)
    dsg = cached_design(PAPER.params, LQRSettings.from_config(PAPER))
    subs = roa_loop.subsystems(dsg)
    if mutate_gain:  # no feedback of the pendulum angle and rate: the catch cannot work
        K = dsg.K.copy()
        K[:, [2, 5]] = 0.0
        subs = {k: dataclasses.replace(s, K=K) for k, s in subs.items()}
    fw = roa.analyse_subsystem(subs["forward"], PAPER.params, st, certify=False)
    co = roa.analyse_subsystem(subs["coupled"], PAPER.params, st, certify=False)
    return roa.ROAAnalysis(st, dsg, fw, co, {}, 0.0)


def test_catch_region_holds_for_the_paper_catch():
    r = roa_claims.decide_catch_region(_roa_analysis(False), PAPER)
    assert r.verdict == "holds" and r.problems() == []
    assert "certificate" in r.evidence and r.numbers["linear_certificate"]["ok"]
    assert r.numbers["rho_certified"] is None  # no SOS level asked for: "no certificate"
    assert "no certificate" in r.numbers["certificate"]


def test_catch_region_fails_without_pendulum_feedback():
    r = roa_claims.decide_catch_region(_roa_analysis(True), PAPER)
    assert r.verdict == "fails" and r.severity == "changes-the-motion"
    assert r.numbers["linear_max_real"] > 0 and r.numbers["rho_simulated"] == 0
    assert r.evidence == ["counterexample", "simulated"] and r.problems() == []
    assert r.witness is not None and "V0" in r.witness


def test_catch_region_inconclusive_when_a_certified_slice_state_does_not_converge():
    """A slice whose 'certified' level is 10 x too large: simulated states of that set do
    not converge, so certificate and simulated basin disagree (inconclusive, with where)."""
    an = _roa_analysis(False)
    fw = an.forward
    good = roa_slices.slice_check(fw.sub, PAPER.params, ("theta", "thetad"), 0.5 * fw.sampled.rho,
                                  fw.sampled.rho, 11, an.settings.t_sim)
    r = roa_claims.decide_catch_region(dataclasses.replace(an, slices=[good]), PAPER)
    assert r.verdict == "holds" and r.numbers["slice_certified_diverged"] == 0
    bad = roa_slices.slice_check(fw.sub, PAPER.params, ("theta", "thetad"), 10 * fw.sampled.rho,
                                 fw.sampled.rho, 11, an.settings.t_sim)
    r = roa_claims.decide_catch_region(dataclasses.replace(an, slices=[bad]), PAPER)
    assert r.verdict == "inconclusive" and r.problems() == []
    assert "simulated basin disagree" in r.summary and r.numbers["slice_certified_diverged"] > 0


# ------------------------------------------------------------------ roa.catch_robustness
def test_catch_robustness_holds_on_a_tiny_box_and_fails_on_a_huge_one():
    r = REGISTRY[roa_claims.ROBUST_ID].check(
        make_config(roa={"robust_box": 0.002, "robust_scalings": [0.001]}), quick=True)
    assert r.verdict == "holds" and r.evidence == ["sampled"] and r.problems() == []
    assert r.numbers["largest_clean_box"] == 0.002 and r.kind == "suite-check"
    assert "not a proof" in r.summary
    r2 = REGISTRY[roa_claims.ROBUST_ID].check(
        make_config(roa={"robust_box": 0.6, "robust_scalings": [0.6]}), quick=True)
    assert r2.verdict == "fails" and r2.severity == "changes-a-conclusion"
    assert r2.evidence == ["counterexample", "sampled"] and r2.problems() == []
    assert r2.witness["Vdot"] >= 0 and r2.witness["V"] <= r2.numbers["rho"]
    assert r2.numbers["largest_clean_box"] == 0.0
    assert r2.reproduce.startswith("python -m analysis roa")


def test_catch_robustness_inconclusive_without_a_coupled_certificate():
    r = roa_claims.decide_catch_robustness({}, PAPER, 0.1)
    assert r.verdict == "inconclusive" and "No coupled certificate" in r.summary
    assert r.problems() == []


# ------------------------------------------------------------------ hybrid claims
LEVELS = {"rho_in": 0.4, "rho_out": 0.8}  # configured: no SOS solve in these tests


def test_hybrid_section4_paper_gains_escape_and_damped_gains_hold():
    """With the paper's gains the hybrid never switches and its run escapes in finite time
    (a bound at t = 3.23 s, confirmed past the stop): a decided failure; with critically
    damped gains it holds."""
    r = REGISTRY[roa_claims.SECTION4_ID].check(make_config(hybrid=LEVELS), quick=True)
    assert r.verdict == "fails" and "escapes in finite time" in r.summary
    assert "counterexample" in r.evidence and r.problems() == []
    run = r.numbers["run"][0]
    assert run["outcome"] == "escaped" and run["escape"]["confirmed"]
    assert r.numbers["severity_basis"]["run_outcome"] == "escaped"
    kv = critical_gains(PAPER)["k_v"]
    r2 = REGISTRY[roa_claims.SECTION4_ID].check(make_config(hybrid=LEVELS, gains={"k_v": kv}),
                                                quick=True)
    assert r2.verdict == "holds" and r2.evidence == ["simulated"] and r2.problems() == []


def test_hybrid_section4_numerical_stop_is_inconclusive():
    """A run classified as a numerical stop (here: the paper-gains run with its outcome
    replaced) decides nothing: inconclusive, with the reason."""
    import copy

    runs = roa_claims._runs(make_config(hybrid=LEVELS), True)
    runs = copy.deepcopy(runs)
    for r in runs:
        r.outcome["run"]["outcome"] = "numerical"
        r.outcome["run"]["message"] = "stopped at t = 3.2 s for a numerical reason (probe)"
    r = roa_claims.decide_hybrid_section4(runs, PAPER)
    assert r.verdict == "inconclusive" and "numerical reason" in r.summary
    assert r.problems() == []


def test_hybrid_section4_fails_when_the_run_ends_before_the_catch():
    # a horizon of 2 s: the run completes without a catch, not upright at the origin
    cfg = make_config(hybrid=LEVELS, simulation={"t_final": 2.0})
    r = REGISTRY[roa_claims.SECTION4_ID].check(cfg, quick=True)
    assert r.verdict == "fails" and r.severity == "changes-the-motion"
    assert "severity_basis" in r.numbers and r.problems() == []


def test_hybrid_critically_damped_holds_and_escapes_with_the_printed_law():
    r = REGISTRY[roa_claims.DAMPED_ID].check(make_config(hybrid=LEVELS), quick=True)
    assert r.verdict == "holds" and r.problems() == []
    r2 = REGISTRY[roa_claims.DAMPED_ID].check(
        make_config(hybrid=LEVELS | {"law": "printed"}), quick=True)
    # the printed swing-up diverges (a [simulate] bound at t = 9.2 s) and the continuation
    # past the stop confirms the escape: a decided failure
    assert r2.verdict == "fails" and "escapes in finite time" in r2.summary
    assert r2.numbers["run"][0]["outcome"] == "escaped" and r2.problems() == []


def test_a_study_that_raised_makes_every_roa_claim_inconclusive_with_the_reason():
    """The decide functions take the failure in place of the study and give the reason."""
    err = np.linalg.LinAlgError("Factor is exactly singular")
    recs = roa_claims.undecided(config_mod.load(), err)
    assert {r.id for r in recs} == {roa_claims.CATCH_REGION_ID, roa_claims.ROBUST_ID,
                                    roa_claims.SECTION4_ID, roa_claims.DAMPED_ID}
    for r in recs:
        assert r.verdict == "inconclusive" and r.problems() == []
        assert "Factor is exactly singular" in r.summary
        assert r.numbers["error"].startswith("LinAlgError")

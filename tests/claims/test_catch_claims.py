"""Verdict logic of the catch-phase claims (``lqr.*``, ``roa.*``): registry, mutations."""

from __future__ import annotations

import dataclasses

import numpy as np

from analysis import config as config_mod
from analysis.claims import lqr as catch_claims
from analysis.claims import roa as roa_claims
from analysis.claims.registry import REGISTRY
from analysis.control.hybrid import Levels
from analysis.studies import lqr as catch
from analysis.studies.roa import HybridRun

PAPER = config_mod.load()


def test_catch_claims_are_registered():
    assert REGISTRY["lqr.linear_catch"].section == "lqr"
    for cid in ("roa.catch_region", "roa.catch_robustness", "roa.hybrid.section4",
                "roa.hybrid.critically_damped"):
        assert REGISTRY[cid].section == "roa"
    assert REGISTRY["lqr.linear_catch"].equations == ("16", "17", "18", "19")


def test_linear_catch_registry_check_equals_the_decision():
    an = catch.analyse(PAPER)
    a = REGISTRY["lqr.linear_catch"].check(PAPER).to_json()
    b = catch_claims.decide_linear_catch(an, PAPER).to_json()
    assert a == b and a["verdict"] == "fails" and a["remedy"]["kind"] == "restricted claim"


def test_linear_catch_mutations():
    an = catch.analyse(PAPER)
    # an unstable closed loop (the gain's sign flipped): fails, with a severity
    bad = dataclasses.replace(an.design, K=-an.design.K)
    r = catch_claims.decide_linear_catch(dataclasses.replace(an, design=bad), PAPER)
    assert r.verdict == "fails" and r.severity == "changes-the-motion" and r.problems() == []
    # an uncontrollable direction that is not the sideways one: inconclusive
    d0 = an.uncontrollable_directions[0]
    tilted = dataclasses.replace(d0, lateral_alignment=0.9)
    r = catch_claims.decide_linear_catch(dataclasses.replace(an, uncontrollable_directions=[
        tilted]), PAPER)
    assert r.verdict == "inconclusive"


class _Result:
    def __init__(self, law: str, k_v: float) -> None:
        self.levels = Levels(0.1, 0.2, "test")
        self.law = law
        self.gains = {"k_v": k_v}


def _run(outcome: str) -> dict:
    return {"outcome": outcome, "message": f"run outcome {outcome}"}


def _outcome(ok: bool, status: str = "completed") -> dict:
    return {"status": status, "t_end": 5.0, "switch_time": 1.0 if ok else None,
            "n_switches": int(ok), "sideways_offset": 0.0, "final_distance_to_origin": 0.0,
            "final_heading": 0.0, "peak_tau_l": {"abs": 1.0}, "peak_tau_r": {"abs": 1.0},
            "ends_upright_at_origin": ok, "final_state": {}, "message": "m",
            "run": _run("horizon")}


def test_hybrid_verdicts_follow_the_runs():
    runs = [HybridRun("corrected swing-up, paper gains", "paper", _Result("corrected", 0.5),
                      _outcome(False)),
            HybridRun("corrected swing-up, damped", "damped", _Result("corrected", 1.9),
                      _outcome(True))]
    s4 = roa_claims.decide_hybrid_section4(runs, PAPER)
    dm = roa_claims.decide_hybrid_critically_damped(runs, PAPER)
    assert (s4.verdict, dm.verdict) == ("fails", "holds")
    assert s4.numbers["rho_in"] == 0.1 and s4.law == "hybrid/corrected"
    assert dm.reproduce.endswith("# with [gains] k_v = 1.9")
    assert s4.severity == "changes-the-motion" and s4.problems() == []
    runs[0].outcome["ends_upright_at_origin"] = True
    assert roa_claims.decide_hybrid_section4(runs, PAPER).verdict == "holds"
    # a run stopped at a bound whose escape is not confirmed (a numerical stop):
    # inconclusive, with the reason
    runs[0].outcome.update(status="diverged", ends_upright_at_origin=False,
                           run=_run("numerical"))
    r = roa_claims.decide_hybrid_section4(runs, PAPER)
    assert r.verdict == "inconclusive" and "stopped" in r.summary and r.problems() == []
    # the same stop confirmed as an escape: fails, whatever the end state
    runs[0].outcome.update(run=_run("escaped"))
    r = roa_claims.decide_hybrid_section4(runs, PAPER)
    assert r.verdict == "fails" and "escapes in finite time" in r.summary
    assert r.numbers["severity_basis"]["run_outcome"] == "escaped" and r.problems() == []
    assert np.isclose(s4.numbers["runs"]["corrected swing-up, paper gains"]["peak_tau_l"], 1.0)

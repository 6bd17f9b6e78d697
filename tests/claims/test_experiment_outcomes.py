"""Two outcomes for every claim of the "simulate" section, through the production checks.

Run claims go through the registered checks (``REGISTRY[id].check(config, quick=True)``) with
mutated configs: a state at rest upright far from the origin (an equilibrium of both laws with
k_p = k_v = 0), the same at 5 cm from the origin, a coast into the origin, a heading offset
with a short horizon, and the Section 4 values.  Law-change claims go through
:func:`analysis.claims.simulate.law_change_check` with the corrected law and a mutated one.
"""

from __future__ import annotations

import math

import pytest
import sympy as sp
from config_factory import make_config

from analysis import config as config_mod
from analysis.claims import simulate as cx
from analysis.claims.registry import REGISTRY
from analysis.control import laws
from analysis.studies import law_changes as lc
from models import printed as pr
from models import symbols as s

PAPER = config_mod.load()
LAWS = laws.LAW_NAMES
NO_PD = {"k_p": 0.0, "k_v": 0.0}


def _state(x, y, psi, v=0.0, theta=0.0):
    return {"x": x, "y": y, "psi": psi, "xdot": v * math.cos(psi), "ydot": v * math.sin(psi),
            "psidot": 0.0, "theta": theta, "thetadot": 0.0}


# at rest upright, heading away from the origin: an equilibrium of both laws (k_p = k_v = 0)
REST = make_config(gains=NO_PD, initial_state=_state(20.0, 30.0, math.atan2(30.0, 20.0)),
                   simulation={"t_final": 2.0})
# the same 5 cm from the origin: at the goal, at rest
AT_GOAL = make_config(gains=NO_PD, initial_state=_state(0.05, 0.0, 0.0),
                      simulation={"t_final": 1.0})
# pendulum hanging, no energy law: the robot coasts backwards into the origin (singular)
COAST = make_config(gains={"k_E": 0.0, **NO_PD}, initial_state=_state(1.0, 0.0, 0.0, v=-1.0,
                                                                       theta=math.pi),
                    simulation={"t_final": 3.0})
# heading 1 rad off psi_d, otherwise at rest upright; 0.5 s is too short for e_psi -> 0
HEADING_OFF = make_config(gains=NO_PD,
                          initial_state=_state(20.0, 30.0, math.atan2(30.0, 20.0) + 1.0),
                          simulation={"t_final": 0.5})
SHORT = make_config(simulation={"t_final": 3.0})


def _verdict(cid: str, config: config_mod.Config) -> str:
    c = REGISTRY[cid].check(config=config, quick=True)
    assert c.problems() == [], (cid, c.problems())
    return c.verdict


# a run stopped by its evaluation budget (a numerical stop: undecided)
BUDGET = make_config(simulate={"max_rhs_evals": 1000})

# claim kind -> [(config, law -> expected verdict)]; from the Section 4 start both laws escape
# in finite time (a bound reached and confirmed past the stop): every long-time claim fails
RUN_OUTCOMES = {
    "swing_up": [(REST, {"printed": "holds", "corrected": "holds"}),
                 (PAPER, {"printed": "fails", "corrected": "fails"}),
                 (BUDGET, {"printed": "inconclusive", "corrected": "inconclusive"})],
    "upright": [(REST, {"printed": "holds", "corrected": "holds"}),
                (PAPER, {"printed": "fails", "corrected": "fails"}),
                (BUDGET, {"printed": "inconclusive", "corrected": "inconclusive"})],
    "regulation": [(AT_GOAL, {"printed": "holds", "corrected": "holds"}),
                   (REST, {"printed": "fails", "corrected": "fails"}),
                   (PAPER, {"printed": "fails", "corrected": "fails"}),
                   (BUDGET, {"printed": "inconclusive", "corrected": "inconclusive"})],
    "bounded": [(REST, {"printed": "holds", "corrected": "holds"}),
                (PAPER, {"printed": "fails", "corrected": "fails"}),
                (COAST, {"printed": "inconclusive", "corrected": "inconclusive"})],
    "avoids_singularity": [(REST, {"printed": "holds", "corrected": "holds"}),
                           (COAST, {"printed": "fails", "corrected": "fails"}),
                           (PAPER, {"printed": "fails", "corrected": "fails"}),
                           (BUDGET, {"printed": "inconclusive", "corrected": "inconclusive"})],
    "heading_converges": [(REST, {"printed": "holds", "corrected": "holds"}),
                          (HEADING_OFF, {"printed": "fails", "corrected": "fails"}),
                          (PAPER, {"printed": "fails", "corrected": "fails"}),
                          (BUDGET, {"printed": "inconclusive", "corrected": "inconclusive"})],
}

COVERED: set[str] = (
    {f"simulate.section4.{law}.{kind}" for law in LAWS for kind in cx.RUN_KINDS}
    | {f"simulate.swing_up_only.{law}.energy" for law in LAWS}
    | {f"simulate.critically_damped.{law}.task" for law in LAWS}
    | {f"simulate.law_change.{cid}" for cid in cx.LAW_CHANGE_CLAIMS})


def test_covered_is_the_section():
    assert COVERED == {c.id for c in REGISTRY.values() if c.section == "simulate"}


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("kind", cx.RUN_KINDS)
def test_section4_claims_two_outcomes(kind, law):
    seen = set()
    for config, expected in RUN_OUTCOMES[kind]:
        v = _verdict(f"simulate.section4.{law}.{kind}", config)
        assert v == expected[law], (kind, law, expected)
        seen.add(v)
    assert len(seen) >= 2


def test_unconfirmed_escape_candidate_is_inconclusive():
    """The coast run reaches the singular radius at 1 m/s (an escape candidate), but it runs
    straight through the origin: continued past the stop with the singular radius lifted it
    reaches the lifted radius without growth -- a numerical stop, inconclusive with the
    reason; the singularity claim is about the path up to the stop and is decided by the
    approach itself (fails)."""
    c = REGISTRY["simulate.section4.corrected.swing_up"].check(config=COAST, quick=True)
    run = c.numbers["run"]
    assert c.verdict == "inconclusive" and run["outcome"] == "numerical"
    assert run["escape"] is not None and not run["escape"]["confirmed"]
    assert "did not confirm growth" in c.summary
    assert c.numbers["stop_reason"] == "singular"
    c = REGISTRY["simulate.section4.corrected.avoids_singularity"].check(config=COAST,
                                                                         quick=True)
    assert c.verdict == "fails" and c.severity == "changes-the-motion"
    assert c.numbers["severity_basis"]["exceeds"] and "counterexample" in c.evidence
    assert c.numbers["tolerances"]["tight_rtol"] < c.numbers["tolerances"]["rtol"]


def test_section4_escape_is_a_counterexample():
    """From the Section 4 start the corrected law stops at a bound 0.07 m from the origin;
    continued past the stop the growth is confirmed: every long-time claim fails, with the
    escape's numbers and a counterexample."""
    c = REGISTRY["simulate.section4.corrected.regulation"].check(config=PAPER, quick=True)
    run, esc = c.numbers["run"], c.numbers["run"]["escape"]
    assert c.verdict == "fails" and run["outcome"] == "escaped"
    assert "escapes in finite time" in c.summary
    assert c.numbers["severity_basis"]["growth"] >= 10
    assert "counterexample" in c.evidence and "simulated" in c.evidence
    assert esc["confirmed"] and esc["growth"] >= 10
    assert run["t_stop"] == pytest.approx(3.228, abs=0.01)
    assert 0 < esc["t_confirm"] - esc["t_stop"] < 0.01
    assert esc["after"] >= 100 * esc["before"] / 2


@pytest.mark.parametrize("law, configs", [
    ("printed", [(PAPER, "fails"), (REST, "holds")]),
    ("corrected", [(PAPER, "holds"), (SHORT, "fails")]),
])
def test_swing_up_only_two_outcomes(law, configs):
    for config, expected in configs:
        assert _verdict(f"simulate.swing_up_only.{law}.energy", config) == expected


@pytest.mark.parametrize("law", LAWS)
def test_critically_damped_task_two_outcomes(law):
    # at the goal at rest with k_p = 0 (so the critical k_v is 0): the task holds
    assert _verdict(f"simulate.critically_damped.{law}.task", AT_GOAL) == "holds"
    # Section 4 with critical k_v, 10 s (quick): printed diverges with the energy escaped,
    # corrected has not reached the origin at the horizon
    assert _verdict(f"simulate.critically_damped.{law}.task", PAPER) == "fails"


def test_critically_damped_stop_at_goal_decides_from_the_end_state():
    """A run that ends at the goal at rest while the pendulum still swings: the outcome is
    ``reached`` (the law defines no motion beyond the singular radius), so both parts are
    decided from the end state, by the same rule as an escape: regulation holds, rest upright
    fails, the task fails, and verdict and summary agree."""
    rr_cfg = make_config(gains={"k_E": 0.0, **NO_PD},
                         initial_state=_state(0.3, 0.0, 0.0, v=-0.04, theta=math.pi / 2),
                         simulation={"t_final": 20.0})
    c = REGISTRY["simulate.critically_damped.corrected.task"].check(config=rr_cfg, quick=True)
    assert c.numbers["status"] == "singular" and c.numbers["reached_goal"]
    assert c.numbers["run"]["outcome"] == "reached"
    assert c.verdict == "fails" and "regulation: holds" in c.summary
    assert "upright: fails" in c.summary and not c.numbers["upright_at_rest"]


# ---------------------------------------------------------------- law changes
def _mutations() -> dict[str, lc.LawTerms]:
    t = lc.corrected_terms()
    p = lc.printed_terms()
    k_E = pr.GAIN_SYMBOLS[0]
    return {
        "a_d.energy_sign": t.replace(a_d=t.a_d.subs(k_E, -k_E)),
        "a_d.centripetal": t.replace(a_d=t.a_d + (sp.cos(s.theta) - 1) * s.l * s.psid**2
                                     * sp.sin(s.theta)),
        "nu_1.centripetal": t.replace(nu_1=p.nu_1),
        "tau.coupling": t.replace(tau_c=p.tau_c),
        "tau.feedforward": t.replace(u_psi=p.u_psi),
    }


@pytest.mark.parametrize("cid", list(cx.LAW_CHANGE_CLAIMS))
def test_law_change_claims_two_outcomes(cid):
    ok = cx.law_change_check(PAPER, cid, 20)
    assert ok.verdict == "holds" and ok.evidence == ["symbolic", "sampled"]
    assert ok.problems() == [] and ok.law == "corrected"
    bad = cx.law_change_check(PAPER, cid, 20, _mutations()[cid])
    assert bad.verdict == "fails" and bad.severity == "changes-the-motion"
    assert "counterexample" in bad.evidence and bad.high_precision["sign_survives"]
    assert bad.high_precision["digits"] == 50 and bad.problems() == []


def test_law_change_claims_are_distinct_statements():
    """Dropping the feedforward breaks the heading-error identity but not the coupling
    compensation; the coupling claim fails only when tau_c changes."""
    no_ff = _mutations()["tau.feedforward"]
    assert cx.law_change_check(PAPER, "tau.coupling", 20, no_ff).verdict == "holds"
    assert cx.law_change_check(PAPER, "tau.feedforward", 20, no_ff).verdict == "fails"
    assert len({c[2] for c in cx.LAW_CHANGE_CLAIMS.values()}) == len(cx.LAW_CHANGE_CLAIMS)

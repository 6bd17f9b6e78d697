"""The one classification of a run's outcome (:mod:`analysis.simulation.outcome`), driven
to each outcome: an escape confirmed past the stop, a candidate that does not confirm, a
numerical stop (evaluation budget, batch step budget), the horizon, the goal reached early;
and the table covers every stop reason of both simulators."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.config.sections.simulate import SimulationSettings
from analysis.simulation import batch, single
from analysis.simulation import outcome as oc

PAPER = config_mod.load()


def _state(x, y, psi, v=0.0, theta=0.0):
    return {"x": x, "y": y, "psi": psi, "xdot": v * math.cos(psi), "ydot": v * math.sin(psi),
            "psidot": 0.0, "theta": theta, "thetadot": 0.0}


def test_the_table_covers_every_stop_reason():
    assert set(single.STOP_REASONS) <= set(oc.STOPS)
    assert set(batch.STATUS_NAMES) <= set(oc.STOPS)
    assert set(oc.STOPS.values()) <= {"horizon", "reached", "numerical", "candidate",
                                      "singular"}
    assert set(oc.MESSAGES) == set(oc.OUTCOMES)
    with pytest.raises(ValueError, match="not in the outcome table"):
        oc.stop_class("nope")


@pytest.mark.parametrize("law, t_stop, quantity", [("corrected", 3.228, "tau"),
                                                    ("printed", 3.478, "F")])
def test_section4_runs_escape_and_the_escape_is_confirmed(law, t_stop, quantity):
    """The Section 4 runs stop at a bound; continued past the stop at rtol = atol = 1e-12
    with the bounds lifted 100-fold, a magnitude reaches 100 times its bound within
    milliseconds: a confirmed finite-time escape, with its numbers."""
    res = single.simulate(PAPER, law=law)
    o = oc.classify_single(res)
    assert res.stop_reason == "bound" and o.outcome == "escaped" and o.decided
    e = o.escape
    assert e.confirmed and e.t_stop == pytest.approx(t_stop, abs=0.01)
    assert 0 < e.t_confirm - e.t_stop < 0.01 and e.quantity == quantity
    assert e.after >= oc.ESCAPE_FACTOR * 1e4 * 0.999 and e.growth >= 50
    assert e.values_confirm[quantity] == e.after and e.tol == oc.ESCAPE_TOL
    assert "finite-time escape" in o.message
    rec = o.as_record()
    assert rec["outcome"] == "escaped" and rec["law"] == law and rec["plant"] == "derived"
    assert rec["start"]["x"] == 20.0 and rec["gains"]["k_v"] == PAPER.gains["k_v"]
    assert rec["escape"]["confirmed"] and rec["t_final"] == PAPER.simulation["t_final"]


def test_a_candidate_that_does_not_confirm_is_a_numerical_stop():
    """A coast straight through the origin at 1 m/s stops at the singular radius at speed (a
    candidate); continued with the radius lifted it reaches the lifted radius without
    growth: numerical, with the reason; a continuation that confirms makes it an escape."""
    coast = make_config(gains={"k_E": 0.0, "k_p": 0.0, "k_v": 0.0},
                        initial_state=_state(1.0, 0.0, 0.0, v=-1.0, theta=math.pi),
                        simulation={"t_final": 3.0})
    res = single.simulate(coast, law="corrected")
    o = oc.classify_single(res)
    assert res.stop_reason == "singular" and o.outcome == "numerical" and not o.decided
    assert o.escape is not None and not o.escape.confirmed
    assert "did not confirm growth" in o.message
    # the same stop with a confirming continuation (the table is the only switch)
    mags = dict.fromkeys(("x", "y", "v", "psid", "thetad", "F", "tau"), 1.0)
    yes = oc.escape_record(True, 1.0, 1.001, mags, {**mags, "psid": 1e4}, {**mags,
                                                                          "psid": 100.0},
                           "bound")
    o2 = oc.classify("singular", 1.0, speed=1.0, rest_tol=0.05, continue_past=lambda: yes)
    assert o2.outcome == "escaped" and o2.escape.quantity == "psid"
    # not continued at all: undecided
    assert oc.classify("bound", 1.0, speed=1.0, rest_tol=0.05).outcome == "numerical"


def test_an_evaluation_budget_is_a_numerical_stop():
    st = dataclasses.replace(SimulationSettings.from_config(PAPER), max_rhs_evals=1000)
    res = single.simulate(PAPER, law="corrected", settings=st)
    o = oc.classify_single(res)
    assert res.stop_reason == "budget" and o.outcome == "numerical" and o.escape is None
    assert "numerical reason" in o.message


def test_a_batch_step_budget_is_a_numerical_stop_and_a_batch_escape_confirms():
    """The batch statuses map through the same table: a step budget is numerical; the
    Section 4 start under the corrected law escapes in the batch simulator too."""
    x0 = np.asarray(single.simulate(PAPER, law="corrected", t_final=0.01).x0)[None]
    p = np.asarray(PAPER.params.as_tuple(), float)
    k = np.array([PAPER.gains[n] for n in ("k_E", "k_p", "k_v", "k_psi", "k_psidot")])
    st = SimulationSettings.from_config(PAPER)
    bounds = batch.Bounds(st.singular_radius, st.position_bound, st.speed_bound,
                          st.rate_bound, st.force_bound, st.torque_bound)

    def run(x, **kw):
        return batch.simulate_batch(x, p, k, controller="corrected", method="DOP853",
                                    **{"rtol": 1e-9, "atol": 1e-9, "bounds": bounds, **kw})

    def cont(idx, factor, tol, window):
        return oc.Continued.of(run(res.x_final[idx], t_final=window, rtol=tol, atol=tol,
                                   bounds=batch.Bounds(**oc.lifted_bounds(st, factor))))

    res = run(x0, t_final=20.0, max_steps=20)
    o = oc.classify_batch(res.status_names(), res.t_end, res.x_final, res.peak_input,
                          rest_tol=st.rest_tol, settings=st, continue_batch=cont)[0]
    assert res.status_names() == ["max_steps"] and o.outcome == "numerical"
    res = run(x0, t_final=20.0)
    o = oc.classify_batch(res.status_names(), res.t_end, res.x_final, res.peak_input,
                          rest_tol=st.rest_tol, settings=st, continue_batch=cont)[0]
    assert res.status_names() == ["diverged"] and o.outcome == "escaped"
    assert o.t_stop == pytest.approx(3.228, abs=0.01) and o.escape.confirmed


def test_the_horizon_and_the_goal_reached_early():
    res = single.simulate(PAPER, law="corrected", t_final=1.0)
    o = oc.classify_single(res)
    assert o.outcome == "horizon" and o.at_end_state and o.escape is None
    # at 5 cm from the goal, coasting in at 1 cm/s: the singular radius at rest
    goal = make_config(gains={"k_E": 0.0, "k_p": 0.0, "k_v": 0.0},
                       initial_state=_state(0.05, 0.0, 0.0, v=-0.01), simulation={
                           "t_final": 10.0})
    res = single.simulate(goal, law="corrected")
    o = oc.classify_single(res)
    assert res.stop_reason == "singular" and o.outcome == "reached" and o.at_end_state
    assert "the goal at rest" in o.message and o.escape is None

"""The tuner converges: its stopping rule, the same design for any worker count, and a
held-out success that does not hang on the third digit of the ``rho_in`` bound (issue 22)."""

from __future__ import annotations

import dataclasses

import pytest

from analysis import config as config_mod
from analysis.config.sections.sweep import SweepSettings
from analysis.studies.sweep import basins, tuning

PAPER = config_mod.load()
BOUND_SHIFT = 0.02
"""The ``rho_in`` bound is moved by this fraction either way."""
MAX_CHANGE = 0.02
"""... and the held-out success may change by at most this (2 percentage points)."""


def test_stopping_rule_stops_on_a_plateau_only():
    stop = tuning.Stopping(3, min_gain=0.01)
    assert stop.stalled([-0.5, -0.6, -0.605, -0.606]) == 2 and not stop([-0.5, -0.6, -0.605])
    assert stop([-0.5, -0.6, -0.605, -0.606, -0.607])  # 0.007 over three: a plateau
    assert not stop([-0.5, -0.6, -0.605, -0.606, -0.62])  # a real gain resets the count
    assert "converged after 5" in stop.describe([-0.5, -0.6, -0.6, -0.6, -0.6], 60)
    assert "not converged" in stop.describe([-0.5, -0.6], 60)


def _ctx(quick: bool, **changes):
    st = SweepSettings.from_config(PAPER, quick=quick).replace(**changes)
    return basins.context(PAPER, st)


def test_the_design_does_not_depend_on_the_worker_count():
    """A small budget (four generations of 18 candidates on 32 starts) with one and with two
    simulation workers: the same design, objective and history, bit for bit."""
    small = dict(tune_maxiter=4, tune_popsize=3, n_starts=32, tune_patience=10)
    one = tuning.tune(_ctx(True, workers=1, **small))
    two = tuning.tune(_ctx(True, workers=2, **small))
    assert (one.gains, one.rho_in, one.objective, one.history) == (
        two.gains, two.rho_in, two.objective, two.history)
    assert len(one.history) == 4 and one.settings["generations"] == 4


@pytest.mark.slow
def test_held_out_success_does_not_hang_on_the_rho_in_bound():
    """The report's tuning (full budget) with the ``rho_in`` bound (the certified coupled
    level) moved by -2 % and +2 %: the held-out success of the tuned design moves by at most
    2 percentage points."""
    ctx = _ctx(False)
    cert = ctx.levels.rho_certified
    assert cert is not None
    rates = {}
    for f in (1 - BOUND_SHIFT, 1.0, 1 + BOUND_SHIFT):
        c = dataclasses.replace(ctx, levels=dataclasses.replace(ctx.levels,
                                                                rho_certified=f * cert))
        t = tuning.tune(c)
        assert t.rho_in <= f * cert * (1 + 1e-12)
        rates[f] = t.validation["tuned"]["success_within_torque_bound"]
    spread = max(rates.values()) - min(rates.values())
    assert spread <= MAX_CHANGE, rates

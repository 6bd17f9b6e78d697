"""Second outcomes of law-dependent ``lyapunov.<law>.*`` claims under their own id, through
the registered check and a changed configuration (no module internals).

The robot held still -- no energy feedback (``k_E = 0``) and the sampled box shrunk to
``|v|, |psidot| <= 1e-9`` -- is a configuration in which the printed law's heading premise
and its energy premise hold on the box, so the printed law's records leave "fails".
"""

from __future__ import annotations

import pytest
from config_factory import make_config

from analysis.claims.registry import REGISTRY

TINY = [-1e-9, 1e-9]
NO_SPIN = {"gains": {"k_E": 0.0}, "lyapunov": {"box_psid": TINY}}
STILL = {"gains": {"k_E": 0.0}, "lyapunov": {"box_v": TINY, "box_psid": TINY}}


def _check(cid: str, **sections):
    r = REGISTRY[cid].check(make_config(**sections), quick=True)
    assert r.id == cid and r.problems() == [], (r.id, r.problems())
    return r


def test_printed_lasalle_is_inconclusive_when_no_start_stays():
    """Without k_E and without psidot, V_E dot <= 0 holds on the box, but no start stays on
    {V_E dot = 0}: the invariant part E = 0 is not observed (the paper's gains: fails)."""
    assert _check("lyapunov.printed.eq29_lasalle").verdict == "fails"
    r = _check("lyapunov.printed.eq29_lasalle", **NO_SPIN)
    assert r.verdict == "inconclusive" and "not observed" in r.summary
    assert r.numbers["prerequisite_VE_dot_nonpositive"] == "holds on the sampled box"


@pytest.mark.slow
def test_printed_heading_claims_hold_for_the_robot_held_still():
    """(38) for the printed torque: with v and psidot ~ 0 the unit-weight V_psi dot <= 0
    holds on the box (a correction of V) while (36)'s own rate does not; (39) holds."""
    r38 = _check("lyapunov.printed.eq38", **STILL)
    assert r38.verdict == "holds-after-correction"
    assert r38.correction["kind"] == "typo"  # a weight of V_psi (typo level)
    assert r38.numbers["V36"]["verdict"] == "fails"
    r39 = _check("lyapunov.printed.eq39", **STILL)
    assert r39.verdict == "holds" and r39.numbers["zeros_outside_S1"] == 0

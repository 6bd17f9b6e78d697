"""Tests of the Floquet claims (analysis.claims.floquet): registration and decisions."""

from __future__ import annotations

import pytest

from analysis.claims import floquet as claims
from analysis.claims.registry import REGISTRY
from analysis.config import load
from analysis.config.sections.floquet import FloquetSettings
from analysis.studies import floquet as fq
from analysis.studies.reduced_loop import mgl


@pytest.fixture(scope="module")
def cfg():
    return load()


def test_claims_are_registered():
    for cid in ("floquet.eq51_reduction", "floquet.chung_hauser", "floquet.homoclinic_limit"):
        assert REGISTRY[cid].section == "floquet"


def test_registered_eq51_check(cfg):
    c = REGISTRY["floquet.eq51_reduction"].check(cfg, quick=True)
    assert c.verdict == "holds" and c.evidence == ["symbolic", "sampled"] and c.problems() == []
    assert c.numbers["n_states"] == 40
    assert "lyapunov.eq51" in c.statement  # (51) as printed is judged there (D1)
    assert c.reproduce == "python -m analysis floquet --check-reduction --json"


def test_chung_hauser_decided_from_orbits(cfg):
    st = FloquetSettings.from_config(cfg)
    p = cfg.params
    orbits = [fq.analyse_orbit(-0.05 * mgl(p), law, "reduction", p, cfg.gains, st,
                               fd_check=False) for law in ("printed", "corrected")]
    c = claims.decide_chung_hauser(fq.OrbitStudy(orbits), cfg)
    assert c.verdict == "fails"
    counts = c.numbers["counts"]
    assert counts["printed/reduction"]["unstable"] == 1
    assert counts["corrected/reduction"]["stable"] == 1
    assert c.witness["law"] == "printed"
    assert set(c.witness["orbit_point"]) == set(claims.WITNESS_STATE)
    assert c.witness["orbit_point"]["theta_dot"] == orbits[0].x0["thetad"]


def test_homoclinic_decision_needs_two_points_per_side(cfg):
    st = FloquetSettings.from_config(cfg)
    few = fq.HomoclinicStudy([], fq.period_slopes([], cfg.params))
    assert claims.decide_homoclinic(few, cfg).verdict == "inconclusive"
    sweep = fq.sweep_e_ref(cfg, st, [-1e-4, -1e-3, 1e-4, 1e-3], [("corrected", "reduction")])
    good = fq.HomoclinicStudy(sweep, fq.period_slopes(sweep, cfg.params))
    assert claims.decide_homoclinic(good, cfg).verdict == "holds"

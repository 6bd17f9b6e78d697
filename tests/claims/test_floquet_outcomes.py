"""Two-outcome tests of the Floquet claims (analysis.claims.floquet).

Each claim is driven through its production ``decide_*`` function (on studies computed by
the production study functions) to at least two verdicts, by a mutated reduction, law,
gain set, target level or fit window.  Every record must also be complete
(``problems() == []``).
"""

from __future__ import annotations

import dataclasses

import pytest

from analysis.claims import floquet as claims
from analysis.config import load
from analysis.config.sections.floquet import FloquetSettings
from analysis.studies import floquet as fq
from analysis.studies.eq51 import CHECK_TOL, reduction_study
from analysis.studies.reduced_loop import mgl, reduced_function

COVERED: set[str] = {"floquet.eq51_reduction", "floquet.chung_hauser",
                     "floquet.homoclinic_limit"}


@pytest.fixture(scope="module")
def cfg():
    return load()


@pytest.fixture(scope="module")
def quick(cfg):
    return FloquetSettings.from_config(cfg, True)


def _orbit(cfg, st, law, **gains):
    p = cfg.params
    return fq.analyse_orbit(-0.05 * mgl(p), law, "reduction", p, dict(cfg.gains, **gains), st,
                            fd_check=True)


# ------------------------------------------------------------------ floquet.eq51_reduction
def test_ray_reduction_holds_for_the_floquet_field(cfg, quick):
    c = claims.decide_eq51(reduction_study(cfg, quick), cfg)
    assert c.verdict == "holds" and c.problems() == []
    assert c.evidence == ["symbolic", "sampled"] and c.witness is None
    assert c.numbers["symbolic"]["printed"]["s_pos"]["tau"] == "0"
    assert c.numbers["symbolic"]["corrected"]["s_neg"]["turns_round"]
    inv = c.numbers["ray_invariance"]
    assert inv["printed"]["reduced_function"] == "reduced_reduction_printed"
    assert max(v["max_abs_psi_ddot"] for v in inv.values()) <= CHECK_TOL


@pytest.mark.parametrize("mutation", ["printed51", "swapped_laws"])
def test_ray_reduction_fails_for_a_mutated_reduction(cfg, quick, mutation):
    if mutation == "printed51":  # (51) as printed used as the 1-D system
        red = {law: reduced_function("printed51") for law in ("printed", "corrected")}
    else:  # each law's 1-D field replaced by the other law's
        red = {"printed": reduced_function("reduction", "corrected"),
               "corrected": reduced_function("reduction", "printed")}
    c = claims.decide_eq51(reduction_study(cfg, quick, red), cfg)
    assert c.verdict == "fails" and c.problems() == []
    assert c.severity == "changes-the-motion"
    assert c.numbers["severity_basis"]["max_rel_diff_s_ddot_theta_ddot"] > CHECK_TOL
    w = c.witness
    assert w["s"] > 0
    assert (w["s_ddot_full"] != pytest.approx(w["s_ddot_reduced"], rel=1e-6)
            or w["theta_ddot_full"] != pytest.approx(w["theta_ddot_reduced"], rel=1e-6))


# ------------------------------------------------------------------ floquet.chung_hauser
def test_chung_hauser_fails_on_the_printed_law_unstable_orbit(cfg, quick):
    r = _orbit(cfg, quick, "printed")
    c = claims.decide_chung_hauser(fq.OrbitStudy([r]), cfg)
    assert r.verdict == "unstable"
    assert c.verdict == "fails" and c.problems() == []
    assert c.severity == "changes-a-conclusion" and "counterexample" in c.evidence
    assert c.witness["verdict"] == "unstable"
    assert c.numbers["severity_basis"]["max_nontrivial_modulus"] == r.max_nontrivial_modulus
    assert c.numbers["target"]["homoclinic"]
    o = c.numbers["orbits"][0]
    assert o["trivial_defect"] <= quick.tol_trivial and o["liouville_residual"] <= \
        quick.tol_liouville and o["fd_error"] <= quick.tol_fd


def test_chung_hauser_mutated_law_gains_and_target(cfg, quick):
    stable = _orbit(cfg, quick, "corrected")
    assert stable.verdict == "stable"
    # the corrected law judged: stable orbits, but the target E = 0 is homoclinic
    c = claims.decide_chung_hauser(fq.OrbitStudy([stable]), cfg, law="corrected")
    # stability of the other orbits only: a narrower scope, so fails with a remedy
    assert c.verdict == "fails" and c.problems() == [] and c.correction is None
    assert c.remedy["kind"] == "restricted claim"
    assert c.numbers["target"]["homoclinic"] and c.numbers["target"]["period"] is None
    # mutated target level: a periodic orbit, no longer homoclinic -> holds
    c = claims.decide_chung_hauser(fq.OrbitStudy([stable]), cfg, law="corrected",
                                   e_target=-0.05 * mgl(cfg.params))
    assert c.verdict == "holds" and c.problems() == []
    assert not c.numbers["target"]["homoclinic"] and c.numbers["target"]["period"] > 0
    # mutated gains (low k_v, resonant k_p): the corrected law's orbit becomes unstable
    unstable = _orbit(cfg, quick, "corrected", k_p=0.914, k_v=0.02)
    assert unstable.verdict == "unstable"
    c = claims.decide_chung_hauser(fq.OrbitStudy([stable, unstable]), cfg, law="corrected")
    assert c.verdict == "fails" and c.problems() == []
    assert c.witness["orbit_point"] and c.numbers["judged"] == {"stable": 1, "unstable": 1,
                                                                "inconclusive": 0}


def test_chung_hauser_inconclusive_without_energy_feedback(cfg, quick):
    r = _orbit(cfg, quick, "printed", k_E=0.0)  # neutral energy direction: |mu| = 1
    assert r.verdict == "inconclusive"
    c = claims.decide_chung_hauser(fq.OrbitStudy([r]), cfg)
    assert c.verdict == "inconclusive" and c.problems() == []
    assert "accuracy check 'trivial' failed" in c.summary
    c = claims.decide_chung_hauser(fq.OrbitStudy([]), cfg)
    assert c.verdict == "inconclusive" and "no orbit of the printed law" in c.summary


# ------------------------------------------------------------------ floquet.homoclinic_limit
def test_homoclinic_limit_holds_fails_inconclusive(cfg, quick):
    c = claims.decide_homoclinic(fq.homoclinic_study(cfg, quick), cfg)
    assert c.verdict == "holds" and c.problems() == [] and c.evidence == ["fit", "simulated"]
    for v in c.numbers["slopes"].values():
        assert v["relative_error"] <= claims.SLOPE_TOL and "max_relative_residual" in v
    # mutated fit window: the asymptotic law does not fit periods far from E = 0
    c = claims.decide_homoclinic(fq.homoclinic_study(cfg, quick, fit_max_mgl=1.9), cfg)
    assert c.verdict == "fails" and c.problems() == []
    assert c.severity == "changes-a-conclusion" and "severity_basis" in c.numbers
    # mutated sweep range: no orbit near E = 0, nothing to fit
    far = dataclasses.replace(quick, e_min_mgl=0.5)
    c = claims.decide_homoclinic(fq.homoclinic_study(cfg, far), cfg)
    assert c.verdict == "inconclusive" and c.problems() == []

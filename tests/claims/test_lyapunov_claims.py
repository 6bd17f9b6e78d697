"""The paper's stability claims (analysis.claims.lyapunov): verdicts and mutations."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import config as config_mod
from analysis.claims import lyapunov as cl
from analysis.claims.lyapunov.energy import study_context
from analysis.studies.lyapunov.context import STATE


@pytest.fixture(scope="module")
def cfg():
    return config_mod.load(None)


def test_one_record_per_statement_ids_and_reproduce(cfg):
    ids = cl.claim_ids()
    assert len(ids) == len(set(ids)) == 27
    assert ids[0] == "lyapunov.eq21" and ids[-1] == "lyapunov.corrected.trajectory"
    assert {"lyapunov.printed.eq27", "lyapunov.corrected.eq27", "lyapunov.eq51"} <= set(ids)
    assert "lyapunov.eq27" not in ids and "lyapunov.printed.eq51" not in ids
    r = cl.check("eq21", cfg, quick=True)
    assert r.law is None and r.id == "lyapunov.eq21"
    assert "--claim lyapunov.eq21" in r.reproduce and "--law" not in r.reproduce
    rc = cl.check("eq27", cfg, "corrected", quick=True)
    assert rc.law == "corrected" and "--law corrected --claim lyapunov.corrected.eq27" \
        in rc.reproduce


def test_printed_law_energy_claim_fails_with_named_terms(cfg):
    r = cl.check("eq27", cfg, "printed", quick=True)
    assert r.verdict == "fails" and r.law == "printed"
    sc_ = r.numbers["sign_check"]
    assert sc_["max_vdot"] > 1.0 and sc_["violation_fraction"] > 0.3
    x = np.array([sc_["counterexample"][n] for n in STATE])
    ctx = study_context(cfg, "printed", quick=True)
    assert float(ctx.fn("VE_dot", ctx.k_swing)(x)) == pytest.approx(sc_["max_vdot"], rel=1e-9)
    assert sum(sc_["terms"].values()) == pytest.approx(sc_["vdot"], rel=1e-9, abs=1e-12)
    assert "energy shaping (k_E term)" in sc_["positive_terms"]
    # the 50-digit value re-evaluates the same state from the exact expression
    assert float(r.high_precision["value"]) == pytest.approx(sc_["vdot"], rel=1e-9)
    rc = cl.check("eq27", cfg, "corrected", quick=True)
    assert rc.verdict == "holds-after-correction" and rc.numbers["identity"]["proved"]
    assert rc.numbers["closed_form_check"]["max_vdot"] < 1e-12
    assert "proved" in rc.summary and "k_p = k_v = 0" in rc.summary


def test_eq23_sign_error_is_one_law_independent_record(cfg):
    r = cl.check("eq23", cfg, quick=True)
    assert r.verdict == "fails" and r.law is None
    assert r.numbers["residual_check"]["max_vdot"] > 1.0
    assert r.numbers["sign_flipped"]["proved"]
    assert r.numbers["sign_flipped_check"]["max_vdot"] < 1e-12


def test_set_S_and_lasalle(cfg):
    r = cl.check("eq29", cfg, quick=True)
    assert r.verdict == "fails" and r.numbers["S_not_subset_of_D"]
    b = r.numbers["zeros_of_VE_dot_outside_S"][0]
    assert b["vdot_zero"] and not b["in_S"] and b["E"] == "0"
    lc = cl.check("eq29_lasalle", cfg, "corrected", quick=True)
    assert lc.verdict == "holds-after-correction"
    assert lc.numbers["lasalle"]["n_stayed"] > 0 and lc.numbers["stayed_on_E0"]


def test_eq51_against_the_reduction(cfg):
    rp = cl.check("eq51", cfg, quick=True)
    assert rp.verdict == "fails" and rp.law is None
    assert rp.numbers["max_abs_residual_printed"] > 1.0
    cp = rp.numbers["max_abs_residual_corrections"]
    assert cp[1] < 1e-9 and cp[2] > 1e-3       # printed law: the 'any heading' hypothesis
    assert cp[0] > 1e-3                          # cos(psi) > 0 only: fails on x < 0


def test_unknown_claim_id_is_rejected():
    with pytest.raises(config_mod.ConfigError, match="--claim: unknown claim"):
        cl.resolve_ids(["nonsense"])
    assert cl.resolve_ids(["eq27", "lyapunov.eq21"]) == [
        "lyapunov.printed.eq27", "lyapunov.corrected.eq27", "lyapunov.eq21"]
    assert cl.resolve_ids(["corrected.eq38"]) == ["lyapunov.corrected.eq38"]

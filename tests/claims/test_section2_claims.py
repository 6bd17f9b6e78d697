"""The statements of Section 2 and the caption of Fig. 3 registered by issue 23: each
driven to two outcomes (the printed statement and a mutated one)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp

from analysis import config as config_mod
from analysis.claims import audit
from analysis.claims.prose import experiment as S4
from analysis.claims.registry import REGISTRY
from analysis.studies import section2 as s2
from models import derivation as dv
from models import printed as pr


@pytest.fixture(scope="module")
def cfg():
    return config_mod.load(None)


def _ok(r):
    assert r.problems() == [], (r.id, r.problems())
    return r


def test_total_mass_fails_by_the_reflected_wheel_inertia_and_holds_when_read_right(cfg):
    r = _ok(audit.decide_total_mass(s2.total_mass_check(), cfg))
    assert r.verdict == "fails" and r.numbers["difference"] == "2*J_w1/R**2"
    assert r.numbers["difference_at_example"] > 0 and r.defects == ["D-M-total-mass"]
    derived, _ = dv.wheel_to_reduced_map()
    h = _ok(audit.decide_total_mass(s2.total_mass_check(printed=derived), cfg))
    assert h.verdict == "holds" and h.numbers["difference"] == "0"


def test_dimensions_hold_and_a_wrong_count_fails(cfg):
    r = _ok(audit.decide_dimensions(s2.dimensions_check(), cfg))
    assert r.verdict == "holds"
    assert r.numbers["items"]["constraint_matrix_shape"]["derived"] == [3, 6]
    bad = dataclasses.replace(pr.SECTION2, constraint_matrix_shape=(3, 5),
                              configuration_space=("SE(2)", "S^1", "S^1"))
    f = _ok(audit.decide_dimensions(s2.dimensions_check(bad), cfg))
    assert f.verdict == "fails"
    assert set(f.witness) == {"constraint_matrix_shape", "configuration_space_dimension"}


def test_lagrange_dalembert_holds_as_printed_and_fails_with_the_other_sign(cfg):
    r = _ok(audit.decide_lagrange_dalembert(s2.lagrange_dalembert_check(), cfg))
    assert r.verdict == "holds" and r.numbers["rank"] == 3 and r.numbers["forces_only_in_r"]
    assert all(e == "0" for e in r.numbers["P_times_A_star_T"])
    f = _ok(audit.decide_lagrange_dalembert(s2.lagrange_dalembert_check(sign=-1), cfg))
    assert f.verdict == "fails" and any(e != "0" for e in f.numbers["P_times_A_star_T"])


def test_section2_claims_are_registered_and_in_the_audit():
    for cid in ("audit.M_total_mass", "audit.dimensions", "audit.lagrange_dalembert"):
        assert REGISTRY[cid].kind == "paper-claim" and REGISTRY[cid].section == "audit"
    assert "prose.s4_fig3_total_energy" in REGISTRY
    assert pr.SECTION2.M_definition == sp.Symbol("m_c", positive=True) + 2 * sp.Symbol(
        "m_w", positive=True)


def _trace(law: str, status: str, t_end: float, t_final: float = 10.0, leak: float = 0.0):
    t = np.linspace(0.0, t_end, 401)
    power = np.cos(t)  # W
    E = 1.0 + np.sin(t) + leak * t  # T + V with dE/dt = power (+ a leak)
    return S4.EnergyTrace(law, status, t, E, power, t_final)


def test_fig3_total_energy_three_outcomes():
    done = {"printed": _trace("printed", "completed", 10.0),
            "corrected": _trace("corrected", "completed", 10.0)}
    h = _ok(S4.decide_fig3_total_energy(done))
    assert h.verdict == "holds" and h.numbers["printed"]["balance_residual"] < 1e-4
    esc = dict(done, printed=_trace("printed", "diverged", 3.478))
    f = _ok(S4.decide_fig3_total_energy(esc))
    assert f.verdict == "fails" and f.witness["printed_run_end"]["t_end"] == pytest.approx(3.478)
    assert "D-sign-23" in f.defects
    leak = dict(done, printed=_trace("printed", "completed", 10.0, leak=1.0))
    assert _ok(S4.decide_fig3_total_energy(leak)).verdict == "inconclusive"


@pytest.mark.slow
def test_fig3_total_energy_of_the_paper_run(cfg):
    r = _ok(REGISTRY["prose.s4_fig3_total_energy"].check(cfg, quick=True))
    assert r.verdict == "fails"
    assert r.numbers["printed"]["balance_residual"] <= S4.ENERGY_BALANCE_TOL
    assert r.numbers["printed"]["E_total_max"] > 10 * r.numbers["printed"]["E_total_start"]

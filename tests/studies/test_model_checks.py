"""The model self-checks: energy conservation, the reduction, the cart-pole limit."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from analysis.claims import audit as claims
from analysis.config import load
from analysis.studies import model_checks as mc
from models import PAPER_PARAMS, derivation, dynamics
from models import symbols as s

CONFIG = load()


@pytest.mark.parametrize("form", ["minimal", "paper"])
def test_zero_input_energy_and_constraint_conserved(form):
    r = mc.energy_drift(form, t_final=20.0)
    assert r.max_rel_drift < 1e-9, r.max_rel_drift
    assert r.max_lateral < 1e-9
    # the energy actually moves between kinetic and potential (the test is not trivial)
    f = dynamics.functions()
    x0 = np.array([1.0, -2.0, 0.4, 2.5, 0.8, 1.2, -0.7])
    E = float(f.swing_up_min(x0, dynamics.params_vector(PAPER_PARAMS)))
    assert abs(E) > 0.1




def test_energy_drift_is_cached_on_disk_by_the_functions_it_integrates(tmp_path, monkeypatch,
                                                                      fresh_caches):
    monkeypatch.setattr(mc, "CACHE_DIR", tmp_path)
    first = mc.energy_drift("minimal", t_final=2.0)
    again = mc.energy_drift("minimal", t_final=2.0)  # read back
    fresh = mc._energy_drift(dynamics.functions(), "minimal", 2.0, 1e-13, 1e-13,
                             np.array([1.0, -2.0, 0.4, 2.5, 0.8, 1.2, -0.7]),
                             np.asarray(dynamics.params_vector(PAPER_PARAMS), dtype=float))
    for r in (again, fresh):
        np.testing.assert_array_equal(r.rel_energy_drift, first.rel_energy_drift)
        assert r.nfev == first.nfev
    assert len(list(tmp_path.glob("drift-minimal-*.pkl"))) == 1
    f = dynamics.functions()
    X, U, P = ca.SX.sym("x", 7), ca.SX.sym("u", 2), ca.SX.sym("p", 5)
    damped = ca.Function("f_min", [X, U, P], [f.f_min(X, U, P) - ca.vertcat(ca.DM.zeros(6),
                                                                          0.01 * X[6])])
    monkeypatch.setattr(dynamics, "functions", lambda: dataclasses.replace(f, f_min=damped))
    assert mc.energy_drift("minimal", t_final=2.0).max_rel_drift > 10 * first.max_rel_drift
    assert len(list(tmp_path.glob("drift-minimal-*.pkl"))) == 2  # another model, another key


def test_energy_drift_detects_a_nonconservative_model(monkeypatch):
    """The drift check itself, fed a dissipative minimal model, must report the drift."""
    f = dynamics.functions()
    X, U, P = ca.SX.sym("x", 7), ca.SX.sym("u", 2), ca.SX.sym("p", 5)
    friction = ca.vertcat(ca.DM.zeros(6), 0.01 * X[6])  # a small friction on the pendulum
    damped = ca.Function("f_min", [X, U, P], [f.f_min(X, U, P) - friction])
    monkeypatch.setattr(dynamics, "functions", lambda: dataclasses.replace(f, f_min=damped))
    r = mc.energy_drift("minimal", t_final=20.0)
    assert r.max_rel_drift > 1e-6
    claim = claims.decide_energy_conservation(mc.energy_conservation_check(), CONFIG)
    assert claim.verdict == "fails"


def test_reduction_symbolic_and_numeric():
    diff = derivation.reduction_difference()
    assert all(sp.simplify(e) == 0 for e in diff)
    res = claims.decide_reduction(mc.reduction_check(n=20, seed=3), CONFIG)
    assert res.verdict == "holds"
    assert res.numbers["max_relative_acceleration_error"] < 1e-12


def test_reduction_check_fails_for_a_wrong_parameter_map(monkeypatch):
    M_true, J_true = derivation.wheel_to_reduced_map()
    monkeypatch.setattr(derivation, "wheel_to_reduced_map", lambda: (M_true - 2 * s.J_w1 / s.R**2,
                                                                     J_true))
    res = claims.decide_reduction(mc.reduction_check(n=5, seed=3), CONFIG)
    assert res.verdict == "fails" and res.problems() == []
    assert res.numbers["max_relative_acceleration_error"] > 1e-6


def test_exact_zero_is_not_fooled_by_rational_forms():
    th = s.theta
    assert mc.exact_zero((sp.sin(th) ** 2 + sp.cos(th) ** 2 - 1) / s.R)
    assert mc.exact_zero(s.tau_l / s.R + s.tau_r / s.R - (s.tau_l + s.tau_r) / s.R)
    assert not mc.exact_zero(sp.cos(th) / s.R - 1 / s.R)


def test_frozen_heading_is_the_cart_pole():
    res = claims.decide_cartpole(mc.cartpole_check(n=10), CONFIG)
    assert res.verdict == "holds", res.summary


def test_energy_conservation_claim_holds_for_the_derived_model():
    res = claims.decide_energy_conservation(mc.energy_conservation_check(), CONFIG)
    assert res.verdict == "holds", res.summary
    assert res.numbers["paper_max_lateral_velocity"] < 1e-9

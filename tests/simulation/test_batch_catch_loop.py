"""simulate_catch_loop: starts in z under the catch LQR, against solve_ivp; divergence."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from analysis.control import lqr as lqr_mod
from analysis.simulation import batch
from models.parameters import PAPER_PARAMS

P = np.array(PAPER_PARAMS.as_tuple())


@pytest.fixture(scope="module")
def design():
    return lqr_mod.cached_design(PAPER_PARAMS)


def _reference(z0, K, t_final, rtol=1e-12, atol=1e-12, method="DOP853", events=None):
    """solve_ivp on the CasADi LQR closed loop, x = (p, 0, e_psi, theta, v, psid, thetad)."""
    g = lqr_mod.closed_loop_function()
    x0 = np.array([z0[0], 0.0, *z0[1:]])
    return solve_ivp(lambda t, x: np.asarray(g(x, 0.0, K, P)).ravel(), (0.0, t_final), x0,
                     method=method, rtol=rtol, atol=atol, events=events)


def _z(x):
    return np.array([x[0], x[2], x[3], x[4], x[5], x[6]])


def _V(x, Pm):
    """V = z_c' P z_c with z_c = lqr.physical_state(x, 0) (the catch law's coordinates)."""
    X = ca.SX.sym("x", 7)
    zc = np.asarray(ca.Function("zc", [X], [lqr_mod.physical_state(X, 0.0)])(x)).ravel()
    return float(zc @ Pm @ zc)


def test_agrees_with_solve_ivp(design):
    """Final z, V(0), V(T) and the RHS count against solve_ivp on the CasADi loop."""
    rng = np.random.default_rng(5)
    Z0 = rng.uniform(-1, 1, (6, 4)) * np.array([[0.5, 0.3, 0.2, 0.3, 0.3, 0.3]]).T
    T = 6.0
    res = batch.simulate_catch_loop(Z0, design.K, design.P, PAPER_PARAMS, T, method="DOP853",
                                    rtol=1e-10, atol=1e-12)
    assert res.status_names() == ["horizon"] * 4
    assert np.allclose(res.t_end, T, rtol=0, atol=0)
    for j in range(4):
        x0 = np.array([Z0[0, j], 0.0, *Z0[1:, j]])
        assert res.V0[j] == pytest.approx(_V(x0, design.P), rel=1e-13)
        ref = _reference(Z0[:, j], design.K, T)
        zT = _z(ref.y[:, -1])
        assert np.max(np.abs(res.ZT[:, j] - zT) / (1 + np.abs(zT))) < 1e-8
        assert abs(res.VT[j] - _V(ref.y[:, -1], design.P)) <= 1e-8 * res.V0[j] + 1e-14
        assert res.VT[j] < 1e-2 * res.V0[j]  # these starts converge
    # same algorithm as solve_ivp RK45: the same RHS count (within the first-step detail)
    res5 = batch.simulate_catch_loop(Z0[:, :1], design.K, design.P, P, T, rtol=1e-6, atol=1e-9)
    ref5 = _reference(Z0[:, 0], design.K, T, rtol=1e-6, atol=1e-9, method="RK45")
    assert abs(int(res5.nfev[0]) - ref5.nfev) <= 2


def test_diverging_start_is_reported_as_diverged(design):
    """A start far outside the catch region: V crosses diverge_factor * V(0); the batch ends
    it there, at the time solve_ivp's reference reaches that level."""
    z_bad = np.array([0.0, 0.0, 2.5, 0.0, 0.0, 3.0])
    z_ok = np.array([0.1, 0.0, 0.05, 0.0, 0.0, 0.0])
    Z0 = np.stack([z_bad, z_ok], axis=1)
    factor = 10.0
    res = batch.simulate_catch_loop(Z0, design.K, design.P, PAPER_PARAMS, 10.0,
                                    diverge_factor=factor, method="DOP853", rtol=1e-10,
                                    atol=1e-12)
    assert res.status_names() == ["diverged", "horizon"]
    assert res.diverged.tolist() == [True, False]
    V0 = _V(np.array([0.0, 0.0, *z_bad[1:]]), design.P)
    assert res.V0[0] == pytest.approx(V0, rel=1e-13)

    def level(t, x):
        return _V(x, design.P) - factor * V0

    level.terminal = True
    ref = _reference(z_bad, design.K, 10.0, events=level)
    assert ref.status == 1  # the reference crosses the level too
    assert abs(res.t_end[0] - ref.t_events[0][0]) < 1e-6
    assert res.VT[0] == pytest.approx(factor * V0, rel=1e-6)
    assert res.nfev[0] < res.nfev[1]  # it stopped early
    # without the V bound it runs on past that time (the state bounds come later)
    t_off = res.t_end[0] + 0.1
    off = batch.simulate_catch_loop(Z0[:, :1], design.K, design.P, PAPER_PARAMS, t_off,
                                    diverge_factor=0.0)
    assert off.status_names() == ["horizon"] and off.VT[0] > factor * V0


def test_bad_inputs_name_the_field(design):
    with pytest.raises(batch.BatchError, match="Z0"):
        batch.simulate_catch_loop(np.zeros((7, 2)), design.K, design.P, P, 1.0)
    with pytest.raises(batch.BatchError, match="P"):
        batch.simulate_catch_loop(np.zeros((6, 2)), design.K, -np.eye(6), P, 1.0)
    with pytest.raises(batch.BatchError, match="params"):
        batch.simulate_catch_loop(np.zeros((6, 2)), design.K, design.P, [1.0, 2.0], 1.0)

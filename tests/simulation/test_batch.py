"""Compiled batch simulator: agreement with solve_ivp, events, determinism, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.control import lqr as lqr_mod
from analysis.control.hybrid import HybridLaw, Levels
from analysis.simulation import batch
from models.parameters import PAPER_PARAMS

P = np.array(PAPER_PARAMS.as_tuple())
K_PAPER = np.array([1.0, 0.8, 0.16, 1.0, 2.0])


@pytest.fixture(scope="module")
def design():
    return lqr_mod.cached_design(PAPER_PARAMS)


def _relerr(a, b):
    return np.max(np.abs(a - b) / (1.0 + np.abs(b)), axis=-1)


# ----------------------------------------------------------------- compiled code = CasADi
def test_compiled_rhs_matches_casadi(design):
    from analysis.control import laws

    X = laws.random_states(20, 4)
    for law in ("printed", "corrected"):
        f = laws.closed_loop(law, "derived")
        for x in X:
            xd, u = batch.compiled_rhs(x, P, K_PAPER, law=law)
            ref = np.asarray(f(x, P, K_PAPER, 0.0)).ravel()
            assert np.max(np.abs(xd - ref) / (1 + np.abs(ref))) < 1e-13
            uref = laws.evaluate_law(law, x, P, K_PAPER)
            assert np.allclose(u, uref, rtol=1e-13, atol=1e-13)
    g = lqr_mod.closed_loop_function()
    for x in X[:5]:
        xd, _ = batch.compiled_rhs(x, P, K_PAPER, lqr=(0.3, design.K))
        ref = np.asarray(g(x, 0.3, design.K, P)).ravel()
        assert np.max(np.abs(xd - ref) / (1 + np.abs(ref))) < 1e-13


def test_library_rebuilt_in_fresh_cache(tmp_path, monkeypatch):
    """A fresh machine (empty cache) rebuilds the artifact under the source hash."""
    monkeypatch.setenv("WMR_AUDIT_CACHE", str(tmp_path))
    src = batch.generate_source()
    key = batch.source_hash(src)
    assert batch.source_hash(src + " ") != key
    lib = batch.build_library(src)
    assert lib.parent == tmp_path and key in lib.name and lib.exists()
    mtime = lib.stat().st_mtime_ns
    assert batch.build_library(src) == lib and lib.stat().st_mtime_ns == mtime  # cached


# ----------------------------------------------------------------- agreement with solve_ivp
@pytest.fixture(scope="module")
def starts():
    return batch.seeded_starts(6, 11, xy=10.0)


@pytest.fixture(scope="module")
def references(starts):
    out = {}
    for law in ("corrected", "printed"):
        X = starts if law == "corrected" else starts[:4]
        out[law] = [batch.reference_run(x, P, K_PAPER, controller=law, t_final=3.0,
                                        method="DOP853", rtol=1e-12, atol=1e-12) for x in X]
    return out


@pytest.mark.parametrize("method,rtol", [("RK45", 1e-6), ("RK45", 1e-8), ("DOP853", 1e-9),
                                         ("DOP853", 1e-11)])
def test_final_states_agree_with_reference(starts, references, method, rtol):
    """Final states vs solve_ivp DOP853 rtol 1e-12, to the order of the requested tolerance."""
    for law, refs in references.items():
        X = starts[:len(refs)]
        res = batch.simulate_batch(X, P, K_PAPER, controller=law, t_final=3.0, method=method,
                                   rtol=rtol, atol=rtol)
        R = np.array([r.x_final for r in refs])
        assert res.status_names() == [r.status for r in refs]
        assert np.allclose(res.t_end, [r.t_end for r in refs], rtol=0, atol=1e3 * rtol)
        err = _relerr(res.x_final, R)
        # no worse than SciPy's own integrator at the same method and tolerance
        same = [batch.reference_run(x, P, K_PAPER, controller=law, t_final=3.0, method=method,
                                    rtol=rtol, atol=rtol) for x in X]
        err_scipy = _relerr(np.array([s.x_final for s in same]), R)
        assert np.all(err <= 3 * err_scipy + 10 * rtol), (law, err / rtol, err_scipy / rtol)
        if law == "corrected":  # well-conditioned loop: global error within 100 rtol
            assert np.all(err <= 100 * rtol), err / rtol


def test_same_algorithm_as_scipy(starts):
    """Same step control as SciPy: same RHS count and final state to round-off."""
    x = starts[1]
    for method, rtol in (("RK45", 1e-6), ("DOP853", 1e-9)):
        ref = batch.reference_run(x, P, K_PAPER, controller="corrected", t_final=3.0,
                                  method=method, rtol=rtol, atol=rtol)
        res = batch.simulate_batch(x[None], P, K_PAPER, controller="corrected", t_final=3.0,
                                   method=method, rtol=rtol, atol=rtol)
        assert abs(int(res.nfev[0]) - ref.nfev) <= 2
        assert _relerr(res.x_final[0], ref.x_final) < 1e-10


def test_lqr_agrees_with_reference(design):
    rng = np.random.default_rng(2)
    X = np.zeros((4, 7))
    X[:, 0] = rng.uniform(-1, 1, 4)
    X[:, 2] = rng.uniform(-0.3, 0.3, 4)
    X[:, 3] = rng.uniform(-0.1, 0.1, 4)
    cs = batch.CatchSpec(design.K, design.P, rho_in=1.0, rho_out=2.0, catch_level=0.0)
    res = batch.simulate_batch(X, P, K_PAPER, controller="lqr", catch=cs, psi_ref=0.0,
                               t_final=8.0, method="DOP853", rtol=1e-9, atol=1e-9)
    R = np.array([batch.reference_run(x, P, K_PAPER, controller="lqr", K=design.K, psi_ref=0.0,
                                      t_final=8.0).x_final for x in X])
    assert np.all(_relerr(res.x_final, R) < 1e-7)


def test_mutation_wrong_parameters_is_flagged(starts, references):
    """A deliberately wrong plant (M off by 1 %) fails the agreement criterion."""
    refs = references["corrected"]
    R = np.array([r.x_final for r in refs])
    wrong = P.copy()
    wrong[0] *= 1.01
    res = batch.simulate_batch(starts, wrong, K_PAPER, controller="corrected", t_final=3.0,
                               method="DOP853", rtol=1e-9, atol=1e-9)
    assert np.max(_relerr(res.x_final, R)) > 1e3 * 1e-9


# ----------------------------------------------------------------- events: known cases
def _straight(r0=2.0, v0=-0.5):
    """Pendulum upright at rest, robot on the x axis moving radially, k_p = k_v = 0.

    Both laws give F = tau = 0 there (E = 0, theta = thetad = 0, e_psi = 0, psi_d
    constant), so x(t) = r0 + v0 t exactly and every event time has a closed form.
    """
    return np.array([r0, 0.0, 0.0, 0.0, v0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0, 1.0, 2.0])


def _crossing_times(Pm, v0, r0, rho):
    """Times where V_c = P00 p^2 + 2 P03 p v0 + P33 v0^2 = rho along p = r0 + v0 t."""
    a, b, c = Pm[0, 0], 2 * Pm[0, 3] * v0, Pm[3, 3] * v0**2 - rho
    disc = math.sqrt(b * b - 4 * a * c)
    p_hi, p_lo = (-b + disc) / (2 * a), (-b - disc) / (2 * a)
    return (p_hi - r0) / v0, (p_lo - r0) / v0


@pytest.mark.parametrize("method", batch.METHODS)
def test_singularity_time_known(method):
    x0, k = _straight()
    for law in ("printed", "corrected"):
        res = batch.simulate_batch(x0[None], P, k, controller=law, t_final=10.0, method=method,
                                   bounds=batch.Bounds(singular_radius=0.01))
        assert res.status_names() == ["singular"]
        assert abs(res.t_end[0] - (2.0 - 0.01) / 0.5) < 1e-9
        assert abs(res.x_final[0, 0] - 0.01) < 1e-9


@pytest.mark.parametrize("method", batch.METHODS)
def test_switch_time_known_and_lqr_after_switch(design, method):
    x0, k = _straight()
    rho = 2.0
    t_sw, _ = _crossing_times(design.P, -0.5, 2.0, rho)
    cs = batch.CatchSpec(design.K, design.P, rho_in=rho, rho_out=2 * rho, catch_level=0.0)
    T = 6.0
    res = batch.simulate_batch(x0[None], P, k, controller="hybrid", catch=cs, t_final=T,
                               method=method, rtol=1e-10, atol=1e-10)
    assert abs(res.t_switch[0] - t_sw) < 1e-9
    assert res.n_switches[0] == 1 and res.mode_end[0] == 1
    # after the switch: the LQR from the switch state with psi_ref = heading at the switch
    xs = x0.copy()
    xs[0] = 2.0 - 0.5 * t_sw
    ref = batch.reference_run(xs, P, k, controller="lqr", K=design.K, psi_ref=0.0,
                              t_final=T - t_sw)
    assert _relerr(res.x_final[0], ref.x_final) < 1e-7


@pytest.mark.parametrize("method", batch.METHODS)
def test_catch_entry_dwell_exit_known(design, method):
    x0, k = _straight()
    level = 1.0
    t_in, t_out = _crossing_times(design.P, -0.5, 2.0, level)
    assert 0 < t_in < t_out < (2.0 - 0.01) / 0.5
    short = batch.CatchSpec(design.K, design.P, 1.0, 2.0, catch_level=level, dwell=1.0)
    res = batch.simulate_batch(x0[None], P, k, controller="corrected", catch=short,
                               t_final=10.0, method=method)
    assert res.status_names() == ["caught"]
    assert abs(res.t_catch[0] - t_in) < 1e-9
    assert abs(res.t_end[0] - (t_in + 1.0)) < 1e-9
    # dwell longer than the stay: exits, not caught, ends at the singularity
    long = batch.CatchSpec(design.K, design.P, 1.0, 2.0, catch_level=level,
                           dwell=(t_out - t_in) + 0.05)
    res = batch.simulate_batch(x0[None], P, k, controller="corrected", catch=long,
                               t_final=10.0, method=method)
    assert res.status_names() == ["singular"]
    assert math.isnan(res.t_catch[0])


def test_caught_at_start_and_success(design):
    x0 = np.array([0.05, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0])  # at the equilibrium
    cs = batch.CatchSpec(design.K, design.P, 1.0, 2.0, catch_level=0.01, origin_tol=0.1,
                         dwell=0.5)
    res = batch.simulate_batch(x0[None], P, K_PAPER, controller="lqr", catch=cs, t_final=5.0)
    assert res.status_names() == ["caught"] and res.t_catch[0] == 0.0
    assert abs(res.t_end[0] - 0.5) < 1e-12
    assert res.success[0]
    far = x0.copy()
    far[1] = 0.5  # sideways offset 0.5 m: caught, but not at the origin
    res = batch.simulate_batch(far[None], P, K_PAPER, controller="lqr", catch=cs, t_final=5.0)
    assert res.caught[0] and not res.success[0]
    # the LQR drives p = x cos psi + y sin psi to 0; the sideways offset is invariant
    assert abs(res.final_sideways[0] - (-0.05 * math.sin(0.3) + 0.5 * math.cos(0.3))) < 1e-9


def test_divergence_event_located():
    x0, k = _straight(r0=50.0, v0=2.0)
    res = batch.simulate_batch(x0[None], P, k, controller="corrected", t_final=100.0,
                               bounds=batch.Bounds(position_bound=60.0))
    assert res.status_names() == ["diverged"]
    assert abs(res.t_end[0] - 5.0) < 1e-9


# ----------------------------------------------------------------- determinism
def test_bit_identical_across_workers_and_chunks(design):
    X = batch.seeded_starts(48, 3, xy=5.0)
    cs = batch.CatchSpec(design.K, design.P, 2.0, 4.0, catch_level=0.01)
    runs = [batch.simulate_batch(X, P, K_PAPER, controller="hybrid", catch=cs, t_final=5.0,
                                 workers=w, chunk_size=c)
            for w, c in ((1, 48), (2, 5), (2, 7), (None, None))]
    for r in runs[1:]:
        assert r.raw.tobytes() == runs[0].raw.tobytes()
        assert r.status.tobytes() == runs[0].status.tobytes()


def test_grouping_by_mode_does_not_change_a_trajectory(design):
    """More starts are in flight than there are lanes and each step takes those in one mode
    (swing-up or catch) first: a hybrid start alone gives the bits it gives among 40."""
    k = np.array([2.964, 0.2354, 0.8948, 1.509, 1.317])  # gains that swing up and switch
    X = batch.seeded_starts(41, 3, xy=5.0)
    cs = batch.CatchSpec(design.K, design.P, 0.25, 0.5, catch_level=0.0)
    all_ = batch.simulate_batch(X, P, k, controller="hybrid", catch=cs, t_final=8.0,
                                workers=1, chunk_size=41)
    sw = np.flatnonzero(all_.n_switches > 0)
    assert 5 < len(sw) < 36  # the modes really mix in flight
    for i in (0, sw[0], sw[len(sw) // 2], sw[-1], 40):
        one = batch.simulate_batch(X[i:i + 1], P, k, controller="hybrid", catch=cs,
                                   t_final=8.0, workers=1)
        assert one.raw.tobytes() == all_.raw[i:i + 1].tobytes()


def test_per_trajectory_gains_equal_separate_runs():
    X = batch.seeded_starts(4, 9, xy=5.0)
    G = np.array([K_PAPER, K_PAPER * 2, K_PAPER * 0.5, K_PAPER])
    both = batch.simulate_batch(X, P, G, controller="corrected", t_final=2.0)
    for i in range(4):
        one = batch.simulate_batch(X[i:i + 1], P, G[i], controller="corrected", t_final=2.0)
        assert one.raw.tobytes() == both.raw[i:i + 1].tobytes()


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs,field", [
    ({"controller": "pid"}, "controller"),
    ({"method": "Euler"}, "method"),
    ({"rtol": 0.0}, "rtol"),
    ({"t_final": -1.0}, "t_final"),
    ({"controller": "hybrid"}, "catch"),
    ({"workers": 0}, "workers"),
    ({"wheels": (0.0, 0.05)}, "wheels"),
])
def test_bad_input_names_field(kwargs, field):
    X = batch.seeded_starts(2, 1)
    with pytest.raises(batch.BatchError, match=field):
        batch.simulate_batch(X, P, K_PAPER, **kwargs)


def test_bad_arrays_and_catch(design):
    with pytest.raises(batch.BatchError, match="x0"):
        batch.simulate_batch(np.zeros((3, 6)), P, K_PAPER)
    with pytest.raises(batch.BatchError, match="gains"):
        batch.simulate_batch(np.zeros((3, 7)), P, np.ones((2, 5)))
    with pytest.raises(batch.BatchError, match="params"):
        batch.simulate_batch(np.zeros((1, 7)), -P, K_PAPER)
    with pytest.raises(batch.BatchError, match="rho_out"):
        batch.CatchSpec(design.K, design.P, rho_in=2.0, rho_out=1.0, catch_level=0.1)
    with pytest.raises(batch.BatchError, match="catch.P"):
        batch.CatchSpec(design.K, -design.P, rho_in=1.0, rho_out=2.0, catch_level=0.1)
    with pytest.raises(batch.BatchError, match="bounds.rate_bound"):
        batch.Bounds(rate_bound=0.0)


@pytest.mark.parametrize("method", batch.METHODS)
def test_hybrid_agrees_with_reference_hybrid(design, method):
    """Switch times and final states vs batch.reference_hybrid (solve_ivp events, DOP853, a
    restart at each switch): checks the continuous extensions of both integrators and the
    switch logic on real swing-ups."""
    k = np.array([2.964, 0.2354, 0.8948, 1.509, 1.317])  # gains that swing up and switch
    lv = Levels(0.25, 0.5, "test")
    X = batch.seeded_starts(3, 5, xy=5.0)
    cs = batch.CatchSpec(design.K, design.P, lv.rho_in, lv.rho_out, catch_level=0.0)
    res = batch.simulate_batch(X, P, k, controller="hybrid", catch=cs, t_final=15.0,
                               method=method, rtol=1e-10, atol=1e-10)
    hl = HybridLaw("corrected", P, k, design)
    for i, x in enumerate(X):
        h = batch.reference_hybrid(hl, lv, x, t_final=15.0, t_eval=np.linspace(0, 15.0, 16),
                                   bounds=batch.Bounds(), rtol=1e-10, atol=1e-10)
        assert h.status == "completed"
        assert len(h.switches) == res.n_switches[i] >= 1
        assert abs(h.switches[0][0] - res.t_switch[i]) < 1e-7
        assert _relerr(res.x_final[i], h.x[-1]) < 1e-6


def test_driver_is_package_data_and_names_are_shared():
    """driver.c ships next to the code and is compiled verbatim; the name tuples are the
    config's (one spelling for validation and dispatch)."""
    from pathlib import Path

    from analysis.config import names
    from analysis.simulation.batch import codegen

    drv = (Path(codegen.__file__).parent / codegen.DRIVER_FILE).read_text()
    assert codegen.driver_source() == drv
    src = batch.generate_source()
    assert src.endswith(drv) and "#define WMR_PRELUDE 1" in src
    assert batch.METHODS is names.INTEGRATION_METHODS
    assert batch.STATE_NAMES is names.STATE_NAMES
    assert batch.CONTROLLERS is names.BATCH_CONTROLLERS

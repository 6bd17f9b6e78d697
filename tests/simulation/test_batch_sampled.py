"""Sampled runs of the compiled batch simulator: time series and switch logs vs solve_ivp."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.control import lqr as lqr_mod
from analysis.control.hybrid import HybridLaw, Levels
from analysis.simulation import batch
from models.parameters import PAPER_PARAMS

P = np.array(PAPER_PARAMS.as_tuple())
K_PAPER = np.array([1.0, 0.8, 0.16, 1.0, 2.0])
K_SWING = np.array([2.964, 0.2354, 0.8948, 1.509, 1.317])  # gains that swing up and switch
LV = Levels(0.25, 0.5, "test")
T_FINAL = 15.0
GRID = np.linspace(0.0, T_FINAL, 301)
TOL = 1e-10
STATE_TOL = {"RK45": 1e-8, "DOP853": 1e-5}
"""Sampled states vs the reference at tolerance 1e-10 (relative to 1 + |x|).  Up to the first
switch both take the same steps (to ~1e-13); after it the batch keeps its step size where
solve_ivp restarts, and the LQR's fast heading loop makes the two differ by the integration
error (DOP853: ~3e-6 in psid; both are that far from a run at 1e-13, see
test_sampled_states_as_accurate_as_the_reference)."""
EXACT_TOL = 1e-9
"""Switch times, switch states and the swing-up samples before the first switch (same
steps; measured ~1e-13).  The LQR alone from the start (no switch) is held to STATE_TOL: its
step sequence parts from SciPy's on last-digit differences of the compiled lane code."""


@pytest.fixture(scope="module")
def design():
    return lqr_mod.cached_design(PAPER_PARAMS)


@pytest.fixture(scope="module")
def starts():
    return batch.seeded_starts(3, 5, xy=5.0)


def _catch(design, **kw):
    return batch.CatchSpec(design.K, design.P, LV.rho_in, LV.rho_out, catch_level=0.0, **kw)


def _relerr(a, b):
    return float(np.max(np.abs(a - b) / (1.0 + np.abs(b)))) if np.size(b) else 0.0


def _on_grid(ref, grid):
    """The reference's samples at the grid points (t = 0 once; not the switch points)."""
    on = np.isin(ref.t, grid)
    t, ix = np.unique(ref.t[on], return_index=True)
    return t, ref.x[on][ix], ref.mode[on][ix], ref.psi_ref[on][ix]


def _errors(res, i, ref, grid) -> dict:
    """Differences between trajectory ``i`` of a sampled batch and a reference run."""
    t, x, mode, pr = res.sampled.series(i)
    rt, rx, rm, rp = _on_grid(ref, grid)
    log = res.sampled.switches(i)
    n_ref = len(ref.switches)
    same_grid = len(t) == len(rt) and np.array_equal(t, rt)
    out = {"same_grid": same_grid, "n_switches": (len(log), n_ref),
           "kinds": [e[1] for e in log] == [e[1] for e in ref.switches]}
    if not same_grid or len(log) != n_ref:
        return out
    pre = t < log[0][0] if log else np.zeros(len(t), bool)  # the swing-up before a catch
    pairs = list(zip(log, ref.switches, strict=True))
    out.update(state=_relerr(x, rx), pre_switch=_relerr(x[pre], rx[pre]),
               modes=bool(np.array_equal(mode, rm)), psi_ref=_relerr(pr, rp),
               switch_t=max([abs(a[0] - b[0]) for a, b in pairs], default=0.0),
               switch_x=max([_relerr(a[2], b[2]) for a, b in pairs], default=0.0),
               switch_psi_ref=max([abs(a[3] - b[3]) for a, b in pairs], default=0.0))
    return out


def _agrees(err: dict, method: str) -> bool:
    """The agreement check of a sampled batch trajectory with its reference."""
    return bool(err["same_grid"] and err["n_switches"][0] == err["n_switches"][1]
                and err["kinds"] and err["modes"] and err["state"] < STATE_TOL[method]
                and err["pre_switch"] < EXACT_TOL and err["switch_t"] < EXACT_TOL
                and err["switch_x"] < EXACT_TOL and err["switch_psi_ref"] < EXACT_TOL
                and err["psi_ref"] < EXACT_TOL)


def _reference(design, x0, method, k=K_SWING, **kw):
    hl = HybridLaw("corrected", P, k, design)
    return batch.reference_hybrid(hl, LV, x0, t_final=kw.pop("t_final", T_FINAL),
                                  t_eval=kw.pop("t_eval", GRID),
                                  bounds=kw.pop("bounds", batch.Bounds()), method=method,
                                  rtol=TOL, atol=TOL, **kw)


@pytest.mark.parametrize("method", batch.METHODS)
def test_samples_and_switch_logs_agree_with_reference(design, starts, method):
    res = batch.simulate_batch(starts, P, K_SWING, controller="hybrid", catch=_catch(design),
                               t_final=T_FINAL, method=method, rtol=TOL, atol=TOL, t_eval=GRID)
    assert res.sampled.t_eval.tolist() == GRID.tolist()
    for i, x0 in enumerate(starts):
        ref = _reference(design, x0, method)
        err = _errors(res, i, ref, GRID)
        assert _agrees(err, method), err
        assert err["n_switches"][0] >= 1 and ref.status == "completed"
        assert res.sampled.n_samples[i] == len(GRID)
        # the last sample is the end state itself (the horizon is a step end)
        assert res.sampled.x[i, -1].tobytes() == res.x_final[i].tobytes()


@pytest.mark.parametrize("method", batch.METHODS)
def test_mutated_input_fails_the_agreement_check(design, starts, method):
    """A wrong gain (swing-up) or a wrong psi_ref (LQR) must fail the agreement check."""
    x0 = starts[0]
    ref = _reference(design, x0, method)
    k_bad = K_SWING * np.array([1.0 + 1e-4, 1, 1, 1, 1])
    bad = batch.simulate_batch(x0[None], P, k_bad, controller="hybrid", catch=_catch(design),
                               t_final=T_FINAL, method=method, rtol=TOL, atol=TOL, t_eval=GRID)
    assert not _agrees(_errors(bad, 0, ref, GRID), method)
    # the LQR alone from a start near upright: psi_ref 0 vs 0.01
    x_l = np.array([0.1, 0.05, 0.2, 0.05, 0.0, 0.1, 0.0])
    ref_l = _reference(design, x_l, method, start_mode="lqr", psi_ref=0.0)
    for pr, ok in ((0.0, True), (0.01, False)):
        r = batch.simulate_batch(x_l[None], P, K_SWING, controller="lqr", catch=_catch(design),
                                 psi_ref=pr, t_final=T_FINAL, method=method, rtol=TOL,
                                 atol=TOL, t_eval=GRID)
        assert _agrees(_errors(r, 0, ref_l, GRID), method) is ok


def test_sampled_states_as_accurate_as_the_reference(design, starts):
    """Against a run at tolerance 1e-13, the batch's DOP853 samples (tol 1e-10) are no less
    accurate than solve_ivp's (their difference is integration error, not a defect)."""
    x0 = starts[0]
    fine = _on_grid(batch.reference_hybrid(HybridLaw("corrected", P, K_SWING, design), LV, x0,
                                           t_final=T_FINAL, t_eval=GRID,
                                           bounds=batch.Bounds(), rtol=1e-13, atol=1e-13),
                    GRID)[1]
    ref = _on_grid(_reference(design, x0, "DOP853"), GRID)[1]
    res = batch.simulate_batch(x0[None], P, K_SWING, controller="hybrid", catch=_catch(design),
                               t_final=T_FINAL, method="DOP853", rtol=TOL, atol=TOL,
                               t_eval=GRID)
    e_batch, e_ref = _relerr(res.sampled.x[0], fine), _relerr(ref, fine)
    assert e_batch <= 2.0 * e_ref and e_batch < STATE_TOL["DOP853"]


@pytest.mark.parametrize("method", batch.METHODS)
def test_sampling_does_not_change_the_steps(design, starts, method):
    kw = dict(controller="hybrid", catch=_catch(design), t_final=T_FINAL, method=method,
              rtol=1e-8, atol=1e-9)
    a = batch.simulate_batch(starts, P, K_SWING, **kw)
    b = batch.simulate_batch(starts, P, K_SWING, t_eval=GRID, **kw)
    assert a.sampled is None and np.all(a.raw[:, batch.OUT_FIELDS.index("n_samples")] == 0)
    for f in ("x_final", "t_end", "t_switch", "status", "n_steps", "n_rejected"):
        assert getattr(a, f).tobytes() == getattr(b, f).tobytes(), f
    if method == "RK45":  # 4th-order interpolant from the stages: no extra evaluations
        assert np.array_equal(a.nfev, b.nfev)
    else:  # 3 extra stages per step that holds grid points (as solve_ivp counts them)
        assert np.all(b.nfev > a.nfev) and np.all((b.nfev - a.nfev) % 3 == 0)


def test_early_end_marks_the_samples():
    X = batch.seeded_starts(8, 3, xy=10.0)
    grid = np.linspace(0.0, 20.0, 201)
    r = batch.simulate_batch(X, P, K_PAPER, controller="corrected", t_final=20.0, t_eval=grid)
    s = r.sampled
    assert np.all(r.t_end < 20.0)  # the paper's gains: every start stops early
    for i in range(len(X)):
        n = int(np.sum(grid <= r.t_end[i]))
        assert s.n_samples[i] == n and r.raw[i, batch.OUT_FIELDS.index("n_samples")] == n
        assert np.all(np.isfinite(s.x[i, :n])) and np.all(np.isnan(s.x[i, n:]))
        assert np.all(s.mode[i, :n] == 0) and np.all(s.mode[i, n:] == -1)
        assert np.all(np.isnan(s.psi_ref[i, n:])) and s.n_logged[i] == 0
        t, x, _, _ = s.series(i)
        assert len(t) == n and t[-1] <= r.t_end[i]


@pytest.mark.parametrize("t_eval,what", [
    ([0.0, 2.0, 1.0], "sorted"),
    ([0.0, 1.0, 3.5], r"\[0, t_final\] = \[0, 3\]"),
    ([-0.1, 1.0], r"\[0, t_final\]"),
    ([0.0, float("nan")], "finite"),
    ([0.0, float("inf")], "finite"),
    (np.zeros((2, 2)), "1-d"),
    ([], "1-d"),
])
def test_bad_t_eval_names_the_field(t_eval, what):
    X = batch.seeded_starts(2, 1)
    with pytest.raises(batch.BatchError, match=f"t_eval: .*{what}"):
        batch.simulate_batch(X, P, K_PAPER, t_final=3.0, t_eval=t_eval)


def test_input_bounds_end_the_run_where_the_reference_does(design):
    """``force_bound`` ends the run when |F| reaches it (an event on the inputs, as in the
    reference); default (inf) and a bound never reached leave the trajectory unchanged."""
    x0 = np.array([1.0, 0.5, 0.3, 2.5, 0.0, 0.0, 0.0])
    kw = dict(controller="hybrid", catch=_catch(design), t_final=5.0, method="DOP853",
              rtol=TOL, atol=TOL)
    free = batch.simulate_batch(x0[None], P, K_PAPER, **kw)
    far = batch.simulate_batch(x0[None], P, K_PAPER, bounds=batch.Bounds(force_bound=1e30),
                               **kw)
    assert far.raw.tobytes() == free.raw.tobytes()
    f_max = free.peak_input[0, 0]
    b = batch.Bounds(force_bound=0.5 * f_max)
    hit = batch.simulate_batch(x0[None], P, K_PAPER, bounds=b, t_eval=np.linspace(0, 5, 51),
                               **kw)
    ref = _reference(design, x0, "DOP853", k=K_PAPER, t_final=5.0,
                     t_eval=np.linspace(0, 5, 51), bounds=b)
    assert batch.STATUS_NAMES[hit.status[0]] == ref.status == "diverged"
    assert abs(hit.t_end[0] - ref.t[-1]) < EXACT_TOL
    assert hit.peak_input[0, 0] == pytest.approx(0.5 * f_max, rel=1e-8)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(batch.BatchError, match=r"bounds.force_bound: .*\(0, inf\]"):
            batch.Bounds(force_bound=bad)


def test_start_swing_inside_the_catch_region(design):
    """Default: a start inside the catch region is caught at t = 0 (logged); start_swing:
    swing-up first, as the reference's start_mode='swing'."""
    x0 = np.array([0.02, 0.0, 0.0, 0.02, 0.0, 0.0, 0.0])
    grid = np.linspace(0.0, 3.0, 31)
    kw = dict(controller="hybrid", catch=_catch(design), t_final=3.0, method="DOP853",
              rtol=TOL, atol=TOL, t_eval=grid)
    caught = batch.simulate_batch(x0[None], P, K_SWING, **kw)
    log = caught.sampled.switches(0)
    assert log[0][0] == 0.0 and log[0][1] == "catch" and caught.sampled.mode[0, 0] == 1
    swing = batch.simulate_batch(x0[None], P, K_SWING, start_swing=True, **kw)
    assert swing.sampled.mode[0, 0] == 0
    ref = _reference(design, x0, "DOP853", t_final=3.0, t_eval=grid, start_mode="swing")
    err = _errors(swing, 0, ref, grid)
    assert _agrees(err, "DOP853"), err

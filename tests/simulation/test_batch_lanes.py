"""The lockstep lanes of the batch integrator and the PI step-size controller."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from analysis.control import laws
from analysis.control import lqr as lqr_mod
from analysis.simulation import batch
from analysis.simulation.batch import vector
from models.parameters import PAPER_PARAMS

P = np.array(PAPER_PARAMS.as_tuple())
K_PAPER = np.array([1.0, 0.8, 0.16, 1.0, 2.0])


def _rel(a, b):
    return float(np.max(np.abs(a - b) / (1.0 + np.abs(b))))


def test_lane_rhs_matches_casadi():
    """The lane RHS (what every stage evaluates) equals the CasADi closed loop at seeded
    states, for both swing-up laws and the LQR, lane by lane."""
    X = batch.seeded_starts(8 * batch.LANES, 21, rate=3.0)
    design = lqr_mod.cached_design(PAPER_PARAMS)
    g = lqr_mod.closed_loop_function()
    for law in ("printed", "corrected"):
        f = laws.closed_loop(law, "derived")
        for s in range(0, len(X), batch.LANES):
            xd, u = batch.compiled_rhs_lanes(X[s:s + batch.LANES], P, K_PAPER, law=law)
            for lane, x in enumerate(X[s:s + batch.LANES]):
                assert _rel(xd[lane], np.asarray(f(x, P, K_PAPER, 0.0)).ravel()) < 1e-13
                assert _rel(u[lane], laws.evaluate_law(law, x, P, K_PAPER)) < 1e-13
    for s in range(0, len(X), batch.LANES):
        xd, _ = batch.compiled_rhs_lanes(X[s:s + batch.LANES], P, K_PAPER,
                                         lqr=(0.3, design.K))
        for lane, x in enumerate(X[s:s + batch.LANES]):
            assert _rel(xd[lane], np.asarray(g(x, 0.3, design.K, P)).ravel()) < 1e-13


def test_vector_function_replays_the_graph():
    """Every operation kind is emitted; an operation without a vector form is refused."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(ca.sin(x[0]) * x[1] - x[0] / x[1],
                                          ca.atan2(x[0], x[1]) + ca.sqrt(x[1] + 3.0),
                                          ca.fmax(x[0], 1.5))])
    src, off_in, off_out = vector.vector_function(f, "vec_f")
    assert off_in == [0, 2] and off_out == [0, 3]
    for token in ("V_SIN(", "V_ATAN2(", "sqrt(", "fmax(", "/"):
        assert token in src, token
    h = ca.Function("h", [x], [ca.erf(x[0])])
    with pytest.raises(NotImplementedError, match="no vector form"):
        vector.vector_function(h, "vec_h")


def test_lane_count_does_not_change_a_trajectory():
    """A start alone (three idle lanes) and among others (lanes refilled as trajectories
    end at different times) gives the same bits."""
    X = batch.seeded_starts(11, 4, xy=5.0)
    all_ = batch.simulate_batch(X, P, K_PAPER, controller="corrected", t_final=3.0,
                                workers=1, chunk_size=11)
    assert len(set(all_.nfev.tolist())) > 3  # the lanes really end at different times
    for i in (0, 5, 10):
        one = batch.simulate_batch(X[i:i + 1], P, K_PAPER, controller="corrected",
                                   t_final=3.0, workers=1)
        assert one.raw.tobytes() == all_.raw[i:i + 1].tobytes()


def test_pi_controller_fewer_rejections_same_accuracy():
    """step_beta = 0.04 (Hairer's PI controller): fewer rejected steps on the same starts,
    final states as close to the reference as SciPy's controller (to a factor 3)."""
    X = batch.seeded_starts(6, 11, xy=10.0)
    refs = np.array([batch.reference_run(x, P, K_PAPER, t_final=3.0, method="DOP853",
                                         rtol=1e-12, atol=1e-12).x_final for x in X])
    for method, rtol in (("RK45", 1e-6), ("DOP853", 1e-9)):
        kw = dict(controller="corrected", t_final=3.0, method=method, rtol=rtol, atol=rtol)
        i_ctl = batch.simulate_batch(X, P, K_PAPER, **kw)
        pi = batch.simulate_batch(X, P, K_PAPER, step_beta=0.04, **kw)
        assert pi.status_names() == i_ctl.status_names()
        assert pi.n_rejected.sum() < i_ctl.n_rejected.sum()
        e_pi = np.abs(pi.x_final - refs) / (1 + np.abs(refs))
        e_i = np.abs(i_ctl.x_final - refs) / (1 + np.abs(refs))
        assert e_pi.max() <= 3 * e_i.max() + 10 * rtol, (method, e_pi.max(), e_i.max())
    with pytest.raises(batch.BatchError, match="step_beta"):
        batch.simulate_batch(X, P, K_PAPER, step_beta=0.5)


def test_last_stage_functions_give_the_plain_bits():
    """The last-stage functions (closed loop and catch values at one state, terms shared)
    give bit for bit what the closed loop and the catch-value functions give apart, at
    seeded states, and share work (fewer instructions than the parts)."""
    from analysis.simulation.batch import codegen

    fns, last = codegen.casadi_functions(), codegen.last_stage_functions()
    X = batch.seeded_starts(32, 23, rate=3.0)
    rng = np.random.default_rng(5)
    Pm = rng.normal(size=(6, 6))
    Pm = Pm @ Pm.T
    KM = rng.normal(size=(2, 6))
    for x in X:
        for law in ("printed", "corrected"):
            xd, u, vc = (np.asarray(o).ravel() for o in last[f"sw_{law}"](x, P, K_PAPER, 0.0, Pm))
            xd0, u0 = (np.asarray(o).ravel() for o in fns[f"sw_{law}"](x, P, K_PAPER, 0.0))
            assert xd.tobytes() == xd0.tobytes() and u.tobytes() == u0.tobytes()
            assert vc.tobytes() == np.asarray(fns["catch_vc"](x, Pm)).ravel().tobytes()
        psi = x[2] + 0.4
        xd, u, vc, v = (np.asarray(o).ravel() for o in last["lqr_rhs"](x, psi, KM, P, Pm))
        xd0, u0 = (np.asarray(o).ravel() for o in fns["lqr_rhs"](x, psi, KM, P))
        assert xd.tobytes() == xd0.tobytes() and u.tobytes() == u0.tobytes()
        assert vc.tobytes() == np.asarray(fns["catch_vc"](x, Pm)).ravel().tobytes()
        assert v.tobytes() == np.asarray(fns["catch_v"](x, psi, Pm)).ravel().tobytes()
    for key, parts in (("sw_corrected", ("sw_corrected", "catch_vc")),
                       ("lqr_rhs", ("lqr_rhs", "catch_vc", "catch_v"))):
        assert last[key].n_instructions() < sum(fns[p].n_instructions() for p in parts)


def test_floor_and_ceil_take_the_vector_form():
    """floor/ceil are one vector rounding (V_FLOOR/V_CEIL), not a loop over the lanes."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(ca.floor(x[0]), ca.ceil(x[1] / x[0]))])
    src, _, _ = vector.vector_function(f, "vec_f")
    assert "V_FLOOR(" in src and "V_CEIL(" in src
    assert "for (int l" not in src


def test_split_form_reads_and_writes_the_callers_rows():
    """split: the first input from x, the outputs to o0, o1 and (the rest, concatenated)
    o2; the offsets as in the plain form."""
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    f = ca.Function("f", [x, p], [x * p, p + 1.0, x[0] - p, x[1]])
    src, off_in, off_out = vector.vector_function(f, "vec_f", split=True)
    plain = vector.vector_function(f, "vec_f")
    assert (off_in, off_out) == (plain[1], plain[2])
    for token in ("= x[0];", "= x[1];", "= in[2];", "o0[1] =", "o1[0] =", "o2[0] =", "o2[1] ="):
        assert token in src, token
    assert "out[" not in src and "in[0]" not in src

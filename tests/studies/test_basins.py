"""Basins, gain maps and tuning: grids, metrics, objective, reproducibility, saving, Dask."""

from __future__ import annotations

import math

import numpy as np
import pytest
from config_factory import make_config

from analysis.config.sections.hybrid import HybridSettings
from analysis.config.sections.roa import ROASettings
from analysis.config.sections.sweep import SweepConfigError, SweepSettings
from analysis.simulation import batch
from analysis.studies import sweep
from analysis.studies.roa import resolve_levels
from analysis.studies.sweep import basins, tuning
from analysis.studies.sweep import store as sweep_store


def _config(tmp_path=None, **sweep_over):
    sec = dict(sweep_over)
    if tmp_path is not None:
        sec.setdefault("out_dir", str(tmp_path))
    return make_config("configs/paper.toml", **({"sweep": sec} if sec else {}))


def _ctx(cfg):
    return basins.context(cfg, SweepSettings.from_config(cfg, quick=True))


@pytest.fixture(scope="module")
def ctx():
    cfg = _config()
    return basins.context(cfg, SweepSettings.from_config(cfg, quick=True))


# ----------------------------------------------------------------- grids
def test_named_and_custom_grids(ctx):
    st = ctx.settings
    g = basins.parse_grid("theta,xy,gains", st, 5)
    assert [x.label if isinstance(x, basins.Grid) else x for x in g] == ["theta", "xy", "gains"]
    assert g[0].axes[0].name == "theta" and g[0].axes[1].name == "thetad"
    (c,) = basins.parse_grid("x=-2:2:3,psid=0:1:4", st)
    X = c.starts(st.resolved_base_state)
    assert X.shape == (12, 7)
    # row-major over (axis1, axis0); other coordinates from the base state
    assert np.allclose(X[:3, 0], [-2, 0, 2]) and np.allclose(X[::3, 5], np.linspace(0, 1, 4))
    keep = [i for i in range(7) if i not in (0, 5)]
    assert np.allclose(X[:, keep], np.asarray(st.resolved_base_state)[keep])
    assert len(basins.parse_grid("all", st)) == 3


@pytest.mark.parametrize("spec,msg", [
    ("foo", "unknown grid"), ("x=-1:1:5", "exactly two axes"), ("q=0:1:3,x=0:1:3", "axis 'q'"),
    ("x=1:0:3,y=0:1:3", "lo < hi"), ("x=0:1:1,y=0:1:3", "integer >= 2"),
    ("x=0:1:2.5,y=0:1:3", "integer >= 2"), ("x=0:a:3,y=0:1:3", "numbers"),
    ("x=0:1:3,x=0:2:3", "must differ"), ("x=0:1:2000,y=0:1:2000", "exceed"),
    ("", "empty"), (" , ", "empty"),
])
def test_bad_grid_names_the_field(ctx, spec, msg):
    with pytest.raises(SweepConfigError, match="--grid") as ei:
        basins.parse_grid(spec or ",", ctx.settings)
    assert msg in str(ei.value)


# ----------------------------------------------------------------- maps and metrics
def test_basin_map_metrics_consistent(ctx):
    (g,) = basins.parse_grid("x=-30:30:4,y=-30:30:4", ctx.settings)
    m = basins.basin_map(ctx, g, "hybrid")
    r, s = m.result, m.summary
    assert s["n"] == 16 and sum(s["status_counts"].values()) == 16
    assert s["success_rate"] == pytest.approx(np.mean(r.success))
    cls = basins.classify(r)
    assert np.array_equal(cls == 0, r.success)
    assert np.all(r.final_radius[r.success] <= ctx.origin_tol)
    # success = caught at the origin; the wheel torques are the derived map of (F, tau)
    d, R = ctx.wheels
    assert np.all(r.peak_wheel_torque.max(axis=1) <= R / 2 * (r.peak_input[:, 0]
                                                             + r.peak_input[:, 1] / d) + 1e-9)


def test_wheel_torque_peak_known_case(ctx):
    """LQR from a pure position offset: peak |tau_l| = |tau_r| = R/2 |F| at t = 0."""
    x0 = np.array([[0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    r = batch.simulate_batch(x0, ctx.params, ctx.gains, controller="lqr", catch=ctx.catch,
                             psi_ref=0.0, t_final=0.01, wheels=(0.2, 0.05))
    F0 = -ctx.catch.K[0, 0] * 0.5  # u = -K z, z = (p, 0, 0, 0, 0, 0)
    assert r.peak_input[0, 1] < 1e-12
    assert r.peak_wheel_torque[0, 0] == pytest.approx(0.05 / 2 * abs(F0), rel=1e-2)
    assert r.peak_wheel_torque[0, 0] == pytest.approx(r.peak_wheel_torque[0, 1], rel=1e-9)


# ----------------------------------------------------------------- objective and tuning
def _fake_result(success_t, torque, n_cand, n):
    """A BatchResult with given catch times (NaN: not caught) and peak wheel torques."""
    out = np.zeros((n_cand * n, batch.NOUT))
    col = {f: i for i, f in enumerate(batch.OUT_FIELDS)}
    t = np.asarray(success_t, float).ravel()
    out[:, col["t_catch"]] = t
    out[:, col["peak_tau_l"]] = np.asarray(torque, float).ravel()
    status = np.where(np.isnan(t), 0, 1).astype(np.int32)
    res = batch.BatchResult.from_raw(out, status)
    res.origin_tol = 0.1
    return res


def test_objective_is_lexicographic_and_respects_torque_bound():
    nan = math.nan
    # candidate 0: 3 successes, slow; candidate 1: 2 successes, fast; 2: 3 slow but one
    # exceeds the torque bound
    t = [[19, 19, 19, nan], [1, 1, nan, nan], [19, 19, 19, nan]]
    tq = [[1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 9, 1]]
    J = tuning.objective_values(_fake_result(t, tq, 3, 4), 3, 4, 20.0, 5.0)
    assert J[0] < J[1]  # one more success beats any catch time
    assert J[2] > J[0] and J[2] == pytest.approx(J[1] + 0.5 / 4 * (19 + 19 - 1 - 1) / 4 / 20)
    t2 = [[5, 5, 5, nan]]
    J2 = tuning.objective_values(_fake_result(t2, [[1] * 4], 1, 4), 1, 4, 20.0, 5.0)
    assert J2[0] < J[0]  # same successes, faster
    assert J[0] == pytest.approx(-0.75 + 0.5 / 4 * (19 * 3 + 20) / 4 / 20)


def test_tuning_reproducible_and_not_worse_than_paper(ctx):
    a = tuning.tune(ctx)
    b = tuning.tune(ctx)
    assert a.gains == b.gains and a.rho_in == b.rho_in and a.objective == b.objective
    # the paper's gains are in the initial population: tuned is never worse on the tuning set
    assert (a.train["tuned"]["success_within_torque_bound"]
            >= a.train["paper"]["success_within_torque_bound"])
    lo = [b_[0] for b_ in ctx.settings.tune_bounds]
    hi = [b_[1] for b_ in ctx.settings.tune_bounds]
    v = np.append(a.vector(), a.rho_in)
    assert np.all(v >= np.array(lo) * (1 - 1e-12)) and np.all(v <= np.array(hi) * (1 + 1e-12))
    assert a.settings["robust_search"].startswith("start k on parameter set k mod")  # default
    for label in ("paper", "tuned"):
        r = a.robust[label]
        assert r["n_sets"] == 16 + ctx.settings.robust_samples and len(r["per_set"]) == 1 + r[
            "n_sets"] and r["n_starts"] == ctx.settings.robust_starts
        assert 0 <= r["worst"] <= r["robust_success"] <= 1


def test_robust_search_and_zero_error_score(ctx):
    """With tune_robust the search spreads its starts over the parameter sets; with zero
    error every perturbed set is the nominal plant, so every rate is the nominal one."""
    c2 = basins.Context(**{**ctx.__dict__, "settings": ctx.settings.replace(
        tune_robust=True, robust_error=0.0)})
    t = tuning.tune(c2)
    assert t.settings["robust_search"].startswith("start k on parameter set k mod 19")
    nominal = basins.Context(**{**ctx.__dict__, "settings": ctx.settings.replace(
        tune_robust=False)})
    assert tuning.tune(nominal).settings["robust_search"] == "nominal parameters only"
    r = t.robust["tuned"]
    assert r["per_set"] == [r["nominal"]] * len(r["per_set"]) and r["worst"] == r["nominal"]


def test_simulated_level_definition(ctx):
    """All boundary starts at rho_sim are caught by the LQR; the next bisection level fails."""
    lv = ctx.levels
    st = ctx.settings
    X = basins.boundary_starts(ctx.catch.P, lv.rho_sim, st.roa_starts, st.seed)
    V = np.array([batch.catch_value(x, 0.0, ctx.catch.P) for x in X])
    # on the level set (e_psi is wrapped to (-pi, pi] and s(theta) is clipped at |s| = 2,
    # so a start past either is off it)
    plain = (np.abs(X[:, 2]) <= math.pi) & (np.abs(X[:, 3]) < math.pi)
    assert plain.sum() >= len(X) // 2
    assert np.allclose(V[plain], lv.rho_sim, rtol=1e-9)
    cs = batch.CatchSpec(ctx.catch.K, ctx.catch.P, 1.0, 2.0, catch_level=1e-3 * lv.rho_sim)
    r = batch.simulate_batch(X, ctx.params, ctx.gains, controller="lqr", catch=cs, psi_ref=0.0,
                             t_final=st.roa_t_final, wheels=ctx.wheels, bounds=ctx.bounds)
    assert np.all(r.caught)


def test_levels_are_the_roa_studys(ctx):
    """The sweep's hybrid uses analysis.studies.roa's switch levels (one rule for the suite)."""
    lv = resolve_levels(ctx.config, HybridSettings.from_config(ctx.config),
                        ROASettings.from_config(ctx.config, quick=True))
    assert (ctx.catch.rho_in, ctx.catch.rho_out) == (lv.rho_in, lv.rho_out)
    assert ctx.levels.source == lv.source
    sweep_catch = {"catch_level": 0.001}
    c2 = _ctx(make_config(sweep=sweep_catch, hybrid={"rho_in": 0.5, "rho_out": 0.75}))
    assert (c2.catch.rho_in, c2.catch.rho_out) == (0.5, 0.75)
    with pytest.raises(ValueError, match="hybrid.rho_out"):
        _ctx(make_config(sweep=sweep_catch, hybrid={"rho_in": 0.5, "rho_out": 0.4}))


# ----------------------------------------------------------------- saving and the report
def test_save_load_round_trip(tmp_path, ctx):
    grids = basins.parse_grid("x=-5:5:3,y=-5:5:3", ctx.settings)
    sr = sweep.run(ctx, grids + ["gains"], ("corrected", "hybrid"))
    files = sweep_store.save_run(sr, tmp_path / "r", "abc", ctx)
    assert files["npz"].endswith(".npz") and files["json"].endswith(".json")
    back, key = sweep_store.load_run(tmp_path / "r")
    assert key == "abc" and len(back.maps) == len(sr.maps)
    for m0, m1 in zip(sr.maps, back.maps, strict=True):
        assert m0.result.raw is not None
        for f in sweep_store.RES_FIELDS:
            assert np.array_equal(np.asarray(getattr(m0.result, f)),
                                  np.asarray(getattr(m1.result, f)), equal_nan=True)
        assert m1.summary["success_rate"] == m0.summary["success_rate"]
    assert [g.label for g in back.gain_maps] == [g.label for g in sr.gain_maps]
    assert [g.label for g in sr.gain_maps] == [
        "k_p-k_v/corrected/paper", "k_p-k_v/hybrid/paper", "k_E-rho_in/hybrid/paper"]
    for g0, g1 in zip(sr.gain_maps, back.gain_maps, strict=True):
        for f in sweep_store.GAIN_MAP_ARRAYS:
            assert np.array_equal(np.asarray(getattr(g0, f)), np.asarray(getattr(g1, f)),
                                  equal_nan=True)
        assert g0.status.shape == (ctx.settings.gain_map_n,) * 2


# ----------------------------------------------------------------- Dask
def test_dask_local_cluster_matches_local_run(ctx):
    distributed = pytest.importorskip("dask.distributed")
    (g,) = basins.parse_grid("theta=-3:3:4,thetad=-2:2:3", ctx.settings)
    local = basins.basin_map(ctx, g, "hybrid")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tcp://127.0.0.1:")
        ctx_d = basins.Context(**{**ctx.__dict__,
                                  "settings": ctx.settings.replace(scheduler=addr,
                                                                   chunk_size=5)})
        remote = basins.basin_map(ctx_d, g, "hybrid")
    assert remote.result.raw.tobytes() == local.result.raw.tobytes()
    assert remote.result.status.tobytes() == local.result.status.tobytes()
    assert remote.summary["success_rate"] == local.summary["success_rate"]


def test_dask_unreachable_scheduler_is_a_clear_error(ctx):
    pytest.importorskip("dask.distributed")
    X0, prm, opt = batch.pack_inputs(batch.seeded_starts(2, 1), ctx.params, ctx.gains)
    with pytest.raises(batch.DistributedError, match="cannot connect"):
        batch.run_on_dask("tcp://127.0.0.1:9", batch.generate_source(), X0, prm, opt,
                                timeout=1.0)

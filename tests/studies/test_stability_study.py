"""The stability study (analysis.studies.lyapunov.energy*): identities, mutations, known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from analysis import config as config_mod
from analysis.claims.lyapunov.energy import study_context
from analysis.control import laws
from analysis.numerics import signcheck
from analysis.studies.lyapunov import energy as st
from analysis.studies.lyapunov import heading as sh
from analysis.studies.lyapunov import symbolic as sy
from models import printed as pr
from models import symbols as s


@pytest.fixture(scope="module")
def cfg():
    return config_mod.load(None)


def test_corrected_energy_identity_to_rounding_and_sign_flip_fails(cfg):
    ctx = study_context(cfg, "corrected", quick=True)
    k0 = ctx.k_swing
    X = ctx.box.sample(2048, seed=99)
    vd = signcheck.evaluate(ctx.fn("VE_dot", k0), X)
    closed = signcheck.evaluate(ctx.fn("eq27", k0), X)       # (27) as printed
    scale = 1.0 + np.abs(vd)
    assert np.max(np.abs(vd - closed) / scale) < 1e-12
    edot = signcheck.evaluate(ctx.fn("Edot", k0), X)
    e25c = signcheck.evaluate(ctx.fn("eq25_corr", k0), X)    # (25) with the factor E
    assert np.max(np.abs(edot - e25c) / (1 + np.abs(edot))) < 1e-12
    ok = ctx.check("eq27_sign", ctx.fn("VE_dot", k0), V=ctx.fn("V_E"))
    assert ok.verdict == signcheck.HOLDS_SAMPLED and ok.violation_fraction == 0.0
    # mutation: k_E -> -k_E pumps energy; the same check must fail with a real violation
    k_bad = k0.copy()
    k_bad[0] = -k_bad[0]
    bad = signcheck.sign_check(ctx.fn("VE_dot", k_bad), ctx.box, n_samples=1 << 12,
                               seed=ctx.st.seed, tolerance=ctx.st.tolerance, local_starts=2)
    assert bad.verdict == signcheck.FAILS and bad.violation_fraction > 0.3
    assert bad.max_vdot > 1.0
    vd_bad = signcheck.evaluate(ctx.fn("VE_dot", k_bad), X)
    assert np.max(np.abs(vd_bad - signcheck.evaluate(ctx.fn("eq27", k_bad), X))) < 1e-10


def test_damping_ratio_known_answers():
    d = sh.damping_ratio(0.8, 0.16, 1.0)
    assert d["zeta"] == pytest.approx(0.16 / (2 * math.sqrt(0.8)), rel=1e-12)
    assert d["zeta_from_eigenvalues"] == pytest.approx(d["zeta"], rel=1e-10)
    crit = sh.damping_ratio(0.8, 2 * math.sqrt(0.8 * 1.1), 1.1)
    assert crit["zeta"] == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ValueError, match="M_eff"):
        sh.damping_ratio(0.8, 0.16, 0.0)


def test_quick_study_results_are_typed_and_cached(cfg):
    ctx = study_context(cfg, "printed", quick=True)
    assert ctx.st.quick and ctx.st.n_samples == 4096 and ctx.st.local_starts == 2
    res = st.study_eq27(ctx)
    assert isinstance(res, st.Eq27Study) and res.sign.verdict == signcheck.FAILS
    assert st.study_eq27(ctx).sign is res.sign          # one computation per context
    tr = st.trajectory(ctx)
    assert isinstance(tr, st.TrajectoryStudy) and tr.t.size == ctx.st.trajectory_points
    assert tr.t_requested == min(10.0, float(cfg.simulation["t_final"]))
    sl = st.sign_slice(ctx, res.sign, "VE_dot", swing=True)
    assert sl is not None and np.asarray(sl.grid["values"]).shape == (61, 61)


def test_exact_identities_of_the_corrected_law_and_their_mutations():
    from analysis.studies.lyapunov import symbolic as sy
    from models import printed as pr
    from models import symbols as s

    assert sy.eq30("corrected").proved and not sy.eq30("printed").proved
    assert sy.eq27("corrected").proved and not sy.eq27("printed").proved
    assert sy.eq21().proved and all(i.proved for i in sy.eq32_33())
    step, flipped, uses_F = sy.eq22_derivation()
    assert not step.proved and flipped.proved and not uses_F
    # the exact test is not fooled by a tiny term, and the cheap screen disproves at once
    tiny = sy.eq30("corrected").residual + sp.Rational(1, 10**12) * s.thetad
    assert not sy.is_identity(tiny) and sy.nonzero_somewhere(tiny)
    assert not sy.nonzero_somewhere(sp.sin(s.theta)**2 + sp.cos(s.theta)**2 - 1)
    assert sy.is_identity(sp.sin(2 * s.theta) - 2 * sp.sin(s.theta) * sp.cos(s.theta))
    c, w = sy.eq27_sign_factor()
    assert sp.expand(pr.LAW27.expr + c * w**2) == 0


def test_high_precision_record_of_a_counterexample(cfg):
    from analysis.studies.lyapunov import symbolic as sy

    ctx = study_context(cfg, "printed", quick=True)
    res = st.study_eq30(ctx)
    r = res.residual
    h = sy.high_precision(sy.eq30("printed").residual, r.counterexample, ctx.p, ctx.k, "==0",
                          double=r.vdot)
    assert h["digits"] == 50 and h["sign_survives"] and h["relative_difference"] < 1e-12
    assert float(h["value"]) == pytest.approx(r.vdot, rel=1e-12)
    assert sy.high_precision(sy.eq30("printed").residual, None, ctx.p, ctx.k, "==0") is None


def test_exact_results_are_cached_on_disk_and_equal_fresh_ones(tmp_path, monkeypatch, fresh_caches):
    monkeypatch.setattr(sy, "CACHE_DIR", tmp_path)
    sy.closed_loop.cache_clear()
    try:
        loop = sy.closed_loop("printed")
        assert len(list(tmp_path.glob("loop-printed-*.pkl"))) == 1
        sy.closed_loop.cache_clear()
        assert sy.closed_loop("printed") == loop == sy.closed_loop_of(
            "printed", laws.law_records("printed"))
    finally:
        sy.closed_loop.cache_clear()
    rate = sy.unit_heading_rate(loop) + pr.k_psidot * loop.e_psidot**2
    unit = sp.sin(s.psi)**2 + sp.cos(s.psi)**2 - 1
    for expr in (rate, rate + s.thetad * sp.sin(s.theta)**2, unit):
        fresh = sy.decide_identity(expr)
        assert sy.is_identity(expr) is fresh and sy.is_identity(expr) is fresh  # stored, then read
    assert len(list(tmp_path.glob("identity-*.pkl"))) == 3
    assert sy.is_identity(unit) and not sy.is_identity(unit + 1)

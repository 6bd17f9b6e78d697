"""The catch LQR design: known answers, the Riccati residual and margins, mutations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

from analysis.config.sections.lqr import LQRSettings
from analysis.control import lqr
from models.parameters import PAPER_PARAMS


# ---------------------------------------------------------------- LQR known answers
@pytest.mark.parametrize("Q,R", [(1.0, 1.0), (4.0, 0.25), (0.3, 7.0)])
def test_scalar_integrator_closed_form(Q, R):
    # A = 0, B = 1: the Riccati equation -S^2/R + Q = 0 gives S = sqrt(QR), K = S/R
    K, S, E = lqr.lqr_gain(np.zeros((1, 1)), np.ones((1, 1)), np.array([[Q]]), np.array([[R]]))
    assert S[0, 0] == pytest.approx(math.sqrt(Q * R), rel=1e-12)
    assert K[0, 0] == pytest.approx(math.sqrt(Q * R) / R, rel=1e-12)
    assert E[0].real == pytest.approx(-math.sqrt(Q / R), rel=1e-12)
    absr, _ = lqr.riccati_residual(np.zeros((1, 1)), np.ones((1, 1)), np.array([[Q]]),
                                   np.array([[R]]), S)
    assert absr < 1e-12


def test_riccati_residual_and_scipy_agree():
    d = lqr.design(PAPER_PARAMS)
    assert d.riccati_residual < 1e-9
    P_sp = solve_continuous_are(d.Ac, d.Bc, d.Q, d.R)
    assert np.max(np.abs(d.P - P_sp)) < 1e-9 * max(1.0, np.max(np.abs(P_sp)))
    assert d.scipy_difference < 1e-9 * np.max(np.abs(P_sp))
    assert np.all(d.eigenvalues.real < 0)
    # K = R^-1 B^T P
    assert np.allclose(d.K, np.linalg.solve(d.R, d.Bc.T @ d.P), atol=1e-10)


def test_riccati_residual_detects_a_wrong_solution():
    d = lqr.design(PAPER_PARAMS)
    absr, _ = lqr.riccati_residual(d.Ac, d.Bc, d.Q, d.R, d.P * 1.01)  # mutation
    assert absr > 1e-3


def test_lqr_margins_meet_the_lqr_guarantee():
    d = lqr.design(PAPER_PARAMS)
    for m in d.margins:
        # single-input LQR with diagonal R: |1 + L(jw)| >= 1, phase margin >= 60 deg
        assert m.return_difference_min >= 1 - 1e-6
        assert m.phase_margin_deg >= 60 - 1e-6
        assert m.gain_margin <= 0.5 + 1e-9 or not math.isfinite(m.gain_margin)
    # mutation: halving the forward gain leaves an unstable loop (gain margin ~0.45 < 0.5)
    bad = d.K.copy()
    bad[0] *= 0.4
    assert np.max(np.linalg.eigvals(d.Ac - d.Bc @ bad).real) > 0


def test_cached_design_is_keyed_by_settings():
    d0 = lqr.cached_design(PAPER_PARAMS)
    assert lqr.cached_design(PAPER_PARAMS, LQRSettings()) is d0
    d1 = lqr.cached_design(PAPER_PARAMS, LQRSettings(Q=(1.0, 1.0, 20.0, 1.0, 1.0, 1.0)))
    assert d1 is not d0 and not np.allclose(d1.K, d0.K)


def test_disk_cached_design_equals_a_fresh_design(tmp_path, monkeypatch, fresh_caches):
    import dataclasses

    st = LQRSettings(Q=(1.0, 2.0, 10.0, 1.0, 1.0, 1.0))
    fresh = lqr.design(PAPER_PARAMS, st)
    lqr._cached_design.cache_clear()
    first = lqr.cached_design(PAPER_PARAMS, st)
    assert list((tmp_path / lqr.CACHE_DIR).glob("*.pkl"))
    lqr._cached_design.cache_clear()

    def no_design(*a, **k):
        raise AssertionError("the cached design must not be recomputed")

    monkeypatch.setattr(lqr, "design", no_design)
    again = lqr.cached_design(PAPER_PARAMS, st)
    lqr._cached_design.cache_clear()
    for d in (first, again):
        for f in dataclasses.fields(fresh):
            a, b = getattr(d, f.name), getattr(fresh, f.name)
            if isinstance(b, np.ndarray):
                assert np.array_equal(a, b), f.name
            else:  # repr: exact for floats, and nan (an absent crossover) equals nan
                assert repr(a) == repr(b), f.name

"""Reproducible SOS levels (:mod:`analysis.numerics.sos_level`): the grid, the retries and
the rejection reasons."""

from __future__ import annotations

import pytest
from sos_problems import planar as _planar

from analysis.numerics import sos, sos_level, sos_verify


def test_rejection_kinds_are_told_apart():
    kinds = {sos_verify.rejection_kind("optimal", 1e-3, True),
             sos_verify.rejection_kind("infeasible", None, False),
             sos_verify.rejection_kind("optimal", -1e-3, False),
             sos_verify.rejection_kind("solver_error: Clarabel failed", None, False),
             sos_verify.rejection_kind("optimal", 1e-6, False),
             sos_verify.rejection_kind("optimal_inaccurate", -1e-3, False)}
    assert kinds == {"", "infeasible", "solver-failed", "exact-check-failed"}
    assert set(sos_verify.REJECTIONS) == kinds - {""}
    # only an accurate optimum with t < 0 is a proof of infeasibility
    assert sos_verify.rejection_kind("optimal_inaccurate", -1e-3, False) == "solver-failed"


def test_grid_level_is_the_last_grid_level_the_rigorous_check_passes():
    lev = sos_level.grid_level(_planar(), 3.0, grid=32, cross_check=False)
    assert lev.certified and lev.rho == pytest.approx(10 * 3 / 32, rel=2e-5)  # k = 10
    above = [a for a in lev.attempts if a.rho > lev.rho]
    assert above and not any(a.ok for a in above)  # the next grid level failed ...
    assert {a.rejection for a in above} <= {"infeasible", "exact-check-failed"}
    assert all(a.tries and a.rejection in sos_verify.REJECTIONS for a in above)  # ... and why
    counts = sos_level.rejections(lev)
    assert sum(counts.values()) == len(above)
    # a problem the solver accepts nowhere: no certificate, and the record says why
    none = sos_level.grid_level(_planar(margin=5.0), 1.0, grid=8, cross_check=False)
    assert not none.certified and none.rho == 0.0 and "accepted no level" in none.reason


def test_where_the_bisection_ends_does_not_change_the_level(monkeypatch):
    """The numerical bisection ends lower (a solver 'fails' above 0.5) or its solves are
    all accepted: the rigorous walk on the grid ends at the same level."""
    ref = sos_level.grid_level(_planar(), 3.0, grid=32, cross_check=False)
    for cut in (0.5, 4.0):
        def fake(prog, rho, psd_tol, residual_tol, settings=None, cut=cut):
            ok = rho <= cut
            return [sos.SolveCheck(rho, "fake", "optimal" if ok else "solver_error: fake", ok,
                                   [], ok, 0.0, ok, 0.0)]
        monkeypatch.setattr(sos_level, "numerical", fake)
        lev = sos_level.grid_level(_planar(), 3.0, grid=32, cross_check=False)
        assert lev.certified and lev.rho == ref.rho
        assert lev.rho_numerical != ref.rho_numerical


def test_a_failed_solver_is_retried_before_a_level_counts_as_rejected(monkeypatch):
    real = sos_verify.verify

    def flaky(problem, rho, digits=6, solver="CLARABEL", solver_opts=None):
        if solver == "CLARABEL" and not solver_opts:  # the default setting always errors
            return sos_verify.Verification(rho, str(rho), False,
                                           reason="interior re-solve returned solver_error",
                                           interior_status="solver_error: injected",
                                           rejection="solver-failed")
        return real(problem, rho, digits, solver, solver_opts)

    monkeypatch.setattr(sos_verify, "verify", flaky)
    ver = sos_level.rigorous(_planar(), 0.9)
    assert ver.ok and [t["setting"] for t in ver.tries][:1] == ["Clarabel"]
    assert ver.tries[0]["rejection"] == "solver-failed" and len(ver.tries) == 2
    only = sos_level.rigorous(_planar(), 0.9, settings=sos_level.RIGOROUS_SETTINGS[:1])
    assert not only.ok and only.rejection == "solver-failed"
    assert only.reason.startswith("solver-failed:")
    # an infeasible level is not retried: the solver proved there is no PSD point
    monkeypatch.setattr(sos_verify, "verify", real)
    bad = sos_level.rigorous(_planar(), 1.5)
    assert not bad.ok and bad.rejection == "infeasible" and len(bad.tries) == 1


def test_grid_level_input_errors():
    with pytest.raises(sos.SOSError, match="rho_cap"):
        sos_level.grid_level(_planar(), 0.0)
    with pytest.raises(sos.SOSError, match="grid"):
        sos_level.grid_level(_planar(), 1.0, grid=1)

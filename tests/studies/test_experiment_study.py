"""The Section 4 study: assessment, energy monotonicity, robust runs, PD damping
(:mod:`analysis.studies.simulate`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from config_factory import make_config
from scipy.integrate import solve_ivp

from analysis import config as config_mod
from analysis.control import laws
from analysis.simulation.single import simulate
from analysis.studies import simulate as ex
from models.dynamics import functions

PAPER = config_mod.load()
NO_PD = {"k_p": 0.0, "k_v": 0.0}


def test_printed_energy_law_drives_the_pendulum_to_the_bottom():
    res = simulate(make_config(gains=NO_PD), law="printed", t_final=25.0)
    a = ex.assess(res)
    assert res.status == "completed"
    assert a.energy_final_level == "bottom" and not a.energy_monotone
    assert res.E[-1] == pytest.approx(-2 * PAPER.params.m * PAPER.params.g * PAPER.params.l,
                                      abs=1e-3)


def test_flipped_k_E_law_is_caught_by_the_monotonicity_check():
    """Mutation: the corrected law with its energy gain's sign flipped (k_E -> -k_E)."""
    p = np.array(PAPER.params.as_tuple())
    k = laws.gains_vector({**PAPER.gains, **NO_PD})
    mf = functions()
    x0 = np.asarray(mf.paper_to_min(PAPER.initial_state)).ravel()
    f = laws.closed_loop("corrected")

    def run(kE):
        kk = k.copy()
        kk[0] = kE
        sol = solve_ivp(lambda t, x: np.asarray(f(x, p, kk, 0.0)).ravel(), (0, 12), x0,
                        method="DOP853", rtol=1e-10, atol=1e-10, t_eval=np.linspace(0, 12, 600))
        return np.asarray(mf.swing_up_min.map(sol.y.shape[1])(sol.y, p)).ravel()

    ok, _ = ex.energy_monotonicity(run(+1.0), tol=1e-6)
    bad, rise = ex.energy_monotonicity(run(-1.0), tol=1e-6)
    assert ok and not bad and rise > 1e-2


def test_robust_run_variants():
    cfg = make_config(gains={"k_E": 0.0, **NO_PD})
    rr = ex.robust_run(cfg, "coast", "corrected", t_final=2.0)
    assert rr.consistent and set(rr.variants) == {"tight", "paper_form"}
    assert rr.variants["tight"].rtol == pytest.approx(cfg.simulation["rtol"] * 0.1)
    assert rr.variants["paper_form"].form == "paper"
    assert set(rr.assessments) == {"base", "tight", "paper_form"}


def test_robust_run_is_cached_on_disk_by_its_inputs_and_equals_a_fresh_run(tmp_path, monkeypatch,
                                                                           fresh_caches):
    monkeypatch.setattr(ex, "CACHE_DIR", tmp_path)
    cfg = make_config(gains={"k_E": 0.0, **NO_PD})
    first = ex.robust_run(cfg, "coast", "corrected", t_final=1.0)
    assert len(list(tmp_path.glob("coast-corrected-*.pkl"))) == 1
    again = ex.robust_run(cfg, "coast", "corrected", t_final=1.0)  # read back
    fresh = ex._robust_run(cfg, "coast", "corrected", "derived", None, 1.0,
                           ex.SimulationSettings.from_config(cfg), 0.0)
    for run in (again, fresh):
        assert run.differing == first.differing and run.assessments == first.assessments
        np.testing.assert_array_equal(run.base.x_min, first.base.x_min)
        np.testing.assert_array_equal(run.variants["paper_form"].x_paper,
                                      first.variants["paper_form"].x_paper)
    other = ex.robust_run(cfg, "coast", "corrected", t_final=1.5)  # another horizon: a new key
    assert other.base.t[-1] == pytest.approx(1.5)
    ex.robust_run(make_config(gains={"k_E": 0.1, **NO_PD}), "coast", "corrected", t_final=1.0)
    assert len(list(tmp_path.glob("coast-corrected-*.pkl"))) == 3


def test_critical_gains_and_pd_damping():
    assert ex.critical_gains(PAPER)["k_v"] == pytest.approx(2 * math.sqrt(0.8 * 1.1))
    d = ex.pd_damping(PAPER)
    assert not d.damped and max(d.zetas) < 1
    assert ex.pd_damping(make_config(gains={"k_v": 3.0})).damped
    assert ex.experiment_gains(PAPER, "section4") is None
    assert ex.experiment_gains(PAPER, "swing_up_only")["k_p"] == 0.0
    with pytest.raises(ValueError, match="experiment"):
        ex.experiment_gains(PAPER, "nope")


def test_settings_resolve_quick_mode():
    full = ex.ExperimentSettings.from_config(PAPER)
    quick = ex.ExperimentSettings.from_config(PAPER, quick=True)
    assert full.t_final is None and full.law_change_states == laws.CHECK_STATES
    assert quick.t_final == pytest.approx(10.0) and quick.law_change_states == 40
    short = make_config(simulation={"t_final": 3.0})
    assert ex.ExperimentSettings.from_config(short, quick=True).t_final == pytest.approx(3.0)

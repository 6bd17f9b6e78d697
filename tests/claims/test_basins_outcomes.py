"""Two outcomes of every sweep claim from the production path (``command_study`` then
``decide_*``) on mutated configs: tiny grids, quick settings.

Mutations: the base state moved into the catch set near the origin (tiny theta map around
upright) with a short dwell or a weak position gain, so the laws catch every start; a
horizon shorter than the dwell, so no run is decided; tuning bounds narrowed around gains
known to work; the config's own gains set to such gains.
"""

from __future__ import annotations

import functools
import json

import pytest
from config_factory import make_config

from analysis.claims import sweep as claims
from analysis.config.sections.sweep import SweepSettings
from analysis.studies import sweep
from analysis.studies.sweep import basins, tuning

COVERED: set[str] = {"sweep.basin.printed", "sweep.basin.corrected", "sweep.basin.hybrid",
                     "sweep.tuned_hybrid"}
CONTROLLERS = ("printed", "corrected", "hybrid")
GOOD = {"k_E": 8.624, "k_p": 1.521, "k_v": 3.434, "k_psi": 1.209, "k_psidot": 1.403,
        "rho_in": 0.9439}
"""Gains and switch level found by the default (full) tuning."""
NEAR = {"base_state": [0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], "theta_range": [-1e-3, 1e-3],
        "thetad_range": [-1e-3, 1e-3]}
WEAK = {"k_E": 1.0, "k_p": 0.01, "k_v": 0.16, "k_psi": 1.0, "k_psidot": 2.0}


def _config(sweep_over: dict, **top):
    return make_config("configs/mutated.toml", sweep=sweep_over, **top)


@functools.cache
def _study(key: str, controllers: tuple[str, ...], tune: bool, out: str):
    spec = json.loads(key)
    cfg = _config({**spec["sweep"], "out_dir": out}, **spec.get("top", {}))
    st = SweepSettings.from_config(cfg, quick=True)
    ctx = basins.context(cfg, st)
    return sweep.command_study(ctx, basins.parse_grid("theta", st, 2), controllers, tune,
                               "outcomes test")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("sweep_outcomes"))

    def get(sweep_over: dict, controllers=CONTROLLERS, tune: bool = False, **top):
        return _study(json.dumps({"sweep": sweep_over, "top": top}, sort_keys=True),
                      tuple(controllers), tune, out)

    return get


def _claim(s, controller: str):
    c = claims.decide_basin(s, controller, "python -m analysis sweep --quick")
    assert c.problems() == [], c.problems()
    assert "simulated" in c.evidence
    assert c.numbers["integrator"]["tight_recheck"] == basins.TIGHT
    return c


# ----------------------------------------------------------------- basin claims
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_basin_fails_on_the_paper_map(study, controller):
    c = _claim(study({}), controller)
    assert c.verdict == "fails"
    assert c.numbers["n"] == 4 and c.numbers["n_success"] == 0
    assert "counterexample" in c.evidence
    w = c.witness
    assert w["status"] in basins.DECIDED_FAILURES
    assert w["tight_recheck"]["status"] == w["status"] and not w["tight_recheck"]["success"]
    assert (w["tight_recheck"]["method"], w["tight_recheck"]["rtol"]) == ("DOP853", 1e-10)
    assert w["integrator"]["rtol"] == 1e-6
    # the paper's Section 4 start itself is not caught: the motion is wrong
    assert c.numbers["base_start"]["success"] is False
    assert c.severity == "changes-the-motion"
    assert c.numbers["severity_basis"]["base_start_success"] is False
    if controller == "hybrid":  # never switches: the corrected law's runs, said so
        assert c.numbers["n_switched_to_catch"] == 0
        assert "not an independent confirmation" in c.notes[0]
        same = _claim(study({}), "corrected").numbers["status_counts"]
        assert c.numbers["status_counts"] == same


def test_basin_printed_holds_near_upright(study):
    c = _claim(study({**NEAR, "dwell": 0.2}, ("printed",), gains=WEAK), "printed")
    assert c.verdict == "holds" and c.correction is None and c.severity is None
    assert c.numbers["n_success"] == c.numbers["n"] == 4
    assert c.witness is None and c.evidence == ["simulated", "sampled"]


def test_basin_corrected_holds_after_correction_near_upright(study):
    c = _claim(study(NEAR, ("corrected",), gains=WEAK), "corrected")
    assert c.verdict == "holds-after-correction"
    assert c.correction["kind"] == "law change" and "derived" in c.correction["text"]


def test_basin_hybrid_holds_after_correction_near_upright(study):
    c = _claim(study({**NEAR, "base_state": [0.03, 0, 0, 0, 0, 0, 0]}, ("hybrid",)), "hybrid")
    assert c.verdict == "holds-after-correction"
    assert c.correction["kind"] == "law change" and "LQR" in c.correction["text"]


def test_basin_fails_but_only_changes_a_conclusion_when_the_base_start_succeeds(study):
    s = study({**NEAR, "dwell": 0.2}, ("printed", "corrected"))
    for ctrl in ("printed", "corrected"):
        c = _claim(s, ctrl)
        assert c.verdict == "fails"
        assert 0 < c.numbers["n_success"] < c.numbers["n"]
        assert c.numbers["base_start"]["success"] is True
        assert c.severity == "changes-a-conclusion"


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_basin_inconclusive_when_no_run_is_decided(study, controller):
    c = _claim(study({**NEAR, "t_final": 0.5}), controller)
    assert c.numbers["status_counts"]["horizon"] == c.numbers["n_undecided"] == 4
    assert c.verdict == "inconclusive" and "undecided" in c.numbers["verdict_reason"]


def test_basin_inconclusive_when_the_tight_recheck_disagrees(study):
    s = study({})
    chk = s.map_checks["corrected"]
    moved = basins.MapCheck(chk.index, basins.Recheck("caught", 20.0, True, 1.0), chk.base)
    s2 = sweep.SweepStudy(s.ctx, s.run, {**s.map_checks, "corrected": moved}, s.tuned_check)
    c = _claim(s2, "corrected")
    assert c.verdict == "inconclusive" and "tight" in c.numbers["verdict_reason"]
    assert "counterexample" not in c.evidence


# ----------------------------------------------------------------- tuned hybrid
def _tuned(s):
    c = claims.decide_tuned(s, "python -m analysis sweep --quick")
    assert c.problems() == [], c.problems()
    assert "simulated" in c.evidence
    assert set(c.numbers["robust"]) == {"paper", "tuned"}
    return c


def test_tuned_inconclusive_not_fails_when_the_search_finds_nothing(study):
    c = _tuned(study({}, ("hybrid",), tune=True))
    assert c.numbers["validation_success_within_torque_bound"] < claims.SUCCESS_THRESHOLD
    assert c.verdict == "inconclusive" and "no proof" in c.numbers["verdict_reason"]
    assert c.witness["tight_recheck"]["method"] == "DOP853"
    assert "counterexample" in c.evidence


def test_tuned_holds_after_a_gain_change(study):
    bounds = {f"bounds_{k}": [v * 0.999, v * 1.001] for k, v in GOOD.items()}
    s = study(bounds, ("hybrid",), tune=True)
    c = _tuned(s)
    assert c.verdict == "holds-after-correction"
    assert c.numbers["validation_success_within_torque_bound"] >= claims.SUCCESS_THRESHOLD
    assert c.numbers["paper_gains_rate"] < claims.SUCCESS_THRESHOLD
    assert c.correction["kind"] == "tuned gains" and c.kind == "suite-design"
    t = s.run.tuned
    assert f"k_p = {t.gains['k_p']:.4g}" in c.correction["text"]
    assert f"rho_in = {t.rho_in:.4g}" in c.correction["text"]
    # the tuned design is critically damped and robust to +-20 % in M, m, J, l
    assert t.damping["tuned"]["meets_requirement"] and not t.damping["paper"]["meets_requirement"]
    assert t.robust["tuned"]["robust_success"] > t.robust["paper"]["robust_success"]


def test_tuned_holds_with_the_papers_gains_when_they_already_work(study):
    gains = {k: v for k, v in GOOD.items() if k != "rho_in"}
    c = _tuned(study({}, ("hybrid",), tune=True, gains=gains,
                     hybrid={"rho_in": GOOD["rho_in"], "rho_out": 2 * GOOD["rho_in"]}))
    assert c.numbers["paper_gains_rate"] >= claims.SUCCESS_THRESHOLD
    assert c.verdict == "holds" and c.correction is None


# ----------------------------------------------------------------- every branch, empty sets
def test_verdict_rules_every_branch():
    bv = claims.basin_verdict
    assert bv(0, 0, 0, True, False)[0] == "inconclusive"
    assert bv(100, 95, 0, True, False)[0] == "holds"
    assert bv(100, 95, 0, True, True)[0] == "holds-after-correction"
    assert bv(100, 90, 5, True, False)[0] == "inconclusive"
    assert bv(100, 90, 4, True, False)[0] == "fails"
    assert bv(100, 90, 4, False, False)[0] == "inconclusive"
    tv = claims.tuned_verdict
    assert tv(0, 0.0, 0.0)[0] == "inconclusive"
    assert tv(10, 0.95, 0.0)[0] == "holds"
    assert tv(10, 0.0, 0.95)[0] == "holds-after-correction"
    assert tv(10, 0.0, 0.94)[0] == "inconclusive"
    assert tv(10, 0.0, 0.0)[0] == "inconclusive"  # no caught run: nothing shown


def test_robust_param_sets_and_damping(study):
    s = study({})
    P, labels = tuning.robust_param_sets(s.ctx.params, 0.2, 3, 5)
    assert P.shape == (1 + 16 + 3, 5) and labels[0] == "nominal"
    assert abs(P[1:17, :4] / s.ctx.params[:4] - 1).max() == pytest.approx(0.2)
    assert (P[:, 4] == s.ctx.params[4]).all()
    d = tuning.damping(s.ctx, 0.8, 0.16)
    assert d["zeta_at_M_plus_m"] == pytest.approx(0.16 / (2 * (0.8 * 1.1) ** 0.5))
    assert d["zeta_min"] < 1 and not d["meets_requirement"]
    assert tuning.damping(s.ctx, 1.0, d["k_v_required"] * 2)["meets_requirement"]

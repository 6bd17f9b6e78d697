"""Single closed-loop runs: energy convergence, statuses and times, forms, wheel torques,
heading error, input errors (:mod:`analysis.simulation.single`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.config.sections.simulate import SimulationInputError, SimulationSettings
from analysis.control import laws
from analysis.simulation import single as sim
from analysis.studies.simulate import energy_monotonicity
from models import derivation
from models import symbols as s

PAPER = config_mod.load()
NO_PD = {"k_p": 0.0, "k_v": 0.0}


# ---------------------------------------------------------------- swing-up energy
@pytest.mark.parametrize("x0", [
    [20.0, 30.0, math.pi, 0.5, 0.0, -1.5, math.pi / 4, 0.0],   # the paper's
    [3.0, -4.0, 0.3, 0.0, 0.0, 0.4, 2.5, 1.0],
    [-6.0, 1.0, -2.0, 0.7 * math.cos(-2.0), 0.7 * math.sin(-2.0), 0.0, -0.3, -2.0],
])
def test_corrected_energy_converges_monotonically(x0):
    cfg = make_config(gains=NO_PD)
    res = sim.simulate(cfg, law="corrected", initial_state=np.array(x0), t_final=25.0)
    assert res.status == "completed"
    monotone, rise = energy_monotonicity(res.E, 0.0, tol=1e-8)
    assert monotone, rise
    assert abs(res.E[-1]) < 0.05 * abs(res.E[0])
    # along the samples, finite differences of E match the intended closed form
    m, l_ = cfg.params.m, cfg.params.l
    t, E = res.t, res.E
    dE = np.gradient(E, t)
    target = -m * l_ * cfg.gains["k_E"] * E * res.x_min[:, 6]**2 * np.cos(res.x_min[:, 3])**2
    inner = slice(5, -5)
    assert np.max(np.abs(dE[inner] - target[inner])) < 2e-2 * (1 + np.max(np.abs(target)))


# ---------------------------------------------------------------- statuses and times
def _coast_state(x: float, v: float) -> np.ndarray:
    """On the X axis heading away from the origin, pendulum hanging, no rates: with
    k_E = k_p = k_v = 0 the corrected law gives F = tau = 0 up to sin(pi) and the robot coasts."""
    return np.array([x, 0.0, 0.0, math.pi, v, 0.0, 0.0])


def test_singular_run_ends_with_status_and_time():
    cfg = make_config(gains={"k_E": 0.0, **NO_PD})
    r0 = SimulationSettings.from_config(cfg).singular_radius
    res = sim.simulate(cfg, law="corrected", initial_state=_coast_state(1.0, -1.0), t_final=5.0)
    assert res.status == "singular" and res.stop_reason == "singular"
    assert res.t_end == pytest.approx(1.0 - r0, abs=1e-7)  # known answer: x(t) = 1 - t
    assert res.events[-1].name == "singular"
    assert res.distance[-1] == pytest.approx(r0, rel=1e-6)


def test_diverged_run_ends_with_status_and_time():
    cfg = make_config(gains={"k_E": 0.0, **NO_PD}, simulate={"position_bound": 5.0})
    res = sim.simulate(cfg, law="corrected", initial_state=_coast_state(1.0, 1.0), t_final=10.0)
    assert res.status == "diverged" and res.stop_reason == "bound"
    assert res.t_end == pytest.approx(4.0, abs=1e-7)  # x(t) = 1 + t reaches 5 m at t = 4 s
    assert "|x|" in res.message and "bound 5" in res.message


def test_input_bound_divergence():
    cfg = make_config(simulate={"force_bound": 30.0})
    res = sim.simulate(cfg, law="corrected", t_final=5.0)
    assert res.status == "diverged" and "|F|" in res.message
    assert abs(res.F[-1]) == pytest.approx(30.0, rel=1e-6)
    assert np.all(np.abs(res.F[:-1]) < 30.0)
    with pytest.raises(SimulationInputError, match="already at or beyond"):
        sim.simulate(make_config(simulate={"force_bound": 2.0}), law="corrected", t_final=5.0)


def test_evaluation_budget_ends_cleanly():
    cfg = make_config(gains=NO_PD, simulate={"max_rhs_evals": 1000})
    res = sim.simulate(cfg, law="corrected", t_final=60.0)
    assert res.status == "diverged" and "budget" in res.message
    assert res.stop_reason == "budget"
    assert 0 < res.t_end < 60.0 and np.all(np.isfinite(res.x_min))


def test_paper_form_agrees_with_minimal_form():
    cfg = make_config(gains=NO_PD)
    a = sim.simulate(cfg, law="corrected", form="minimal", t_final=5.0)
    b = sim.simulate(cfg, law="corrected", form="paper", t_final=5.0)
    assert np.allclose(a.t, b.t)
    assert np.max(np.abs(a.x_min - b.x_min)) < 1e-6
    assert np.max(np.abs(b.lateral_velocity)) < 1e-9


def test_wheel_torques_reproduce_the_inputs():
    res = sim.simulate(PAPER, law="corrected", t_final=1.0, wheels={"d": 0.3, "R": 0.07})
    F_expr, tau_expr = derivation.input_map()
    sub = {s.d: 0.3, s.R: 0.07}
    for i in (0, len(res.t) // 2, -1):
        v = {s.tau_l: res.tau_l[i], s.tau_r: res.tau_r[i], **sub}
        assert float(F_expr.subs(v)) == pytest.approx(res.F[i], rel=1e-12, abs=1e-12)
        assert float(tau_expr.subs(v)) == pytest.approx(res.tau[i], rel=1e-12, abs=1e-12)


def test_heading_error_follows_the_closed_form():
    """Corrected law: e'' + k_psi e + k_psidot e' = 0; k_psi = 1, k_psidot = 2 (critical):
    e(t) = (e0 + (e0' + e0) t) exp(-t)."""
    cfg = make_config(gains=NO_PD)
    x0 = np.array([10.0, 5.0, 2.0, 0.3, 0.4, 0.2, -0.5])
    res = sim.simulate(cfg, law="corrected", initial_state=x0, t_final=6.0)
    assert res.status == "completed"
    e0 = float(laws.wrap_angle(x0[2] - math.atan2(x0[1], x0[0])))
    pdd0 = (x0[0] * x0[4] * math.sin(x0[2]) - x0[1] * x0[4] * math.cos(x0[2])) / (
        x0[0]**2 + x0[1]**2)
    ed0 = x0[5] - pdd0
    t = res.t
    e_exact = (e0 + (ed0 + e0) * t) * np.exp(-t)
    assert np.max(np.abs(res.e_psi - e_exact)) < 1e-7
    # the printed law does not follow it
    rp = sim.simulate(cfg, law="printed", initial_state=x0, t_final=6.0)
    n = min(len(rp.t), len(t))
    assert np.max(np.abs(rp.e_psi[:n] - e_exact[:n])) > 1e-2


# ---------------------------------------------------------------- input errors
@pytest.mark.parametrize("kwargs, exc, match", [
    ({"law": "paper"}, laws.UnknownLawError, "allowed laws"),
    ({"plant": "real"}, laws.UnknownPlantError, "allowed plants"),
    ({"form": "eight"}, SimulationInputError, "form"),
    ({"t_final": 0.0}, SimulationInputError, "t_final"),
    ({"t_final": float("inf")}, SimulationInputError, "t_final"),
    ({"rtol": 2.0}, SimulationInputError, "rtol"),
    ({"e_ref": float("nan")}, SimulationInputError, "e_ref"),
    ({"initial_state": np.zeros(5)}, SimulationInputError, "7 .* or 8"),
    ({"initial_state": np.array([1, 2, 0, 1, 1, 0, 0, 0.0])}, config_mod.ConfigError,
     "nonholonomic constraint"),
    ({"initial_state": np.array([0.001, 0, 0, 0, 0, 0, 0.0])}, SimulationInputError,
     "singular radius"),
    ({"initial_state": np.array([1, np.nan, 0, 0, 0, 0, 0.0])}, SimulationInputError,
     "finite"),
    ({"wheels": {"d": 0.0}}, SimulationInputError, "wheels.d"),
    ({"gains": {"k_E": 1.0}}, laws.GainError, "missing"),
])
def test_bad_inputs_raise_clear_errors(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        sim.simulate(PAPER, **kwargs)


def test_bare_params_require_gains_and_state():
    with pytest.raises(SimulationInputError, match="gains and initial_state"):
        sim.simulate(PAPER.params, law="corrected")
    res = sim.simulate(PAPER.params, law="corrected", gains=PAPER.gains,
                       initial_state=PAPER.initial_state, t_final=0.5)
    assert res.status == "completed"


@pytest.mark.parametrize("section, match", [
    ({"wheels": {"R": -1.0}}, "wheels.R"),
    ({"simulate": {"singular_radius": 0.0}}, "singular_radius"),
    ({"simulate": {"tight_factor": 2.0}}, "tight_factor"),
])
def test_bad_config_sections(section, match):
    # rejected when the config is validated (range rules of every section at load time)
    with pytest.raises(ValueError, match=match):
        sim.simulate(make_config(**section), law="corrected", t_final=0.1)

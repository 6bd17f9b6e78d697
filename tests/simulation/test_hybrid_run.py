"""The hybrid swing-up / LQR catch run: known answers, event location, hysteresis, and the
wrapper over the compiled batch simulator vs the solve_ivp reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.config.sections.hybrid import HybridInputError, HybridSettings
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.roa import ROASettings
from analysis.config.sections.simulate import SimulationSettings
from analysis.control import hybrid, laws, lqr
from analysis.simulation import batch
from analysis.simulation import single as sim
from analysis.simulation.hybrid import simulate_hybrid
from analysis.studies import roa
from analysis.studies.roa import loop as roa_loop
from analysis.studies.roa import sos as roa_sos
from analysis.studies.simulate import critical_gains
from models import dynamics as dyn

PAPER = config_mod.load()


@pytest.fixture(scope="module")
def level():
    """The certified forward level (the test fails without a certificate)."""
    c = roa_sos.forward_certificate(PAPER.params, LQRSettings.from_config(PAPER),
                                    ROASettings.from_config(PAPER, quick=True))
    assert c.certified, c.reason
    return c.rho


@pytest.fixture(scope="module")
def design():
    return lqr.cached_design(PAPER.params, LQRSettings.from_config(PAPER))


def _x7_from_z(zf, heading, w=0.0):
    """Minimal state from forward coordinates (p, theta, v, thetad) at a heading."""
    p, th, v, thd = zf
    c, s = math.cos(heading), math.sin(heading)
    return np.array([p * c - w * s, p * s + w * c, heading, th, v, 0.0, thd])


def _on_orbit_start(th0=0.5, x=1.0):
    thd = -math.sqrt(2 * PAPER.params.g * (1 - math.cos(th0)) / PAPER.params.l)
    return np.array([x, 0.0, 0.0, th0, 0.0, 0.0, thd])  # E = 0, rising to upright


def test_lqr_alone_converges_from_inside_the_sos_level(level, design):
    sub = roa_loop.subsystems(design)["forward"]
    Z = roa.boundary_starts(sub, 0.95 * level, 6, 21)
    lv = hybrid.Levels(0.5 * level, level, "test")
    for j, heading in enumerate([0.0, 0.8, -2.5, 2.0, 3.0, -0.4]):
        zf = Z[[0, 2, 3, 5], j]
        x0 = _x7_from_z(zf, heading, w=0.3 * (j % 2))
        r = simulate_hybrid(PAPER, levels=lv, initial_state=x0, start_mode="lqr",
                                   t_final=25.0, rtol=1e-9, atol=1e-10)
        o = r.outcome()
        assert r.status == "completed" and not r.switches
        assert r.V[-1] < 1e-6 * r.V[0]
        assert o["upright"] and o["at_rest"]
        # known answer: the sideways offset is uncontrollable -- it stays where it started
        assert o["sideways_offset"] == pytest.approx(0.3 * (j % 2), abs=1e-8)
        assert abs(o["along_heading_offset"]) < 1e-3
        assert o["ends_upright_at_origin"] == (j % 2 == 0)


def test_switch_event_fires_once_with_hysteresis(level):
    lv = hybrid.Levels(0.5 * level, level, "test")
    r = simulate_hybrid(PAPER, levels=lv, initial_state=_on_orbit_start(),
                               gains=critical_gains(PAPER), t_final=20.0)
    assert r.status == "completed"
    assert [e.kind for e in r.switches] == ["catch"]
    ev = r.switches[0]
    # the switch is located by the event: V_c = rho_in there, to the root-finding tolerance
    assert ev.V == pytest.approx(lv.rho_in, rel=1e-8)
    before = r.t < ev.t
    assert np.all(r.V[before] > lv.rho_in)
    assert np.all(r.mode[before] == 0) and np.all(r.mode[r.t > ev.t] == 1)
    # after the catch V(x; psi_ref) stays below rho_out (no release) and decays
    after = r.t > ev.t
    assert np.all(r.V[after] < lv.rho_out) and r.V[-1] < 1e-6 * lv.rho_in
    o = r.outcome()
    assert o["ends_upright_at_origin"] and o["switch_time"] == ev.t
    assert o["peak_tau_l"]["abs"] > 0 and o["peak_tau_r"]["abs"] > 0


def _releasing_start(design):
    """A start inside a (too large) catch level where V rises fast under the LQR."""
    sub = roa_loop.subsystems(design)["forward"]
    rng = np.random.default_rng(4)
    U = rng.standard_normal((4, 4000))
    U /= np.linalg.norm(U, axis=0)
    Z = roa_loop.level_points(sub, 4.0, U)
    V, Vd, _ = roa_loop.evaluate(Z, design.K, sub.embed_P(), PAPER.params)
    j = int(np.argmax(Vd / V))
    assert Vd[j] > 0  # a start from which V increases
    x0 = _x7_from_z(Z[[0, 2, 3, 5], j], 0.0)
    V0 = float(hybrid.catch_value_function()(x0, 0.0, design.P))
    return x0, hybrid.Levels(1.001 * V0, 1.01 * V0, "test")


def test_release_when_the_lqr_loses_the_state(design):
    # the release event fires at rho_out (hysteresis above rho_in) and swing-up takes over
    x0, lv = _releasing_start(design)
    r = simulate_hybrid(PAPER, levels=lv, initial_state=x0, t_final=2.0)
    kinds = [e.kind for e in r.switches]
    assert kinds[:2] == ["catch", "release"]
    assert r.switches[0].t == 0.0 and r.switches[1].t > 0
    assert r.switches[1].V == pytest.approx(lv.rho_out, rel=1e-8)
    assert np.all(r.mode[(r.t > 0) & (r.t < r.switches[1].t)] == 1)


def test_no_catch_reproduces_the_swing_up_run():
    # from the Section 4 start the corrected swing-up diverges before any catch; the
    # hybrid run must then coincide with analysis.simulation.single's run of the same law
    lv = hybrid.Levels(1e-3, 2e-3, "test")
    r = simulate_hybrid(PAPER, law="corrected", levels=lv, t_final=5.0)
    ref = sim.simulate(PAPER, law="corrected", t_final=5.0)
    assert not r.switches
    assert r.status == ref.status == "diverged"
    assert r.t[-1] == pytest.approx(ref.t_end, abs=1e-6)
    assert np.allclose(r.x_min[-1], ref.x_min[-1], rtol=1e-6, atol=1e-6)


def test_start_mode_is_validated():
    with pytest.raises(HybridInputError, match="start_mode"):
        simulate_hybrid(PAPER, levels=hybrid.Levels(0.1, 0.2, "t"), start_mode="x")


def test_levels_are_required():
    with pytest.raises(TypeError):
        simulate_hybrid(PAPER, t_final=1.0)  # the simulation never computes ROA levels


def _reference(cfg, design, lv, x0, t_final, **kw):
    """batch.reference_hybrid with the settings simulate_hybrid takes from ``cfg``."""
    st, ss = HybridSettings.from_config(cfg), SimulationSettings.from_config(cfg)
    hl = hybrid.HybridLaw(st.law, dyn.params_vector(cfg.params), laws.gains_vector(cfg.gains),
                          design)
    b = batch.Bounds(ss.singular_radius, ss.position_bound, ss.speed_bound, ss.rate_bound,
                     ss.force_bound, ss.torque_bound)
    return batch.reference_hybrid(hl, lv, x0, t_final=t_final,
                                  t_eval=np.linspace(0.0, t_final, st.n_out), bounds=b,
                                  rtol=cfg.simulation["rtol"], atol=cfg.simulation["atol"],
                                  max_switches=st.max_switches, **kw)


@pytest.mark.parametrize("max_switches,status", [(20, "completed"), (2, "chattering")])
def test_series_and_switches_equal_the_reference(design, max_switches, status):
    """simulate_hybrid (the compiled batch, sampled) = the solve_ivp reference: the same
    samples (grid + the states before/after each switch), modes, switches and status; a
    catch at t = 0, a release, a later catch -- or, with max_switches = 2, chattering at
    that third switch."""
    cfg = make_config(hybrid={"max_switches": max_switches})
    x0, lv = _releasing_start(design)
    r = simulate_hybrid(cfg, levels=lv, initial_state=x0, t_final=10.0)
    ref = _reference(cfg, design, lv, x0, 10.0)
    assert r.status == ref.status == status
    assert [e.kind for e in r.switches] == [e[1] for e in ref.switches]
    assert len(r.switches) == min(3, max_switches)
    for e, (t, _, x, pr) in zip(r.switches, ref.switches, strict=True):
        assert abs(e.t - t) < 1e-8 and abs(e.psi_ref - pr) < 1e-8
        assert np.allclose(list(e.state.values()), x, rtol=1e-7, atol=1e-8)
    assert len(r.t) == len(ref.t) and np.max(np.abs(r.t - ref.t)) < 1e-8
    assert np.array_equal(r.mode, ref.mode)
    assert np.max(np.abs(r.x_min - ref.x) / (1 + np.abs(ref.x))) < 1e-6
    if status == "chattering":
        assert r.t[-1] == pytest.approx(ref.t[-1], abs=1e-8)  # ends at the third switch
        assert r.message.startswith("more than 2 switches")
    o = r.outcome()
    assert o["integrator"]["method"] == "DOP853" and o["nfev"] == r.nfev > 0


def test_input_bound_ends_the_run(design):
    """The [simulate] force bound is part of the divergence event (as the reference's)."""
    lv = hybrid.Levels(1e-3, 2e-3, "test")
    free = simulate_hybrid(PAPER, levels=lv, t_final=5.0)
    f_half = 0.5 * float(np.max(np.abs(free.F)))
    cfg = make_config(simulate={"force_bound": f_half})
    r = simulate_hybrid(cfg, levels=lv, t_final=5.0)
    ref = _reference(cfg, design, lv, np.asarray(dyn.functions().paper_to_min(
        np.asarray(cfg.initial_state, float))).ravel(), 5.0)
    assert r.status == ref.status == "diverged" and r.t[-1] < free.t[-1]
    assert r.t[-1] == pytest.approx(ref.t[-1], abs=1e-8)
    assert abs(r.F[-1]) == pytest.approx(f_half, rel=1e-8)

"""Tests of the reduced 1-D closed loop and its periodic orbits (analysis.studies.reduced_loop,
analysis.studies.floquet): known answers, shooting behaviour, mutations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from analysis.config import load
from analysis.config.sections.floquet import FloquetInputError, FloquetSettings
from analysis.numerics.monodromy import floquet
from analysis.numerics.periodic import NoPeriodicOrbitError, find_periodic_orbit
from analysis.studies import floquet as fq
from analysis.studies import reduced_loop as rl


@pytest.fixture(scope="module")
def cfg():
    return load()


@pytest.fixture(scope="module")
def st(cfg):
    return FloquetSettings.from_config(cfg)


# ------------------------------------------------------------------ known answers
_CASES = [(e, law, "reduction") for e in (-1.0, -0.05, 1e-4, 0.5)
          for law in ("printed", "corrected")] + [(-1.0, "printed", "printed51"),
                                                  (-0.05, "printed", "printed51")]


@pytest.mark.parametrize("e_mgl,law,model", _CASES)
def test_orbit_period_is_the_elliptic_period(cfg, st, e_mgl, law, model):
    p = cfg.params
    e = e_mgl * rl.mgl(p)
    r = fq.analyse_orbit(e, law, model, p, cfg.gains, st, fd_check=False)
    assert r.error is None
    # independent closed form: 4 sqrt(l/g) K(k^2) / 2 sqrt(l/g) K(1/k^2)/k
    k2 = 1 + e_mgl / 2
    w = math.sqrt(p.l / p.g)
    exact = 4 * w * ellipk(k2) if e_mgl < 0 else 2 * w * ellipk(1 / k2) / math.sqrt(k2)
    assert r.period == pytest.approx(exact, rel=1e-8)
    assert r.orbit_check["intended"], r.orbit_check
    assert r.kind == ("swinging" if e_mgl < 0 else "rotating")
    assert r.trivial_defect < 1e-6


def _energy_multiplier(p, e_ref, k_E, sign):
    """exp(sign m l k_E int theta_dot^2 cos^2 theta dt) over the free pendulum orbit."""
    thd0 = math.sqrt(2 * (e_ref + 2 * p.m * p.g * p.l) / (p.m * p.l**2))
    T = rl.elliptic_period(e_ref, p)

    def rhs(t, y):
        return [y[1], p.g / p.l * math.sin(y[0]), y[1] ** 2 * math.cos(y[0]) ** 2]

    sol = solve_ivp(rhs, (0, T), [math.pi, thd0, 0.0], method="DOP853", rtol=1e-12,
                    atol=1e-12)
    return math.exp(sign * p.m * p.l * k_E * sol.y[2, -1])


@pytest.mark.parametrize("law,sign", [("corrected", -1.0), ("printed", 1.0)])
def test_energy_multiplier_closed_form_without_pd(cfg, st, law, sign):
    """k_p = k_v = 0: Edot = -+ m l k_E (E - E_ref) thetadot^2 cos^2 theta exactly on the ray,
    so the energy multiplier is exp(-+ m l k_E int thetadot^2 cos^2 theta dt); the cart adds
    a Jordan block (1, 1) (translation and uniform motion)."""
    p = cfg.params
    gains = dict(cfg.gains, k_p=0.0, k_v=0.0)
    e = -0.05 * rl.mgl(p)
    r = fq.analyse_orbit(e, law, "reduction", p, gains, st, fd_check=False)
    mu = np.array([complex(a, b) for a, b in r.multipliers])
    expected = _energy_multiplier(p, e, gains["k_E"], sign)
    assert np.min(np.abs(mu - expected)) < 1e-7 * max(1, expected)
    ones = np.sort(np.abs(mu - 1))[:3]  # trivial + the cart's Jordan block
    assert np.all(ones < 1e-5)


def test_printed_law_unstable_corrected_stable_at_paper_gains(cfg, st):
    p = cfg.params
    for e_mgl in (-1.0, -0.05, 0.05, 0.5):
        rp = fq.analyse_orbit(e_mgl * rl.mgl(p), "printed", "reduction", p, cfg.gains, st)
        rc = fq.analyse_orbit(e_mgl * rl.mgl(p), "corrected", "reduction", p, cfg.gains, st)
        assert rp.verdict == "unstable" and rp.max_nontrivial_modulus > 1.5
        assert rc.verdict == "stable" and rc.max_nontrivial_modulus < 0.95
        assert rc.liouville_residual < 1e-8 and rc.fd_error < 1e-5


def test_near_homoclinic_orbit_is_decided(cfg, st):
    """|E_ref| = 1e-4 m g l: multiple shooting keeps the checks within tolerance."""
    p = cfg.params
    r = fq.analyse_orbit(-1e-4 * rl.mgl(p), "corrected", "reduction", p, cfg.gains, st)
    assert r.segments >= 4
    assert r.verdict == "stable", r.reasons
    assert r.trivial_defect < st.tolerances["trivial"]


# ------------------------------------------------------------------ shooting behaviour
def test_perturbed_guess_converges_to_the_same_orbit(cfg, st):
    p = cfg.params
    e = -0.05 * rl.mgl(p)
    z0, T, _ = rl.orbit_guess(e, p)
    q = rl.q_vector(p, cfg.gains, e, st.ray_angle)
    flow = rl.reduced_flow("reduction", "corrected", st.rtol, st.atol)
    ref = find_periodic_orbit(flow, z0, T, phase_index=2, q=q, segments=2)
    pert = find_periodic_orbit(flow, z0 + np.array([0.02, -0.01, 0.0, 0.03]), 1.05 * T,
                               phase_index=2, phase_value=math.pi, q=q, segments=2)
    assert abs(pert.period - ref.period) < 1e-9
    assert np.max(np.abs(pert.x0 - ref.x0)) < 1e-8
    res = floquet(flow, pert.x0, pert.period, q=q, points=pert.points)
    assert res.verdict == "stable"


def test_no_orbit_guess_gives_clear_error(cfg, st):
    p = cfg.params
    q = rl.q_vector(p, cfg.gains, -0.05 * rl.mgl(p), st.ray_angle)
    flow = rl.reduced_flow("reduction", "corrected", st.rtol, st.atol)
    # the hanging equilibrium: no orbit through it
    with pytest.raises(NoPeriodicOrbitError, match="no periodic orbit found"):
        find_periodic_orbit(flow, [0.0, 0.0, math.pi, 0.0], 2.0, phase_index=3, q=q)


@pytest.mark.parametrize("bad,match", [(0.0, "homoclinic"), (-3.0, "below the minimum"),
                                       (float("nan"), "finite")])
def test_invalid_e_ref(cfg, bad, match):
    with pytest.raises(FloquetInputError, match=match):
        rl.check_e_ref(bad, cfg.params)


def test_printed51_equals_hypothesis_free_reading(cfg):
    """(51) solved for s_ddot at cos psi > 0: -k_v s_dot - k_p s - E thetadot cos/(M+m sin^2)."""
    p = cfg.params
    f = rl.reduced_function("printed51")
    z = np.array([0.7, -0.3, 2.1, 1.4])
    e_ref = -0.2
    q = rl.q_vector(p, cfg.gains, e_ref, 0.4)
    sdd = float(np.asarray(f(z, q))[1, 0])
    E = 0.5 * p.m * p.l**2 * z[3] ** 2 - p.m * p.g * p.l * (1 - math.cos(z[2])) - e_ref
    k = cfg.gains
    expected = (-k["k_v"] * z[1] - k["k_p"] * z[0]
                - E * z[3] * math.cos(z[2]) / (p.M + p.m * math.sin(z[2]) ** 2))
    assert sdd == pytest.approx(expected, rel=1e-12)




def test_solved_51_is_cached_on_disk_and_equals_a_fresh_solve(tmp_path, monkeypatch, fresh_caches):
    monkeypatch.setattr(rl, "CACHE_DIR", tmp_path)
    rl.printed51_exprs.cache_clear()
    try:
        cached = rl.printed51_exprs()
        assert len(list(tmp_path.glob("printed51-*.pkl"))) == 1
        rl.printed51_exprs.cache_clear()
        assert rl.printed51_exprs() == cached == rl.solve_printed51()
    finally:
        rl.printed51_exprs.cache_clear()


def test_floquet_study_is_cached_on_disk_and_equals_a_fresh_one(cfg, tmp_path, monkeypatch,
                                                                fresh_caches):
    monkeypatch.setattr(fq, "CACHE_DIR", tmp_path)
    quick = FloquetSettings.from_config(cfg, quick=True)
    first = fq.floquet_study(cfg, quick)
    assert len(list(tmp_path.glob("study-*.pkl"))) == 1
    again = fq.floquet_study(cfg, quick)  # read back
    fresh = fq.compute_floquet_study(cfg, quick)

    def numbers(study):
        orbits = study.orbits.table + study.orbits.sweep
        return ([(o.law, o.model, o.e_ref, o.period, o.multipliers, o.verdict) for o in orbits],
                [m.to_json() for m in study.gain_maps], study.homoclinic.slopes,
                study.orbit_curves)

    assert repr(numbers(again)) == repr(numbers(first)) == repr(numbers(fresh))  # nan-safe

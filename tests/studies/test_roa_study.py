"""The region of attraction of the catch: polynomial model, certificate, sampling, simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.config.sections.hybrid import HybridSettings
from analysis.config.sections.roa import ROASettings
from analysis.control import lqr
from analysis.numerics import sos, sos_level
from analysis.studies import roa
from analysis.studies.roa import loop as roa_loop
from analysis.studies.roa import sos as roa_sos
from models.parameters import PAPER_PARAMS

PAPER = config_mod.load()
QUICK = ROASettings.from_config(PAPER, quick=True)


# ---------------------------------------------------------------- the robot
@pytest.fixture(scope="module")
def design():
    return lqr.cached_design(PAPER_PARAMS)


@pytest.fixture(scope="module")
def subs(design):
    return roa_loop.subsystems(design)


def test_catch_angle_is_sin_on_the_catch_region_and_inverts():
    th = np.linspace(-math.pi + 1e-9, math.pi, 2001)
    s = roa_loop.catch_angle(th)
    inside = np.cos(th) >= 0
    np.testing.assert_allclose(s[inside], np.sin(th[inside]), rtol=0, atol=1e-15)
    assert np.all(np.diff(s) > 0)                       # increasing on (-pi, pi]
    assert np.max(np.abs(np.diff(s))) < 2 * (th[1] - th[0])   # continuous
    np.testing.assert_allclose(roa_loop.angle_of(s), th, atol=1e-6)
    # a full turn is the same state
    np.testing.assert_allclose(roa_loop.catch_angle(th + 2 * math.pi), s, atol=1e-12)


def test_numpy_catch_value_is_the_casadi_one(subs):
    # roa_loop.catch_angle (numpy) and lqr.catch_angle (CasADi, in the law and the simulator)
    sub = subs["coupled"]
    rng = np.random.default_rng(4)
    Z = rng.uniform(-1, 1, (6, 200)) * np.array([[1], [1], [math.pi], [1], [1], [1]])
    V, _, _ = roa_loop.evaluate(Z, sub.K, sub.embed_P(), PAPER_PARAMS)
    np.testing.assert_allclose(roa_loop.catch_value(Z, sub.embed_P()), V, rtol=1e-12)


def test_cos_cap_is_where_the_set_reaches_sin_theta_one(subs):
    for sub in subs.values():
        cap = sub.theta_cap(math.pi / 2)
        rng = np.random.default_rng(2)
        U = rng.standard_normal((len(sub.idx), 20000))
        U /= np.linalg.norm(U, axis=0)
        Z = roa_loop.level_points(sub, cap, U)
        assert np.max(np.abs(np.sin(Z[2]))) <= 1 + 1e-12
        np.testing.assert_allclose(roa_loop.catch_value(Z, sub.embed_P()), cap, rtol=1e-9)
        # the extremal point z_c = P^-1 e_S sqrt(cap / (P^-1)_SS) has sin theta = 1 exactly
        k = sub.idx.index(2)
        Pi = np.linalg.inv(sub.P)
        zc = sub.embed((Pi[:, k] * math.sqrt(cap / Pi[k, k]))[:, None])
        assert zc[2, 0] == pytest.approx(1.0, abs=1e-12)
        assert roa_loop.catch_value(roa_loop.theta_coordinates(zc), sub.embed_P())[0] == \
            pytest.approx(cap, rel=1e-9)


@pytest.mark.parametrize("name", ["forward", "coupled"])
def test_polynomial_model_matches_the_casadi_model(subs, name):
    sub = subs[name]
    for end in roa_sos.COS_E_ENDS[: 2 if name == "coupled" else 1]:
        pm = roa_sos.polynomial_model(sub, PAPER_PARAMS, sub.theta_cap(math.pi / 2), end)
        assert roa_sos.model_error(pm, sub, PAPER_PARAMS) < 1e-10
        assert set(pm.variables) >= {"p", "S", "U", "v", "thetad"}


def test_polynomial_model_detects_a_mutated_plant(subs):
    # the same construction on a plant with 10 % more gravity disagrees with the true model
    sub = subs["forward"]
    cap = sub.theta_cap(math.pi / 2)
    pm = roa_sos.polynomial_model(sub, PAPER_PARAMS.replace(g=9.81 * 1.1), cap)
    assert roa_sos.model_error(pm, sub, PAPER_PARAMS) > 1e-3


def test_cos_e_ends_bracket_the_true_vdot(subs):
    sub = subs["coupled"]
    cap = sub.theta_cap(math.pi / 2)
    ends = [roa_sos.polynomial_model(sub, PAPER_PARAMS, cap, e) for e in roa_sos.COS_E_ENDS]
    rng = np.random.default_rng(3)
    Z = roa_loop.level_points(sub, cap, roa_loop.unit_sphere(rng, 6, 500)
                              * rng.uniform(0, 1, 500) ** (1 / 6))
    _, Vd, _ = roa_loop.evaluate(Z, sub.K, sub.embed_P(), PAPER_PARAMS)
    col = {"p": Z[0], "e_psi": Z[1], "S": np.sin(Z[2]), "U": 1 - np.cos(Z[2]), "v": Z[3],
           "psid": Z[4], "thetad": Z[5]}
    vals = []
    for pm in ends:
        Xh = np.vstack([col[n] for n in pm.variables]) / pm.scales[:, None]
        vals.append(sos.poly_eval(pm.vdot, Xh) * cap)
    true = (PAPER_PARAMS.M + PAPER_PARAMS.m * np.sin(Z[2]) ** 2) * Vd
    lo, hi = np.minimum(*vals), np.maximum(*vals)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(true))))
    assert np.all(true >= lo - tol) and np.all(true <= hi + tol)
    assert np.max(hi - lo) > 1e-6   # the ends differ off e_psi = 0


def test_symmetry_blocks_cover_the_reduced_basis():
    names = ("p", "e_psi", "S", "U", "v", "psid", "thetad")
    blocks = roa_sos._blocks(names, 3, 1)
    flat = [m for b in blocks for m in b]
    assert len(flat) == len(set(flat)) and len(blocks) == 4
    full = [m for m in sos.monomial_basis(7, 3, 1)
            if m[3] <= 1 and m[1] + m[5] <= 1]
    assert sorted(flat) == sorted(full)


# ---------------------------------------------------------------- certificates
@pytest.fixture(scope="module")
def forward_cert():
    return roa_sos.forward_certificate(PAPER_PARAMS, lqr.LQRSettings.from_config(PAPER), QUICK)


@pytest.fixture(scope="module")
def coupled_cert():
    return roa_sos.coupled_certificate(PAPER_PARAMS, lqr.LQRSettings.from_config(PAPER), QUICK)


@pytest.mark.parametrize("name", ["forward", "coupled"])
def test_certificate_is_rigorous_and_below_the_sampled_level(subs, forward_cert, coupled_cert,
                                                             name):
    sub = subs[name]
    cert = forward_cert if name == "forward" else coupled_cert
    assert cert.certified and cert.rho > 0, cert.reason
    assert all(lv.verification.ok for lv in cert.levels)
    samp = roa.sampling_estimate(sub, PAPER_PARAMS, 20000, 5, sub.theta_cap(math.pi / 2))
    assert cert.rho <= samp.rho and cert.rho_numerical <= samp.rho  # (the rigorous grid walk
    # may pass above the bisection's level: rho_numerical is not an upper bound)
    assert cert.rho < cert.rho_cap
    # Vdot < 0 at every sample inside the certified set (sampled check of the claim)
    rng = np.random.default_rng(9)
    d = len(sub.idx)
    U = roa_loop.unit_sphere(rng, d, 20000) * rng.uniform(0, 1, 20000) ** (1 / d)
    Z = roa_loop.level_points(sub, cert.rho, U)
    V, Vd, _ = roa_loop.evaluate(Z, sub.K, sub.embed_P(), PAPER_PARAMS)
    assert np.all(Vd[V > 1e-12] < 0)


@pytest.fixture(scope="module")
def coupled_sampled(subs):
    """The coupled loop's sampled level: a sampled state with ``Vdot >= 0`` lies at that
    level, so it bounds the true level from above."""
    sub = subs["coupled"]
    return roa.sampling_estimate(sub, PAPER_PARAMS, 20000, 5, sub.theta_cap(math.pi / 2))


def _true_level_bound(sub, witness) -> float:
    """An upper bound of the true level of ``V`` (the smallest ``V`` with ``Vdot >= 0``):
    ``V`` minimised subject to ``Vdot >= 0`` from the sampled witness (SLSQP), then scaled
    out along its ray until ``Vdot >= 0`` holds at the state returned."""
    from scipy.optimize import minimize

    Pm = sub.embed_P()
    V = lambda z: float(roa_loop.catch_value(np.reshape(z, (6, 1)), Pm)[0])  # noqa: E731
    Vd = lambda z: float(roa_loop.evaluate(np.reshape(z, (6, 1)), sub.K, Pm,  # noqa: E731
                                           PAPER_PARAMS)[1][0])
    z = np.array([witness[k] for k in ("p", "e_psi", "theta", "v", "psid", "thetad")])
    z = minimize(V, z, constraints=[{"type": "ineq", "fun": Vd}], method="SLSQP",
                 options={"maxiter": 500, "ftol": 1e-12}).x
    for _ in range(400):
        if Vd(z) >= 0:
            return V(z)
        z = z * 1.0005
    raise AssertionError("no state with Vdot >= 0 near the sampled witness")


@pytest.fixture(scope="module")
def coupled_true_bound(subs, coupled_sampled) -> float:
    assert not coupled_sampled.capped and coupled_sampled.witness["Vdot"] >= 0
    return _true_level_bound(subs["coupled"], coupled_sampled.witness)


def test_coupled_certificate_reaches_0_8_of_the_true_level(coupled_cert, coupled_sampled,
                                                           coupled_true_bound):
    # issue 21: {V <= 0.8 x true level} inside the certified coupled set
    true_hi = coupled_true_bound
    assert true_hi <= coupled_sampled.rho   # (about 1.162; sampled 1.32)
    assert coupled_cert.certified and all(lv.verification.ok for lv in coupled_cert.levels)
    assert coupled_cert.rho >= 0.8 * true_hi, (coupled_cert.rho, true_hi)


def test_the_yaw_degree_of_the_gram_bases_decides_the_coupled_level(subs,
                                                                    coupled_true_bound):
    # at 0.8 x the true level (its bound), both cos(e_psi) ends: yaw degree 1 (sigma_0 at
    # half the yaw degree of Vdot) finds no certificate, yaw degree 2 is accepted by
    # Clarabel within the tolerances (the rigorous check there: the stored certificate,
    # test above)
    sub = subs["coupled"]
    cap = sub.theta_cap(math.pi / 2)
    rho = 0.8 * coupled_true_bound / cap
    for yaw, want in ((1, False), (2, True)):
        st = ROASettings(quick=True, sos_yaw_degree=yaw)
        for _end, prob, _pm, _e in roa_sos.programs(sub, PAPER_PARAMS, st):
            caps = dict(prob.multiplier_caps)
            assert caps[(1, 5)] == yaw and max(
                m[1] + m[5] for b in prob.basis0_blocks for m in b) == yaw
            if want:
                chk = sos_level.numerical(sos.CompiledLevel(prob), rho, st.psd_tol,
                                          st.residual_tol)
                assert chk[-1].accepted, chk[-1]
            else:
                assert not sos_level.rigorous(prob, rho).ok


def test_catch_converges_from_the_boundary_of_the_certified_set(subs, coupled_cert):
    sub = subs["coupled"]
    Z0 = roa.boundary_starts(sub, coupled_cert.rho, 24, 11)
    b = roa_loop.simulate_batch(sub, PAPER_PARAMS, Z0, 20.0)
    assert b.converged.all()
    assert np.all(b.VT < 1e-6 * b.V0)


def test_rigorous_check_rejects_the_level_where_the_sampling_finds_vdot_positive(subs):
    sub = subs["forward"]
    cap = sub.theta_cap(math.pi / 2)
    samp = roa.sampling_estimate(sub, PAPER_PARAMS, 20000, 5, cap)
    pm = roa_sos.polynomial_model(sub, PAPER_PARAMS, cap)
    prob = roa_sos.level_problem(pm, QUICK, "forward")
    ver = sos.sos_verify.verify(prob, 1.05 * samp.rho / cap)
    assert not ver.ok and ver.reason


def test_simulation_flags_a_start_far_outside(subs):
    Z0 = np.zeros((6, 2))
    Z0[2] = [0.05, 2.5]   # theta: small (converges) and far past horizontal
    Z0[5] = [0.0, 3.0]
    b = roa_loop.simulate_batch(subs["forward"], PAPER_PARAMS, Z0, 15.0)
    assert b.converged.tolist() == [True, False]


def test_resolve_levels_from_config_and_from_the_coupled_certificate(coupled_cert):
    cfg = make_config(hybrid={"rho_in": 0.5})
    lv = roa.resolve_levels(cfg, HybridSettings.from_config(cfg), ROASettings.from_config(cfg))
    assert (lv.rho_in, lv.rho_out, lv.source, lv.rho_certified) == (0.5, 1.0, "config", None)
    hst = HybridSettings.from_config(PAPER)
    lv = roa.resolve_levels(PAPER, hst, QUICK)
    assert lv.rho_out == pytest.approx(hst.hysteresis * lv.rho_in, rel=1e-15)
    # the catch switches inside the certified coupled set
    assert lv.rho_certified == coupled_cert.rho
    assert lv.rho_in == pytest.approx(hst.rho_fraction * coupled_cert.rho, rel=1e-15)
    assert lv.rho_in <= coupled_cert.rho and "certified coupled" in lv.source


def test_catch_level_is_computed_once_and_cached_on_disk(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    lst = lqr.LQRSettings.from_config(PAPER)
    key = roa_sos.cache_key(PAPER_PARAMS, lst, QUICK)
    assert key != roa_sos.cache_key(PAPER_PARAMS.replace(m=0.2), lst, QUICK)
    assert key != roa_sos.cache_key(PAPER_PARAMS, lst, ROASettings(margin=2e-4, quick=True))
    assert key != roa_sos.cache_key(PAPER_PARAMS, lst, QUICK, "coupled")
    roa_sos.catch_certificate.cache_clear()
    first = roa_sos.forward_certificate(PAPER_PARAMS, lst, QUICK)
    assert (tmp_path / roa_sos.CACHE_DIR / f"forward-{key}.pkl").is_file()
    roa_sos.catch_certificate.cache_clear()

    def no_solve(*a, **k):
        raise AssertionError("the cached level must not be re-solved")

    monkeypatch.setattr(roa_sos, "sos_certificate", no_solve)
    again = roa_sos.forward_certificate(PAPER_PARAMS, lst, QUICK)
    assert (again.rho, again.certified, again.rho_numerical, again.reason) == (
        first.rho, first.certified, first.rho_numerical, first.reason)
    roa_sos.catch_certificate.cache_clear()


def test_coupled_sampling_is_cached_on_disk_and_equals_a_fresh_estimate(tmp_path, monkeypatch,
                                                                       fresh_caches):
    lst = lqr.LQRSettings.from_config(PAPER)
    sub = roa_loop.subsystems(lqr.cached_design(PAPER.params, lst))["coupled"]
    fresh = roa.sampling_estimate(sub, PAPER.params, QUICK.n_samples, QUICK.seed,
                                  sub.theta_cap(math.pi / 2))
    first = roa.coupled_sampling(PAPER, lst, QUICK)
    assert list((tmp_path / roa_sos.CACHE_DIR).glob("sampled-coupled-*.pkl"))

    def no_sampling(*a, **k):
        raise AssertionError("the cached sampling estimate must not be recomputed")

    monkeypatch.setattr(roa, "sampling_estimate", no_sampling)
    again = roa.coupled_sampling(PAPER, lst, QUICK)
    for est in (first, again):
        assert (est.rho, est.rho_raw, est.rho_max, est.n_samples, est.n_violations, est.capped,
                est.witness) == (fresh.rho, fresh.rho_raw, fresh.rho_max, fresh.n_samples,
                                 fresh.n_violations, fresh.capped, fresh.witness)

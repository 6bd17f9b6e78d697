"""The certified sets on slices (against the sampled set and the simulated basin) and the
nominal certificates under parameter error (:mod:`analysis.studies.roa.slices`,
:mod:`analysis.studies.roa.robust`)."""

from __future__ import annotations

import numpy as np
import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.config import ConfigError
from analysis.config.sections.roa import ROASettings
from analysis.control import lqr
from analysis.studies import roa
from analysis.studies.roa import loop as roa_loop
from analysis.studies.roa import robust as roa_robust
from analysis.studies.roa import slices as roa_slices
from analysis.studies.roa import sos as roa_sos
from models import dynamics
from models.parameters import PAPER_PARAMS

PAPER = config_mod.load()
QUICK = ROASettings.from_config(PAPER, quick=True)
LST = lqr.LQRSettings.from_config(PAPER)
GRID = 15


@pytest.fixture(scope="module")
def subs():
    return roa_loop.subsystems(lqr.cached_design(PAPER_PARAMS, LST))


@pytest.fixture(scope="module")
def levels(subs):
    """Certified (stored certificates, verified on load) and sampled levels of both."""
    out = {}
    for name, sub in subs.items():
        cert = roa_sos.catch_certificate(PAPER_PARAMS, LST, QUICK, name)
        assert cert.certified
        samp = roa.sampling_estimate(sub, PAPER_PARAMS, QUICK.n_samples, QUICK.seed,
                                     sub.theta_cap(np.pi / 2))
        out[name] = (cert.rho, samp.rho)
    return out


@pytest.fixture(scope="module")
def paper_slices(subs, levels):
    return [s for name, sub in subs.items() for s in roa_slices.subsystem_slices(
        sub, PAPER_PARAMS, levels[name][0], levels[name][1], GRID, QUICK.t_sim)]


def test_slices_of_each_subsystem(paper_slices):
    assert [(s.subsystem, s.coords) for s in paper_slices] == [
        ("forward", ("theta", "thetad")), ("coupled", ("theta", "thetad")),
        ("coupled", ("e_psi", "psid"))]


def test_certified_mask_inside_the_sampled_mask_and_the_basin(paper_slices):
    """The paper's catch: every certified state is in the sampled set of the same V and
    converged in simulation; the fractions are in (0, 1]."""
    for s in paper_slices:
        sm = s.summary()
        cm, tm = s.certified_mask, s.true_mask
        assert cm.any() and not (cm & ~tm).any() and sm["certified_in_true"]
        assert sm["certified_in_basin"] and sm["certified_diverged"] == 0
        assert sm["n_certified_grid"] > 0 and sm["n_boundary"] == 4 * GRID
        for k in ("level_fraction", "area_fraction_sampled", "area_fraction_basin"):
            assert 0 < sm[k] <= 1, (s.subsystem, s.coords, k, sm[k])
        assert sm["true_vdot_nonneg"] == 0  # Vdot < 0 on the sampled set's slice
        assert sm["area_certified"] <= sm["area_sampled"] <= sm["area_basin"] + 1e-9


def test_heading_slice_basin_is_the_whole_window(paper_slices):
    """(e_psi, psid) with the rest 0 is invariant and linear under the catch."""
    s = paper_slices[2]
    assert s.converged.all() and s.summary()["basin_at_window_edge"]


def test_a_corrupted_level_fails_the_inclusion_in_the_basin(subs, levels):
    """10 x the certified level: the 'certified' set reaches states the catch does not
    bring back (and leaves the sampled set)."""
    rho_c, rho_s = levels["forward"]
    bad = roa_slices.slice_check(subs["forward"], PAPER_PARAMS, ("theta", "thetad"),
                                 10 * rho_c, rho_s, GRID, QUICK.t_sim).summary()
    assert not bad["certified_in_basin"] and bad["certified_diverged"] > 0
    assert bad["witness"] is not None and not bad["certified_in_true"]


def test_slice_grid_setting_changes_the_slices():
    a = ROASettings.from_config(make_config(roa={"slice_grid": 7}))
    b = ROASettings.from_config(make_config(roa={"quick_slice_grid": 9}), quick=True)
    assert (a.slice_grid, b.slice_grid, QUICK.slice_grid) == (7, 9, 25)
    with pytest.raises(ConfigError, match="roa.slice_grid"):
        make_config(roa={"slice_grid": 2})


# ---------------------------------------------------------------- parameter error
def test_perturbed_vdot_at_the_nominal_plant_is_the_nominal_one(subs):
    sub = subs["coupled"]
    rng = np.random.default_rng(1)
    Z = roa_loop.level_points(sub, 0.5, roa_loop.unit_sphere(rng, 6, 50))
    p0 = dynamics.params_vector(PAPER_PARAMS)
    V, Vd, _ = roa_loop.evaluate(Z, sub.K, sub.embed_P(), PAPER_PARAMS)
    V2, Vd2 = roa_loop.evaluate_perturbed(Z, sub.K, sub.embed_P(), p0, p0)
    assert np.allclose(V, V2, rtol=1e-12) and np.allclose(Vd, Vd2, rtol=1e-10, atol=1e-12)
    pp = p0.copy()
    pp[3] *= 1.3  # the plant's l only: Vdot changes
    assert not np.allclose(Vd, roa_loop.evaluate_perturbed(Z, sub.K, sub.embed_P(), p0, pp)[1])


def test_parameter_sets_are_the_one_at_a_time_sets_and_the_corners():
    sets = roa_robust.parameter_sets((0.1,))
    assert len(sets) == 1 + 8 + 16 and sets[0][0] == "nominal"
    assert all(np.allclose(np.abs(f - 1), 0.1) for lab, _, f in sets if "corner" in lab)
    assert all(np.sum(f != 1) == 1 for lab, _, f in sets if lab.startswith("one"))


def test_a_tiny_box_survives_and_a_huge_box_fails(subs, levels):
    rho = levels["coupled"][0]
    r = roa_robust.robustness(subs["coupled"], PAPER_PARAMS, rho, (0.002, 0.6), 300, 7)
    assert r.clean_up_to(0.002) and not r.clean_up_to(0.6)
    assert r.largest_clean == 0.002 and r.violations(0.002) == 0 and r.violations(0.6) > 0
    fv = r.first_violation()
    assert fv.scaling == 0.6 and fv.witness["Vdot"] >= 0 and fv.witness["V"] <= rho
    # the witness is re-evaluated: Vdot >= 0 on that plant, < 0 on the nominal one
    z = np.array([[fv.witness[c]] for c in roa_loop.CONTROLLABLE_COORDS])
    p0 = dynamics.params_vector(PAPER_PARAMS)
    pp = p0.copy()
    pp[:4] *= np.array([fv.factors[n] for n in roa_robust.ROBUST_PARAMS])
    sub = subs["coupled"]
    assert roa_loop.evaluate_perturbed(z, sub.K, sub.embed_P(), p0, pp)[1][0] >= 0
    assert roa_loop.evaluate_perturbed(z, sub.K, sub.embed_P(), p0, p0)[1][0] < 0
    table = r.table()
    assert [t["scaling"] for t in table] == [0.0, 0.002, 0.6]
    assert table[0]["violations"] == 0 and table[2]["violating_sets"] > 0


def test_robust_settings_change_the_measurement():
    base = roa.robustness_study(PAPER, QUICK)["coupled"]
    st = ROASettings.from_config(make_config(roa={"quick_robust_samples": 200,
                                                  "robust_scalings": [0.03],
                                                  "robust_box": 0.04}), quick=True)
    other = roa.robustness_study(PAPER, st)["coupled"]
    assert base.n_samples == QUICK.robust_samples and other.n_samples == 200
    assert other.scalings == (0.03, 0.04) and base.scalings == (0.01, 0.02, 0.05, 0.1, 0.2)
    full = ROASettings.from_config(make_config(roa={"robust_samples": 123}))
    assert full.robust_samples == 123
    with pytest.raises(ConfigError, match="roa.robust_scalings"):
        make_config(roa={"robust_scalings": [0.2, 0.1]})
    with pytest.raises(ConfigError, match="roa.robust_box"):
        make_config(roa={"robust_box": 1.5})

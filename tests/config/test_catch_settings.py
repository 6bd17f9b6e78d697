"""Settings of the catch phase: ``[lqr]``, ``[roa]``, ``[hybrid]`` (defaults, rules, quick)."""

from __future__ import annotations

import dataclasses

import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.config.schema import OPTIONAL_SECTIONS
from analysis.config.sections.hybrid import HybridInputError, HybridSettings
from analysis.config.sections.lqr import LQRConfigError, LQRSettings
from analysis.config.sections.roa import ROAConfigError, ROASettings

PAPER = config_mod.load()


def test_lqr_settings_validation():
    with pytest.raises(LQRConfigError, match="lqr.Q"):
        LQRSettings(Q=(1.0, 1.0, -1.0, 1.0, 1.0, 1.0))
    with pytest.raises(LQRConfigError, match="lqr.R"):
        LQRSettings(R=(1.0,))
    with pytest.raises(LQRConfigError, match="param_error"):
        LQRSettings(param_error=1.5)
    with pytest.raises(LQRConfigError, match="lqr.heading"):
        dataclasses.replace(LQRSettings(), heading=float("nan"))
    with pytest.raises(config_mod.ConfigError, match="lqr.Q"):
        make_config(lqr={"Q": "big"})


def test_lqr_defaults_are_the_reported_six_headings():
    st = LQRSettings.from_config(PAPER)
    assert st == LQRSettings() and len(st.headings) == 6
    assert OPTIONAL_SECTIONS["lqr"]["headings"] == list(st.headings)


def test_roa_settings_validation():
    with pytest.raises(ROAConfigError, match="sos_degree"):
        ROASettings(sos_degree=5)
    assert ROASettings(sos_degree=4).sos_degree == 4
    for bad in (0, 4, True, 2.0):  # 1..sos_degree (3), an integer
        with pytest.raises(ROAConfigError, match="sos_yaw_degree"):
            ROASettings(sos_yaw_degree=bad)
    assert ROASettings(sos_yaw_degree=1).sos_yaw_degree == 1
    assert ROASettings(sos_degree=4, sos_yaw_degree=4).sos_yaw_degree == 4
    with pytest.raises(config_mod.ConfigError, match="roa.sos_yaw_degree"):
        make_config(roa={"sos_yaw_degree": 5})
    with pytest.raises(config_mod.ConfigError, match="roa.n_samples"):
        make_config(roa={"n_samples": "many"})


def test_roa_quick_presets():
    full = ROASettings.from_config(PAPER)
    quick = ROASettings.from_config(PAPER, quick=True)
    assert (full.n_samples, full.n_sim, full.t_sim, full.level_grid) == (100000, 200, 20.0, 256)
    assert full.cross_check and full.level_rel_tol == 5e-2 and not full.quick
    assert (quick.n_samples, quick.n_sim, quick.t_sim, quick.level_grid) == (20000, 16, 15.0, 32)
    assert not quick.cross_check and quick.level_rel_tol == 0.3 and quick.quick
    # quick mode never lengthens the horizon nor refines the level grid
    q2 = ROASettings.from_config(make_config(roa={"t_sim": 5.0, "level_grid": 16}), quick=True)
    assert (q2.t_sim, q2.level_grid) == (5.0, 16)
    assert "quick" not in OPTIONAL_SECTIONS["roa"]


def test_hybrid_settings_validation():
    with pytest.raises(HybridInputError, match="hybrid.law"):
        HybridSettings(law="lqr")
    with pytest.raises(HybridInputError, match="hybrid.law"):
        HybridSettings().with_law("lqr")
    with pytest.raises(HybridInputError, match="rho_out"):
        HybridSettings(rho_in=1.0, rho_out=0.5)
    with pytest.raises(HybridInputError, match="hysteresis"):
        HybridSettings(hysteresis=1.0)
    with pytest.raises(config_mod.ConfigError, match="hybrid.max_switches"):
        make_config(hybrid={"max_switches": 0})


def test_hybrid_quick_presets():
    full = HybridSettings.from_config(PAPER)
    quick = HybridSettings.from_config(PAPER, quick=True)
    assert (full.n_out, full.t_cap, full.both_laws) == (1501, 0.0, True)
    assert (quick.n_out, quick.t_cap, quick.both_laws) == (601, 20.0, False)
    assert HybridSettings.from_config(None) == HybridSettings()

"""The tuner switches in only inside the certified coupled catch: ``rho_in`` is capped."""

from __future__ import annotations

import dataclasses

import pytest

from analysis import config as config_mod
from analysis.config.sections.sweep import SweepSettings
from analysis.studies.sweep import basins, tuning

PAPER = config_mod.load()


@pytest.fixture(scope="module")
def ctx():
    return basins.context(PAPER, SweepSettings.from_config(PAPER, quick=True))


def test_switch_levels_rest_on_the_certified_coupled_level(ctx):
    lv = ctx.levels
    assert lv.rho_certified is not None and "certified coupled" in lv.source
    assert lv.rho_in <= lv.rho_certified and ctx.catch.rho_in == lv.rho_in


@pytest.mark.parametrize("shrink", [1.0, 0.3])
def test_tuned_rho_in_never_exceeds_the_certified_level(ctx, shrink):
    # a smaller certified level (a mutated certificate) pulls the tuned rho_in down with it
    cert = shrink * ctx.levels.rho_certified
    c2 = dataclasses.replace(ctx, levels=dataclasses.replace(ctx.levels, rho_certified=cert))
    t = tuning.tune(c2)
    assert t.rho_in <= cert * (1 + 1e-12)
    assert t.settings["rho_in_cap"] == f"rho_in <= the certified coupled level {cert:.6g}"
    assert t.settings["bounds"]["rho_in"][1] == pytest.approx(cert, rel=1e-12)

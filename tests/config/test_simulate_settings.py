"""Settings of ``[simulate]`` and ``[wheels]`` (:mod:`analysis.config.sections.simulate`)."""

from __future__ import annotations

import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.config.sections.simulate import (
    SimulationInputError,
    SimulationSettings,
    WheelSettings,
    wheels_from_config,
)

PAPER = config_mod.load()


def test_defaults_are_the_sections_of_the_schema():
    assert config_mod.OPTIONAL_SECTIONS["simulate"] == SimulationSettings.defaults()
    assert config_mod.OPTIONAL_SECTIONS["wheels"] == {"d": 0.2, "R": 0.05}
    st = SimulationSettings.from_config(PAPER)
    assert (st.singular_radius, st.n_out, st.tight_factor, st.quick_t_final) == (
        0.01, 1501, 0.1, 10.0)
    assert wheels_from_config(None) == {"d": 0.2, "R": 0.05}


def test_config_values_and_overrides():
    cfg = make_config(simulate={"energy_tol": 0.5}, wheels={"d": 0.3})
    assert SimulationSettings.from_config(cfg).energy_tol == 0.5
    assert wheels_from_config(cfg) == {"d": 0.3, "R": 0.05}
    assert wheels_from_config(cfg, {"R": 0.1}) == {"d": 0.3, "R": 0.1}


@pytest.mark.parametrize("build, match", [
    (lambda: SimulationSettings(energy_tol=0.0), "simulate.energy_tol"),
    (lambda: SimulationSettings(energy_escape_factor=-1.0), "simulate.energy_escape_factor"),
    (lambda: SimulationSettings(tight_factor=1.0), "simulate.tight_factor"),
    (lambda: SimulationSettings(n_out=1), "simulate.n_out"),
    (lambda: SimulationSettings(max_rhs_evals=10), "simulate.max_rhs_evals"),
    (lambda: WheelSettings(R=float("inf")), "wheels.R"),
    (lambda: wheels_from_config(PAPER, {"r": 1.0}), "unknown key"),
])
def test_invalid_values_raise_config_errors(build, match):
    with pytest.raises(config_mod.ConfigError, match=match):
        build()
    with pytest.raises(SimulationInputError, match=match):
        build()

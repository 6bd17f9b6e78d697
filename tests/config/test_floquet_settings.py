"""Tests of the ``[floquet]`` settings (analysis.config.sections.floquet)."""

from __future__ import annotations

import pytest
from config_factory import make_config

from analysis.config import OPTIONAL_SECTIONS, ConfigError, load
from analysis.config.sections.floquet import FloquetInputError, FloquetSettings

# the effective defaults before the section moved to its settings class
LEGACY = {"e_ref_mgl": [-1.0, -0.05, 0.05, 0.5], "ray_angle": 0.982793723247329,
          "rtol": 1e-13, "atol": 1e-13, "shooting_tol": 1e-10, "fd_step": 1e-5,
          "margin": 1e-4, "tol_trivial": 1e-5, "tol_liouville": 1e-6, "tol_fd": 1e-5,
          "n_e_ref": 8, "quick_n_e_ref": 3, "e_min_mgl": 1e-5, "e_max_mgl": 1.9,
          "n_gain": 6, "quick_n_gain": 2, "k_p_range": [0.1, 4.0],
          "k_v_range": [0.02, 2.0], "k_E_values": [0.25, 0.5, 1.0, 2.0, 4.0],
          "map_e_ref_mgl": -0.05, "n_check": 200, "seed": 20261216}


def test_defaults_equal_the_legacy_defaults():
    d = FloquetSettings.defaults()
    for k, v in LEGACY.items():
        assert d[k] == v, k
    assert OPTIONAL_SECTIONS["floquet"] == d


def test_quick_presets_and_tolerances():
    cfg = load()
    full = FloquetSettings.from_config(cfg)
    quick = FloquetSettings.from_config(cfg, quick=True)
    assert (full.n_e_ref, full.n_gain, full.n_check) == (8, 6, 200)
    assert (quick.n_e_ref, quick.n_gain, quick.n_check) == (3, 2, 40)
    assert quick.k_E_values == full.k_E_values[:2]
    assert full.sweep_printed51 and not quick.sweep_printed51
    assert full.tolerances == {"trivial": 1e-5, "liouville": 1e-6, "fd": 1e-5}
    assert full.numerics()["tolerances"] == full.tolerances


@pytest.mark.parametrize("key,value,match", [
    ("rtol", 2.0, r"floquet\.rtol: must be in \(0, 1\)"),
    ("ray_angle", 1.5707963267948966, r"floquet\.ray_angle"),
    ("e_min_mgl", 3.0, r"floquet\.e_min_mgl"),
    ("n_gain", 0, r"floquet\.n_gain: must be an integer >= 1"),
    ("e_ref_mgl", [0.0], r"floquet\.e_ref_mgl"),
])
def test_invalid_values_name_the_key(key, value, match):
    with pytest.raises(ConfigError, match=match):  # at load or when the settings are built
        FloquetSettings.from_config(make_config(floquet={key: value}))
    assert issubclass(FloquetInputError, ConfigError)

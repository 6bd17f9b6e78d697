"""``[sweep]`` settings: defaults from one place, every bad value names its field."""

from __future__ import annotations

import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.config.sections.sweep import (
    SweepConfigError,
    SweepSettings,
    is_scheduler_address,
)


def _config(tmp_path=None, **sweep_over):
    sec = dict(sweep_over)
    if tmp_path is not None:
        sec.setdefault("out_dir", str(tmp_path))
    return make_config("configs/paper.toml", **({"sweep": sec} if sec else {}))


@pytest.mark.parametrize("over,field", [
    ({"theta_range": [1.0, 0.0]}, "sweep.theta_range"),
    ({"x_range": [0.0]}, "sweep.x_range"),
    ({"bounds_k_E": [0.0, 1.0]}, "sweep.bounds_k_E"),
    ({"bounds_rho_in": [0.001, 1.0]}, "sweep.catch_level"),
    ({"base_state": [1.0, 2.0]}, "sweep.base_state"),
    ({"method": "Euler"}, "sweep.method"),
    ({"grid_n": 1}, "sweep.grid_n"),
    ({"rtol": 2.0}, "sweep.rtol"),
    ({"scheduler": "localhost:8786"}, "sweep.scheduler"),
    ({"torque_bound": -1.0}, "sweep.torque_bound"),
    ({"robust_error": 1.0}, "sweep.robust_error"),
    ({"robust_samples": -1}, "sweep.robust_samples"),
    ({"robust_starts": 0}, "sweep.robust_starts"),
    ({"gain_map_n": 1}, "sweep.gain_map_n"),
])
def test_bad_sweep_config_names_the_field(over, field):
    """Rejected when the config is loaded (every section is validated at load time) and by
    the settings class itself."""
    with pytest.raises(config_mod.ConfigError, match=field):
        _config(**over)
    raw = {k: list(v) if isinstance(v, tuple) else v for k, v in SweepSettings.defaults().items()}
    raw.update(over)
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()}
    with pytest.raises(SweepConfigError, match=field):
        SweepSettings(**values)


def test_config_rejects_unknown_and_badly_typed_keys():
    with pytest.raises(config_mod.ConfigError, match="sweep.grid_size"):
        _config(grid_size=3)
    with pytest.raises(config_mod.ConfigError, match="sweep.n_starts"):
        _config(n_starts=1.5)


def test_defaults_quick_presets_and_derived_fields():
    cfg = _config()
    full, quick = SweepSettings.from_config(cfg), SweepSettings.from_config(cfg, quick=True)
    assert config_mod.OPTIONAL_SECTIONS["sweep"] == SweepSettings.defaults()
    assert (full.grid_n, quick.grid_n) == (32, 8) and (full.n_starts, quick.n_starts) == (128, 16)
    assert (full.check_starts, quick.check_starts) == (5, 2) and not full.quick and quick.quick
    assert len(full.resolved_base_state) == 7 and full.base_state == ()
    assert full.tune_bounds[0] == full.bounds_k_E and full.tune_bounds[-1] == full.bounds_rho_in
    assert (full.gain_map_n, quick.gain_map_n) == (15, 4)
    assert (full.robust_error, full.robust_samples, quick.robust_samples) == (0.2, 8, 2)
    assert (full.robust_starts, quick.robust_starts) == (64, 8)
    assert full.out_path.is_absolute() and full.out_path.name == "sweep"
    assert full.replace(workers=None, scheduler="tcp://h:1").scheduler == "tcp://h:1"


@pytest.mark.parametrize("addr,ok", [("tcp://127.0.0.1:8786", True), ("tls://h:1", True),
                                     ("localhost:8786", False), ("tcp://host", False),
                                     ("", False), (None, False)])
def test_scheduler_address_check(addr, ok):
    assert is_scheduler_address(addr) is ok

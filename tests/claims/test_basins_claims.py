"""Sweep claims: verdicts are functions of the study result (basin maps, re-checks, tuning)."""

from __future__ import annotations

import pytest

from analysis import config as config_mod
from analysis.claims import sweep as claims
from analysis.claims.registry import REGISTRY
from analysis.config.sections.sweep import SweepSettings
from analysis.studies import sweep
from analysis.studies.sweep import basins


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    cfg = config_mod.load()
    st = SweepSettings.from_config(cfg, quick=True).replace(
        out_dir=str(tmp_path_factory.mktemp("sweep")))
    ctx = basins.context(cfg, st)
    grids = basins.parse_grid("theta", st, 4)
    return sweep.command_study(ctx, grids, ("printed", "corrected"), False, "claims test")


def test_registered_with_the_sweep_section():
    for cid in ("sweep.basin.printed", "sweep.basin.corrected", "sweep.basin.hybrid",
                "sweep.tuned_hybrid"):
        assert REGISTRY[cid].section == "sweep"


def test_decide_all_follows_the_maps(study):
    out = claims.decide_all(study, "python -m analysis sweep --quick")
    assert [c.id for c in out] == ["sweep.basin.printed", "sweep.basin.corrected"]
    for c in out:
        m = study.basin_maps()[c.law]
        assert c.numbers["success_rate"] == m.summary["success_rate"]
        assert (c.witness is None) == bool(m.result.success.all())
        assert c.reproduce.endswith(f"--grid theta --controller {c.law}")
    with pytest.raises(ValueError, match="tuned"):
        claims.decide_tuned(study, "python -m analysis sweep")


def test_basin_verdict_rules_are_functions_of_the_counts():
    """The map's counts decide (every branch is driven in test_basins_outcomes.py)."""
    assert claims.basin_verdict(4, 4, 0, True, False)[0] == "holds"
    assert claims.basin_verdict(4, 0, 4, True, False)[0] == "inconclusive"
    assert claims.basin_verdict(4, 0, 0, True, True)[0] == "fails"


def test_records_are_complete(study):
    for c in claims.decide_all(study, "r"):
        assert c.problems() == []
        assert c.verdict == "fails" and c.severity in ("changes-the-motion",
                                                       "changes-a-conclusion")

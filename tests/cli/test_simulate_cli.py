"""``python -m analysis simulate``: errors, JSON fields, ``--law-changes``."""

from __future__ import annotations

import json

import pytest

from analysis import cli
from analysis import config as config_mod

PAPER = config_mod.load()


def test_cli_errors_exit_2(capsys, tmp_path):
    assert cli.main(["simulate", "--law", "nope"]) == 2
    assert "error: law" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(open(config_mod.PAPER_CONFIG).read().replace("x = 20.0", "x = 0.0")
                   .replace("y = 30.0", "y = 0.0"))
    assert cli.main(["simulate", "--config", str(bad), "--law", "printed"]) == 2
    assert "singular radius" in capsys.readouterr().err


def test_cli_json_fields(capsys):
    assert cli.main(["simulate", "--law", "corrected", "--t-final", "1.5", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for key in ("status", "t_end", "final_state", "min_distance_to_origin",
                "final_swing_up_energy", "extreme_swing_up_energy", "events", "tolerances",
                "assessment", "claims"):
        assert key in doc
    assert doc["status"] == "completed" and doc["t_end"] == pytest.approx(1.5)
    assert doc["stop_reason"] == "horizon"
    assert set(doc["final_state"]["paper"]) == {"x", "y", "psi", "xdot", "ydot", "psidot",
                                                "theta", "thetadot"}
    assert doc["tolerances"]["rtol"] == PAPER.simulation["rtol"]
    assert doc["assessment"]["status"] == "completed" and doc["claims"] == []


def test_cli_text(capsys):
    assert cli.main(["simulate", "--law", "printed", "--t-final", "0.5"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("law printed on the derived plant (minimal form)")
    assert "status: completed" in out


def test_cli_law_changes_json(capsys):
    assert cli.main(["simulate", "--law-changes", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["changes"]) == 7 and doc["corrected_law"][-1]["key"] == "38"
    assert [c["id"] for c in doc["claims"]] == [
        f"simulate.law_change.{i}" for i in ("a_d.energy_sign", "a_d.centripetal",
                                             "nu_1.centripetal", "tau.coupling",
                                             "tau.feedforward")]
    assert all(c["verdict"] == "holds" and "symbolic" in c["evidence"] for c in doc["claims"])


@pytest.mark.parametrize("law", ["printed", "corrected"])
def test_cli_section4_run_carries_the_report_claims(capsys, law):
    """From the paper's start and horizon the command decides what it runs: its ``claims``
    are the ``simulate.section4.<law>.*`` records, with the verdicts of the report's checks
    (the same robust runs), and ``run`` is the outcome every one of them reports."""
    from analysis.claims import simulate as sim_claims
    from analysis.claims.registry import REGISTRY

    assert cli.main(["simulate", "--law", law, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    ids = [c["id"] for c in doc["claims"]]
    assert ids == [f"simulate.section4.{law}.{k}" for k in sim_claims.RUN_KINDS]
    report = {i: REGISTRY[i].check(config=PAPER) for i in ids}
    assert {c["id"]: c["verdict"] for c in doc["claims"]} == {
        i: r.verdict for i, r in report.items()}
    assert doc["run"]["outcome"] == "escaped"
    assert all(c["numbers"]["run"] == doc["run"] for c in doc["claims"])

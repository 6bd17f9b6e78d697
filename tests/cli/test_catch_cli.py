"""The catch-phase commands: ``lqr``, ``roa``, ``simulate --law hybrid`` (JSON, claims, errors)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from analysis import cli
from analysis import config as config_mod
from analysis.claims.registry import ClaimResult

PAPER_TOML = Path(config_mod.PAPER_CONFIG)


def test_lqr_json_has_the_required_fields_and_claims(capsys):
    assert cli.main(["lqr", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for key in ("A", "B", "eigenvalues_open_loop", "controllability_rank",
                "uncontrollable_directions", "K", "eigenvalues_closed_loop",
                "riccati_residual", "claims"):
        assert key in doc
    assert doc["controllability_rank"] == 6
    assert np.asarray(doc["K"]).shape == (2, 7)
    assert doc["riccati_residual"] < 1e-9
    assert doc["uncontrollable_directions"][0]["lateral_alignment"] == pytest.approx(1.0)
    (claim,) = doc["claims"]
    assert claim["id"] == "lqr.linear_catch" and claim["verdict"] == "fails"
    assert claim["remedy"]["kind"] == "restricted claim" and claim["defects"] == ["D-no-catch"]
    assert claim["reproduce"] == "python -m analysis lqr --json"


def test_lqr_heading_option(capsys):
    assert cli.main(["lqr", "--json", "--heading", "0.7"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["heading"] == 0.7
    assert cli.main(["lqr", "--heading", "nan"]) == 2
    assert "--heading" in capsys.readouterr().err


def test_lqr_bad_config_exits_2(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(config_mod.PAPER_CONFIG.read_text()
                 + "\n[lqr]\nR = [1.0, 0.0]\n")
    assert cli.main(["lqr", "--config", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "lqr.R[1]" in err


def test_roa_bad_setting_exits_2(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(config_mod.PAPER_CONFIG.read_text() + "\n[roa]\nmargin = 2.0\n")
    assert cli.main(["roa", "--config", str(p), "--quick"]) == 2
    assert "roa.margin" in capsys.readouterr().err


def test_roa_quick_json_carries_the_claims(run_cli):
    # also the one-JSON-document check of tests/cli/test_cli_json.py for roa: stdout
    # captured at fd level, the whole of it parsed
    proc = run_cli("roa", "--quick", "--json")
    assert proc.returncode == 0, proc.stderr[-2000:]
    doc = json.loads(proc.stdout)
    for key in ("rho_certified", "rho_sampled", "rho_simulated", "forward", "coupled",
                "ordered", "hybrid", "closing_note"):
        assert key in doc
    ids = [c["id"] for c in doc["claims"]]
    assert ids == ["roa.catch_region", "roa.catch_robustness", "roa.hybrid.section4",
                   "roa.hybrid.critically_damped"]
    assert doc["claims"][0]["numbers"]["rho_certified"] == doc["rho_certified"]


def test_simulate_hybrid_json_and_errors(tmp_path, capsys):
    p = tmp_path / "h.toml"
    p.write_text(config_mod.PAPER_CONFIG.read_text()
                 + "\n[hybrid]\nrho_in = 0.2\nrho_out = 0.4\n")
    assert cli.main(["simulate", "--law", "hybrid", "--config", str(p), "--t-final", "4",
                     "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for key in ("status", "switch_time", "final_state", "sideways_offset", "final_heading",
                "peak_tau_l", "peak_tau_r", "ends_upright_at_origin", "rho_in", "rho_out",
                "claims"):
        assert key in doc
    assert doc["rho_in"] == 0.2 and doc["swing_law"] == "corrected" and doc["t_end"] <= 4
    assert cli.main(["simulate", "--law", "hybrid", "--swing-law", "nope", "--config",
                     str(p)]) == 2
    assert "hybrid.law" in capsys.readouterr().err


def _design_family(n: int = 3, seed: int = 20261215) -> list[dict[str, float]]:
    """A seeded family of robots spanning M in [0.5, 5], m in [0.05, 1], l in [0.2, 2],
    J in [0.005, 0.5] (log-uniform), after the design of issue 12."""
    rng = np.random.default_rng(seed)
    lo = np.log([0.5, 0.05, 0.2, 0.005])
    hi = np.log([5.0, 1.0, 2.0, 0.5])
    out = [{"M": 2.5, "m": 0.4, "J": 0.05, "l": 0.6}]
    for _ in range(n):
        M, m, l_, J = np.exp(rng.uniform(lo, hi)).tolist()
        out.append({"M": M, "m": m, "J": J, "l": l_})
    return out


@pytest.mark.slow
@pytest.mark.parametrize("design", _design_family())
def test_roa_runs_for_any_valid_design(tmp_path, capsys, design):
    # the paper's gains on another robot: the command never dies with a traceback; where a
    # method cannot decide, the claim is inconclusive with the reason
    text = PAPER_TOML.read_text()
    for k, v in design.items():
        text = re.sub(rf"(?m)^{k} = .*$", f"{k} = {v!r}", text, count=1)
    text += ("\n[roa]\nquick_samples = 4000\nquick_sim = 8\n"
             "\n[hybrid]\nquick_t_cap = 10.0\nquick_n_out = 101\n")
    path = tmp_path / "design.toml"
    path.write_text(text)
    assert cli.main(["roa", "--config", str(path), "--quick", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for c in doc["claims"]:
        rec = ClaimResult(**c)
        assert rec.problems() == [], (c["id"], rec.problems())
        if rec.verdict == "inconclusive":
            assert rec.summary
    assert doc["rho_certified"] is None or doc["rho_certified"] > 0


@pytest.mark.slow
def test_quick_report_runs_for_another_robot(tmp_path, config_file):
    # the robot of issue 12 (M = 2.5, m = 0.4, J = 0.05, l = 0.6, the paper's gains): every
    # section is written (no failed section, no traceback), the catch levels rest on this
    # robot's own certificates
    text = PAPER_TOML.read_text()
    for k, v in _design_family(0)[0].items():
        text = re.sub(rf"(?m)^{k} = .*$", f"{k} = {v!r}", text, count=1)
    path = config_file("robot.toml", text)
    out = tmp_path / "report"
    # --jobs 1: the sections one after another in this process (the pytest-xdist workers
    # already use the cores); the worker pool is tested in tests/reports/test_report_build.py
    assert cli.main(["report", "--quick", "--jobs", "1", "--config", str(path), "--out",
                     str(out)]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert doc["section_failures"] == {} and doc["figure_failures"] == []
    assert doc["config"]["params"]["M"] == 2.5
    roa = [s for s in doc["sections"] if s["key"] == "roa"][0]["data"]
    lv = roa["hybrid"]["levels"]
    assert 0 < lv["rho_in"] and (lv["rho_certified"] is None or lv["rho_in"] <= lv["rho_certified"])

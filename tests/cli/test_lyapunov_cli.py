"""``python -m analysis lyapunov``: JSON fields, errors."""

from __future__ import annotations

import json

from analysis import cli
from analysis import config as config_mod
from analysis.studies.lyapunov.context import STATE


def test_cli_json_fields_and_errors(capsys):
    code = cli.main(["lyapunov", "--quick", "--law", "corrected", "--claim", "eq27", "--json"])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    assert isinstance(doc, dict) and len(doc["claims"]) == 1
    r = doc["claims"][0]
    for key in ("id", "equations", "law", "verdict", "max_vdot", "violation_fraction",
                "counterexample", "reproduce"):
        assert key in r
    assert r["id"] == "lyapunov.corrected.eq27" and r["law"] == "corrected"
    assert set(r["counterexample"]) == set(STATE)
    assert r["evidence"] and r["correction"]["kind"] == "law change"
    assert "--law corrected" in r["reproduce"]
    assert "--claim lyapunov.corrected.eq27" in r["reproduce"]
    assert cli.main(["lyapunov", "--claim", "nonsense"]) == 2
    assert "unknown claim" in capsys.readouterr().err


def test_cli_text_has_closing_note(capsys):
    assert cli.main(["lyapunov", "--quick", "--law", "printed", "--claim", "eq21"]) == 0
    out = capsys.readouterr().out
    assert "lyapunov.eq21 [21] law=any: holds (evidence: symbolic)" in out
    assert "Closing note" in out


def test_cli_rejects_bad_box_config(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(config_mod.PAPER_CONFIG.read_text() + "\n[lyapunov]\nbox_v = [3.0, -3.0]\n")
    assert cli.main(["lyapunov", "--config", str(p), "--claim", "eq21"]) == 2
    assert "lyapunov.box_v" in capsys.readouterr().err

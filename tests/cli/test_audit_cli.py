"""``python -m analysis audit``: JSON with claim records, clear errors."""

from __future__ import annotations

import json


def test_audit_cli_json(run_cli):
    out = run_cli("audit", "--json", "--equation", "19")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    ids = [c["id"] for c in doc["claims"]]
    assert ids == ["audit.eq19"]
    assert doc["claims"][0]["verdict"] == "fails"
    assert doc["claims"][0]["severity"] == "changes-the-motion"
    assert doc["claims"][0]["evidence"] == ["symbolic", "counterexample"]
    assert doc["claims"][0]["high_precision"]["digits"] == 50
    assert doc["claims"][0]["reproduce"].startswith("python -m analysis audit")
    assert {"n_samples", "seed", "tolerance", "seconds"} <= set(doc)


def test_audit_cli_rejects_unknown_equation(run_cli):
    out = run_cli("audit", "--equation", "99")
    assert out.returncode == 2
    assert "--equation" in out.stderr and "99" in out.stderr

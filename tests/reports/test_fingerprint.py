"""``results.json`` fingerprint and ``report --compare OTHER/results.json``."""

from __future__ import annotations

import copy
import json

import pytest

from analysis.claims.registry import ClaimResult
from analysis.cli import main
from reports import compare as C
from reports import fingerprint as F
from reports.section import SectionResult


def _claims(level=0.6645, verdict="holds-after-correction", gain=2.8):
    return [ClaimResult("roa.catch_region", ["51"], "a level", "holds",
                        numbers={"rho_certified": 1.7, "coupled": {"rho_certified": level}},
                        law="lqr", section="roa", evidence=["certificate"]).to_json(),
            ClaimResult("sweep.tuned_hybrid", ["52"], "tuned", verdict,
                        numbers={"tuned_gains": {"k_E": gain}, "rho_in": 0.486,
                                 "validation_success_within_torque_bound": 0.998},
                        law="hybrid", section="sweep", evidence=["simulated"],
                        correction={"kind": "gain change", "text": "t"}
                        if verdict == "holds-after-correction" else None).to_json()]


def test_fingerprint_sees_verdicts_and_key_numbers_not_last_bits():
    a = F.fingerprint(_claims())
    assert a["key_numbers"]["coupled certified level"] == 0.6645
    assert a["key_numbers"]["tuned gains"] == {"k_E": 2.8}
    assert a["key_numbers"]["tuned robust success"] is None  # absent: None, not an error
    assert a["counts"] == {"holds": 1, "holds-after-correction": 1}
    assert F.fingerprint(_claims(level=0.6645 * (1 + 1e-13)))["digest"] == a["digest"]
    for other in (_claims(level=0.6528), _claims(verdict="inconclusive"),
                  _claims(gain=2.8 * (1 + 1e-4))):
        b = F.fingerprint(other)
        assert b["digest"] != a["digest"] and F.differences(a, b)
    assert F.differences(a, a) == []
    with pytest.raises(ValueError, match="claims"):
        F.of_results({"meta": {}})


def _results(tmp_path, name, claims):
    path = tmp_path / name / "results.json"
    path.parent.mkdir()
    path.write_text(json.dumps({"config": {}, "claims": claims,
                                "fingerprint": F.fingerprint(claims)}))
    return path


def test_compare_with_a_results_json_from_elsewhere(tmp_path):
    mine = [SectionResult(s, s, claims=[ClaimResult(**c) for c in _claims() if c["section"] == s])
            for s in ("roa", "sweep")]
    same = C.load_results(_results(tmp_path, "same", _claims()))
    doc = C.compare(mine, same.sections(), labels=("this run", same.label))
    assert doc["counts"]["verdict_changes"] == 0 and doc["differences"] == []
    assert doc["fingerprints"]["a"] == doc["fingerprints"]["b"]
    other = C.load_results(_results(tmp_path, "other", _claims(level=0.6528,
                                                             verdict="inconclusive")))
    doc = C.compare(mine, other.sections(), labels=("this run", other.label))
    assert doc["counts"]["verdict_changes"] == 1
    assert doc["fingerprints"]["a"] != doc["fingerprints"]["b"]
    (d,) = [x for x in doc["differences"] if x["id"] == "roa.catch_region"]
    assert d["numbers"] == ["coupled.rho_certified"]
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="--compare"):
        C.load_results(bad)
    broken = copy.deepcopy(_claims())
    broken[0]["verdict"] = "maybe"
    with pytest.raises(ValueError, match="does not read back"):
        C.load_results(_results(tmp_path, "broken", broken))


def test_report_compare_cli_takes_a_results_json(tmp_path, capsys):
    """A quick one-section report, then the same report compared with its results.json:
    no differences and equal fingerprints; a bad file exits 2 naming the option."""
    out_a, out_b = tmp_path / "a", tmp_path / "b"
    assert main(["report", "--quick", "--only", "lqr", "--jobs", "1", "--out", str(out_a)]) == 0
    res_a = json.loads((out_a / "results.json").read_text())
    assert res_a["fingerprint"] == F.of_results(res_a)
    capsys.readouterr()
    assert main(["report", "--quick", "--only", "lqr", "--jobs", "1", "--out", str(out_b),
                 "--compare", str(out_a / "results.json"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    cmp = json.loads((out_b / "compare.json").read_text())
    assert cmp["counts"]["verdict_changes"] == 0
    assert cmp["fingerprints"]["a"] == cmp["fingerprints"]["b"] == res_a["fingerprint"]["digest"]
    assert summary["fingerprint"]["digest"] == res_a["fingerprint"]["digest"]
    (tmp_path / "x.json").write_text("[]")
    assert main(["report", "--quick", "--only", "lqr", "--out", str(tmp_path / "c"),
                 "--compare", str(tmp_path / "x.json")]) == 2
    assert "--compare" in capsys.readouterr().err

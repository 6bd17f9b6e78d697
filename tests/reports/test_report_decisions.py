"""Issue 23 over the paper's report (the session's shared ``report --quick``): every record
has its kind and is complete, every failing paper claim names registered root defects, the
summary counts the distinct defects first and the paper's claims apart from the suite's
records, no statement is decided two ways, and restatements inherit their evidence."""

from __future__ import annotations

import json

from analysis.claims import defects as D
from analysis.claims.prose import common as prose_common
from analysis.claims.registry import KINDS, REGISTRY, contradictions, correction_verdict


def _records(report):
    return [c for s in report.sections for c in s.claims]


def test_every_record_has_its_registered_kind_and_is_complete(paper_quick_report):
    for c in _records(paper_quick_report):
        assert c.kind in KINDS and c.kind == REGISTRY[c.id].kind, (c.id, c.kind)
        assert c.problems() == [], (c.id, c.problems())
        if c.kind == "paper-claim" and c.correction:
            assert correction_verdict(c.correction["kind"]) == c.verdict, c.id


def test_every_failing_paper_claim_names_registered_defects(paper_quick_report):
    fails = [c for c in _records(paper_quick_report)
             if c.verdict == "fails" and c.kind == "paper-claim"]
    assert fails
    for c in fails:
        assert c.defects and all(d in D.BY_ID for d in c.defects), (c.id, c.defects)
        assert c.severity == D.record_severity(c.defects, {
            r["id"]: r["severity"] for r in paper_quick_report.results["summary"]["defects"]})


def test_summary_counts_defects_first_and_paper_claims_apart(paper_quick_report):
    res = paper_quick_report.results
    summ = res["summary"]
    k = summ["counts"]
    assert k["defects"]["total"] == len(summ["defects"]) > 0
    assert sum(k["defects"][s] for s in D.SEVERITIES) == k["defects"]["total"]
    assert sum(k["verdict"].values()) == k["statements"]["statements"]
    suite = {(c["id"], c["law"]) for c in res["claims"] if c["kind"] != "paper-claim"}
    assert {(c["id"], c["law"]) for c in summ["suite"]} == suite and suite
    paper = {(c["id"], c["law"]) for c in res["claims"] if c["kind"] == "paper-claim"}
    assert k["statements"]["statements"] == len(paper)
    tally = summ["bottom_line"][-1]
    assert tally.startswith(f"The paper has {k['defects']['total']} distinct defects")
    assert tally.index("distinct defects") < tally.index("claims (once per law)")
    html = (paper_quick_report.outdir / "index.html").read_text()
    assert "id='defects'" in html and "id='suite'" in html
    assert html.index("distinct defects") < html.index("paper statements")


def test_no_statement_is_decided_two_ways(paper_quick_report):
    recs = paper_quick_report.results["claims"]
    assert contradictions(recs) == []
    # not vacuous: the restatements are there, with what they restate
    restating = {c["id"]: c["numbers"]["restates"] for c in recs if c["numbers"].get("restates")}
    assert set(restating) == set(prose_common.RESTATES)
    ids = {c["id"] for c in recs}
    assert all(set(v) <= ids for v in restating.values()), restating
    # and the rules find a conflict when one is made
    flipped = [dict(c, verdict="holds") if c["id"] == "lyapunov.corrected.eq43_46" else c
               for c in recs]
    found = contradictions(flipped)
    assert [f["rule"] for f in found] == ["restates"]
    assert found[0]["verdicts"]["lyapunov.corrected.eq43_46 [corrected]"] == "holds"


def test_contradictions_by_shared_witness():
    w = {"state": [1.0, 2.0]}
    a = {"id": "a", "law": None, "verdict": "fails", "witness": w, "equations": ["1"],
         "numbers": {}}
    assert contradictions([a, dict(a, id="b")]) == []
    assert contradictions([a, dict(a, id="b", verdict="holds")])[0]["rule"] == "shared witness"
    assert contradictions([a, dict(a, id="b", verdict="holds", equations=["2"])]) == []


def test_restatements_inherit_evidence_and_cite_the_weakest_link(paper_quick_report):
    recs = {(c.id, c.law): c for c in _records(paper_quick_report)}
    n = 0
    for c in recs.values():
        ev = c.numbers.get("rests_on_evidence")
        if not ev:
            continue
        n += 1
        for kinds in ev.values():
            assert set(kinds) <= set(c.evidence), (c.id, kinds, c.evidence)
        weak = c.numbers["weakest_link"]
        assert weak["record"] in ev and weak["record"] in c.summary
    assert n >= 10
    # e.g. the corrected (27): a symbolic record, inherited by the prose claims on it
    assert "symbolic" in recs[("prose.intro_energy_square_lyapunov", None)].evidence


def test_a_section_run_alone_gives_the_reports_severities(paper_quick_report, run_cli):
    """``lyapunov --quick --json`` on its own computes the records its defects' effects are
    read from, so every record has the report's verdict and severity (without that, the
    printed (27), (29), (38), (39) kept their checks' own estimate, changes-a-conclusion)."""
    run = run_cli("lyapunov", "--quick", "--json")
    assert run.returncode == 0, run.stderr
    alone = {(c["id"], c["law"]): c for c in json.loads(run.stdout)["claims"]}
    report = {(c.id, c.law): c for c in _records(paper_quick_report)}
    assert len(alone) >= 20 and set(alone) <= set(report)
    differ = {k: (c["verdict"], c["severity"], report[k].verdict, report[k].severity)
              for k, c in alone.items()
              if (c["verdict"], c["severity"]) != (report[k].verdict, report[k].severity)}
    assert differ == {}
    moved = alone[("lyapunov.printed.eq27", "printed")]
    assert moved["severity"] == "changes-the-motion"
    assert moved["numbers"]["severity_from_defects"]["check_estimate"] == "changes-a-conclusion"


def test_a_report_of_some_sections_gives_the_full_reports_severities(paper_quick_report):
    """``report --only sweep`` computes the records the defects' effects are read from, as a
    lone section command does: the sweep's failing basins keep the full report's severity
    (assessed on the sweep's records alone, they read changes-a-conclusion)."""
    from analysis import config as config_mod
    from reports import build as build_mod
    part = [c for s in build_mod.collect(config_mod.load(None), True, only=["sweep"])
            for c in s.claims]
    full = {(c.id, c.law): c for c in _records(paper_quick_report)}
    assert part and all((c.id, c.law) in full for c in part)
    differ = {(c.id, c.law): (c.severity, full[c.id, c.law].severity) for c in part
              if (c.verdict, c.severity) != (full[c.id, c.law].verdict,
                                             full[c.id, c.law].severity)}
    assert differ == {}
    assert any(c.verdict == "fails" and c.severity == "changes-the-motion" for c in part)

"""Issue 23 over the paper's report (the session's shared ``report --quick``): every record
has its kind and is complete, every failing paper claim names registered root defects, the
summary counts the distinct defects first and the paper's claims apart from the suite's
records, no statement is decided two ways, and restatements inherit their evidence."""

from __future__ import annotations

import json
from collections import defaultdict

from analysis.claims import defects as D
from analysis.claims.registry import KINDS, REGISTRY, correction_verdict

SAME_STATEMENT: dict[str, tuple[str, ...]] = {
    "(46) gives psi_d dot, psi_d ddot -> 0": (
        "lyapunov.printed.eq43_46", "lyapunov.corrected.eq43_46",
        "prose.s5_heading_tends_to_constant"),
    "the Section 4 PD gains meet Section 3's damping requirement": (
        "lyapunov.pd_damping", "prose.s3_pd_gains_used_satisfy_condition"),
    "stability by the Floquet theory of [7]": (
        "floquet.chung_hauser", "prose.s5_stability_by_floquet_chung_hauser"),
    "with the heading frozen the model is the cart-pole": (
        "model.cartpole_limit", "prose.intro_closer_to_cart_pole_chung_hauser"),
    "(51) as printed follows from (40)": (
        "lyapunov.eq51", "prose.s5_reduction_to_1d_cart_pole"),
}
"""Records that decide one statement (the same equation and quantity), by statement."""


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
    recs = _records(paper_quick_report)
    by_id = defaultdict(list)
    for c in recs:
        by_id[c.id].append(c)
    for what, ids in SAME_STATEMENT.items():
        verdicts = {(c.id, c.law): c.verdict for i in ids for c in by_id[i]}
        assert len(verdicts) >= len(ids), (what, verdicts)
        assert len(set(verdicts.values())) == 1, (what, verdicts)
    shared = defaultdict(dict)
    for c in recs:
        if c.witness:
            key = (json.dumps(c.witness, sort_keys=True, default=str), tuple(c.equations))
            shared[key][(c.id, c.law)] = c.verdict
    for verdicts in shared.values():
        assert len(set(verdicts.values())) == 1, verdicts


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

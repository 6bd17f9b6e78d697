"""The report's "Model and equation audit" section (quick)."""

from __future__ import annotations


def test_report_section_quick(paper_quick_sections):
    sec = paper_quick_sections["audit"]  # section.report_section(paper, quick=True)
    assert sec.key == "audit" and sec.order == 10
    ids = [c.id for c in sec.claims]
    assert len(ids) == len(set(ids)) and any(i.startswith("model.") for i in ids)
    assert all(c.problems() == [] for c in sec.claims)
    # each thing once: the claim records are the only listing of the claims (no summary
    # table repeats them); what that table showed stays in each record's numbers
    assert sec.tables == []
    eqs = [c for c in sec.claims if "max_relative_residual" in c.numbers]
    assert eqs and all({"dimensions", "effect_on_motion"} <= set(c.numbers) for c in eqs)
    bad = [c.id for c in eqs if c.numbers["dimensions"].get("consistent") is False]
    assert bad, "the printed (6)-(8), (16), (17) are dimensionally inconsistent"
    facts = sec.intro[-1]
    assert facts.startswith("Each equation record keeps in its numbers")
    assert ("Dimensionally inconsistent as printed: " + ", ".join(bad) + ".") in facts
    assert "F [N], tau [N m]" in sec.intro[0]
    assert [f.kind for f in sec.figures] == ["audit.energy_drift"]

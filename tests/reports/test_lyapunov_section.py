"""The report's "Stability claims" section (quick)."""

from __future__ import annotations

from analysis.claims.lyapunov import claim_ids
from reports.sections import lyapunov as section


def test_report_section_quick(paper_quick_sections, paper_quick_report):
    sec = paper_quick_sections["lyapunov"]  # section.report_section(paper, quick=True)
    assert sec.key == "lyapunov" and sec.order == 30 and sec.title == "Stability claims"
    assert [r.id for r in sec.claims] == claim_ids()
    assert all(r.problems() == [] for r in sec.claims)
    # each thing once: the claim records are the only listing of the claims; the one table
    # is the closing note, a row (with units) per failing record
    assert [t.title for t in sec.tables] == [
        "Closing note: worst counterexample of each failing claim"]
    note = sec.tables[0]
    assert note.columns == ["claim", "law", "max value", "50-digit value",
                            "unit of the values", "violation fraction", "worst state / witness"]
    fails = [r for r in sec.claims if r.verdict == "fails"]
    assert [row[0] for row in note.rows] == [r.id for r in fails]  # linked to the records
    assert len(note.rows) < len(sec.claims)
    for row in note.rows:
        if row[2] != "-":  # a sampled value has its unit and a state with units
            assert row[4] != "-" and " m, " in row[6] and "rad/s" in row[6]
            assert "psid =" not in row[6] and "psidot =" in row[6]
    intro = " ".join(sec.intro)
    assert "desired heading psi_d" in intro and "yaw rate psidot in [" in intro
    assert "'sampled': held at every sample (never a proof)" in intro
    kinds = {f.kind for f in sec.figures}
    assert {"lyapunov.trajectory", "lyapunov.sign_map"} <= kinds
    assert "Closing note" in sec.data["closing_note"]
    figdir = paper_quick_report.outdir / "figures"  # drawn by the shared report
    for f in sec.figures:
        drawn = list(figdir.glob(f"lyapunov_{f.name}.*"))
        assert len(drawn) == 1 and drawn[0].stat().st_size > 1000
    text = section.render_text(sec.claims)
    assert text.count("reproduce: ") == len(sec.claims) and "Closing note" in text

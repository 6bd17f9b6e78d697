"""Tests of the report's Floquet section (reports.sections.floquet) and its plots."""

from __future__ import annotations

import pytest

from analysis.config import load


@pytest.fixture(scope="module")
def cfg():
    return load()


def test_report_section_quick(paper_quick_sections, paper_quick_report):
    sec = paper_quick_sections["floquet"]  # section.report_section(cfg, quick=True)
    assert sec.key == "floquet" and sec.title == "Floquet analysis of the 1-D limit"
    assert sec.order == 50
    verdicts = {c.id: c.verdict for c in sec.claims}
    assert verdicts["floquet.eq51_reduction"] == "holds"
    assert verdicts["floquet.chung_hauser"] == "fails"
    assert verdicts["floquet.homoclinic_limit"] == "holds"
    assert all(c.problems() == [] for c in sec.claims)  # outcomes: test_floquet_outcomes
    closing = sec.tables[0]
    assert closing.title.startswith("Closing note")
    assert {row[0] for row in closing.rows} == {"-1", "-0.05", "0.05", "0.5"}
    assert {row[2] for row in closing.rows} == {"printed", "corrected"}
    figdir = paper_quick_report.outdir / "figures"  # drawn by the shared report
    for fig in sec.figures:
        drawn = list(figdir.glob(f"floquet_{fig.name}.*"))
        assert len(drawn) == 1 and drawn[0].stat().st_size > 1000

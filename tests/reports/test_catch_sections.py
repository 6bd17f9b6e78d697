"""Report sections ``lqr`` and ``roa`` (the catch phase)."""

from __future__ import annotations

import json

from analysis import config as config_mod
from analysis.claims.registry import to_jsonable
from reports import plots

PAPER = config_mod.load()


def test_report_section(paper_quick_sections):
    sec = paper_quick_sections["lqr"]  # lqr_section.report_section(PAPER, quick=True)
    assert sec.key == "lqr" and sec.order == 40
    assert sec.claims[0].verdict == "fails" and sec.claims[0].remedy["record"] == \
        "roa.catch_region"
    assert any("Brockett" in p for p in sec.intro)
    assert sec.figures and sec.figures[0].kind == "lqr_eigenvalues"


def test_quick_report_section_is_ordered_and_complete(paper_quick_sections):
    sec = paper_quick_sections["roa"]  # roa_section.report_section(PAPER, quick=True)
    d = sec.data
    assert sec.key == "roa" and sec.order == 45
    fw, co = d["forward"], d["coupled"]
    # both catches are rigorously certified, inside the sampled and simulated levels
    assert 0 < d["rho_certified"] <= d["rho_sampled"] <= d["rho_simulated"]
    assert 0 < d["coupled_rho_certified"] <= co["rho_sampled"] <= co["rho_simulated"]
    for sub in (fw, co):
        cert_row = [c for c in sub["confusion"] if c["label"] == "certified"][0]
        assert cert_row["inside_diverged"] == 0
        assert all(b["converged"] == b["n"] for b in sub["boundary_checks"])
        for prog in sub["certificate"]["programs"]:
            assert prog["rigorous_check"]["ok"]
            # a stored certificate is verified on load with no solve; a searched one carries
            # the accepted primary solve
            assert (prog["primary"] is None) == (prog["stored_certificate"] is not None)
            assert prog["stored_certificate"] or prog["primary"]["accepted"]
            assert prog["cross_check"] is None  # quick mode: no SCS
    assert len(co["certificate"]["programs"]) == 2   # the two ends of cos(e_psi)
    assert d["ordered"]
    # the hybrid switches inside the certified coupled set
    lv = d["hybrid"]["levels"]
    assert lv["rho_in"] <= d["coupled_rho_certified"] == lv["rho_certified"]
    ids = {c.id: c for c in sec.claims}
    assert ids["roa.catch_region"].verdict in ("holds", "inconclusive")
    assert all(c.problems() == [] for c in sec.claims)
    assert ids["roa.hybrid.section4"].verdict in ("holds", "fails", "inconclusive")
    assert all(c.reproduce.startswith("python -m analysis") for c in sec.claims)
    plots._load_all()
    assert {f.kind for f in sec.figures} <= set(plots.PLOTTERS)
    assert "K (F row)" in d["closing_note"] and "rho_certified" in d["closing_note"]
    assert "hybrid" in d and d["hybrid"]["runs"]
    json.dumps(to_jsonable(d))
    # the certified sets on the slices: inside the sampled set and the simulated basin, the
    # fractions stated in the record, the data, the text and the figure
    assert [(x["subsystem"], tuple(x["coords"])) for x in d["slices"]] == [
        ("forward", ("theta", "thetad")), ("coupled", ("theta", "thetad")),
        ("coupled", ("e_psi", "psid"))]
    for x in d["slices"]:
        assert x["certified_in_true"] and x["certified_in_basin"]
        assert 0 < x["level_fraction"] <= 1 and 0 < x["area_fraction_basin"] <= 1
    assert ids["roa.catch_region"].numbers["slices"] == d["slices"]
    assert any(p.startswith("Certified fraction") for p in sec.intro)
    assert "roa_certified_slices" in {f.kind for f in sec.figures}
    rob = ids["roa.catch_robustness"]
    assert rob.verdict in ("holds", "fails") and rob.kind == "suite-check"
    assert rob.numbers["measurements"] == d["robustness"]
    assert any(p.startswith("Parameter error") for p in sec.intro)
    # the hybrid claims come from the same runs as the table and the figure
    runs = d["hybrid"]["runs"]
    assert set(ids["roa.hybrid.section4"].numbers["runs"]) <= set(runs)

"""The report section "Controller and the paper's experiment" (quick mode)."""

from __future__ import annotations

from analysis import config as config_mod
from analysis.claims import catalog, registry
from analysis.claims.simulate import LAW_CHANGE_CLAIMS
from analysis.control import laws

PAPER = config_mod.load()


def test_report_section_quick(paper_quick_sections):
    sec = paper_quick_sections["simulate"]  # report_section(PAPER, quick=True)
    assert sec.key == "simulate" and sec.order == 20
    assert sec.title == "Controller and the paper's experiment"
    kinds = {f.kind for f in sec.figures}
    assert kinds >= {"simulate.states", "simulate.figure3", "simulate.path_heading",
                     "simulate.animation"}
    ids = {c.id for c in sec.claims}
    for law in laws.LAW_NAMES:
        for kind in ("swing_up", "upright", "regulation", "bounded", "avoids_singularity",
                     "heading_converges"):
            assert f"simulate.section4.{law}.{kind}" in ids
            assert f"simulate.section4.{law}.{kind}" in registry.REGISTRY
    for c in sec.claims:
        assert c.verdict in registry.VERDICTS and c.reproduce and c.section == "simulate"
        assert c.problems() == [], (c.id, c.problems())
    for law in laws.LAW_NAMES:
        assert f"simulate.critically_damped.{law}.task" in ids
    assert "critically_damped" in {f.name for f in sec.figures}
    changes = [c for c in sec.claims if c.id.startswith("simulate.law_change.")]
    assert len(changes) == 5 and all(c.verdict == "holds" for c in changes)
    assert all(c.numbers["n_states"] == 40 for c in changes)
    by_id = {c.id: c for c in sec.claims}
    # every change names the claim that carries it (a claim of this report), and the
    # changes table links it
    entries = sec.data["changes"]
    assert {e["id"] for e in entries} >= {"V_psi.weight", "Edot.factor_E"}
    carried = {e["id"]: e["claim"] for e in entries}
    assert carried["V_psi.weight"] == "lyapunov.eq36_37"
    assert carried["Edot.factor_E"] == "lyapunov.corrected.eq25"
    known = {c.id for c in catalog.all_claims()}
    for e in entries:
        assert e["claim"] in known, e
        if e["kind"] == "law":
            assert e["claim"] == f"simulate.law_change.{e['id']}" and e["claim"] in ids
        assert (e["kind"] == "law") == (e["id"] in LAW_CHANGE_CLAIMS)
    table = next(t for t in sec.tables if t.title.startswith("Changes from the printed law"))
    col = table.columns.index("claim")
    assert [r[col] for r in table.rows] == [e["claim"] for e in entries]
    assert all(r[table.columns.index("residual unit")] != "-" for r in table.rows)
    # the energy panels get the data they are scaled by
    fig3 = next(f for f in sec.figures if f.name == "figure3_energy")
    for run in fig3.data["runs"]:
        assert run["mgl"] > 0 and set(run["peaks"]) == {"E", "E_total"}
        assert abs(run["peaks"]["E"][0]) >= max(abs(v) for v in run["E"]) - 1e-12
    intro = " ".join(sec.intro)
    assert "desired heading psi_d" in intro and "yaw rate psidot = -1.5 rad/s" in intro
    assert "k_p = 0.8 N/m" in intro and "k_v = 0.16 N s/m" in intro
    assert by_id["simulate.swing_up_only.corrected.energy"].verdict == "holds"
    assert by_id["simulate.swing_up_only.printed.energy"].verdict == "fails"
    printed = by_id["simulate.swing_up_only.printed.energy"]
    basis = printed.numbers["severity_basis"]
    assert printed.severity == "changes-the-motion" and basis["exceeds"]
    assert basis["corrected_law"]["verdict"] == "holds"
    assert basis["corrected_law"]["max_state_difference"] > 1.0  # the printed law's effect

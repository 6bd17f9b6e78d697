"""The summary, the recommended design and the counts are computed from the claim records."""

from __future__ import annotations

import pytest

from analysis.claims.registry import ClaimResult
from reports import html as H
from reports import page as P
from reports import summary as S
from reports.section import FigureData, SectionResult

META = {"title": "T", "generated": "now", "config": "c.toml", "quick": True, "seconds": 1.0,
        "command": "python -m analysis report", "versions": {"python": "3"}}


def _run(law, t, dist, verdict="fails", outcome="escaped"):
    esc = {"t_stop": t, "t_confirm": t + 0.0012, "quantity": "tau", "unit": "N m",
           "after": 1e6, "before": 7984.0}
    nums = {"status": "diverged", "t_end": t, "final_distance": dist,
            "run": {"outcome": outcome, "escape": esc if outcome == "escaped" else None}}
    return [ClaimResult(f"simulate.section4.{law}.upright", ["20"], "upright", verdict,
                        numbers=nums, law=law, section="simulate", evidence=["simulated"],
                        severity="changes-the-motion" if verdict == "fails" else None),
            ClaimResult(f"simulate.section4.{law}.regulation", ["40"], "at the origin",
                        verdict, numbers=nums, law=law, section="simulate",
                        evidence=["simulated"],
                        severity="changes-the-motion" if verdict == "fails" else None)]


def claims(t_printed=3.478, kv=0.16, rate=1.0, upright=True, corrected=("fails", "escaped")):
    damping = ClaimResult("lyapunov.pd_damping", ["40"], "critically damped", "fails",
                          numbers={"k_p": 0.8, "k_v": kv, "zeta_min": kv / 1.876,
                                   "at_M": {"zeta": kv / 1.789}, "k_v_required": 1.876},
                          law="printed", section="lyapunov", evidence=["symbolic"],
                          severity="changes-a-conclusion")
    hybrid = ClaimResult("roa.hybrid.critically_damped", ["33"], "catch", "holds",
                         numbers={"corrected swing-up, k_v = 1.876": {
                             "status": "completed", "switch_time": 13.44,
                             "final_distance_to_origin": 4.1e-7,
                             "ends_upright_at_origin": upright},
                             "printed swing-up, k_v = 1.876": {
                             "status": "diverged", "ends_upright_at_origin": False}},
                         section="roa", evidence=["simulated"], law="hybrid")
    tuned = ClaimResult("sweep.tuned_hybrid", ["33"], "tuned", "holds-after-correction",
                        numbers={"validation_success_within_torque_bound": rate,
                                 "paper_gains_rate": 0.002, "n_validate": 512,
                                 "torque_bound": 5.0, "tuned_gains": {"k_E": 8.6, "k_v": 3.4},
                                 "rho_in": 0.94},
                        section="sweep", evidence=["simulated", "sampled"],
                        correction={"kind": "gain change", "text": "tuned gains"})
    return (_run("printed", t_printed, 24.68) + _run("corrected", 3.228, 0.069, *corrected)
            + [damping, hybrid, tuned])


def sections(cl):
    by = {}
    for c in cl:
        by.setdefault(c.section, []).append(c)
    figs = {"simulate": [FigureData("states", "simulate.states", "States: x, y ... vs t")],
            "sweep": [FigureData("basin", "sweep.basins", "Basins: outcome per start")]}
    return [SectionResult(k, k.title(), i, claims=v, figures=figs.get(k, []))
            for i, (k, v) in enumerate(by.items())]


def test_bottom_line_follows_the_numbers():
    a = " ".join(S.bottom_line(claims()))
    assert "the printed law fails (diverged at t = 3.478 s, 24.7 m from the origin," in a
    assert "ζ = 0.0853 … 0.0894, under-damped" in a and "k_v ≥ 1.876 N s/m" in a
    assert "reaches upright at the origin (caught at t = 13.44 s" in a
    assert "100.0 % of 512 held-out starts" in a and "0.2 % with the configured gains" in a
    b = " ".join(S.bottom_line(claims(t_printed=7.5, kv=2.0, rate=0.25, upright=False)))
    assert "t = 7.5 s" in b and "at least critical" in b and "does not reach upright" in b
    assert "25.0 % of 512" in b
    assert 3 <= len(S.bottom_line(claims())) <= 5
    # the bottom line follows the run outcome: an escape is a failure, a numerical stop not
    assert ("the corrected law fails (diverged at t = 3.228 s, 0.069 m from the origin, a "
            "finite-time escape: |tau| = 1e+06 N m 1.2 ms later") in a
    c = " ".join(S.bottom_line(claims(corrected=("inconclusive", "numerical"))))
    assert "the corrected law is inconclusive (" in c and "a numerical stop" in c


def test_counts_once_per_statement_and_law():
    cl = claims()
    cl.append(cl[0])  # a repeated record (same id and law) counts once
    k = S.counts(cl)
    assert k["statements"] == {"records": len(cl), "statements": len(cl) - 1,
                               "all_statements": len(cl) - 1}
    assert k["verdict"]["fails"] == 5 and k["severity"]["changes-the-motion"] == 4
    assert k["evidence"]["simulated"] == 6 and k["evidence"]["sampled"] == 1
    assert k["correction"] == {"gain change": 1}


def test_headlines_ranked_by_severity(monkeypatch):
    cl = claims()
    monkeypatch.setattr(S, "HEADLINE_IDS", ("sweep.tuned_hybrid", "lyapunov.pd_damping",
                                            "simulate.section4.printed.upright", "no.such"))
    heads, source = S.headlines(cl)
    assert source == "headline"
    assert [h.id for h in heads] == ["simulate.section4.printed.upright",
                                     "lyapunov.pd_damping", "sweep.tuned_hybrid"]
    monkeypatch.setattr(S, "HEADLINE_IDS", ())
    heads, source = S.headlines(cl)
    assert source == "fallback" and heads[0].severity == "changes-the-motion"


def test_summary_on_the_page(monkeypatch):
    monkeypatch.setattr(S, "HEADLINE_IDS", ("lyapunov.pd_damping",
                                            "simulate.section4.corrected.upright"))
    secs = sections(claims())
    html = P.render_page(secs, {}, META)
    assert H.page_problems(html) == []
    summ = html[html.index("<section id='summary'>"):html.index("<h2 id='design'>")]
    assert '<a href="#claim-simulate.section4.corrected.upright-corrected">' in summ
    assert summ.index("section4.corrected") < summ.index("pd_damping</a>")  # motion first
    assert "Figure 1." in summ and "Figure 2." in summ  # the two lead figures
    # the failing headline claim is open in its section, the others collapsed
    sim = html[html.index('id="simulate"'):]
    assert sim.index("Failing headline claims") < sim.index('<details class="claims">')
    design = html[html.index("<h2 id='design'>"):html.index("<h2 id='overview'>")]
    assert "k_v ≥ 1.876" in design.replace("k<sub>v</sub>", "k_v")
    assert 'href="#claim-sweep.tuned_hybrid"' in design
    assert "counted once per law" in html


def test_per_law_records_side_by_side():
    a = ClaimResult("lyapunov.eq25", ["25"], "same words", "fails", law="printed",
                    section="lyapunov", evidence=["symbolic"], severity="changes-the-motion")
    b = ClaimResult("lyapunov.eq25", ["25"], "same words", "holds", law="corrected",
                    section="lyapunov", evidence=["symbolic"])
    html = P.render_page([SectionResult("lyapunov", "L", claims=[a, b])], {}, META)
    assert H.page_problems(html) == []
    sec = html[html.index('id="lyapunov"'):]
    assert sec.count("same words") == 1  # one row for the statement
    row = html[html.index('<tr id="claim-lyapunov.eq25-printed">'):]
    row = row[:row.index("</tr>")]
    assert 'id="claim-lyapunov.eq25-corrected"' in row  # one row, both anchors
    assert "<th>printed law</th><th>corrected law</th>" in html
    assert "symbolic" in row and "changes-the-motion" in row


def test_rates_as_percent_and_symbols():
    from reports.section import Table
    t = Table("Gain sweep: success rate vs factor", ["parameter", "x0.1", "x1"],
              [["k_psidot", "0.00", "0.25"], ["theta_dot", 0.5, 1.0]])
    html = H.render_table(t, H._Page())
    assert "25.0 %" in html and "100.0 %" in html
    assert "k<sub>ψ\u0307</sub>" in html and "θ\u0307" in html


@pytest.mark.parametrize("raw,want", [("thetadot", "θ\u0307"), ("theta_dot", "θ\u0307"),
                                      ("rho_in", "ρ<sub>in</sub>"), ("swing_up", "swing_up")])
def test_one_name_per_quantity(raw, want):
    assert H.symbols(raw) == want

"""Rendering of the report page: anchors, links, figures, collapsed tables, escaping."""

from __future__ import annotations

import re
import struct
import zlib
from html.parser import HTMLParser

import pytest

from analysis.claims.registry import ClaimResult
from reports import html as H
from reports import page as P
from reports.section import FigureData, SectionResult, Table

META = {"title": "T <&>", "generated": "2026-01-01T00:00:00+00:00", "config": "c.toml",
        "quick": True, "seconds": 1.0, "command": "python -m analysis report",
        "versions": {"python": "3.11"}}


def _png(path):
    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    raw = b"".join(b"\0" + b"\x10\x20\x30" * 4 for _ in range(3))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 4, 3, 8, 2,
                                                                        0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    return path


def sections(tmp_path):
    lyap = [
        ClaimResult("lyapunov.eq27", ["27"], 'V <= 0 & "V" < 1 <script>x</script>', "fails",
                    summary="See also lyapunov.eq51; x**2 + y**(1/2), m s^-2, r 1.5e-08, k*x",
                    notes=["lyapunov.eq27 mentions itself; audit.eq16 [corrected] is no law"],
                    law="printed", numbers={"r": 1e-12}, witness={"x": 1},
                    reproduce="python -m analysis lyapunov --claim lyapunov.eq27 --json"),
        ClaimResult("lyapunov.eq27", ["27"], "the corrected one", "holds", law="corrected",
                    summary="printed: lyapunov.eq27 (printed)"),
        ClaimResult("lyapunov.eq51", ["51"], "reduction", "holds-after-correction",
                    law="corrected", notes=["numbers.negative_s is not a claim"]),
    ]
    audit = [ClaimResult("audit.eq16", ["16"], "x equation", "holds", summary="ok",
                         section="audit"),
             ClaimResult("audit.eq16", ["16"], "listed twice, same law", "holds",
                         section="audit")]
    long = Table("Long & wide", ["a**2", "b"], [[i, i / 7] for i in range(13)], note="n")
    short = Table("Short", ["claim", "v"],
                  [["lyapunov.eq51", None], ["x", [0.5, 2.0]], ["y", "2.5e-03"]])
    fig = FigureData("drift", "line", 'Energy drift E(t) <"quoted">')
    missing = FigureData("gone", "line", "A figure whose plot failed")
    return ([SectionResult("audit", "Audit", 10, intro=["Intro mentions lyapunov.eq27."],
                           claims=audit, tables=[short], figures=[fig, missing]),
             SectionResult("lyapunov", "Stability", 20, claims=lyap, tables=[long]),
             SectionResult("summary", "A section keyed like a reserved id", 30)],
            {"audit/drift": _png(tmp_path / "audit_drift.png")})


@pytest.fixture
def page(tmp_path):
    secs, files = sections(tmp_path)
    return P.render_page(secs, files, META)


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def tags(page):
    p = _Tags()
    p.feed(page)
    return p.tags


def test_no_problems(page):
    assert H.page_problems(page) == []


def test_anchors_unique_valid_and_derived_from_id_and_law(page):
    ids = [a["id"] for _, a in tags(page) if "id" in a]
    assert len(ids) == len(set(ids))
    assert all(H.VALID_ID.match(i) for i in ids), ids
    rows = [a["id"] for t, a in tags(page) if t == "tr" and "id" in a]
    assert rows == ["claim-audit.eq16", "claim-audit.eq16-2", "claim-lyapunov.eq27-printed",
                    "claim-lyapunov.eq27-corrected", "claim-lyapunov.eq51-corrected"]
    assert H.claim_anchor("a b/c", "printed law") == "claim-a-b-c-printed-law"
    # the section keyed "summary" does not take the id of the verdict summary
    assert 'id="section-summary"' in page and "id='summary'" in page


def test_claim_mentions_become_links(page):
    hrefs = [a["href"] for t, a in tags(page) if t == "a"]
    assert "#claim-lyapunov.eq51-corrected" in hrefs  # summary "See also lyapunov.eq51"
    # intro and the first matching law; an explicit "(printed)" picks that law
    assert 'Intro mentions <a href="#claim-lyapunov.eq27-printed">lyapunov.eq27</a>.' in page
    assert '<a href="#claim-lyapunov.eq27-printed">lyapunov.eq27 (printed)</a>' in page
    # a table cell naming a claim links to it; non-claims and self-mentions stay text
    assert '<td><a href="#claim-lyapunov.eq51-corrected">lyapunov.eq51</a></td>' in page
    assert "numbers.negative_s is not a claim" in page
    assert '<a href="#claim-audit.eq16">audit.eq16</a> [corrected] is no law' in page
    assert "<p class=\"note\">lyapunov.eq27 mentions itself" in page
    # reproduce commands are code, never linkified
    assert "--claim lyapunov.eq27 --json</pre>" in page
    for h in hrefs:
        if h.startswith("#"):
            assert f'id="{h[1:]}"' in page or f"id='{h[1:]}'" in page, h


def test_toc_links_every_section(page):
    toc = page[page.index("<nav id='toc'"):page.index("</nav>")]
    for target in ("#audit", "#lyapunov", "#section-summary", "#versions"):
        assert f'href="{target}"' in toc or f"href='{target}'" in toc


def test_figures_numbered_with_caption_alt(page):
    imgs = [a for t, a in tags(page) if t == "img"]
    assert len(imgs) == 1
    assert imgs[0]["alt"] == 'Figure 1: Energy drift E(t) <"quoted">'
    assert imgs[0]["src"].startswith("data:image/png;base64,")
    assert '<figure id="figure-1">' in page and "<b>Figure 1.</b>" in page
    assert '<figure id="figure-2">' in page and "Figure 2 could not be drawn" in page
    assert "Energy drift E(t) &lt;&quot;quoted&quot;&gt;" in page


def test_long_tables_collapse_with_row_count(page):
    assert re.search(r'<details class="table"><summary><h3>Table 2\. Long &amp; wide</h3> '
                     r'<span class="meta">\(13 rows, 2 columns\)</span></summary>', page)
    short = page[page.index("Table 1. Short"):]
    short = short[:short.index("</section>")]
    assert "<details" not in short
    assert '<div class="scroll"><table>' in page  # wide tables scroll in their own box


def test_claim_evidence_in_details(page):
    row = page[page.index('id="claim-lyapunov.eq27-printed"'):]
    row = row[:row.index("</tr>")]
    assert ('<details class="evidence"><summary>defects, witness, numbers, command</summary>'
            in row)
    assert row.index("<details") < row.index("&quot;r&quot;: 1e-12")


def test_escaping_and_notation(page):
    assert "<script>x</script>" not in page
    assert "V ≤ 0 &amp; &quot;V&quot; &lt; 1 &lt;script&gt;x&lt;/script&gt;" in page
    assert H.text("a >= b, c != d, +-20%, x -> y", sym=True) == "a ≥ b, c ≠ d, ±20%, x → y"
    assert "T &lt;&amp;&gt;</title>" in page
    assert ('x<sup>2</sup> + y<sup>1/2</sup>, m s<sup>-2</sup>, '
            'r <span class="nb">1.5×10<sup>-8</sup></span>, k·x') in page
    # a number given as text: exponent shown the same way, cell aligned as a number
    assert '<td class="num"><span class="nb">2.5×10<sup>-3</sup></span></td>' in page
    assert '<th title="a**2">a<sup>2</sup></th>' in page
    assert "**" not in re.sub(r'title="[^"]*"', "", page)  # raw names only in tooltips


def test_header_symbols():
    assert H.text("E_ref/(m g l)", sym=True) == "E<sub>ref</sub>/(m g l)"
    assert H.text("max |mu_nontrivial|", sym=True) == "max |μ<sub>nontrivial</sub>|"
    assert H.text("thetad0, theta0, psi_d**2", sym=True) == ("θ\u0307<sub>0</sub>, θ<sub>0</sub>, "
                                                            "ψ<sub>d</sub><sup>2</sup>")
    assert H.text("theta12x & k_E", sym=True) == "theta12x &amp; k<sub>E</sub>"
    assert H.text("theta_0 in prose") == "theta_0 in prose"  # prose keeps code names


def test_float_display():
    assert H.fmt_float(0.1) == "0.1"
    assert H.fmt_float(1 / 7) == "0.14286"
    assert H.fmt_float(1.5e-12) == '<span class="nb">1.5×10<sup>-12</sup></span>'
    assert H.fmt_float(123456.0) == '<span class="nb">1.2346×10<sup>5</sup></span>'
    assert H.fmt_float(float("nan")) == "NaN" and H.fmt_float(-float("inf")) == "-∞"
    assert H.value(2.0) == "2" and H.value(None) == "—" and H.value(True) == "True"
    assert H.value(1 / 7) == '<span title="0.14285714285714285">0.14286</span>'
    assert H.value([0.5, 3]) == "[0.5, 3]"


def test_text_links_only_known_claims():
    page = H._Page(claims={"a.b": [(None, "claim-a.b")]}, ids=set())
    assert H.text("see a.b, a.bc and x.a.b", page) == 'see <a href="#claim-a.b">a.b</a>, a.bc ' \
                                                     "and x.a.b"
    assert H.text("a.b & <i>", None) == "a.b &amp; &lt;i&gt;"


def test_link_check_fails_on_broken_target(page):
    broken = page.replace('href="#claim-lyapunov.eq51-corrected"', 'href="#claim-nowhere"', 1)
    assert any("#claim-nowhere" in p for p in H.page_problems(broken))
    dup = page.replace('id="figure-2"', 'id="figure-1"', 1)
    assert any("duplicate id 'figure-1'" in p for p in H.page_problems(dup))
    no_alt = re.sub(r'alt="[^"]*"', 'alt="audit_drift.png"', page, count=1)
    assert any("alt" in p for p in H.page_problems(no_alt))


def test_same_claim_object_twice_gets_two_anchors():
    c = ClaimResult("audit.eq1", ["1"], "s", "holds")
    secs = [SectionResult("a", "A", claims=[c]), SectionResult("b", "B", claims=[c])]
    page = P.render_page(secs, {}, META)
    assert 'id="claim-audit.eq1"' in page and 'id="claim-audit.eq1-2"' in page
    assert H.page_problems(page) == []

"""The report page in a real browser: headless Chromium, no console errors, nothing broken.

A copy of the page gets a small probe script (first thing in ``<head>``) that records
console errors and failed resources, and after ``load`` writes its measurements as JSON
into a ``<pre id="probe">``; ``chromium --headless --dump-dom`` prints the DOM and the test
reads the probe back.  No Python dependency beyond the standard library; without a
``chromium`` (or ``chromium-browser``) binary on PATH the tests skip.
"""

from __future__ import annotations

import html
import json
import re
import shutil
import struct
import subprocess
import zlib
from pathlib import Path

import pytest

from analysis.claims.registry import ClaimResult
from reports.page import render_page
from reports.section import FigureData, SectionResult, Table

WIDTH = 1000
"""Window width (px) the page must fit without sideways scrolling."""

PROBE = r"""
(function(){
var errs=[];
var oe=console.error;
console.error=function(){errs.push('console.error: '+Array.prototype.join.call(arguments,' '));
  return oe.apply(console,arguments);};
window.addEventListener('error',function(e){var t=e.target;
  if(t&&t!==window&&t.tagName){errs.push('failed to load '+t.tagName+' '
    +String(t.currentSrc||t.src||t.href||'').slice(0,60));}
  else{errs.push('uncaught: '+e.message);}},true);
window.addEventListener('unhandledrejection',function(e){errs.push('rejection: '+e.reason);});
function measure(){
  var de=document.documentElement,r={};
  r.scroll_width=de.scrollWidth;r.client_width=de.clientWidth;r.inner_width=innerWidth;
  r.scroll_height=de.scrollHeight;r.inner_height=innerHeight;
  r.wide=Array.prototype.slice.call(document.querySelectorAll('body *')).filter(function(e){
    return e.getBoundingClientRect().right>de.clientWidth+0.5;}).slice(0,5).map(function(e){
    return e.tagName+'.'+e.className+'#'+e.id;});
  r.boxes_scrolling=Array.prototype.filter.call(document.querySelectorAll('.scroll'),
    function(e){return e.scrollWidth>e.clientWidth+1;}).length;
  return r;}
window.addEventListener('load',function(){setTimeout(function(){
  var res={errors:errs};
  var imgs=Array.prototype.slice.call(document.images);
  res.images=imgs.length;
  res.broken_images=imgs.filter(function(i){return !(i.complete&&i.naturalWidth>0);})
    .map(function(i){return (i.alt||'').slice(0,60);});
  res.no_alt=imgs.filter(function(i){return !(i.alt||'').trim();}).length;
  var links=Array.prototype.slice.call(document.querySelectorAll('a[href^="#"]'));
  res.links=links.length;
  res.broken_links=links.map(function(a){return a.getAttribute('href');}).filter(function(h){
    return !document.getElementById(decodeURIComponent(h.slice(1)));});
  var s=document.getElementById('summary');
  res.summary_top=s?s.getBoundingClientRect().top+scrollY:null;
  res.summary_bottom=s?s.getBoundingClientRect().bottom+scrollY:null;
  res.closed=measure();
  Array.prototype.forEach.call(document.querySelectorAll('details'),function(d){d.open=true;});
  res.open=measure();
  var p=document.createElement('pre');p.id='probe';p.textContent=JSON.stringify(res);
  document.body.appendChild(p);},50);});
})();
"""


def chromium() -> str | None:
    """The Chromium binary on PATH, or None."""
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def probe_page(page: Path, tmp: Path, width: int = WIDTH, height: int = 1000) -> dict:
    """Load a probed copy of ``page`` in headless Chromium; return the probe's JSON."""
    exe = chromium()
    if exe is None:
        pytest.skip("headless Chromium not found on PATH (`chromium` or `chromium-browser`; "
                    "Debian: apt-get install chromium)")
    src = page.read_text()
    script = f"<script>{PROBE}</script>"
    m = re.search(r"<head[^>]*>", src, re.I)
    probed = src[:m.end()] + script + src[m.end():] if m else script + src
    copy = tmp / "probed.html"
    copy.write_text(probed)
    cmd = [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-extensions", f"--user-data-dir={tmp / 'profile'}",
           f"--window-size={width},{height}", "--virtual-time-budget=15000", "--dump-dom",
           copy.as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    found = re.search(r'<pre id="probe">(.*?)</pre>', proc.stdout, re.S)
    assert found, f"probe produced nothing (rc {proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(html.unescape(found.group(1)))


PRINT_PAGES = 25
"""Most A4 pages the printed report may take (issue 23: a reviewer prints it)."""


def printed_pages(page: Path, tmp: Path) -> int:
    """Pages of ``page`` printed to PDF by headless Chromium (A4 from the page's ``@page``)."""
    exe = chromium()
    if exe is None:
        pytest.skip("headless Chromium not found on PATH (`chromium` or `chromium-browser`)")
    pdf = tmp / "printed.pdf"
    cmd = [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-extensions", f"--user-data-dir={tmp / 'profile-print'}",
           "--no-pdf-header-footer", f"--print-to-pdf={pdf}", page.as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert pdf.exists(), f"no PDF (rc {proc.returncode}): {proc.stderr[-2000:]}"
    data = pdf.read_bytes()
    assert re.search(rb"/MediaBox \[0 0 59[45]\.?\d* 84[12]\.?\d*\]", data), "not A4"
    return len(re.findall(rb"/Type\s*/Page(?![s\w])", data))


def assert_page_ok(res: dict, width: int = WIDTH) -> None:
    assert not res["errors"], res["errors"]
    assert not res["broken_images"], res["broken_images"]
    assert res["no_alt"] == 0
    assert not res["broken_links"], res["broken_links"]
    for state in ("closed", "open"):
        m = res[state]
        assert m["scroll_width"] <= width, (state, m)
        assert m["client_width"] <= width
    if res["summary_top"] is not None:
        assert res["summary_top"] < 1000, res["summary_top"]


def _png(path: Path, w: int = 40, h: int = 20) -> Path:
    """A tiny valid PNG (no matplotlib needed)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    rows = b"".join(b"\0" + bytes([200, 80, 40]) * w for _ in range(h))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2,
                                                                        0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
    return path


def synthetic_sections(tmp: Path) -> tuple[list[SectionResult], dict[str, Path]]:
    """A small, deterministic report: claims that mention each other, a long and a very
    wide table, long unbroken expressions, a figure and a failed section."""
    long_expr = "+".join(f"l**2*m*thetad**{k}*sin(theta)" for k in range(40))
    claims_a = [
        ClaimResult("lyapunov.eq27", ["27"], "V <= 0 & \"quoted\" <b>not bold</b>", "fails",
                    summary="Vdot > 0 somewhere; see also lyapunov.eq51 (corrected)",
                    notes=["compare audit.eq16 and " + long_expr], law="printed",
                    numbers={"max": 1.5e-12, "expr": long_expr}, witness={"x": [0.1] * 30},
                    reproduce="python -m analysis lyapunov --claim eq27"),
        ClaimResult("lyapunov.eq27", ["27"], "same, corrected", "holds", law="corrected"),
        ClaimResult("lyapunov.eq51", ["51"], "the 1-D reduction", "holds-after-correction",
                    law="corrected", summary="See also lyapunov.eq27."),
    ]
    claims_b = [ClaimResult("audit.eq16", ["16"], "x-equation of motion", "holds",
                            summary="identical; kg m^2 s^-2", section="audit")]
    wide = Table("A wide table", [f"column number {i}" for i in range(30)],
                 [[1.234567e-7 * (i + 1) * 10 ** j for j in range(30)] for i in range(20)],
                 note="20 rows: collapsed; see lyapunov.eq27")
    short = Table("Short", ["claim", "value"], [["audit.eq16", 0.1], ["x**2", None]])
    figs = [FigureData("energy", "line", "Energy E(t) = l**2*m*thetad**2/2 along the run")]
    files = {"audit/energy": _png(tmp / "audit_energy.png")}
    sections = [
        SectionResult("audit", "Model audit", 10, intro=["Intro citing lyapunov.eq51."],
                      claims=claims_b, tables=[short], figures=figs, seconds=0.1),
        SectionResult("lyapunov", "Stability", 20, claims=claims_a, tables=[wide], seconds=0.2),
        SectionResult("floquet", "floquet (failed)", 30, seconds=0.0,
                      error="ImportError: nothing\n" + "Traceback line " * 200),
    ]
    return sections, files


META = {"title": "Synthetic report <&>", "generated": "2026-01-01T00:00:00+00:00",
        "config": "configs/paper.toml", "quick": True, "seconds": 1.0,
        "command": "python -m analysis report --quick", "versions": {"python": "3.11"}}


def test_synthetic_page_in_browser(tmp_path):
    sections, files = synthetic_sections(tmp_path)
    page = tmp_path / "index.html"
    page.write_text(render_page(sections, files, META))
    res = probe_page(page, tmp_path)
    assert_page_ok(res)
    assert res["images"] == 1
    assert res["links"] >= 8
    assert res["open"]["boxes_scrolling"] >= 1  # the 30-column table scrolls in its own box


def test_probe_catches_problems(tmp_path):
    """The probe is not blind: a broken link, image, script error and a too-wide block."""
    page = tmp_path / "bad.html"
    page.write_text("<!doctype html><html><head></head><body><a href='#nowhere'>x</a>"
                    "<img src='data:image/png;base64,AAAA' alt='broken'>"
                    "<div style='width:1500px'>wide</div><script>undefined_fn()</script>"
                    "</body></html>")
    res = probe_page(page, tmp_path)
    assert res["broken_links"] == ["#nowhere"]
    assert res["broken_images"] == ["broken"]
    assert any("undefined_fn" in e for e in res["errors"])
    assert res["closed"]["scroll_width"] > WIDTH
    with pytest.raises(AssertionError):
        assert_page_ok(res)


def test_printed_page_count_probe(tmp_path):
    """The page counter is not blind: 30 forced page breaks print as 30 A4 pages."""
    page = tmp_path / "pages.html"
    body = "".join(f"<div style='break-after:page'>page {i}</div>" for i in range(30))
    page.write_text(f"<!doctype html><html><head><style>@page{{size:A4}}</style></head>"
                    f"<body>{body}</body></html>")
    assert printed_pages(page, tmp_path) == 30


def test_printed_report_pages(tmp_path, paper_quick_report):
    """Printed from a browser (A4), the report fits a reviewer's stack of paper."""
    n = printed_pages(paper_quick_report.outdir / "index.html", tmp_path)
    assert 3 <= n <= PRINT_PAGES, n


def test_quick_report_in_browser(tmp_path, paper_quick_report):
    if chromium() is None:
        pytest.skip("headless Chromium not found on PATH (`chromium` or `chromium-browser`)")
    out = paper_quick_report.outdir
    res = probe_page(out / "index.html", tmp_path)
    assert_page_ok(res)
    assert res["images"] >= 1
    assert res["links"] > 0
    wide = probe_page(out / "index.html", tmp_path, width=1400)
    assert_page_ok(wide, width=1400)
    assert wide["summary_bottom"] <= 1000, wide["summary_bottom"]  # the summary: one screen

"""``report --compare``: two designs side by side, differences listed and highlighted."""

from __future__ import annotations

import contextlib
import io
import json
import sys
from pathlib import Path

import pytest
from config_factory import config_file

from analysis.claims.registry import ClaimResult
from analysis.cli import main
from analysis.config import load
from reports import compare as C
from reports import html as H
from reports.section import SectionResult

sys.path.insert(0, str(Path(__file__).parent))
from test_browser import assert_page_ok, probe_page  # noqa: E402


def _sections(verdict: str, residual: float, extra: bool = False) -> list[SectionResult]:
    cl = [ClaimResult("lyapunov.pd_damping", ["40"], "critically damped", verdict,
                      numbers={"zeta_min": residual, "k_p": 0.8, "nested": {"k_v": residual}},
                      law="printed", evidence=["symbolic"],
                      severity="changes-a-conclusion" if verdict == "fails" else None),
          ClaimResult("audit.eq16", ["16"], "x equation", "holds", numbers={"r": 1e-15},
                      evidence=["symbolic"])]
    if extra:
        cl.append(ClaimResult("audit.eq99", ["99"], "only here", "holds", evidence=["sampled"]))
    return [SectionResult("lyapunov", "L", claims=cl)]


def test_compare_lists_differences():
    doc = C.compare(_sections("fails", 0.085), _sections("holds", 1.0, extra=True),
                    labels=("paper", "mine"))
    assert doc["counts"] == {"statements": 3, "verdict_changes": 2, "number_changes_only": 0,
                             "same": 1}
    d = {x["id"]: x for x in doc["differences"]}
    assert d["lyapunov.pd_damping"]["verdict_a"] == "fails"
    assert d["lyapunov.pd_damping"]["verdict_b"] == "holds"
    assert set(d["lyapunov.pd_damping"]["numbers"]) == {"zeta_min", "nested.k_v"}
    assert d["audit.eq99"]["verdict_a"] is None  # computed for one design only
    same = C.compare(_sections("fails", 0.085), _sections("fails", 0.085))
    assert same["differences"] == [] and same["counts"]["same"] == 2
    assert C.differ(1.0, 1.0 + 1e-12) is False and C.differ(float("nan"), float("nan")) is False


def test_config_differences_and_page(tmp_path):
    a = load(None)
    other = tmp_path / "mine.toml"
    src = (Path(a.source).read_text() if Path(a.source).is_file() else "")
    other.write_text(src.replace("k_v = 0.16", "k_v = 1.876"))
    b = load(other)
    diffs = C.config_differences(a, b)
    assert {"key": "gains.k_v", "a": 0.16, "b": 1.876} in diffs
    doc = C.compare(_sections("fails", 0.085), _sections("holds", 1.0), a, b,
                    (C.label(a, "A"), C.label(b, "B")))
    page = C.render(doc)
    assert H.page_problems(page) == []
    assert "mine.toml" in page and 'class="v-fails diff"' in page
    path = C.write(tmp_path, doc)
    res = probe_page(path, tmp_path)
    assert_page_ok(res)


LEVELS = "\n[hybrid]\nrho_in = 0.4\nrho_out = 0.8\n"
"""Configured switch levels: the roa section then solves no SOS program."""


@pytest.fixture(scope="module")
def compare_run(tmp_path_factory):
    """``report --quick --only roa --compare``: the paper with configured switch levels
    against the same with the critically damped k_v = 1.876 (the CLI's JSON and the folder)."""
    base = Path(load(None).source).read_text() + LEVELS
    mine = config_file("paper-levels.toml", base)
    other = config_file("critical.toml", base.replace("k_v = 0.16", "k_v = 1.876"))
    out = tmp_path_factory.mktemp("compare") / "r"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["report", "--quick", "--only", "roa", "--config", str(mine), "--compare",
                     str(other), "--out", str(out), "--json"])
    assert code == 0
    return json.loads(buf.getvalue()), out


@pytest.mark.slow
def test_report_compare_command(compare_run):
    doc, out = compare_run
    cmp = doc["compare"]
    assert cmp["labels"] == ["paper-levels.toml", "critical.toml"]
    assert {"key": "gains.k_v", "a": 0.16, "b": 1.876} in cmp["config_differences"]
    # the paper gains' hybrid run escapes in finite time; with the critically damped k_v it
    # ends upright at the origin: the one verdict the change moves
    assert cmp["counts"]["verdict_changes"] == 1
    (changed,) = [d for d in cmp["differences"] if d["verdict_a"] != d["verdict_b"]]
    assert (changed["id"], changed["verdict_a"], changed["verdict_b"]) == (
        "roa.hybrid.section4", "fails", "holds")
    assert (out / "compare.html").is_file() and (out / "index.html").is_file()
    full = json.loads((out / "compare.json").read_text())
    assert len(full["rows"]) == cmp["counts"]["statements"] >= 3
    row = next(r for r in full["rows"] if r["id"] == "roa.hybrid.section4")
    assert row["verdict_differs"] and (row["verdict_a"], row["verdict_b"]) == (
        "fails", "holds")
    assert "compare.html" in (out / "index.html").read_text()


@pytest.mark.slow
def test_report_compare_pages_in_a_browser(compare_run, tmp_path):
    """Skips, with the reason, where no headless Chromium is installed (``-ra`` lists it)."""
    _, out = compare_run
    for name in ("compare.html", "index.html"):
        assert_page_ok(probe_page(out / name, tmp_path))

"""`make report` in a quick form: the report is written, self-contained and complete (the
shared ``paper_quick_report`` of ``tests/conftest.py``)."""

from __future__ import annotations

import json

import pytest

from analysis import config as config_mod
from reports import build as build_mod


@pytest.mark.slow
def test_quick_report(paper_quick_report):
    out_dir = paper_quick_report.outdir
    assert paper_quick_report.ok
    index = (out_dir / "index.html").read_text()
    assert "Model and equation audit" in index
    assert index.index("<section id='summary'>") < index.index("<h2 id='design'>") \
        < index.index("<h2 id='overview'>") < index.index('id="audit"')  # reviewer order
    assert "data:image/png;base64," in index  # figures are embedded
    assert 'src="figures/' not in index
    res = json.loads((out_dir / "results.json").read_text())
    assert res["meta"]["versions"]["casadi"] != "not installed"
    for dep in ("python", "numpy", "scipy", "sympy", "control", "cvxpy", "clarabel"):
        assert dep in res["meta"]["versions"]
    assert res["config"]["params"]["M"] == 1.0
    assert "audit" in res["timings"]
    ids = {c["id"] for c in res["claims"]}
    assert {"audit.eq16", "audit.eq19", "model.reduction", "model.energy_conservation"} <= ids
    assert not res["figure_failures"]
    summ = res["summary"]
    assert 3 <= len(summ["bottom_line"]) <= 5
    assert 8 <= len(summ["headline"]) <= 12 and len(summ["lead_figures"]) == 2
    assert summ["counts"]["statements"]["records"] == len(res["claims"])
    assert summ["design"]
    assert list((out_dir / "figures").glob("*.png"))
    for c in res["claims"]:
        assert c["verdict"] in ("holds", "fails", "holds-after-correction", "inconclusive")
        assert c["reproduce"].startswith("python -m analysis")


@pytest.mark.slow
def test_sections_from_worker_processes_equal_the_serial_ones(paper_quick_sections):
    """``collect`` with a pool of spawned workers (the default of ``report`` on several cores)
    gives the sections computed one after another (the shared quick report's)."""
    pool = build_mod.make_pool(2, 2)
    assert pool is not None
    try:
        got = build_mod.collect(config_mod.load(None), True, ["lqr", "floquet"], pool)
    finally:
        pool.shutdown()
    assert [s.key for s in got] == ["lqr", "floquet"]
    for sec in got:
        ref = paper_quick_sections[sec.key]
        assert not sec.error and sec.title == ref.title
        assert [(c.id, c.law, c.verdict, c.summary) for c in sec.claims] == \
            [(c.id, c.law, c.verdict, c.summary) for c in ref.claims]
        assert [f.kind for f in sec.figures] == [f.kind for f in ref.figures]

"""`make report` in a quick form: the report is written, self-contained and complete."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_quick_report(tmp_path, root):
    out_dir = tmp_path / "latest"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "analysis", "report", "--quick", "--out",
                           str(out_dir)], cwd=root, capture_output=True, text=True,
                          timeout=1200, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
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

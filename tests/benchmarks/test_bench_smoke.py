"""Smoke tests of ``make bench`` (``python -m benchmarks``): machinery only, nothing timed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_quick_bench_runs_and_writes_the_json(tmp_path):
    """``python -m benchmarks --quick`` runs and writes the JSON with the expected keys."""
    out = tmp_path / "latest.json"
    p = subprocess.run([sys.executable, "-m", "benchmarks", "--quick", "--no-sos", "--out",
                        str(out)],
                       cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert p.returncode == 0, p.stderr[-3000:]
    doc = json.loads(out.read_text())
    for key in ("date", "machine", "workloads", "table", "accuracy", "scaling", "startup",
                "skipped", "rhs_cost_compiled_s", "code_hash"):
        assert key in doc, key
    assert set(doc["workloads"]) == {"W1", "W2", "W3"}
    names = [r["name"] for r in doc["table"]]
    assert any(n.startswith("solve_ivp RK45") for n in names)
    assert any(n.startswith("python-control") for n in names)
    assert any(n.startswith("compute-limit") for n in names)
    assert doc["scaling"][0]["workers"] == 1 and doc["date"]
    assert doc["accuracy"]["batch DOP853"] < 1e-5
    assert "sos" not in doc   # --no-sos
    for w in doc["workloads"].values():
        assert w["reference_rhs_agreement"] <= 1e-12  # compiled RHS of the reference = CasADi
        for m in ("RK45", "DOP853"):
            assert w[f"batch {m}"]["nfev_per_traj"] > 0
            assert f"batch {m}" in w["accuracy"]
    assert set(doc["startup"]) == {"config", "lqr --json",
                                   "sweep --grid theta --controller hybrid --json",
                                   "python -c pass (interpreter)", "import analysis.cli"}
    for k in ("config", "import analysis.cli"):  # timed even in --quick
        assert doc["startup"][k]["wall_s"] > 0 and doc["startup"][k]["returncode"] == 0
    for w in doc["workloads"].values():
        for m in ("RK45", "DOP853"):
            assert w[f"batch {m} PI"]["nfev_per_traj"] > 0
            assert 0 < w[f"batch {m}"]["lane_compute_limit_fraction"]
    assert doc["rhs_cost_lanes_s"] > 0 and doc["lanes"] >= 1
    rows = doc["table"]
    assert {r["workload"] for r in rows} == {"W1", "W2", "W3"}
    for r in rows:
        assert {"workload", "peer", "name", "n", "accuracy", "traj_per_s", "ratio", "rhs"} <= set(r)
    peers = " | ".join(r["peer"] for r in rows)
    for name in ("batch RK45", "solve_ivp RK45", "solve_ivp DOP853", "python-control",
                 "CVODES", "compute-limit", "scaling", "PI step control"):
        assert name in peers, name
    if doc["skipped"]:
        assert "diffrax" not in peers
    else:
        assert "diffrax Dopri5" in peers
    assert doc["scaling"][0]["workers"] == 1
    assert doc["accuracy"]["batch DOP853"] < 1e-5
    assert "written" in p.stdout


def _wrong(f):
    def g(x):
        y = np.array(f(x), float)
        y[3] *= 1 + 1e-9
        return y
    return g


def test_rhs_agreement_check_accepts_the_translation_and_refuses_a_wrong_rhs():
    """The replayed CasADi graph agrees with the CasADi and compiled RHS; a wrong RHS
    (one component off by 1e-9 relative) makes the check raise."""
    from analysis.control import laws
    from analysis.simulation import batch
    from benchmarks import jax_rhs, workloads
    from models.parameters import PAPER_PARAMS

    P = np.asarray(PAPER_PARAMS.as_tuple(), float)
    G = workloads.PAPER_GAINS
    fn = jax_rhs.to_jax(laws.closed_loop("corrected", "derived"), np)
    ref = batch.casadi_rhs("corrected")

    def test(x):
        return fn(x, P, G, 0.0)

    def casadi(x):
        return ref(0.0, x, P, G, 0.0)

    assert jax_rhs.check_agreement(test, casadi, name="numpy replay", n=200) <= 1e-12
    assert jax_rhs.check_agreement(test, lambda x: batch.compiled_rhs(x, P, G)[0],
                                   name="numpy replay vs C", n=200) <= 1e-12
    with pytest.raises(jax_rhs.RhsMismatch, match="refusing to compare"):
        jax_rhs.check_agreement(_wrong(test), casadi, name="wrong", n=200)
    with pytest.raises(jax_rhs.RhsMismatch):
        jax_rhs.check_agreement(lambda x: test(x) * np.nan, casadi, name="nan", n=5)


def test_diffrax_rows_are_skipped_without_jax(tmp_path):
    """Without jax (the ``bench`` extra) the bench says so instead of failing."""
    (tmp_path / "jax.py").write_text("raise ImportError('jax hidden by the test')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT)]))
    code = ("from benchmarks import jax_rhs; ok, msg = jax_rhs.jax_status(); "
            "print(ok); print(msg)")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=120, check=False)
    assert p.returncode == 0, p.stderr
    assert p.stdout.splitlines()[0] == "False"
    assert ".[bench]" in p.stdout


def test_handwritten_rhs_equals_the_casadi_closed_loops():
    """The diffrax peer's hand-written vector fields (:mod:`benchmarks.handwritten`, run here
    with numpy) equal the CasADi closed loops at 1000 seeded states, for the corrected law
    and for the catch law with a seeded gain; a field with one term dropped is refused."""
    from analysis.simulation import batch
    from benchmarks import handwritten, jax_rhs, workloads
    from models.parameters import PAPER_PARAMS

    P = np.asarray(PAPER_PARAMS.as_tuple(), float)
    G = workloads.PAPER_GAINS
    ref, rl = batch.casadi_rhs("corrected"), batch.casadi_rhs("lqr")
    f, g = handwritten.corrected(np), handwritten.lqr(np)
    K = np.random.default_rng(7).normal(size=(2, 6))
    assert jax_rhs.check_agreement(lambda x: f(x, P, G, 0.0),
                                   lambda x: ref(0.0, x, P, G, 0.0), name="corrected") <= 1e-12
    assert jax_rhs.check_agreement(lambda x: g(x, 0.3, K, P),
                                   lambda x: rl(0.0, x, P, 0.3, K), name="lqr") <= 1e-12
    G0 = G.copy()
    G0[0] = 0.0  # another law entirely (k_E = 0) must be refused against the k_E = 1 loop
    with pytest.raises(jax_rhs.RhsMismatch):
        jax_rhs.check_agreement(lambda x: f(x, P, G0, 0.0), lambda x: ref(0.0, x, P, G, 0.0),
                                name="k_E = 0", n=200)
    with pytest.raises(jax_rhs.RhsMismatch):
        jax_rhs.check_agreement(_wrong(lambda x: g(x, 0.3, K, P)),
                                lambda x: rl(0.0, x, P, 0.3, K), name="wrong lqr", n=200)


def test_cold_breakdown_sums_test_seconds_by_folder(tmp_path):
    """The cold-cost breakdown adds JUnit test times per test folder and names the slowest
    (known answer on a small file)."""
    from benchmarks import cold

    xml = tmp_path / "j.xml"
    xml.write_text(
        '<testsuites><testsuite>'
        '<testcase classname="tests.studies.test_a" name="t1" time="2.5"/>'
        '<testcase classname="tests.studies.test_b" name="t2" time="1.0"/>'
        '<testcase classname="tests.claims.test_c" name="t3" time="4.0"/>'
        '<testcase classname="tests.test_top" name="t4" time="0.5"/>'
        '</testsuite></testsuites>')
    b = cold.junit_breakdown(xml, slowest=2)
    assert b["tests"] == 4
    assert b["seconds_by_folder"] == {"tests/claims": 4.0, "tests/studies": 3.5,
                                      "tests": 0.5}
    assert [t["test"] for t in b["slowest"]] == ["tests.claims.test_c::t3",
                                                 "tests.studies.test_a::t1"]

"""The same certificate, the same tuned design and the same verdicts under two BLAS kernels
and two thread counts, each on cold caches (issue 22).

Each variant runs, in its own empty working directory (every cache under ``build/`` is cold;
the derivation and compiled-driver caches under ``~/.cache`` hold no floating-point results
of BLAS and stay shared): a fresh level search of the quick forward SOS program
(``python -m analysis.studies.roa.certify --mode quick --subsystem forward``, stored
certificates ignored), ``roa --quick --json`` (which verifies the shipped certificates
exactly) and ``sweep --quick --tune --json``.  One variant keeps this machine's defaults, the
other selects another OpenBLAS kernel (``OPENBLAS_CORETYPE=Prescott``, as another CPU would)
with one BLAS/OpenMP thread and one simulation worker.  Without the kernel-independent LQR
design (:func:`analysis.control.lqr.canonical`) the two differ already in ``P`` (and the
programs' fingerprints differ).

The coupled programs' search has its own test
(:func:`test_coupled_search_same_under_two_kernels`, a few minutes): with the same bit-identical
program data, Clarabel's iterates depend on the kernel, and at the largest grid level the
exact check's outcome did too (quick, program 0: 7/32 of ``rho_cap`` passed with this
machine's default kernel and failed with Prescott, so the search certified 6/32); the search
now runs in the pinned environment of :mod:`analysis.numerics.blas_env`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from analysis.numerics import blas_env
from reports import fingerprint as F

VARIANTS: dict[str, tuple[dict[str, str], str]] = {
    "default": ({}, "2"),
    "Prescott, one thread": ({"OPENBLAS_CORETYPE": "Prescott", "OPENBLAS_NUM_THREADS": "1",
                              "OMP_NUM_THREADS": "1"}, "1"),
}
"""Variant -> (environment, ``sweep --workers``)."""


def _env(env: dict[str, str]) -> dict[str, str]:
    return {k: v for k, v in os.environ.items()
            if not k.startswith(("OPENBLAS_", "OMP_", "MKL_"))} | env


def _run(cwd: Path, env: dict[str, str], *args: str) -> dict:
    out = subprocess.run([sys.executable, "-m", "analysis", *args, "--json"], cwd=cwd,
                         env=_env(env), capture_output=True, text=True, timeout=3600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


def _certify(cwd: Path, env: dict[str, str], subsystem: str) -> Path:
    """``certify --mode quick --subsystem <subsystem>`` into ``cwd/certs`` (returned)."""
    certs = cwd / "certs"
    out = subprocess.run([sys.executable, "-m", "analysis.studies.roa.certify", "--mode",
                          "quick", "--subsystem", subsystem, "--out", str(certs)], cwd=cwd,
                         env=_env(env), capture_output=True, text=True, timeout=3600)
    assert out.returncode == 0, out.stderr[-3000:]
    return certs


def _variant(tmp: Path, name: str) -> dict:
    env, workers = VARIANTS[name]
    cwd = tmp / name.replace(" ", "_").replace(",", "")
    cwd.mkdir()
    certs = _certify(cwd, env, "forward")
    searched = {p.name: json.loads(p.read_text())["rho_exact"] for p in certs.glob("*.json")}
    roa = _run(cwd, env, "roa", "--quick")
    sweep = _run(cwd, env, "sweep", "--quick", "--tune", "--grid", "theta",
                 "--controller", "hybrid", "--workers", workers, "--out", str(cwd / "sweep"))
    return {"roa": roa, "sweep": sweep, "searched": searched}


def key_results(r: dict) -> dict:
    """What must agree exactly: every verdict, the certified levels and their grid levels,
    the catch design's ``P``, the switch levels and the tuned design."""
    roa, sweep = r["roa"], r["sweep"]
    subs = {k: v for k, v in roa.items() if isinstance(v, dict) and "certificate" in v}
    return {
        "verdicts": [(c["id"], c["law"], c["verdict"]) for c in roa["claims"] + sweep["claims"]],
        "certified": {k: v.get("rho_certified") for k, v in subs.items()},
        "K": roa["K"], "P": {k: v.get("P") for k, v in subs.items()},
        "programs": {k: [p["rho"] for p in (v["certificate"] or {}).get("programs", [])]
                     for k, v in subs.items()},
        "hybrid": roa["hybrid"]["levels"],
        "tuned": sweep.get("tuned", {}).get("gains"), "tuned_rho_in":
            sweep.get("tuned", {}).get("rho_in"),
        "fingerprint": F.fingerprint(roa["claims"] + sweep["claims"])["digest"],
        "searched_forward": r["searched"],
        "sources": {k: [p["source"] for p in (v["certificate"] or {}).get("programs", [])]
                    for k, v in subs.items()},
    }


@pytest.mark.slow
def test_same_results_under_two_blas_kernels_and_thread_counts(tmp_path):
    with ThreadPoolExecutor(max_workers=len(VARIANTS)) as ex:
        res = dict(zip(VARIANTS, ex.map(lambda n: _variant(tmp_path, n), VARIANTS),
                       strict=True))
    keys = {n: key_results(r) for n, r in res.items()}
    a, b = keys.values()
    assert a["certified"] and all(v is not None for v in a["certified"].values())
    assert a["tuned"] and a["P"] and len(a["searched_forward"]) == 1
    assert all(s and all(x.startswith("stored certificate") for x in s)
               for s in a["sources"].values()), a["sources"]
    for field in a:
        assert a[field] == b[field], f"{field} differs between {list(VARIANTS)}"


def _search_coupled(tmp: Path, name: str) -> dict:
    """``certify --mode quick --subsystem coupled`` (stored certificates ignored) in an empty
    working directory under variant ``name``: per program, what the search decided."""
    env, _workers = VARIANTS[name]
    cwd = tmp / name.replace(" ", "_").replace(",", "")
    cwd.mkdir()
    certs = _certify(cwd, env, "coupled")
    docs = {p.name: json.loads(p.read_text()) for p in sorted(certs.glob("*.json"))}
    return {n: {"rho_exact": d["rho_exact"], "values": d["values"],
                "attempts": [(a["rho"], a["ok"], a["rejection"],
                              [(t["setting"], t["ok"], t["rejection"]) for t in a["tries"]])
                             for a in d["search_record"]["attempts"]],
                "pinned": d["search_record"]["environment"]["pinned"]}
            for n, d in docs.items()}


@pytest.mark.slow
@pytest.mark.skipif(not blas_env.can_pin()[0], reason="this CPU cannot run the pinned kernel")
def test_coupled_search_same_under_two_kernels(tmp_path):
    """The coupled quick level search, cold caches, no stored certificate: the same levels,
    the same rejections and the same block values under the default kernel and under
    Prescott with one thread (about 6 min on two free cores; the variants run at once)."""
    with ThreadPoolExecutor(max_workers=len(VARIANTS)) as ex:
        res = dict(zip(VARIANTS, ex.map(lambda n: _search_coupled(tmp_path, n), VARIANTS),
                       strict=True))
    a, b = res.values()
    assert len(a) == 2 and all(p["rho_exact"] for p in a.values()), a.keys()
    for name in a:
        for key in ("rho_exact", "attempts", "values"):
            assert a[name][key] == b.get(name, {}).get(key), (
                f"{name}: {key} differs between {list(VARIANTS)}: "
                f"{a[name][key] if key != 'values' else ''} vs "
                f"{b.get(name, {}).get(key) if key != 'values' else ''}")
    assert all(p["pinned"] for r in res.values() for p in r.values())  # (and says so)

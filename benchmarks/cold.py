"""Cold costs: what a fresh clone's first ``make report`` and first ``make test`` take.

:func:`cold_run` clones the working tree's ``HEAD`` into a temporary folder (no ``build/``
caches, no ``.venv``, no byte-code), then runs, timing each wall-clock:

1. ``make venv`` (the install from the project's own files; pip's download cache is the
   machine's);
2. ``make report`` (every cache cold), broken down by the report's own section timings
   (``results.json`` ``timings``: wall seconds per section, run side by side by the report's
   workers, so they add up to more than the whole);
3. ``make test`` (the caches the report just wrote are deleted first, as CI runs the tests
   on a clone without a report), broken down by test folder from pytest's JUnit XML (summed
   test seconds over the xdist workers) with the slowest tests named.

Each step's return code is recorded; a failing step does not stop the next.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
import time
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

from analysis.config.io import progress

STEPS = ("venv", "report", "test")
SLOWEST = 10
"""How many of the slowest tests the breakdown names."""


def _run(cmd: list[str], cwd: Path, env: dict, log: Path) -> tuple[float, int]:
    t0 = time.perf_counter()
    with log.open("w") as fh:
        rc = subprocess.run(cmd, cwd=cwd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                            check=False).returncode
    return time.perf_counter() - t0, rc


def junit_breakdown(xml_file: Path, slowest: int = SLOWEST) -> dict:
    """Summed test seconds per test folder and the ``slowest`` tests, from JUnit XML."""
    per_dir: dict[str, float] = defaultdict(float)
    tests: list[tuple[float, str]] = []
    for case in ET.parse(xml_file).getroot().iter("testcase"):
        sec = float(case.get("time", 0.0))
        cls = case.get("classname", "")
        parts = cls.split(".")
        folder = "/".join(parts[:2]) if len(parts) > 2 else parts[0]
        per_dir[folder] += sec
        tests.append((sec, f"{cls}::{case.get('name', '')}"))
    tests.sort(reverse=True)
    return {"seconds_by_folder": dict(sorted(per_dir.items(), key=lambda kv: -kv[1])),
            "slowest": [{"test": n, "s": s} for s, n in tests[:slowest]],
            "tests": len(tests)}


def cold_run(root: Path, workdir: Path | None = None) -> dict:
    """Clone ``root``'s ``HEAD`` and time :data:`STEPS` on the cold clone (see the module)."""
    base = Path(workdir or tempfile.mkdtemp(prefix="cold-"))
    clone = base / "clone"
    subprocess.run(["git", "clone", "--quiet", str(root), str(clone)], check=True)
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=clone, capture_output=True,
                          text=True, check=True).stdout.strip()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE",
                                                            "VIRTUAL_ENV", "PYTHONPATH")}
    out: dict = {"commit": head, "clone": str(clone), "steps": {}}
    progress(f"[bench] cold: make venv in {clone} ...")
    wall, rc = _run(["make", "venv"], clone, env, base / "venv.log")
    out["steps"]["venv"] = {"wall_s": wall, "returncode": rc}
    progress(f"[bench] cold: make report ({wall:.0f} s for the venv) ...")
    wall, rc = _run(["make", "report"], clone, env, base / "report.log")
    rep = {"wall_s": wall, "returncode": rc}
    res = clone / "reports" / "latest" / "results.json"
    if res.exists():
        doc = json.loads(res.read_text())
        rep["section_wall_s"] = doc.get("timings", {})
        rep["summary"] = doc.get("summary", {}).get("counts", doc.get("summary"))
    out["steps"]["report"] = rep
    shutil.rmtree(clone / "build", ignore_errors=True)  # CI tests a clone without a report
    progress(f"[bench] cold: make test ({wall:.0f} s for the report) ...")
    xml = base / "junit.xml"
    env_t = dict(env, PYTEST_ADDOPTS=f"--junitxml={xml}")
    wall, rc = _run(["make", "test"], clone, env_t, base / "test.log")
    test = {"wall_s": wall, "returncode": rc}
    if xml.exists():
        test.update(junit_breakdown(xml))
    out["steps"]["test"] = test
    out["logs"] = str(base)
    progress(f"[bench] cold: make test {wall:.0f} s")
    return out


def cold_text(doc: dict) -> list[str]:
    """Lines of the printed cold-cost table."""
    st = doc["steps"]
    lines = [f"Cold first run of a fresh clone (commit {doc['commit'][:10]}):"]
    for k in STEPS:
        if k in st:
            lines.append(f"  make {k:<7} {st[k]['wall_s']:8.1f} s  (exit {st[k]['returncode']})")
    for name, sec in (st.get("report", {}).get("section_wall_s") or {}).items():
        lines.append(f"    report section {name:<10} {sec:7.1f} s")
    for name, sec in list((st.get("test", {}).get("seconds_by_folder") or {}).items())[:8]:
        lines.append(f"    tests {name:<28} {sec:7.1f} s (summed over workers)")
    for t in (st.get("test", {}).get("slowest") or [])[:5]:
        lines.append(f"    slowest: {t['s']:6.1f} s {t['test']}")
    return lines

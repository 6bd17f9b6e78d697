"""Project-wide structure rules that import-linter cannot see.

* No project module imports another project module inside a function (the rule behind
  the layers contract: an import placed in a function to dodge a cycle is still a
  dependency).  Optional third-party packages may be imported lazily.
* No module is longer than :data:`MAX_LINES` lines, except those listed in
  :data:`LONG_MODULES` with the reason.
* ``pip install .`` (not editable) into a fresh folder works from outside the checkout:
  the default config is package data and outputs go to the working directory.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("models", "analysis", "reports")
MAX_LINES = 650
LONG_MODULES: dict[str, str] = {}


def _modules():
    for pkg in PACKAGES:
        yield from sorted((ROOT / pkg).rglob("*.py"))


def _function_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), str(path))
    found = []
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(fn):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""] if node.level == 0 else ["." * node.level]
            for n in names:
                if n.startswith(".") or n.split(".")[0] in PACKAGES:
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno} {fn.name}: {n}")
    return found


def test_no_project_import_inside_a_function():
    found = [f for p in _modules() for f in _function_imports(p)]
    assert not found, "imports inside functions:\n" + "\n".join(found)


def test_the_function_import_check_finds_one():
    src = "def f():\n    from analysis.config import load\n    import numpy\n"
    p = ROOT / "analysis" / "_probe_tmp.py"
    try:
        p.write_text(src)
        assert len(_function_imports(p)) == 1
    finally:
        p.unlink()


def test_module_length():
    long = {str(p.relative_to(ROOT)): n for p in _modules()
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    unexplained = {k: v for k, v in long.items() if k not in LONG_MODULES}
    assert not unexplained, f"modules over {MAX_LINES} lines: {unexplained}"


@pytest.mark.slow
def test_non_editable_install_runs_from_an_empty_folder(tmp_path):
    """``pip install --no-deps .`` into a target folder; run there with the deps of this venv."""
    target, work = tmp_path / "site", tmp_path / "work"
    work.mkdir()
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--no-build-isolation", "--target", str(target), str(ROOT)],
                   check=True, capture_output=True, text=True, timeout=600)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(target)
    where = subprocess.run([sys.executable, "-c", "import analysis, sys; print(analysis.__file__)"],
                           cwd=work, env=env, capture_output=True, text=True, check=True)
    assert where.stdout.strip().startswith(str(target)), where.stdout
    rep = subprocess.run([sys.executable, "-m", "analysis", "report", "--quick", "--only", "audit",
                          "--json"], cwd=work, env=env, capture_output=True, text=True,
                         timeout=900)
    assert rep.returncode == 0, rep.stderr[-2000:]
    doc = json.loads(rep.stdout)  # --json: one document on stdout, with the claim records
    assert any(c["id"].startswith("audit.") for c in doc["claims"])
    assert (work / "reports" / "latest" / "index.html").is_file()
    assert not list(target.rglob("latest")), "nothing is written into the installed package"

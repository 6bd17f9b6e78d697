"""The tutorial "Review your own robot" (docs/tutorial.rst): its commands run here.

The page's figures are produced when the docs are built (each ``suite-run`` directive runs
its command and quotes what it printed), so changed numbers change the page instead of
making it wrong.  This test runs the same commands, in the page's order and in its working
folder layout (the tutorial's config files side by side), and checks what the page
relies on: each command exits with the status the page states, prints every figure the
page quotes (each figure's pattern finds its value in the output), and every ``:fig:`` of
the prose names a figure defined by a command above it.
"""

from __future__ import annotations

import re
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import suite_docs  # noqa: E402

PAGE = ROOT / "docs" / "tutorial.rst"
QUICK = {"config", "audit"}
"""Commands without a quick mode (they take seconds); every other one runs with --quick."""


def test_page_declares_its_runs_and_figures():
    runs = suite_docs.tutorial_runs(PAGE)
    commands = [r.argv[0] for r in runs]
    for needed in ("config", "audit", "lyapunov", "roa", "sweep", "report"):
        assert needed in commands, f"the tutorial has no {needed} command"
    for run in runs:
        assert run.argv[0] in QUICK or "--quick" in run.argv, run.command
    assert any("--tune" in r.argv for r in runs)
    assert any("--compare" in r.argv for r in runs)
    defined = {f"{r.name}.{f}" for r in runs for f in r.figures}
    used = re.findall(r":fig:`([^`]+)`", PAGE.read_text())
    assert used and set(used) <= defined, sorted(set(used) - defined)
    assert set(used) == defined, f"figures defined but never quoted: {defined - set(used)}"


def test_figure_patterns_reject_other_output():
    """A figure pattern is a real check: it finds nothing in output that lacks the figure."""
    run = next(r for r in suite_docs.tutorial_runs(PAGE) if r.name == "roa")
    pattern = run.figures["coupled_certified"]
    assert suite_docs.figure_value("[coupled] x\n  rho_certified = 1.5  (rigorous", pattern) \
        == "1.5"
    assert suite_docs.figure_value("[coupled] x\n  no certificate: solver failed", pattern) is None


@pytest.mark.slow
def test_tutorial_commands_print_the_figures_the_page_quotes(run_cli, tmp_path, monkeypatch):
    work = tmp_path / "tutorial"
    work.mkdir()
    for f in suite_docs.TUTORIAL_FILES.glob("*.toml"):
        shutil.copyfile(f, work / f.name)
    (ROOT / "build").mkdir(exist_ok=True)
    (work / "build").symlink_to((ROOT / "build").resolve())  # the content-keyed caches
    monkeypatch.chdir(work)
    for run in suite_docs.tutorial_runs(PAGE):
        res = run_cli(*run.argv)
        assert res.returncode == run.exit_code, (run.command, res.stderr[-2000:])
        if run.redirect:
            (work / run.redirect).write_text(res.stdout)
        text = res.stderr if run.stream == "stderr" else res.stdout
        missing = {name: pattern for name, pattern in run.figures.items()
                   if suite_docs.figure_value(text, pattern) is None}
        assert not missing, f"{run.command}: printed none of {missing}"
    assert (work / "reports" / "latest" / "compare.html").is_file()

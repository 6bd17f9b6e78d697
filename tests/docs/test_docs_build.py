"""``make docs`` fails on a broken cross-reference and on a docstring section numpydoc does
not know: Sphinx with the project's ``docs/conf.py`` (``-c docs``) and ``-W`` on a one-page
source folder that documents a small module written here, once sound and once broken."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")

ROOT = Path(__file__).resolve().parents[2]

SOUND = '''
"""A module of the test: see :func:`analysis.config.load`."""


def f(x):
    """Twice ``x``; the config loader is :func:`analysis.config.schema.load`.

    Parameters
    ----------
    x : float

    Returns
    -------
    float
    """
    return 2 * x
'''

BROKEN_REF = SOUND.replace(":func:`analysis.config.schema.load`",
                           ":func:`analysis.config.schema.no_such_loader`")
BAD_SECTION = SOUND.replace("    Returns\n    -------", "    Results\n    -------")


def build(tmp_path: Path, module_source: str) -> subprocess.CompletedProcess:
    src = tmp_path / "src"
    src.mkdir()
    (tmp_path / "docprobe.py").write_text(textwrap.dedent(module_source))
    (src / "index.rst").write_text("Probe\n=====\n\n.. automodule:: docprobe\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}
    return subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", "-c", str(ROOT / "docs"),
         str(src), str(tmp_path / "out")],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)


def test_sound_docstrings_build(tmp_path):
    res = build(tmp_path, SOUND)
    assert res.returncode == 0, res.stderr
    assert "Twice" in (tmp_path / "out" / "index.html").read_text()


def test_broken_cross_reference_fails_the_build(tmp_path):
    res = build(tmp_path, BROKEN_REF)
    assert res.returncode != 0
    assert "no_such_loader" in res.stderr and "reference target not found" in res.stderr


def test_unknown_docstring_section_fails_the_build(tmp_path):
    res = build(tmp_path, BAD_SECTION)
    assert res.returncode != 0
    assert "Unknown section Results" in res.stderr

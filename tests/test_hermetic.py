"""The caches a fresh-computation test sees (the ``fresh_caches`` fixture of ``conftest.py``)."""

from __future__ import annotations

from pathlib import Path

from analysis.control import lqr
from analysis.studies import audit, floquet, model_checks, simulate


def test_fresh_caches_put_every_study_cache_in_the_test_folder(fresh_caches):
    for mod in (lqr, audit, simulate, floquet, model_checks):
        assert not mod.CACHE_DIR.is_absolute(), mod.__name__  # resolved at use, in the cwd
        assert fresh_caches in mod.CACHE_DIR.resolve().parents, mod.__name__
        assert not mod.CACHE_DIR.exists()  # nothing stored by another run
    assert Path.cwd() == fresh_caches

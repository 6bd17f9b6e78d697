"""Shared fixtures."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def pytest_collection_modifyitems(config, items):
    """Tests marked ``slow`` first (otherwise in collection order): pytest-xdist hands them out
    at the start, so that no worker ends the run alone on a long test."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)

"""Shared fixtures.

* :func:`run_cli` -- ``python -m analysis ARGS`` in the test's own process (no interpreter
  start-up and no re-import per call; output captured at the file-descriptor level, so what
  native libraries write to fd 1 is caught as in a subprocess).  The real entry point in a
  fresh interpreter is tested by ``tests/test_layout.py`` (non-editable install) and the
  exit-status test of ``tests/config/test_config_rules.py``.
* :func:`config_file` -- a config file at a path that depends only on its content (under
  ``build/test-configs/``), so that results cached with the config's reproduce line (which
  names the file) are found again in the next run.
* :mod:`claim_coverage` (registered here) -- the (claim id, verdict) pairs production code
  builds while ``tests/claims`` runs; a full run of ``tests/claims`` fails unless every
  registered id reaches two distinct verdicts under its own id.
* :mod:`config_factory` -- :func:`~config_factory.make_config`, the one way a test builds a
  mutated configuration.
* :mod:`sos_problems` -- small SOS level problems with known true levels, shared by the tests
  of the SOS numerics.
* :func:`fresh_caches` -- the working directory moved to the test's temporary folder, so the
  study caches under ``build/`` start empty (for tests that compare with a fresh computation).
* :func:`paper_quick_report` -- ``report --quick`` of the paper's configuration, built once
  per test run and shared by every pytest-xdist worker (the first worker to ask builds it
  under a file lock, the others read it back), for the tests of the report and its sections.
"""

from __future__ import annotations

import fcntl
import pickle
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import config_factory  # noqa: E402
from claim_coverage import ClaimCoverage  # noqa: E402

from analysis.numerics.lazy import lazy_module  # noqa: E402

# loaded on first use: the pytest-xdist controller process loads this file too, but runs no
# test; it should not pay for importing the suite before it starts the workers
cli = lazy_module("analysis.cli")
config_mod = lazy_module("analysis.config")
build_mod = lazy_module("reports.build")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def pytest_configure(config):
    """Measured claim coverage (:mod:`claim_coverage`): every registered id must reach two
    verdicts while ``tests/claims`` runs."""
    config.pluginmanager.register(ClaimCoverage(config), "claim-coverage")


def pytest_collection_modifyitems(config, items):
    """Tests marked ``slow`` first (otherwise in collection order): pytest-xdist hands them out
    at the start, so that no worker ends the run alone on a long test."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@dataclass
class CliRun:
    """Exit status and captured output of one :func:`analysis.cli.main` call."""

    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def run_cli(capfd):
    """``run_cli(*args) -> CliRun``: ``python -m analysis *args`` in this process."""

    def run(*args: str) -> CliRun:
        capfd.readouterr()
        try:
            code = cli.main([str(a) for a in args])
        except SystemExit as exc:  # argparse: --help (0) and usage errors (2)
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        out, err = capfd.readouterr()
        return CliRun(code, out, err)

    return run


@pytest.fixture
def config_file():
    """``config_file(name, text) -> Path``: :func:`config_factory.config_file`."""
    return config_factory.config_file


@pytest.fixture
def fresh_caches(tmp_path, monkeypatch) -> Path:
    """A test that compares a cached result with a fresh computation runs in ``tmp_path``:
    every study cache (``build/<study>/``, relative to the working directory) starts empty
    there, so neither side reads what another run or checkout stored.  The derivation pickles
    and the compiled simulator (``$WMR_DERIVATION_CACHE``, ``$WMR_AUDIT_CACHE``, default
    ``~/.cache/wmr-pendulum-audit``) stay shared: see README, "Caches and the tests"."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


QUICK_REPORT_COMMAND = "python -m analysis report --quick"


@pytest.fixture(scope="session")
def paper_quick_report(tmp_path_factory, request):
    """The paper's ``report --quick`` (a :class:`reports.build.ReportRun` of
    :func:`reports.build.build`, sections computed one after another in the worker that
    builds it), with its sections: written once per run into the run's shared temporary
    folder."""
    base = tmp_path_factory.getbasetemp()
    if hasattr(request.config, "workerinput"):  # a pytest-xdist worker: the run's folder
        base = base.parent
    done = base / "paper-quick-report.pkl"
    with open(base / "paper-quick-report.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.is_file():
            run = build_mod.build(config_mod.load(None), base / "paper-quick-report",
                                  quick=True, jobs=1, command=QUICK_REPORT_COMMAND)
            tmp = done.with_suffix(".tmp")
            tmp.write_bytes(pickle.dumps(run))
            tmp.replace(done)
        return pickle.loads(done.read_bytes())


@pytest.fixture(scope="session")
def paper_quick_sections(paper_quick_report) -> dict:
    """The sections of :func:`paper_quick_report`, by key."""
    return {s.key: s for s in paper_quick_report.sections}

"""Measured two-outcome coverage of the claims registry (a pytest plugin, see ``conftest.py``).

While a test of ``tests/claims/`` runs, every :class:`~analysis.claims.registry.ClaimResult`
that production code builds (its ``__post_init__`` is wrapped) is recorded as the pair
``(claim id, verdict)``.  Records a test builds itself (made-up dependency records, a
``dataclasses.replace`` of a result) are not counted: the nearest project frame that
constructed the record must lie outside ``tests/``.  Records read back from a pickle do not
pass through ``__init__`` and are not counted either.

At the end of a session that ran every test of ``tests/claims/`` (no ``-k``, ``-m``,
deselection, single file or early stop), every registered claim id must have been recorded
with at least two distinct verdicts under its own id; otherwise the session fails and the
summary names each id with the verdicts it reached.  Under pytest-xdist each worker sends
its pairs and its collection to the controller (``workeroutput``), which checks the union.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
CLAIMS_TESTS = TESTS / "claims"
OUTPUT_KEY = "claim_verdicts"


def missing_two_outcomes(pairs: Iterable[tuple[str, str]], ids: Iterable[str]) -> dict[str, list]:
    """The ids of ``ids`` that reach fewer than two distinct verdicts in ``pairs``, each with
    the verdicts it reached (sorted)."""
    seen: dict[str, set[str]] = {}
    for cid, verdict in pairs:
        seen.setdefault(cid, set()).add(verdict)
    return {cid: sorted(seen.get(cid, ())) for cid in ids if len(seen.get(cid, ())) < 2}


def _built_by_production_code() -> bool:
    """Whether the record being initialised was constructed by project code outside
    ``tests/`` (the nearest frame in a file under the project root decides)."""
    frame = sys._getframe(2)  # skip this function and the wrapped __post_init__
    while frame is not None:
        path = Path(frame.f_code.co_filename)
        if path.is_absolute() and ROOT in path.parents and ".venv" not in path.parts:
            return TESTS not in path.parents
        frame = frame.f_back
    return False


def _in_claims_tests(nodeid: str) -> bool:
    return nodeid.startswith("tests/claims/")


class ClaimCoverage:
    """Records (id, verdict) pairs during ``tests/claims`` tests; checks them at the end."""

    def __init__(self, config: pytest.Config) -> None:
        self.config = config
        self.worker = hasattr(config, "workerinput")
        self.pairs: set[tuple[str, str]] = set()
        self.n_recorded = 0               # records counted (with repeats)
        self.running: str | None = None
        self.wrapped = False
        self.collected: list[str] = []    # tests/claims node ids of this process's collection
        self.complete = False             # the collection holds every tests/claims test
        self.finished: set[str] = set()   # tests/claims node ids that ran to their teardown
        self.reports: list[dict] = []     # workers' outputs (controller only)

    # ------------------------------------------------------------------ recording
    def _wrap(self) -> None:
        from analysis.claims.registry import ClaimResult

        original = ClaimResult.__post_init__
        plugin = self

        def recording_post_init(record) -> None:
            original(record)
            if plugin.running is not None and _built_by_production_code():
                plugin.pairs.add((record.id, record.verdict))
                plugin.n_recorded += 1

        ClaimResult.__post_init__ = recording_post_init
        self.wrapped = True

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(self, item):
        if _in_claims_tests(item.nodeid):
            if not self.wrapped:
                self._wrap()
            self.running = item.nodeid
        try:
            yield
        finally:
            self.running = None

    # ------------------------------------------------------------------ what ran
    def pytest_deselected(self, items) -> None:
        if any(_in_claims_tests(i.nodeid) for i in items):
            self.config.stash[_DESELECTED] = True

    def pytest_collection_finish(self, session) -> None:
        self.collected = [i.nodeid for i in session.items if _in_claims_tests(i.nodeid)]
        modules = {n.split("::")[0] for n in self.collected}
        on_disk = {f"tests/claims/{p.name}" for p in CLAIMS_TESTS.glob("test_*.py")}
        self.complete = (modules == on_disk and not self.config.stash.get(_DESELECTED, False)
                         and not any("::" in str(a) for a in self.config.args))

    def pytest_runtest_logreport(self, report) -> None:
        if report.when == "teardown" and _in_claims_tests(report.nodeid):
            self.finished.add(report.nodeid)

    # ------------------------------------------------------------------ xdist
    def pytest_sessionfinish(self, session) -> None:
        if self.worker:
            self.config.workeroutput[OUTPUT_KEY] = {
                "pairs": sorted(self.pairs), "collected": self.collected,
                "complete": self.complete}
            return
        self._check(session)

    @pytest.hookimpl(optionalhook=True)
    def pytest_testnodedown(self, node, error) -> None:
        out = getattr(node, "workeroutput", {}).get(OUTPUT_KEY)
        if out is not None:
            self.reports.append(out)

    # ------------------------------------------------------------------ the check
    def _check(self, session) -> None:
        if self.reports:  # controller of pytest-xdist workers
            pairs = {tuple(p) for r in self.reports for p in r["pairs"]}
            collected = set(self.reports[0]["collected"])
            complete = all(r["complete"] for r in self.reports)
        else:
            pairs, collected, complete = self.pairs, set(self.collected), self.complete
        if not (complete and collected and collected <= self.finished):
            self.result = None
            return
        from analysis.claims.catalog import all_claims

        self.result = missing_two_outcomes(pairs, [c.id for c in all_claims()])
        self.n_pairs = len(pairs)
        if self.result:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED

    def pytest_terminal_summary(self, terminalreporter) -> None:
        result = getattr(self, "result", None)
        if result is None:
            return
        if result:
            terminalreporter.section("claim coverage FAILED", red=True)
            for cid, verdicts in sorted(result.items()):
                terminalreporter.line(f"{cid}: reached {verdicts or 'no verdict'} under its own "
                                      f"id; needs two distinct verdicts")
        else:
            terminalreporter.line(f"claim coverage: every registered id reached two or more "
                                  f"verdicts ({self.n_pairs} (id, verdict) pairs recorded)")


_DESELECTED = pytest.StashKey[bool]()

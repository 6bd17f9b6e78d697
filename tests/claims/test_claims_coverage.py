"""The measured two-outcome coverage (``tests/claim_coverage.py``, registered by the root
``conftest.py``).

The coverage itself is checked at the end of every session that runs all of
``tests/claims`` (the summary prints "claim coverage: ..." and the session fails naming
each id with fewer than two verdicts).  These tests pin the rule it applies and what it
records.
"""

from __future__ import annotations

import dataclasses

from claim_coverage import missing_two_outcomes
from config_factory import make_config

from analysis.claims.catalog import all_claims
from analysis.claims.registry import REGISTRY, ClaimResult


def test_an_id_with_one_verdict_is_named_with_it():
    pairs = [("a", "holds"), ("a", "fails"), ("b", "fails"), ("b", "fails"),
             ("c.printed", "holds"), ("c.corrected", "fails")]
    assert missing_two_outcomes(pairs, ["a", "b", "c.printed", "d"]) == {
        "b": ["fails"], "c.printed": ["holds"], "d": []}
    assert missing_two_outcomes(pairs, ["a"]) == {}


def test_only_records_built_by_production_code_are_counted(request):
    plugin = request.config.pluginmanager.get_plugin("claim-coverage")
    n = plugin.n_recorded
    made_up = ClaimResult("audit.no_such_claim", [], "", "holds", evidence=["symbolic"])
    dataclasses.replace(made_up, verdict="fails")
    assert plugin.n_recorded == n  # built in this file: not counted
    r = REGISTRY["lyapunov.pd_damping"].check(make_config(), quick=True)
    assert plugin.n_recorded > n and (r.id, r.verdict) in plugin.pairs  # the registered check
    assert ("audit.no_such_claim", "holds") not in plugin.pairs


def test_every_registered_id_is_unique_and_has_a_check():
    ids = [c.id for c in all_claims()]
    assert len(ids) == len(set(ids)) and all(callable(c.check) for c in all_claims())

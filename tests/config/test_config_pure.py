"""A Config is a pure value: nothing is written into it after construction.

Shared results of a run travel in an explicit :class:`~analysis.claims.registry.Session`;
a claim checked without one computes from scratch, so its result does not depend on what
ran before.
"""

from __future__ import annotations

import dataclasses
import pickle

import pytest

from analysis.claims import catalog  # noqa: F401  (fills the registry)
from analysis.claims.registry import REGISTRY, ClaimResult, Session
from analysis.config import load

CONFIG = load()
F_ALONE = "prose.s3_F_alone_cannot_regulate"


def test_config_has_no_place_to_hide_state():
    assert not hasattr(CONFIG, "__dict__")
    with pytest.raises(AttributeError):
        object.__setattr__(CONFIG, "_memo", {})
    with pytest.raises(dataclasses.FrozenInstanceError):
        CONFIG.source = "elsewhere"  # type: ignore[misc]


def test_checks_leave_the_config_unchanged_and_results_travel_in_the_session():
    before = pickle.dumps(CONFIG)
    real = REGISTRY[F_ALONE].check(CONFIG)
    assert pickle.dumps(CONFIG) == before
    assert real.numbers["rests_on_verdicts"] == {"lqr.linear_catch": "fails"}
    # a record shared into a session is what the prose claim rests on ...
    fake = dataclasses.replace(REGISTRY["lqr.linear_catch"].check(CONFIG), verdict="inconclusive",
                               severity=None, correction=None, remedy=None, defects=[])
    session = Session(CONFIG)
    session.share([fake])
    seen = REGISTRY[F_ALONE].check(CONFIG, session=session)
    assert seen.numbers["rests_on_verdicts"] == {"lqr.linear_catch": "inconclusive"}
    assert session.results["lqr.linear_catch"] is fake
    # ... and it does not leak into a later check that has no session
    again = REGISTRY[F_ALONE].check(CONFIG)
    assert again.numbers["rests_on_verdicts"] == real.numbers["rests_on_verdicts"]
    assert pickle.dumps(CONFIG) == before
    assert isinstance(again, ClaimResult)

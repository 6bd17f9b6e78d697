"""A restating prose claim driven through its registered check (its ``inputs`` and
``decide_*``) by a change of the input its dependency decides on (not by made-up dependency
records).

``prose.s3_Vpsi_for_positive_gains`` rests on ``lyapunov.eq36_37`` and
``lyapunov.corrected.eq38``; with ``k_psidot = 1`` the V_psi of (36) is the unit-weight one,
so ``lyapunov.eq36_37`` holds as printed and the restatement moves with it.
"""

from __future__ import annotations

import pytest
from config_factory import make_config

from analysis.claims.registry import REGISTRY

VPSI = "prose.s3_Vpsi_for_positive_gains"
DEPS = ("lyapunov.eq36_37", "lyapunov.corrected.eq38")


def _with_deps(cfg):
    r = REGISTRY[VPSI].check(cfg, quick=True)
    assert r.problems() == [], r.problems()
    assert tuple(r.numbers["rests_on"]) == DEPS
    own = {d: REGISTRY[d].check(cfg, quick=True).verdict for d in DEPS}
    assert r.numbers["rests_on_verdicts"] == own  # the dependencies' own records
    return r, own


@pytest.mark.slow
def test_vpsi_follows_its_dependencies_through_the_real_check():
    paper, paper_deps = _with_deps(make_config())
    unit, unit_deps = _with_deps(make_config(gains={"k_psidot": 1.0}))
    assert paper_deps["lyapunov.eq36_37"] == "holds-after-correction"
    assert unit_deps["lyapunov.eq36_37"] == "holds"
    assert (paper.verdict, unit.verdict) == ("holds-after-correction", "holds")

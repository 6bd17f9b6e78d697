"""The prose claims: registry, statements, headline list and the section's records."""

from __future__ import annotations

import pytest

from analysis.claims import catalog
from analysis.claims.prose import abstract as P
from analysis.claims.prose.common import PROSE, resolve
from analysis.claims.registry import REGISTRY, claims


def test_every_prose_statement_is_registered_in_the_prose_section():
    ids = {c.id for c in claims("prose")}
    assert ids == set(PROSE) == set(P.ORDER)
    for cid in ids:
        quote, where, eqs = PROSE[cid]
        assert quote in REGISTRY[cid].statement and where in REGISTRY[cid].statement
        assert "l." in where  # the line of the source text


def test_headline_ids():
    assert len(P.HEADLINE_IDS) == 12 and len(set(P.HEADLINE_IDS)) == 12
    assert set(P.HEADLINE_IDS) <= set(PROSE)
    assert P.HEADLINE_IDS[0] == "prose.abstract_swing_up_and_regulate"


def test_catalog_includes_prose():
    assert P in catalog.TOPIC_MODULES or any(m.__name__ == P.__name__
                                             for m in catalog.TOPIC_MODULES)


def test_not_registered_are_not_claims():
    for cid, _, _ in P.NOT_REGISTERED:
        assert cid not in REGISTRY


def test_resolve_finds_law_specific_ids():
    assert resolve("lyapunov.eq27", "printed") == "lyapunov.printed.eq27"
    assert resolve("lyapunov.eq34_35", "printed") == "lyapunov.eq34_35"
    with pytest.raises(KeyError):
        resolve("no.such.claim")


def test_section_records_are_complete(paper_quick_sections):
    # the report's prose section (it reuses the other sections' results, as in the report)
    sec = paper_quick_sections["prose"]
    assert sec.key == "prose" and sec.order == 5
    assert [c.id for c in sec.claims][:12] == list(P.HEADLINE_IDS)
    # each thing once: the records are the only listing (the summary ranks the headline
    # claims); no table repeats them, and the intro says the order
    assert sec.tables == []
    assert "12 headline claims first, in their headline rank" in sec.intro[1]
    assert {c.id for c in sec.claims} == set(PROSE)
    for c in sec.claims:
        assert c.problems() == [], (c.id, c.problems())
        assert c.section == "prose"
        if c.numbers.get("rests_on"):
            assert all(isinstance(x, str) for x in c.numbers["rests_on"])
    # the purely symbolic ones
    by = {c.id: c for c in sec.claims}
    for cid in ("prose.s3_goal_at_origin_wlog", "prose.s3_al_is_forward_acceleration",
                "prose.s3_F_alone_cannot_regulate", "prose.s3_error_terms_radial",
                "prose.abstract_time_invariant_law"):
        inherited = {k for ks in by[cid].numbers.get("rests_on_evidence", {}).values()
                     for k in ks}
        assert by[cid].verdict == "holds" and "symbolic" in by[cid].evidence
        assert set(by[cid].evidence) <= {"symbolic"} | inherited, by[cid].evidence
    assert by["prose.s3_E0_level_reaches_upright_in_finite_time"].verdict == "fails"

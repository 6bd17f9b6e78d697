"""The decision rules of issue 23: a kind on every record, what holds-after-correction
means (:func:`~analysis.claims.registry.correction_verdict`), the root defects and the one
severity rule (:mod:`analysis.claims.defects`), the weakest link of a restatement."""

from __future__ import annotations

import pytest

from analysis.claims import defects as D
from analysis.claims.catalog import all_claims
from analysis.claims.prose import common as prose_common
from analysis.claims.registry import (
    CORRECTION_KINDS,
    KINDS,
    LOCAL_CORRECTIONS,
    REGISTRY,
    ClaimResult,
    correction_verdict,
    register,
    settle,
)


def rec(cid: str, verdict: str, *, section: str = "audit", kind: str = "paper-claim",
        correction: dict | None = None, evidence=("sampled",), **numbers) -> ClaimResult:
    return ClaimResult(id=cid, equations=[], statement="", verdict=verdict, summary="s",
                       numbers=dict(numbers), section=section, evidence=list(evidence),
                       kind=kind, correction=correction,
                       severity="cosmetic" if verdict == "fails" else None)


# ---------------------------------------------------------------- kind
def test_every_registered_claim_has_a_kind_and_the_suite_ones_are_named():
    kinds = {c.id: c.kind for c in all_claims()}
    assert set(kinds.values()) == set(KINDS)
    assert kinds["model.energy_conservation"] == "suite-check"
    assert kinds["simulate.law_change.a_d.energy_sign"] == "suite-check"
    assert kinds["roa.hybrid.critically_damped"] == "suite-design"
    assert kinds["sweep.tuned_hybrid"] == "suite-design"
    assert kinds["prose.abstract_swing_up_and_regulate"] == "paper-claim"
    assert kinds["audit.eq22"] == "paper-claim"


def test_a_kind_outside_the_table_is_refused():
    with pytest.raises(ValueError, match="kind must be one of"):
        register("test.no_such_kind", (), "s", "audit", kind="opinion")
    assert "test.no_such_kind" not in REGISTRY
    with pytest.raises(ValueError, match="kind must be one of"):
        rec("x", "holds", kind="opinion")


def test_settle_stamps_the_registered_kind():
    r = rec("roa.hybrid.critically_damped", "holds")
    assert settle(r, REGISTRY[r.id].kind).kind == "suite-design"


# ---------------------------------------------------------------- holds-after-correction
@pytest.mark.parametrize("kind", CORRECTION_KINDS)
def test_correction_rule_over_every_kind(kind):
    expected = "holds-after-correction" if kind in LOCAL_CORRECTIONS else "fails"
    assert correction_verdict(kind) == expected
    r = rec("prose.abstract_swing_up_and_regulate", "holds-after-correction",
            correction={"kind": kind, "text": "t", "record": "roa.hybrid.critically_damped"})
    assert r.verdict == expected and r.problems() == [], r.problems()
    if expected == "fails":
        assert r.correction is None and r.remedy == {
            "kind": kind, "text": "t", "record": "roa.hybrid.critically_damped"}
        assert r.defects and r.severity is not None
    else:
        assert r.remedy is None and r.correction["kind"] == kind


def test_a_suite_design_keeps_its_verdict_under_a_non_local_correction():
    r = rec("sweep.tuned_hybrid", "holds-after-correction", kind="suite-design",
            correction={"kind": "tuned gains", "text": "t"})
    assert r.verdict == "holds-after-correction" and r.remedy is None and r.problems() == []


def test_problems_name_a_fails_without_defect_and_a_remedy_elsewhere():
    r = rec("x.unmapped", "fails")
    assert r.defects == [f"{D.UNLISTED}x.unmapped"] and r.problems() == []
    r.defects = []
    assert "fails without a root defect" in r.problems()
    h = rec("audit.eq9", "holds")
    h.remedy = {"kind": "added controller", "text": "", "record": ""}
    assert "remedy on a holds" in h.problems()
    h.remedy, h.verdict = None, "holds-after-correction"
    h.correction = {"kind": "added controller", "text": ""}
    assert any("non-local" in p for p in h.problems())


# ---------------------------------------------------------------- root defects
def test_every_mapped_defect_is_registered_and_every_defect_is_mapped():
    mapped = {d for _, ids in D.RECORD_DEFECTS for d in ids}
    assert mapped <= set(D.BY_ID)
    assert set(D.BY_ID) <= mapped
    assert len(D.BY_ID) == len(D.DEFECTS)  # ids are unique
    assert D.defects_of("lyapunov.printed.eq43_46") == ["D-psi-d-ddot-46"]
    assert D.defects_of("simulate.section4.corrected.regulation") == [
        "D-underdamped-gains", "D-heading-singularity-31"]


def _law_change(residual: float) -> ClaimResult:
    return rec("simulate.law_change.nu_1.centripetal", "holds", section="simulate",
               kind="suite-check", printed_law_max_residual=residual, tolerance=1e-6)


@pytest.mark.parametrize("residual, expected", [
    (0.68, "changes-the-motion"),
    (1e-9, "changes-a-conclusion"),
])
def test_severity_rule_reaches_each_outcome_from_the_numbers(residual, expected):
    """D-bob-centripetal-22 from the records: the printed law's residual in the corrected
    law's identity (above or below its tolerance); the paper's conclusions that depend on it
    (the static map) decide when the motion does not change."""
    records = [_law_change(residual), rec("audit.eq22", "fails")]
    rows = {r.defect.id: r for r in D.assess(records)}
    row = rows["D-bob-centripetal-22"]
    assert row.severity == expected
    assert D.severity_rule(row.effect) == expected
    assert records[1].severity == expected  # the record's severity follows its defect
    assert row.records == ["audit.eq22"]
    assert "prose.s3_F_can_realise_al_for_any_kE" in row.effect["conclusions"]


def test_severity_rule_on_its_three_outcomes():
    assert D.severity_rule({"motion": [{"changed": True}], "conclusions": []}) == \
        "changes-the-motion"
    assert D.severity_rule({"motion": [{"changed": False}], "conclusions": ["prose.x"]}) == \
        "changes-a-conclusion"
    assert D.severity_rule({"motion": [{"changed": False}], "conclusions": []}) == "cosmetic"


def test_conclusions_and_motion_sources_come_from_the_registry():
    assert D.conclusions_of("D-weight-36") == ["prose.s3_Vpsi_for_positive_gains"]
    assert D.conclusions_of("D-lambda") == []
    assert D.conclusions_of(D.UNLISTED + "prose.s3_x") == ["prose.s3_x"]
    assert D.conclusions_of(D.UNLISTED + "audit.eq9") == []
    assert D.motion_sources(["D-underdamped-gains", "D-coupling-19"]) == [
        "simulate.critically_damped.corrected.task", "simulate.section4.corrected.regulation",
        "simulate.law_change.tau.coupling", "audit.eq19"]
    assert D.motion_sources(["D-weight-36", D.UNLISTED + "x"]) == []


def test_audit_motion_effect_reads_the_audit_numbers():
    moves = rec("audit.eq12", "fails", severity_basis={"changes_motion_as_printed": True,
                                                       "dimensionally_consistent": True})
    typo = rec("audit.eq12", "fails", severity_basis={
        "changes_motion_as_printed": True, "dimensionally_consistent": False,
        "changes_motion_after_typo_correction": False})
    assert D.assess([moves])[0].severity == "changes-the-motion"
    assert D.assess([typo])[0].severity == "cosmetic"


def test_gains_effect_compares_the_two_runs():
    s4 = rec("simulate.section4.corrected.regulation", "inconclusive", section="simulate",
             status="diverged", t_end=3.228, final_distance=0.069)
    same = rec("simulate.critically_damped.corrected.task", "fails", section="simulate",
               kind="suite-design", status="diverged", t_end=3.228, final_distance=0.069)
    other = rec("simulate.critically_damped.corrected.task", "fails", section="simulate",
                kind="suite-design", status="completed", t_end=10.0, final_distance=0.26)
    dmp = rec("lyapunov.pd_damping", "fails", section="lyapunov")
    assert D.effect(D.BY_ID["D-underdamped-gains"], [s4, other, dmp])["motion"][0]["changed"]
    row = {r.defect.id: r for r in D.assess([s4, same, dmp])}["D-underdamped-gains"]
    assert not row.effect["motion"][0]["changed"]
    assert row.severity == "changes-a-conclusion"  # the conclusions on it still depend on it


def test_record_severity_is_the_strongest_of_its_defects():
    sev = {"a": "cosmetic", "b": "changes-a-conclusion", "c": "changes-the-motion"}
    assert D.record_severity(["a", "b"], sev) == "changes-a-conclusion"
    assert D.record_severity(["a", "c", "b"], sev) == "changes-the-motion"
    assert D.record_severity(["a"], sev) == "cosmetic"
    assert D.record_severity([], sev) is None


# ---------------------------------------------------------------- weakest link
def test_a_restatement_inherits_evidence_and_cites_the_weakest_link():
    sym = rec("lyapunov.corrected.eq27", "holds-after-correction", evidence=("symbolic",),
              correction={"kind": "law change", "text": "x"})
    run = rec("simulate.swing_up_only.corrected.energy", "holds", evidence=("simulated",))
    r = prose_common.record("prose.intro_energy_square_lyapunov", verdict="holds", summary="s",
                            evidence=["sampled"], rests=(sym, run))
    assert r.evidence == ["symbolic", "sampled", "simulated"]
    assert r.numbers["rests_on_evidence"] == {sym.id: ["symbolic"], run.id: ["simulated"]}
    assert r.numbers["weakest_link"]["record"] == run.id and run.id in r.summary
    r2 = prose_common.record("prose.intro_energy_square_lyapunov", verdict="holds", summary="s",
                             evidence=["sampled"], rests=(sym,))
    assert r2.numbers["weakest_link"]["record"] == sym.id

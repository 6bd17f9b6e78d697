"""The severities of a section's records when the section runs alone, by the report's rule:
a section command computes, in one :class:`~analysis.claims.registry.Session`, the records
it lacks that measure its defects' effects on the motion
(:func:`~analysis.claims.defects.motion_sources`) and applies :mod:`analysis.claims.defects`.
"""

from __future__ import annotations

from analysis.claims import audit, defects, simulate  # noqa: F401  (they register the sources)
from analysis.claims.registry import REGISTRY, ClaimResult, Session, registered_kind
from analysis.claims.registry import settle as settle_record
from analysis.config import Config
from analysis.config.io import progress


def settle(records: list[ClaimResult], config: Config, quick: bool = False) -> list[ClaimResult]:
    """Give every ``fails`` of ``records`` its defect-derived severity (in place), computing
    the motion-source records they lack; returns ``records``."""
    for r in records:
        settle_record(r, registered_kind(r.id) if r.id in REGISTRY else None)
    failing = [d for r in records if r.verdict == "fails" for d in r.defects]
    have = {r.id for r in records}
    need = [i for i in defects.motion_sources(failing) if i not in have and i in REGISTRY]
    session = Session(config, quick)
    session.share(records)
    if need:
        progress(f"[severity] {len(need)} source record(s) of the defects' effects ...")
    sources = [REGISTRY[i].check(config, quick=quick, session=session) for i in need]
    defects.assess([*records, *sources])
    return records

"""The report's section "The paper's claims in words" (key ``prose``).

Every statement the paper makes in prose that the suite can decide is a ``prose.*`` claim
(:mod:`analysis.claims.prose.abstract`); the twelve headline claims come first, in their rank order,
then the others in the paper's order.  The claim records are the section's only listing (the
summary ranks the headline claims): no table repeats them.  The statements that are
literature, opinion or an alias are listed in the text, not judged.
"""

from __future__ import annotations

from collections import Counter

from analysis.claims.prose.abstract import HEADLINE_IDS, NOT_REGISTERED, ORDER, run_claims
from analysis.claims.prose.common import SECTION
from analysis.claims.registry import Session
from analysis.config import Config
from reports.section import SectionResult

TITLE = "The paper's claims in words"
ORDER_KEY = 5


def section_result(claims: list, quick: bool = False) -> SectionResult:
    """Format the prose claims (in :data:`ORDER`) as the section."""
    by_id = {c.id: c for c in claims}
    head = [by_id[i] for i in HEADLINE_IDS if i in by_id]
    others = [c for c in claims if c.id not in HEADLINE_IDS]
    counts = Counter(c.verdict for c in claims)
    ev = Counter(e for c in claims for e in c.evidence)
    sev = Counter(c.severity for c in claims if c.severity)
    intro = [
        "The paper states most of its results in words rather than equations. Each statement "
        "below is quoted from the paper (section and line of the source text) and judged "
        "like an equation: by its own symbolic or numerical check, or, where it restates "
        "claims judged elsewhere in this report, from those claims' verdicts (the record "
        "names them in its numbers under 'rests_on'; without it the verdict is the claim's "
        "own computation). The paper has no conclusion section; Section 4 has no "
        "result sentence, and its figures are empty, so what the experiment 'shows' is the "
        "abstract's 'effectiveness has been demonstrated' and the two captions.",
        f"{len(claims)} prose claims: " + ", ".join(f"{v} {k}" for k, v in counts.items())
        + f" (the {len(head)} headline claims first, in their headline rank -- the summary "
        "lists them by severity -- then the others in the paper's order). Evidence: "
        + ", ".join(f"{k} {v}" for k, v in sorted(ev.items()))
        + ". Severity of the failures: " + (", ".join(f"{k} {v}" for k, v in sev.items())
                                            or "none") + ".",
        "Not judged (literature, opinion or an alias): " + "; ".join(
            f"{cid} ({where}): {why}" for cid, where, why in NOT_REGISTERED),
    ]
    return SectionResult(key=SECTION, title=TITLE, order=ORDER_KEY, intro=intro,
                         claims=head + others, tables=[],
                         data={"headline_ids": list(HEADLINE_IDS), "order": list(ORDER),
                               "not_registered": [list(x) for x in NOT_REGISTERED],
                               "quick": quick})


def report_section(config: Config, quick: bool = False,
                   session: Session | None = None) -> SectionResult:
    """Decide every prose claim and format the section (``session``: the results of the
    sections computed before, which the prose claims reuse)."""
    return section_result(run_claims(session or Session(config, quick)), quick)

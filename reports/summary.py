"""What a reviewer reads first, computed from the sections' claim records and data.

Nothing here is a hard-coded result: the bottom line, the ranked headline claims, the lead
figures and the recommended design are read from
:class:`~analysis.claims.registry.ClaimResult` records (verdicts, ``numbers``, severities,
corrections) and from the sections' ``data``.  A piece whose source is absent (a section not
computed, ``--only``) is left out rather than invented.  The text is plain (claim ids in it
become links when rendered).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from typing import Any

from analysis.claims import defects as defects_mod
from analysis.claims.registry import EVIDENCE_KINDS, KINDS, SEVERITIES, VERDICTS, ClaimResult
from reports.section import SectionResult

try:  # the prose claims' module may not exist yet in every checkout
    from analysis.claims.prose.abstract import HEADLINE_IDS
except ImportError:  # pragma: no cover - depends on the checkout
    HEADLINE_IDS: tuple[str, ...] = ()

FALLBACK_HEADLINES = 10
"""Without headline claims in the report: this many of the most severe failing claims."""

_RANK = {**{s: i for i, s in enumerate(SEVERITIES)}, None: len(SEVERITIES)}
_VERDICT_RANK = {"fails": 0, "holds-after-correction": 1, "inconclusive": 2, "holds": 3}
LEAD_FIGURES: tuple[tuple[str, str], ...] = (
    ("simulate", "simulate.states"), ("simulate", "simulate.figure3"),
    ("sweep", "sweep.basins"), ("roa", "hybrid_runs"))
"""(section, figure kind) in order of preference for the two lead figures: the Section 4
trajectories first, then a basin map (a different section from the first)."""


def all_claims(sections: Iterable[SectionResult]) -> list[ClaimResult]:
    return [c for s in sections for c in s.claims]


def find(claims: list[ClaimResult], cid: str, law_part: str | None = None) -> ClaimResult | None:
    """The first record whose id matches ``cid`` (exactly, or as an ``fnmatch`` pattern such
    as ``"*.pd_damping"``; and whose law contains ``law_part``, if given)."""
    for c in claims:
        if fnmatchcase(c.id, cid) and (law_part is None or law_part in (c.law or "")):
            return c
    return None


def damping_claim(claims: list[ClaimResult]) -> ClaimResult | None:
    """The claim on the PD gains' damping ratio (whichever topic keeps it)."""
    return (find(claims, "lyapunov.pd_damping") or find(claims, "*.pd_damping")
            or find(claims, "*pd_gains.damping"))


def num(c: ClaimResult | None, *paths: str) -> Any:
    """The first of the dotted ``paths`` present in ``c.numbers`` (None if none is)."""
    if c is None:
        return None
    for path in paths:
        cur: Any = c.numbers
        for part in path.split("."):
            if not isinstance(cur, dict) or part not in cur:
                cur = None
                break
            cur = cur[part]
        if cur is not None:
            return cur
    return None


def g(v: Any, digits: int = 4) -> str:
    """A number in plain text, ``digits`` significant digits."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    return f"{v:.{digits}g}"


def pct(rate: Any) -> str:
    """A fraction as a percentage (``0.002 -> '0.2 %'``)."""
    return f"{100 * float(rate):.1f} %" if isinstance(rate, (int, float)) else "—"


# ---------------------------------------------------------------- counting


def statements(claims: list[ClaimResult]) -> list[ClaimResult]:
    """One record per statement and law: the first record of each ``(id, law)``."""
    seen: dict[tuple[str, str | None], ClaimResult] = {}
    for c in claims:
        seen.setdefault((c.id, c.law), c)
    return list(seen.values())


COUNTING_RULE = ("Distinct defects of the paper are counted first, each once by its own "
                 "severity; then the paper's claims: each statement counted once per law it "
                 "was checked under (a claim id judged for the printed and the corrected law "
                 "counts twice, a record repeated under the same id and law once); a claim "
                 "resting on several kinds of evidence counts under each kind; severities count "
                 "the fails, corrections the holds-after-correction.  The suite's own checks "
                 "and designs are counted apart (by kind).")


def paper_claims(claims: list[ClaimResult]) -> list[ClaimResult]:
    """The records of the paper's claims (kind ``paper-claim``)."""
    return [c for c in claims if c.kind == "paper-claim"]


def suite_records(claims: list[ClaimResult]) -> list[ClaimResult]:
    """The suite's own checks and designs (one per statement and law)."""
    return [c for c in statements(claims) if c.kind != "paper-claim"]


def defect_rows(claims: list[ClaimResult]) -> list[defects_mod.DefectRow]:
    """The distinct defects the records follow from, with their computed severities (the
    records are not changed: the report applied the rule when it collected them)."""
    return defects_mod.assess(list(claims), apply=False)


def counts(claims: list[ClaimResult]) -> dict[str, dict[str, int]]:
    """Counts over the paper claims' :func:`statements`: by verdict, evidence kind,
    severity, correction; the distinct defects by severity; the records by kind."""
    everything = statements(claims)
    rows = defect_rows(claims)
    st = statements(paper_claims(claims))
    out = {"verdict": {v: sum(c.verdict == v for c in st) for v in VERDICTS},
           "evidence": {k: sum(k in c.evidence for c in st) for k in EVIDENCE_KINDS},
           "severity": {s: sum(c.severity == s for c in st) for s in SEVERITIES},
           "correction": {}}
    out["evidence"]["none given"] = sum(not c.evidence for c in st)
    out["severity"]["none given"] = sum(c.verdict == "fails" and not c.severity for c in st)
    for c in st:
        if c.verdict == "holds-after-correction":
            k = (c.correction or {}).get("kind", "none given")
            out["correction"][k] = out["correction"].get(k, 0) + 1
    out["statements"] = {"records": len(claims), "statements": len(st),
                         "all_statements": len(everything)}
    out["defects"] = {**defects_mod.counts(rows), "total": len(rows)}
    out["kind"] = {k: sum(c.kind == k for c in everything) for k in KINDS}
    out["suite_verdict"] = {v: sum(c.verdict == v for c in everything
                                   if c.kind != "paper-claim") for v in VERDICTS}
    return out


# ---------------------------------------------------------------- bottom line


def _run_phrase(c: ClaimResult) -> str:
    status, t = num(c, "status"), num(c, "t_end")
    dist = num(c, "final_distance", "final_distance_to_origin", "min_distance")
    bits = [f"{status} at t = {g(t)} s" if status and t is not None else str(status or "")]
    if dist is not None:
        bits.append(f"{g(dist, 3)} m from the origin")
    run = num(c, "run")
    outcome = run.get("outcome") if isinstance(run, dict) else None
    esc = run.get("escape") if isinstance(run, dict) else None
    if outcome == "escaped" and isinstance(esc, dict):
        dt = 1e3 * (esc["t_confirm"] - esc["t_stop"])
        bits.append(f"a finite-time escape: |{esc['quantity']}| = {g(esc['after'], 3)} "
                    f"{esc['unit']} {g(dt, 2)} ms later, past the lifted bounds")
    elif outcome == "numerical":
        bits.append("a numerical stop that decides nothing")
    return ", ".join(b for b in bits if b)


_PREDICATE = {"holds": "holds", "fails": "fails", "inconclusive": "is inconclusive",
              "holds-after-correction": "holds after correction"}


def _section4(claims: list[ClaimResult]) -> str | None:
    parts, ids = [], []
    for law in ("printed", "corrected"):
        c = (find(claims, f"simulate.section4.{law}.upright")
             or find(claims, f"simulate.section4.{law}.regulation"))
        if c is None:
            continue
        reg = find(claims, f"simulate.section4.{law}.regulation") or c
        ids.append(c.id)
        parts.append(f"the {law} law {_PREDICATE[c.verdict]} ({_run_phrase(reg)}; {c.id})")
    if not parts:
        return None
    gains = num(find(claims, "simulate.section4.*"), "gains")
    given = (" (gains " + ", ".join(f"{k} = {g(v)}" for k, v in gains.items()) + ")"
             if isinstance(gains, dict) and gains else " with the configured gains")
    return f"From the Section 4 start{given}, {' and '.join(parts)}."


def _damping(claims: list[ClaimResult]) -> str | None:
    c = damping_claim(claims)
    if c is None:
        return None
    zr = num(c, "zeta_range")
    lo = zr[0] if isinstance(zr, list) else num(c, "zeta_min")
    hi = zr[1] if isinstance(zr, list) else num(c, "at_M.zeta")
    need = num(c, "k_v_required")
    if need is None and isinstance(num(c, "k_v_for_critical_damping"), list):
        need = max(num(c, "k_v_for_critical_damping"))
    kp, kv = num(c, "k_p"), num(c, "k_v")
    zeta = f"ζ = {g(lo, 3)} … {g(hi, 3)}" if hi is not None else f"ζ = {g(lo, 3)}"
    under = "under-damped" if (hi if hi is not None else lo or 0) < 1 else "at least critical"
    return (f"The PD gains (k_p = {g(kp)}, k_v = {g(kv)}) give {zeta}, {under}; "
            f"the critical damping Section 3 asks for needs k_v ≥ {g(need)} N s/m ({c.id} "
            f"{_PREDICATE[c.verdict]}).")


def _catch(claims: list[ClaimResult]) -> str | None:
    c = find(claims, "roa.hybrid.critically_damped")
    runs = c.numbers if c is not None else {}
    good = {k: r for k, r in runs.items() if isinstance(r, dict) and "corrected" in k}
    if not good:
        return None
    r = next(iter(good.values()))
    reached = bool(r.get("ends_upright_at_origin"))
    how = (f"caught at t = {g(r.get('switch_time'))} s, ending "
           f"{g(r.get('final_distance_to_origin'), 2)} m from it" if reached
           else f"{r.get('status')}, final distance {g(r.get('final_distance_to_origin'), 3)} m")
    kv = num(damping_claim(claims), "k_v_required")
    gains = f" (k_v = {g(kv)})" if kv is not None else ""
    return (f"The corrected law with critically damped gains{gains} and the LQR catch "
            f"{'reaches' if reached else 'does not reach'} upright at the origin ({how}; "
            f"{c.id} {_PREDICATE[c.verdict]}).")


def _tuned(claims: list[ClaimResult]) -> str | None:
    c = find(claims, "sweep.tuned_hybrid")
    rate = num(c, "validation_success_within_torque_bound", "success_rate")
    if c is None or rate is None:
        return None
    paper = num(c, "paper_gains_rate")
    bound = num(c, "torque_bound")
    n = num(c, "n_validate", "n")
    vs = f", against {pct(paper)} with the configured gains" if paper is not None else ""
    tq = f" within wheel torques ≤ {g(bound)} N m" if bound is not None else ""
    return (f"The tuned gains catch {pct(rate)} of {n} held-out starts{tq}{vs} ({c.id} "
            f"{_PREDICATE[c.verdict]}).")


def _tally(claims: list[ClaimResult]) -> str | None:
    if not claims:
        return None
    k = counts(claims)
    v, s, d = k["verdict"], k["severity"], k["defects"]
    n = k["statements"]["statements"]
    sev = ", ".join(f"{s[x]} {x}" for x in SEVERITIES if s.get(x))
    dsev = ", ".join(f"{d[x]} {x}" for x in SEVERITIES if d.get(x))
    lead = (f"The paper has {d['total']} distinct defects ({dsev}). " if d["total"] else "")
    suite = sum(k["kind"][x] for x in KINDS if x != "paper-claim")
    return (lead + f"Of its {n} claims (once per law), {v['fails']} fail"
            + (f" ({sev})" if sev else "")
            + f", {v['holds-after-correction']} hold after a correction, {v['holds']} hold, "
            f"{v['inconclusive']} inconclusive"
            + (f"; the suite's own {suite} checks and designs are counted apart." if suite
               else "."))


def bottom_line(claims: list[ClaimResult]) -> list[str]:
    """Three to five sentences with numbers, each from the claims (absent ones left out)."""
    parts = (_section4(claims), _damping(claims), _catch(claims), _tuned(claims),
             _tally(claims))
    return [p for p in parts if p]


# ---------------------------------------------------------------- headline claims


@dataclass
class Headline:
    """One headline statement: its records (one per law), rank in the paper's order."""

    id: str
    records: list[ClaimResult]
    paper_rank: int
    evidence: list[str] = field(default_factory=list)

    @property
    def worst(self) -> ClaimResult:
        return min(self.records, key=lambda c: (_VERDICT_RANK[c.verdict], _RANK[c.severity]))

    @property
    def severity(self) -> str | None:
        return self.worst.severity

    def key(self) -> tuple[int, int, int]:
        """Sort key: fails first by severity, then the other verdicts, then the paper's rank."""
        w = self.worst
        return (_VERDICT_RANK[w.verdict], _RANK[w.severity], self.paper_rank)


FALLBACK_SECTIONS = ("prose", "simulate", "roa", "sweep", "floquet", "lyapunov", "lqr", "audit")
"""Without headline claims, failing claims of equal severity are taken in this section
order (the task-level experiments before the equation checks)."""


def _section_rank(key: str) -> int:
    return FALLBACK_SECTIONS.index(key) if key in FALLBACK_SECTIONS else len(FALLBACK_SECTIONS)


def headlines(claims: list[ClaimResult]) -> tuple[list[Headline], str]:
    """The headline claims ranked by severity (then the paper's rank), and where they came
    from: ``"headline"`` (:data:`HEADLINE_IDS`) or ``"fallback"`` (most severe fails)."""
    by_id: dict[str, list[ClaimResult]] = {}
    for c in statements(claims):
        by_id.setdefault(c.id, []).append(c)
    ids = [i for i in HEADLINE_IDS if i in by_id]
    source = "headline"
    if not ids:
        source = "fallback"
        fails = sorted((i for i, rs in by_id.items() if any(r.verdict == "fails" for r in rs)),
                       key=lambda i: (min(_RANK[r.severity] for r in by_id[i]),
                                      _section_rank(by_id[i][0].section)))
        ids = fails[:FALLBACK_HEADLINES]
    rows = []
    for rank, i in enumerate(ids, 1):
        ev = list(dict.fromkeys(e for r in by_id[i] for e in r.evidence))
        rows.append(Headline(i, by_id[i], rank, ev))
    return sorted(rows, key=Headline.key), source


def lead_figures(sections: list[SectionResult]) -> list[tuple[str, str]]:
    """Two ``(section key, figure name)``: the Section 4 trajectories and a basin map."""
    out: list[tuple[str, str]] = []
    for key, kind in LEAD_FIGURES:
        if len(out) == 2 or any(k == key for k, _ in out):
            continue
        for s in sections:
            f = next((f for f in s.figures if s.key == key and f.kind == kind), None)
            if f is not None:
                out.append((s.key, f.name))
                break
    for s in sections:  # too few of the preferred ones: the first figures of other sections
        for f in s.figures[:1]:
            if len(out) < 2 and (s.key, f.name) not in out:
                out.append((s.key, f.name))
    return out


# ---------------------------------------------------------------- recommended design


@dataclass
class DesignItem:
    """One part of the recommended design: what, the values, the claims behind it."""

    part: str
    text: str
    claims: list[str]


def _corrections(sections: list[SectionResult], claims: list[ClaimResult]) -> list[DesignItem]:
    out, seen = [], set()
    sim = next((s for s in sections if s.key == "simulate"), None)
    for ch in (sim.data.get("changes", []) if sim else []):
        cid = f"simulate.law_change.{ch.get('id')}"
        refs = [cid] if find(claims, cid) else []
        seen.update(refs)
        eqs = ", ".join(f"({e})" for e in ch.get("equations", []))
        out.append(DesignItem(f"law {eqs}", f"{ch.get('what')}: {ch.get('printed')} → "
                              f"{ch.get('corrected')}", refs))
    more = [c.id for c in statements(claims)
            if (c.correction or {}).get("kind") in ("law change", "typo")
            and c.section != "prose" and c.id not in seen]
    if more:  # the prose claims restate these, so they are not listed again
        out.append(DesignItem("law (other checks)", "the same corrected law also makes these "
                              "checks hold (each record says what it needed)",
                              list(dict.fromkeys(more))))
    return out


def _gains(claims: list[ClaimResult]) -> list[DesignItem]:
    c = damping_claim(claims)
    if c is None:
        return []
    need = num(c, "k_v_required")
    if need is None and isinstance(num(c, "k_v_for_critical_damping"), list):
        need = max(num(c, "k_v_for_critical_damping"))
    refs = [c.id]
    run = find(claims, "simulate.critically_damped.corrected.task")
    tail = ""
    if run is not None:
        refs.append(run.id)
        tail = f"; the corrected law with it: {run.verdict} ({_run_phrase(run)})"
    return [DesignItem("PD gains", f"k_p = {g(num(c, 'k_p'))}, k_v ≥ {g(need)} N s/m "
                       f"(ζ ≥ 1 for every M + m sin²θ; configured k_v = {g(num(c, 'k_v'))}){tail}",
                       refs)]


def _catch_items(claims: list[ClaimResult]) -> list[DesignItem]:
    out = []
    lq = find(claims, "lqr.linear_catch")
    if lq is not None:
        out.append(DesignItem("linear catch (LQR)", f"controllability rank "
                              f"{num(lq, 'controllability_rank')} of {num(lq, 'n')}; max Re of "
                              f"the closed-loop eigenvalues {g(num(lq, 'max_real_closed_loop'))}"
                              f" ({lq.verdict})", [lq.id]))
    rc = find(claims, "roa.catch_region")
    if rc is not None:
        cert = num(rc, "rho_certified")
        cpl = num(rc, "coupled") or {}
        ccert = cpl.get("rho_certified")
        out.append(DesignItem("catch region", f"level of V = z_cᵀPz_c (sin θ in z_c): forward "
                              f"certified {g(cert) if cert is not None else 'none'}, sampled "
                              f"{g(num(rc, 'rho_sampled'))}, simulated "
                              f"{g(num(rc, 'rho_simulated'))}; coupled (6 coordinates) "
                              f"certified {g(ccert) if ccert is not None else 'none'}, sampled "
                              f"{g(num(rc, 'coupled_rho_sampled'))} ({rc.verdict})", [rc.id]))
    hy = find(claims, "roa.hybrid.section4") or find(claims, "roa.hybrid.critically_damped")
    if hy is not None and num(hy, "rho_in") is not None:
        out.append(DesignItem("switch levels", f"catch when V ≤ ρ_in = {g(num(hy, 'rho_in'))}"
                              f", back to swing-up when V > ρ_out = {g(num(hy, 'rho_out'))}",
                              [hy.id]))
    cr = find(claims, "roa.catch_robustness")
    if cr is not None and num(cr, "largest_clean_box") is not None:
        out.append(DesignItem("certificate under parameter error", (
            f"no sampled violation of Vdot < 0 on the certified coupled set up to "
            f"±{pct(num(cr, 'largest_clean_box'))} in M, m, J, l (box ±{pct(num(cr, 'box'))}: "
            f"{cr.verdict}; sampled, not a proof)"), [cr.id]))
    cd = find(claims, "roa.hybrid.critically_damped")
    if cd is not None:
        out.append(DesignItem("hybrid, critically damped", cd.summary, [cd.id]))
    return out


def _tuned_items(claims: list[ClaimResult]) -> list[DesignItem]:
    c = find(claims, "sweep.tuned_hybrid")
    if c is None:
        return []
    gains = num(c, "tuned_gains") or {}
    gtxt = ", ".join(f"{k} = {g(v)}" for k, v in gains.items())
    rate = num(c, "validation_success_within_torque_bound")
    return [DesignItem("tuned gains", f"{gtxt}, ρ_in = {g(num(c, 'rho_in'))}", [c.id]),
            DesignItem("robustness", f"{pct(rate)} of {num(c, 'n_validate')} held-out seeded "
                       f"starts caught within wheel torques ≤ {g(num(c, 'torque_bound'))} N m "
                       f"(configured gains {pct(num(c, 'paper_gains_rate'))}){_robust_txt(c)}; "
                       f"{c.verdict}", [c.id])]


def _robust_txt(c: ClaimResult) -> str:
    """The tuned design under parameter error, from ``sweep.tuned_hybrid``'s numbers."""
    r = (num(c, "robust") or {}).get("tuned") or {}
    if "robust_success" not in r:
        return ""
    return (f"; under ±{pct(r['error'])} in M, m, J, l {pct(r['robust_success'])} (worst "
            f"{r['worst_set']}: {pct(r['worst'])})")


def design(sections: list[SectionResult]) -> list[DesignItem]:
    """The recommended design, each part with the claims behind it."""
    claims = all_claims(sections)
    return (_corrections(sections, claims) + _gains(claims) + _catch_items(claims)
            + _tuned_items(claims))


def to_json(sections: list[SectionResult]) -> dict[str, Any]:
    """The summary as data (for ``results.json``)."""
    claims = all_claims(sections)
    heads, source = headlines(claims)
    return {
        "bottom_line": bottom_line(claims),
        "headline_source": source,
        "headline": [{"id": h.id, "paper_rank": h.paper_rank, "severity": h.severity,
                      "evidence": h.evidence,
                      "verdicts": {(r.law or ""): r.verdict for r in h.records}}
                     for h in heads],
        "lead_figures": [f"{k}/{n}" for k, n in lead_figures(sections)],
        "design": [{"part": d.part, "text": d.text, "claims": d.claims}
                   for d in design(sections)],
        "counts": counts(claims), "counting_rule": COUNTING_RULE,
        "defects": [r.to_json() for r in defect_rows(claims)],
        "suite": [{"id": c.id, "law": c.law, "kind": c.kind, "verdict": c.verdict,
                   "summary": c.summary} for c in suite_records(claims)],
    }

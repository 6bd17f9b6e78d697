"""The report page, ordered by what a reviewer needs first.

1. **Summary** (``id="summary"``, one screen at 1400 x 1000): the bottom line in a few
   sentences with numbers, the headline claims ranked by severity (verdict, evidence kind,
   link to the claim) and two lead figures; all computed by :mod:`reports.summary`.
2. **Recommended design**: corrections, gains, catch, tuned design, each linked to its claims.
3. **Verdicts and contents**: counts per section (each statement once per law), by evidence
   kind, by severity and by correction, with the counting rule.
4. The sections: intro, the section's failing headline claims (open), all other claims in
   one collapsed table (per-law records of one statement side by side in one row), tables
   (long or wide ones collapsed), figures in a grid (lead figures only linked).

Every claim record keeps its anchor (:func:`reports.html.claim_anchor`); a claim's details
(numbers, witness, command) appear only in its row.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from analysis.claims.registry import EVIDENCE_KINDS, SEVERITIES, VERDICTS, ClaimResult
from reports import summary as S
from reports.html import (
    _CSS,
    _JS,
    VALID_ID,
    _breakable,
    _json_block,
    _Page,
    claim_anchor,
    esc,
    render_figure,
    render_figures,
    render_table,
    slug,
    text,
    value,
)
from reports.section import SectionResult

# ---------------------------------------------------------------- claims


def _law_free(c: ClaimResult) -> str:
    """The claim id without its law segment (``a.printed.b`` -> ``a.b``)."""
    return c.id.replace(f".{c.law}.", ".", 1) if c.law else c.id


def _groups(claims: list[ClaimResult], anchors: list[str]) -> list[list[tuple[ClaimResult, str]]]:
    """Records of one statement under several laws (same statement, distinct laws, and the
    same id or ids that differ only by the law's segment, ``x.printed.y``/``x.corrected.y``)
    grouped, in order of first appearance; every other record alone."""
    groups: list[list[tuple[ClaimResult, str]]] = []
    where: dict[tuple[str, str], int] = {}
    for c, a in zip(claims, anchors, strict=True):
        k = (_law_free(c), c.statement)
        i = where.get(k)
        if c.law and i is not None and all(x.law and x.law != c.law for x, _ in groups[i]):
            groups[i].append((c, a))
            continue
        if c.law:
            where[k] = len(groups)
        groups.append([(c, a)])
    return groups


def _kinds(c: ClaimResult) -> str:
    """Evidence kind, severity and correction kind of one record (always shown)."""
    ev = ", ".join(c.evidence) if c.evidence else "evidence —"
    extra = ""
    if c.verdict == "fails":
        extra = f"<br>{esc(c.severity or 'severity —')}"
    elif c.verdict == "holds-after-correction":
        extra = f"<br>{esc((c.correction or {}).get('kind', 'correction —'))}"
    return f'<span class="kinds">{esc(ev)}{extra}</span>'


def _explain(c: ClaimResult, page: _Page, anchor: str) -> str:
    """Summary and notes of one record."""
    ctx = {"page": page, "law": c.law, "self_anchor": anchor, "sym": True}
    notes = "".join(f'<p class="note">{text(n, **ctx)}</p>' for n in c.notes)
    return f"{text(c.summary, **ctx)}{notes}"


def _details(c: ClaimResult, page: _Page, anchor: str) -> str:
    """The collapsed evidence of one record: correction, terms, witness, numbers, command."""
    ctx = {"page": page, "law": c.law, "self_anchor": anchor, "sym": True}
    parts, labels = [], []
    if c.correction:
        labels.append("correction")
        parts.append(f"<p><b>correction</b> ({esc(c.correction.get('kind', ''))}): "
                     f"{text(c.correction.get('text', ''), **ctx)}</p>")
    if c.remedy:
        labels.append("remedy")
        parts.append(f"<p><b>remedy</b> ({esc(c.remedy.get('kind', ''))}; what works: "
                     f"{text(c.remedy.get('record', ''), **ctx)}): "
                     f"{text(c.remedy.get('text', ''), **ctx)}</p>")
    if c.defects:
        labels.append("defects")
        parts.append(f"<p><b>root defects</b>: {esc(', '.join(c.defects))} (see "
                     "<a href='#defects'>Defects of the paper</a>)</p>")
    if c.differing_terms:
        labels.append(f"{len(c.differing_terms)} differing terms")
        items = "".join(f"<li>{value(t, page)}</li>" for t in c.differing_terms)
        parts.append(f"<p><b>differing terms</b></p><ul>{items}</ul>")
    if c.witness:
        labels.append("witness")
        parts.append(f"<p><b>witness</b> (JSON)</p><pre>{_json_block(c.witness)}</pre>")
    if c.high_precision:
        labels.append("high precision")
        parts.append(f"<p><b>high precision</b> (JSON)</p><pre>"
                     f"{_json_block(c.high_precision)}</pre>")
    if c.numbers:
        labels.append("numbers")
        parts.append(f"<p><b>numbers</b> (JSON)</p><pre>{_json_block(c.numbers)}</pre>")
    if c.reproduce:
        labels.append("command")
        parts.append(f"<p><b>reproduce</b></p><pre>{esc(c.reproduce)}</pre>")
    return (f"<details class=\"evidence\"><summary>{esc(', '.join(labels))}</summary>"
            f"{''.join(parts)}</details>" if parts else "")


def _row(group: list[tuple[ClaimResult, str]], page: _Page, laws: list[str]) -> str:
    c0, a0 = group[0]
    badges = "".join(f' <span class="law">{esc(c.law)}</span>' for c, _ in group if c.law)
    ids = "<br>".join(f'<a class="self" href="#{a}" title="link to this claim"><code>'
                      f"{_breakable(c.id)}</code></a>"
                      for c, a in ([group[0]] + [x for x in group[1:] if x[0].id != c0.id]))
    head = (f'<td class="cid">{ids}{badges}</td><td class="stmt">'
            f"{text(c0.statement, page=page, law=c0.law, self_anchor=a0, sym=True)}"
            f"{' (' + esc(', '.join(c0.equations)) + ')' if c0.equations else ''}</td>")
    by_law = {c.law: (c, a) for c, a in group}
    cells = []
    if len(laws) > 1 and set(by_law) <= set(laws):
        for law in laws:
            if law not in by_law:
                cells.append("<td>—</td>")
                continue
            c, a = by_law[law]
            aid = f' id="{a}"' if a != a0 else ""
            cells.append(f'<td class="v-{slug(c.verdict)}"{aid}><b>{esc(c.verdict)}</b><br>'
                         f"{_kinds(c)}</td>")
    else:
        span = f' colspan="{len(laws)}"' if len(laws) > 1 else ""
        cells.append(f'<td class="v-{slug(c0.verdict)}"{span}><b>{esc(c0.verdict)}</b><br>'
                     f"{_kinds(c0)}</td>")
    if len(group) == 1:
        det = _explain(c0, page, a0) + _details(c0, page, a0)
    elif len({(c.summary, tuple(c.notes)) for c, _ in group}) == 1:  # same words: once
        det = (f"{_explain(c0, page, a0)}<p class='meta'>(the same for every law)</p>"
               + "".join(f'<div><span class="law">{esc(c.law)}</span> {_details(c, page, a)}'
                         "</div>" for c, a in group))
    else:
        det = "".join(f'<div><span class="law">{esc(c.law)}</span> {_explain(c, page, a)}'
                      f"{_details(c, page, a)}</div>" for c, a in group)
    return f'<tr id="{a0}">{head}{"".join(cells)}<td>{det}</td></tr>'


def _claims_table(groups, page: _Page, laws: list[str]) -> str:
    vhead = ("".join(f"<th>{esc(law)} law</th>" for law in laws) if len(laws) > 1
             else "<th>verdict</th>")
    return ('<div class="scroll"><table class="claims"><thead><tr><th>claim</th>'
            f"<th>statement (eq.)</th>{vhead}<th>why (summary; details)</th></tr></thead>"
            "<tbody>" + "".join(_row(g, page, laws) for g in groups) + "</tbody></table></div>")


def render_claims(section: SectionResult, page: _Page, anchors: list[str],
                  open_ids: set[str]) -> str:
    """The section's claims: failing headline ones open, the rest in a collapsed table."""
    if not section.claims:
        return ""
    groups = _groups(section.claims, anchors)
    laws = list(dict.fromkeys(c.law for g in groups if len(g) > 1 for c, _ in g if c.law))
    first = [g for g in groups if any(c.id in open_ids for c, _ in g)
             and any(c.verdict == "fails" for c, _ in g)]
    opened = {id(g) for g in first}
    rest = [g for g in groups if id(g) not in opened]
    st = S.statements(section.claims)
    counts = [f"{n} {v}" for v in VERDICTS if (n := sum(c.verdict == v for c in st))]
    out = []
    if first:
        out.append(f"<p class='meta'>Failing headline claims of this section ({len(first)}):"
                   f"</p>{_claims_table(first, page, laws)}")
    if rest:
        label = "the other" if first else "all"
        out.append(f'<details class="claims"><summary>{label} {len(rest)} claim rows '
                   f"({len(st)} statements by law: {esc(', '.join(counts))})</summary>"
                   f"{_claims_table(rest, page, laws)}</details>")
    return "".join(out)


# ---------------------------------------------------------------- summary, design, overview


def _verdict_cell(h: S.Headline) -> str:
    parts = []
    for r in h.records:
        law = f'<span class="law">{esc(r.law)}</span> ' if r.law and len(h.records) > 1 else ""
        parts.append(f"{law}<b>{esc(r.verdict)}</b>")
    return f'<td class="v-{slug(h.worst.verdict)}">{"<br>".join(parts)}</td>'


def render_summary(sections: list[SectionResult], files: dict[str, Path], page: _Page) -> str:
    claims = S.all_claims(sections)
    heads, source = S.headlines(claims)
    lines = " ".join(S.bottom_line(claims))
    rows = []
    for i, h in enumerate(heads, 1):
        anchor = page.target(h.id, None, None)
        link = f'<a href="#{anchor}">{esc(h.id)}</a>' if anchor else esc(h.id)
        sev = h.severity or (h.worst.correction or {}).get("kind", "") or "—"
        quote = " ".join(h.records[0].statement.split())
        ev = ", ".join(h.evidence)
        rows.append(f"<tr><td class='num'>{i}</td><td class='hl' title='{esc(quote)}'>{link} "
                    f"<span class='meta'>{text(quote, sym=True)}</span></td>{_verdict_cell(h)}"
                    f"<td title='{esc(ev)}'>{esc(ev or '—')}</td>"
                    f"<td title='{esc(sev)}'>{esc(sev)}</td></tr>")
    what = ("the paper's headline claims, ranked by severity (paper's rank breaks ties)"
            if source == "headline" else
            f"no headline claims in this report: the {len(heads)} most severe failing claims")
    table = ("<table class='headline'><thead><tr><th>#</th><th>claim (link to its evidence; "
             "the statement in the tooltip)</th><th>verdict</th><th>evidence</th><th>severity /"
             " correction</th></tr></thead><tbody>"
             + "".join(rows) + "</tbody></table>") if rows else ""
    by_key = {s.key: s for s in sections}
    figs = []
    for key, name in S.lead_figures(sections):
        f = next(f for f in by_key[key].figures if f.name == name)
        figs.append(render_figure(key, f, files, page, short=True))
    design = "<a href='#design'>the recommended design</a> and " if S.design(sections) else ""
    return ("<section id='summary'><h2>Summary</h2><div class='main'>"
            f"<p class='bottom'><b>Bottom line.</b> {text(lines, page, sym=True)}</p>"
            f"<p class='meta'>{esc(what[0].upper() + what[1:])}; details in {design}"
            f"<a href='#overview'>the verdict counts</a>.</p>{table}</div><div class='lead'>"
            f"{''.join(figs)}</div></section>")


def render_design(sections: list[SectionResult], page: _Page) -> str:
    items = S.design(sections)
    if not items:
        return ""
    rows = "".join(
        f"<tr><td>{esc(d.part)}</td><td>{text(d.text, page, sym=True)}</td><td>"
        + (", ".join(text(c, page) for c in d.claims) or "—") + "</td></tr>" for d in items)
    return ("<section><h2 id='design'>Recommended design</h2><p class='note'>What the checks "
            "support instead of the paper's design: the corrected law, gains that meet the "
            "paper's own damping requirement, the linear catch with its switch levels, and the "
            "tuned gains with their held-out success rate. Every value is read from the "
            "claim records linked on its row.</p><div class='scroll'><table><thead><tr>"
            "<th>part</th><th>design and values</th><th>claims</th></tr></thead><tbody>"
            f"{rows}</tbody></table></div></section>")


def _count_table(title: str, counts: dict[str, int], what: str = "statements") -> str:
    head = "".join(f"<th>{esc(k)}</th>" for k in counts)
    cells = "".join(f'<td class="num">{n}</td>' for n in counts.values())
    return (f"<div class='scroll'><table><thead><tr><th>{esc(title)}</th>{head}</tr></thead>"
            f"<tbody><tr><td>{esc(what)}</td>{cells}</tr></tbody></table></div>")


def render_defects(sections: list[SectionResult], page: _Page) -> str:
    """The distinct defects of the paper: severity (from the computed effect), what is
    wrong, and the records that follow from each."""
    rows = []
    for r in S.defect_rows(S.all_claims(sections)):
        d, eff = r.defect, r.effect
        moved = [m for m in eff["motion"] if m.get("changed")]
        why = ("correcting it alone changes the motion (" + ", ".join(m["record"] for m in moved)
               + ")" if moved else
               "conclusions that rest on it: " + ", ".join(eff["conclusions"])
               if eff["conclusions"] else "no motion and no conclusion of the paper changes")
        rows.append(f"<tr><td><code>{esc(d.id)}</code></td><td>{esc(d.name)}</td><td>"
                    f"{esc(', '.join(d.equations))}</td><td class='sev'>{esc(r.severity)}</td>"
                    f"<td>{esc(d.wrong)}</td><td>{text(why, page)}</td><td>"
                    f"{text(', '.join(r.records), page)}</td></tr>")
    if not rows:
        return ""
    return ("<section><h2 id='defects'>Defects of the paper</h2><p class='note'>Each distinct "
            "defect once; its severity follows from its computed effect (changes-the-motion "
            "when correcting it alone changes a simulated or derived motion; "
            "changes-a-conclusion when a conclusion the paper draws rests on it; otherwise "
            "cosmetic); a failing record's severity is the strongest of its defects'.</p>"
            "<div class='scroll'><table><thead><tr><th>defect</th><th>name</th>"
            "<th>equations</th><th>severity</th><th>what is wrong</th><th>effect</th>"
            f"<th>records</th></tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
            "</section>")


def render_suite(sections: list[SectionResult], page: _Page) -> str:
    """The suite's own checks and designs, apart from the paper's claims."""
    rows = "".join(f"<tr><td>{text(c.id, page)}</td><td>{esc(c.law or '')}</td><td>"
                   f"{esc(c.kind)}</td><td class='v-{c.verdict}'>{esc(c.verdict)}</td><td>"
                   f"{esc(c.summary[:240])}</td></tr>"
                   for c in S.suite_records(S.all_claims(sections)))
    if not rows:
        return ""
    return ("<section><h2 id='suite'>The suite's own checks and designs</h2><p class='note'>"
            "Checks of the suite's model and code (suite-check) and designs the suite "
            "proposes (suite-design); not counted among the paper's claims.</p>"
            "<div class='scroll'><table><thead><tr><th>record</th><th>law</th><th>kind</th>"
            f"<th>verdict</th><th>summary</th></tr></thead><tbody>{rows}</tbody></table></div>"
            "</section>")


def render_overview(sections: list[SectionResult], anchors: dict[str, str]) -> str:
    """The distinct defects by severity, then contents and the paper claims' verdict counts
    in one table (statements once per law; the suite's records in their own column), then
    counts by evidence kind, severity and correction, with the counting rule."""
    head = "".join(f"<th class='v-{v}'>{v}</th>" for v in VERDICTS)
    rows = []
    for i, s in enumerate(sections, 1):
        st = S.statements(S.paper_claims(s.claims))
        suite = len(S.suite_records(s.claims))
        cells = "".join(f'<td class="num">{sum(c.verdict == v for c in st)}</td>'
                        for v in VERDICTS)
        failed = " <b>(failed)</b>" if s.error else ""
        rows.append(f'<tr><td>{i}. <a href="#{anchors[s.key]}">{esc(s.title)}</a>{failed}</td>'
                    f'{cells}<td class="num">{len(st)}</td><td class="num">{suite}</td>'
                    f'<td class="num">{len(s.claims)}'
                    f'</td><td class="num">{len(s.tables)}</td><td class="num">'
                    f"{len(s.figures)}</td></tr>")
    k = S.counts(S.all_claims(sections))
    cells = "".join(f'<td class="num"><b>{k["verdict"][v]}</b></td>' for v in VERDICTS)
    n_suite = sum(n for kind, n in k["kind"].items() if kind != "paper-claim")
    rows.append(f"<tr><td><b>all sections</b></td>{cells}<td class=\"num\"><b>"
                f"{k['statements']['statements']}</b></td><td class=\"num\"><b>{n_suite}"
                f"</b></td><td class=\"num\"><b>"
                f"{k['statements']['records']}</b></td><td></td><td></td></tr>")
    dcounts = {x: k["defects"][x] for x in (*SEVERITIES, "total")}
    ev = {e: k["evidence"][e] for e in (*EVIDENCE_KINDS, "none given")}
    sev = {s: k["severity"][s] for s in (*SEVERITIES, "none given")}
    return ("<section><h2 id='overview'>Verdicts and contents</h2>"
            f"<p class='note'>{esc(S.COUNTING_RULE)}</p>"
            "<div class='counts'>" + _count_table("distinct defects", dcounts, "defects")
            + "</div>"
            "<nav id='toc' aria-label='Contents'><div class='scroll'><table><thead><tr>"
            f"<th>section</th>{head}<th>paper statements</th><th>suite checks and designs"
            "</th><th>records</th><th>tables</th>"
            f"<th>figures</th></tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
            "<p class='meta'>Also: <a href='#versions'>versions of Python and the packages"
            "</a>.</p></nav>"
            + "<div class='counts'>" + _count_table("evidence kind", ev)
            + _count_table("severity (fails)", sev)
            + (_count_table("correction (holds-after-correction)", k["correction"])
               if k["correction"] else "") + "</div></section>")


# ---------------------------------------------------------------- page


def _index_claims(sections: list[SectionResult], page: _Page) -> None:
    for s in sections:
        page.row_anchors.append([])
        for c in s.claims:
            anchor = page.new_id(claim_anchor(c.id, c.law))
            page.row_anchors[-1].append(anchor)
            page.claims.setdefault(c.id, []).append((c.law, anchor))


def _section_anchors(sections: list[SectionResult], page: _Page) -> dict[str, str]:
    out = {}
    for s in sections:
        base = slug(s.key)
        if base in page.ids or not VALID_ID.match(base):
            base = f"section-{base}"
        out[s.key] = page.new_id(base)
    return out


def render_page(sections: list[SectionResult], figure_files: dict[str, Path],
                meta: dict[str, Any]) -> str:
    """The whole report page (self-contained HTML)."""
    page = _Page()
    _index_claims(sections, page)
    anchors = _section_anchors(sections, page)
    heads, _ = S.headlines(S.all_claims(sections))
    open_ids = {h.id for h in heads}
    title = meta.get("title", "Report")
    seconds = meta.get("seconds")
    took = f" in {seconds:.1f} s" if isinstance(seconds, (int, float)) else ""
    mode = "quick" if meta.get("quick") else "full"
    compare = meta.get("compare")
    cmp_link = (f" Design comparison: <a href='{esc(compare)}'>{esc(compare)}</a>."
                if compare else "")
    parts = [
        f"<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        f"<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{esc(title)}</title><style>{_CSS}</style><script>{_JS}</script></head>"
        f"<body><header><h1 id='top'>{esc(title)}</h1>",
        f"<p class='meta'>Generated {esc(meta.get('generated', ''))} from "
        f"<code>{esc(meta.get('config', ''))}</code>{took} ({mode} mode). "
        f"Reproduce: <code>{esc(meta.get('command', ''))}</code>.{cmp_link}</p>"
        "<p class='meta print-only'>Printed view: collapsed tables, claim rows and evidence "
        "print as their titles; every number of every record is in <code>results.json</code> "
        "next to this page.</p></header>",
        render_summary(sections, figure_files, page),
        render_design(sections, page),
        render_overview(sections, anchors),
        render_defects(sections, page),
        render_suite(sections, page),
    ]
    for i, s in enumerate(sections, 1):
        parts.append(f'<section class="report-section"><h2 id="{anchors[s.key]}">{i}. '
                     f"{esc(s.title)}</h2>")
        if s.error:
            parts.append("<p class='err'><b>This section failed</b>; the other sections "
                         f"are complete.</p><pre>{esc(s.error)}</pre>")
        parts.extend(f"<p>{text(p, page, sym=True)}</p>" for p in s.intro)
        parts.append(render_claims(s, page, page.row_anchors[i - 1], open_ids))
        parts.extend(render_table(t, page) for t in s.tables)
        parts.append(render_figures(s, figure_files, page))
        parts.append(f"<p class='meta'>section computed in {s.seconds:.1f} s</p></section>")
    vers = "".join(f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>"
                   for k, v in meta.get("versions", {}).items())
    parts.append(f"<section><h2 id='versions'>Versions</h2><div class='scroll'><table>{vers}"
                 "</table></div></section></body></html>")
    return "".join(parts)

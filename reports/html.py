"""Self-contained HTML rendering of report sections (figures embedded as data URIs).

The page is built for review: every claim row has an anchor (:func:`claim_anchor`), every
table and figure a number and a caption (figures an ``alt`` text taken from the caption),
a claim id mentioned in running text links to that claim's row, long tables collapse into
``<details>``, and nothing is wider than the window (wide tables scroll inside their own
box).  Printed (A4), collapsed tables, claim rows and evidence print as their titles, with a
pointer to ``results.json`` for the numbers.  :func:`page_problems` checks a rendered page
for broken internal links, duplicate or invalid ids and images without a real ``alt`` text.

Text from the sections is plain text; it is escaped here and only then decorated
(superscripts for ``x**2`` and ``m^2``, ``code`` for backtick spans, claim links), so a
``<`` or ``&`` in a claim statement shows as written.
"""

from __future__ import annotations

import base64
import html
import json
import math
import numbers
import re
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

from reports.section import FigureData, SectionResult, Table

OPEN_TABLE_ROWS = 8
"""Tables with more rows than this are collapsed into ``<details>`` (title visible)."""
OPEN_TABLE_COLUMNS = 9
"""Tables with more columns than this are collapsed too."""
OPEN_FIGURES = 2
"""Figures shown open per section; the others collapse."""

VERDICTS = ("holds", "fails", "holds-after-correction", "inconclusive")
RESERVED_IDS = frozenset({"summary", "toc", "versions", "probe", "top", "overview", "design"})

_CSS = """
*{box-sizing:border-box}
body{font-family:system-ui,sans-serif;max-width:1360px;margin:.6em auto;padding:0 1em;
color:#222;line-height:1.35}
h1{font-size:1.3em;margin:.1em 0} h2{border-bottom:2px solid #ccc;padding-bottom:.1em;
margin:1.2em 0 .4em;font-size:1.25em} h3{font-size:1em;margin:.8em 0 .3em}
summary h3{display:inline;margin:0} section.table{margin:.3em 0}
.scroll{overflow-x:auto;max-width:100%;margin:.4em 0}
table{border-collapse:collapse;font-size:.85em} td,th{border:1px solid #ccc;
padding:.25em .45em;vertical-align:top;text-align:left;overflow-wrap:break-word}
th{background:#f3f3f3} td.num{text-align:right;white-space:nowrap}
table.wide{font-size:.78em} table.wide td,table.wide th{padding:.2em .3em}
table.claims{width:100%} table.claims td,table.claims th{overflow-wrap:anywhere}
table.claims td.cid{width:12em} table.claims td.stmt{width:26%} table.claims td.kind{width:9em}
table.claims td.cid code{font-size:.95em;background:none}
table.claims td[class^="v-"]{width:9em}
details.evidence pre{max-height:30em;overflow:auto}
tr:target,td:target,li:target{outline:3px solid #2a6ad8;outline-offset:-3px}
.v-holds{background:#d9f2d9}.v-fails{background:#f8d0d0}
.v-holds-after-correction{background:#fff0c0}.v-inconclusive{background:#e4e4e4}
td.diff{outline:2px solid #c05000;outline-offset:-2px} span.diff{background:#ffe0b0}
code,pre{font-size:.85em;background:#f6f6f6;overflow-wrap:anywhere}
pre{padding:.5em;white-space:pre-wrap;max-width:100%;overflow-x:auto}
figure{margin:.4em 0} figcaption{font-size:.85em;color:#444}
img{max-width:100%;height:auto}
.figs{display:grid;grid-template-columns:repeat(auto-fill,minmax(min(100%,600px),1fr));
gap:.4em 1.2em;align-items:start}
details{margin:.25em 0} summary{cursor:pointer} details.table>summary,
details.claims>summary,details.figures>summary{color:#1a4f9c}
.law{font-size:.8em;background:#e8eefc;border-radius:3px;padding:0 .3em;white-space:nowrap}
.kinds{font-size:.8em;color:#333}
a.self{color:inherit;text-decoration:none} a.self:hover{text-decoration:underline}
.meta{color:#444;font-size:.85em;margin:.2em 0} .err{background:#f8d0d0;padding:.4em}
.note{font-size:.9em;color:#333;margin:.3em 0} .nb{white-space:nowrap}
.counts{display:flex;flex-wrap:wrap;gap:0 1.2em}
#summary{display:grid;grid-template-columns:minmax(0,1fr) 330px;gap:0 1.2em}
table.headline{table-layout:fixed} table.headline td.hl{white-space:nowrap;overflow:hidden;
text-overflow:ellipsis} table.headline th:nth-child(1){width:2.2em}
table.headline th:nth-child(3){width:13.2em} table.headline th:nth-child(4){width:11.2em}
table.headline th:nth-child(5){width:12.6em} table.headline td{white-space:nowrap;
overflow:hidden;text-overflow:ellipsis}
#summary>h2{grid-column:1/-1;margin-top:.3em} #summary .lead figure{margin:0 0 .4em}
#summary .lead figcaption{font-size:.8em} #summary p.bottom{margin:.2em 0 .5em}
#summary table{font-size:.8em;width:100%} #summary td,#summary th{padding:.15em .35em}
@media (max-width:1200px){#summary{grid-template-columns:minmax(0,1fr)}
#summary .lead{display:grid;grid-template-columns:1fr 1fr;gap:0 1em}}
.print-only{display:none}
@page{size:A4;margin:12mm}
@media print{body{max-width:none;margin:0;padding:0;font-size:9pt;line-height:1.25}
details:not([open])>:not(summary),details.evidence>:not(summary){display:none}
.print-only{display:block}
#summary{display:block} .figs{display:block} figure{break-inside:avoid}
img{max-height:95mm;width:auto} h2,h3{break-after:avoid} tr{break-inside:avoid}
.scroll{overflow:visible} pre{max-height:none;white-space:pre-wrap}
a{color:inherit;text-decoration:none}}
"""

_JS = """
(function(){
function openTo(){var h=location.hash.slice(1);if(!h)return;
var e=document.getElementById(decodeURIComponent(h));if(!e)return;
for(var p=e.parentElement;p;p=p.parentElement){if(p.tagName==='DETAILS')p.open=true;}
e.scrollIntoView();}
window.addEventListener('hashchange',openTo);
window.addEventListener('DOMContentLoaded',openTo);
})();
"""


def esc(x: Any) -> str:
    """HTML-escape ``str(x)`` (quotes included)."""
    return html.escape(str(x), quote=True)


# ---------------------------------------------------------------- ids and anchors

_ID_BAD = re.compile(r"[^A-Za-z0-9_.-]+")
VALID_ID = re.compile(r"^[A-Za-z][A-Za-z0-9_.:-]*$")
"""The ids this module writes: a letter, then letters, digits, ``_ . : -``."""


def slug(text: Any) -> str:
    """``text`` reduced to id characters (runs of others become ``-``)."""
    s = _ID_BAD.sub("-", str(text)).strip("-")
    return s or "x"


def claim_anchor(claim_id: str, law: str | None = None) -> str:
    """Anchor id of a claim row: ``claim-<id>`` or ``claim-<id>-<law>``."""
    return f"claim-{slug(claim_id)}" + (f"-{slug(law)}" if law else "")


# ---------------------------------------------------------------- numbers and notation


def fmt_float(v: float) -> str:
    """A float as HTML: 5 significant digits, exponents as ``×10<sup>n</sup>``."""
    v = float(v)
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "∞" if v > 0 else "-∞"
    if v == 0:
        return "0"
    s = f"{v:.5g}"
    if "e" in s:
        mant, exp = s.split("e")
        return f'<span class="nb">{mant}×10<sup>{int(exp)}</sup></span>'
    return s


def _is_float(v: Any) -> bool:
    return (isinstance(v, numbers.Real) and not isinstance(v, numbers.Integral)
            and not isinstance(v, bool))


_POW = (r"(?<=[\w)\]}'])(?:\*\*|\^)"
        r"(?P<exp>\{[^{}]*\}|\([^()]*\)|-?\d+(?:\.\d+)?|[A-Za-z]\w*)")
_MUL = r"(?<=[\w)\]])\*(?=[\w(])"
_CODE = r"`(?P<inner>[^`\n]+)`"
_CLAIM = r"(?<![\w.])[A-Za-z_]\w*(?:\.\w+)+(?:\s*[\[(](?:printed|corrected|hybrid|[a-z_]+)[\])])?"
_SCI = r"(?<![\w.])(?P<mant>-?\d+(?:\.\d+)?)[eE](?P<e10>[+-]?\d+)(?![\w.])"
_TOKENS = re.compile(f"(?P<code>{_CODE})|(?P<sci>{_SCI})|(?P<pow>{_POW})|(?P<mul>{_MUL})"
                     f"|(?P<claim>{_CLAIM})")
_NUMERIC = re.compile(r"^\s*[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?\s*%?\s*$")
_QUALIFIED = re.compile(r"^(?P<id>[A-Za-z_]\w*(?:\.\w+)+)(?:\s*[\[(](?P<law>[a-z_]+)[\])])?$")


@dataclass
class _Page:
    """Render state: ids in use, the claim index, figure and table counters."""

    claims: dict[str, list[tuple[str | None, str]]] = field(default_factory=dict)
    ids: set[str] = field(default_factory=lambda: set(RESERVED_IDS))
    row_anchors: list[list[str]] = field(default_factory=list)
    figures: int = 0
    tables: int = 0
    figure_ids: dict[str, tuple[str, int]] = field(default_factory=dict)

    def new_id(self, base: str) -> str:
        cand, n = base, 2
        while cand in self.ids:
            cand, n = f"{base}-{n}", n + 1
        self.ids.add(cand)
        return cand

    def target(self, claim_id: str, law: str | None, context_law: str | None) -> str | None:
        rows = self.claims.get(claim_id)
        if not rows:
            return None
        for want in (law, context_law):
            for row_law, anchor in rows:
                if want and row_law == want:
                    return anchor
        return rows[0][1]


_GREEK = dict(zip(
    "alpha beta gamma delta epsilon zeta eta theta kappa lambda mu nu xi pi rho sigma tau "
    "phi chi psi omega Gamma Delta Theta Lambda Sigma Phi Psi Omega".split(),
    "αβγδεζηθκλμνξπρστφχψωΓΔΘΛΣΦΨΩ", strict=True))
_GREEK_WORD = re.compile(r"(?<![A-Za-z])(" + "|".join(_GREEK)
                         + r")(_?ddot|_?dot|dd|d)?(\d*+)(?![A-Za-z])")
_DOTS = {None: "", "d": "\u0307", "dot": "\u0307", "dd": "\u0308", "ddot": "\u0308",
         "_dot": "\u0307", "_ddot": "\u0308"}
_SUB = re.compile(r"(?<![A-Za-z0-9_\u0370-\u03ff])([A-Za-z\u0370-\u03ff][\u0307\u0308]?)"
                  r"_([A-Za-z0-9\u0370-\u03ff]+[\u0307\u0308]?)")


_NAME = r"(?:" + "|".join(_GREEK) + r"|[A-Za-z])"
_SUB_DOT = re.compile(r"(?<![A-Za-z0-9_])(" + _NAME + r")_([A-Za-z0-9]+)(?:_| )(ddot|dot)"
                      r"(?![A-Za-z0-9])")
_RELATIONS = (("&lt;=", "≤"), ("&gt;=", "≥"), ("!=", "≠"), ("+-", "±"), ("-&gt;", "→"))
"""ASCII relations (escaped) and their symbols."""
_LETTER_DOT = re.compile(r"(?<![A-Za-z0-9_])([A-Za-z])(ddot|dot)(?![A-Za-z0-9_])")


def symbols(fragment: str) -> str:
    """Greek names as letters (``thetad`` dotted), ``k_E`` as k<sub>E</sub>, ``xdot`` as ẋ,
    ``psi_d_dot`` and ``psi_d dot`` as ψ̇<sub>d</sub>: one symbol per quantity (escaped
    text)."""
    def letter(m: re.Match) -> str:
        sub = f"<sub>{m.group(3)}</sub>" if m.group(3) else ""
        return _GREEK[m.group(1)] + _DOTS[m.group(2)] + sub

    def sub_dot(m: re.Match) -> str:
        base = _GREEK.get(m.group(1), m.group(1))
        return f"{base}{_DOTS[m.group(3)]}<sub>{m.group(2)}</sub>"

    for a, b in _RELATIONS:
        fragment = fragment.replace(a, b)
    fragment = _SUB_DOT.sub(sub_dot, fragment)
    fragment = _LETTER_DOT.sub(lambda m: m.group(1) + _DOTS[m.group(2)], fragment)
    greek = _GREEK_WORD.sub(letter, fragment)
    return _SUB.sub(r"\1<sub>\2</sub>", greek)


def text(raw: Any, page: _Page | None = None, *, law: str | None = None,
         self_anchor: str | None = None, sym: bool = False) -> str:
    """Plain text -> HTML: escaped, powers (``x**2``, ``m^2``) and exponents (``1.5e-08``)
    as superscripts, ``a*b`` as ``a·b``, `code`, claim ids as links to their rows.

    ``law`` prefers the claim row of that law when an id exists for several laws;
    ``self_anchor`` (the row the text belongs to) is never linked to itself; ``sym`` also
    applies :func:`symbols` (table headers and titles, not prose, where names are code).
    """
    raw = "" if raw is None else str(raw)
    out: list[str] = []
    pos = 0
    plain = (lambda x: symbols(esc(x))) if sym else esc
    for m in _TOKENS.finditer(raw):
        out.append(plain(raw[pos:m.start()]))
        pos = m.end()
        if m.group("code") is not None:
            out.append(f"<code>{esc(m.group('inner'))}</code>")
        elif m.group("sci") is not None:  # 1.5e-08 -> 1.5×10^-8, digits kept
            out.append(f"<span class=\"nb\">{m.group('mant')}×10"
                       f"<sup>{int(m.group('e10'))}</sup></span>")
        elif m.group("mul") is not None:
            out.append("·")
        elif m.group("pow") is not None:
            exp = m.group("exp")
            if exp[0] in "{(":
                exp = exp[1:-1]
            out.append(f"<sup>{text(exp, sym=sym)}</sup>")
        else:
            out.append(_claim_link(m.group("claim"), page, law, self_anchor))
    out.append(plain(raw[pos:]))
    return "".join(out)


def _claim_link(token: str, page: _Page | None, law: str | None,
                self_anchor: str | None) -> str:
    """A mentioned claim id as a link; a ``(law)``/``[law]`` suffix picks that law's row
    and joins the link only when the claim was checked under that law."""
    q = _QUALIFIED.match(token)
    cid, qlaw = (q.group("id"), q.group("law")) if q else (token, None)
    rows = page.claims.get(cid, []) if page is not None else []
    if qlaw is not None and qlaw not in {row_law for row_law, _ in rows}:
        # not a law of this claim: link the id alone, the rest is ordinary text
        return _claim_link(cid, page, law, self_anchor) + text(token[len(cid):], page)
    anchor = page.target(cid, qlaw, law) if page is not None else None
    if anchor is None or anchor == self_anchor:
        return esc(token)
    return f'<a href="#{anchor}">{esc(token)}</a>'


def value(v: Any, page: _Page | None = None, sym: bool = False) -> str:
    """One table value as HTML (floats by :func:`fmt_float`, text by :func:`text`; ``sym``
    as there)."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return esc(v)
    if _is_float(v):
        shown, f = fmt_float(v), float(v)
        exact = not math.isfinite(f) or float(f"{f:.5g}") == f
        return shown if exact else f'<span title="{esc(repr(f))}">{shown}</span>'
    if isinstance(v, numbers.Integral):
        return esc(int(v))
    if isinstance(v, dict):
        return "; ".join(f"{text(k, sym=sym)}: {value(x, page, sym)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x, page, sym) for x in v) + "]"
    if hasattr(v, "tolist"):  # numpy arrays
        return value(v.tolist(), page, sym)
    return text(v, page, sym=sym)


def _breakable(name: str) -> str:
    """An identifier, escaped, with line-break hints after its dots and underscores."""
    return re.sub(r"([._])", r"\1<wbr>", esc(name))


def _json_block(obj: Any) -> str:
    return esc(json.dumps(obj, indent=1, default=str))


# ---------------------------------------------------------------- pieces


def _as_float(v: Any) -> float | None:
    if isinstance(v, bool):
        return None
    if isinstance(v, numbers.Real):
        return float(v)
    if isinstance(v, str) and _NUMERIC.match(v) and "%" not in v:
        return float(v)
    return None


_RATE = re.compile(r"\b(rate|fraction)\b", re.I)


def rate_columns(t: Table) -> set[int]:
    """Columns whose values are fractions labelled as a rate (shown as percent): a header
    naming a rate or fraction, or, in a table titled a rate, every all-fraction column but
    the first; never a column already in percent."""
    out = set()
    for j, col in enumerate(t.columns):
        if "%" in col:
            continue
        vals = [_as_float(r[j]) for r in t.rows if j < len(r) and r[j] is not None]
        fracs = bool(vals) and all(v is not None and 0.0 <= v <= 1.0 for v in vals)
        if fracs and (_RATE.search(col) or (j > 0 and _RATE.search(t.title))):
            out.add(j)
    return out


def _cell(v: Any, page: _Page, as_rate: bool) -> str:
    f = _as_float(v)
    if as_rate and f is not None:
        return f'<td class="num" title="{esc(v)}">{100 * f:.1f} %</td>'
    if f is not None or (isinstance(v, str) and _NUMERIC.match(v)):
        return f'<td class="num">{value(v, page)}</td>'
    return f"<td>{value(v, page, sym=True)}</td>"


def render_table(t: Table, page: _Page) -> str:
    """One numbered table; more than :data:`OPEN_TABLE_ROWS` rows or a wide one collapses
    (its title stays visible as the summary); rate columns show percent."""
    page.tables += 1
    tid = page.new_id(f"table-{page.tables}")
    rates = rate_columns(t)
    head = "".join(f'<th title="{esc(c)}">{text(c, sym=True)}'
                   f"{' (%)' if j in rates else ''}"
                   "</th>" for j, c in enumerate(t.columns))
    body = "".join("<tr>" + "".join(_cell(v, page, j in rates) for j, v in enumerate(r))
                   + "</tr>" for r in t.rows)
    wide = ' class="wide"' if len(t.columns) > 8 else ""
    table = (f'<div class="scroll"><table{wide}><thead><tr>{head}</tr></thead>'
             f"<tbody>{body}</tbody></table></div>")
    note = f'<p class="note">{text(t.note, page, sym=True)}</p>' if t.note else ""
    title = f"<h3>Table {page.tables}. {text(t.title, page, sym=True)}</h3>"
    if len(t.rows) > OPEN_TABLE_ROWS or len(t.columns) > OPEN_TABLE_COLUMNS:
        return (f'<section class="table" id="{tid}"><details class="table"><summary>{title} '
                f'<span class="meta">({len(t.rows)} rows, {len(t.columns)} columns)</span>'
                f"</summary>{table}{note}</details></section>")
    return f'<section class="table" id="{tid}">{title}{table}{note}</section>'


def alt_text(caption: str, limit: int = 300) -> str:
    """Plain-text alt of a figure: its caption (whitespace collapsed, cut at ``limit``)."""
    s = " ".join(str(caption).split())
    if len(s) > limit:
        s = s[:limit - 1].rsplit(" ", 1)[0] + "…"
    return s or "figure"


def _embed(path: Path, alt: str) -> str:
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    b64 = base64.b64encode(path.read_bytes()).decode()
    return f'<img src="data:{mime};base64,{b64}" alt="{esc(alt)}">'


def short_caption(caption: str, limit: int = 110) -> str:
    """The first clause of a caption (up to ``;`` or a sentence end), at most
    ``limit`` characters."""
    s = re.split(r"; |\. ", " ".join(caption.split()), maxsplit=1)[0].rstrip(".")
    return s if len(s) <= limit else s[:limit - 1].rsplit(" ", 1)[0] + " …"


def _sentence(s: str) -> str:
    return s if s.endswith(("…", ".")) else s + "."


def render_figure(key: str, f: FigureData, figure_files: dict[str, Path], page: _Page,
                  short: bool = False) -> str:
    """One numbered figure (``figure-<n>``); ``short`` cuts the caption to its first
    sentence (the lead figures of the summary; the alt text keeps the whole caption)."""
    page.figures += 1
    n = page.figures
    fid = page.new_id(f"figure-{n}")
    page.figure_ids[f"{key}/{f.name}"] = (fid, n)
    path = figure_files.get(f"{key}/{f.name}")
    shown = short_caption(f.caption) if short else f.caption
    cap = text(shown, page, sym=True)
    if path is None or not Path(path).is_file():
        return (f'<figure id="{fid}"><p class="err">Figure {n} could not be drawn '
                f"(see figure_failures in results.json).</p><figcaption><b>Figure {n}."
                f"</b> {cap}</figcaption></figure>")
    alt = alt_text(f"Figure {n}: {f.caption}")
    where = "" if short else f" (<code>figures/{esc(Path(path).name)}</code>)"
    return (f'<figure id="{fid}">{_embed(Path(path), alt)}<figcaption><b>Figure {n}.'
            f"</b> {cap}{where}</figcaption></figure>")


def render_figures(section: SectionResult, figure_files: dict[str, Path], page: _Page) -> str:
    """The section's figures in a grid; one already shown (a lead figure of the summary)
    is a link to it; past :data:`OPEN_FIGURES` figures the rest collapse."""
    shown, more = [], []
    for f in section.figures:
        placed = page.figure_ids.get(f"{section.key}/{f.name}")
        if placed is not None:
            fid, n = placed
            shown.append(f'<p class="note">See <a href="#{fid}">Figure {n}</a> in the summary: '
                         f"{text(_sentence(short_caption(f.caption)), page, sym=True)}</p>")
            continue
        html_f = render_figure(section.key, f, figure_files, page)
        (shown if len(shown) < OPEN_FIGURES else more).append(html_f)
    out = [p for p in shown if p.startswith("<p")]
    figs = [p for p in shown if not p.startswith("<p")]
    if figs:
        out.append(f'<div class="figs">{"".join(figs)}</div>')
    if more:
        out.append(f'<details class="figures"><summary>{len(more)} more figure'
                   f'{"s" if len(more) > 1 else ""}</summary><div class="figs">'
                   f'{"".join(more)}</div></details>')
    return "".join(out)


# ---------------------------------------------------------------- checks


class _Collector(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: list[str] = []
        self.hrefs: list[str] = []
        self.imgs: list[dict[str, str | None]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if a.get("id") is not None:
            self.ids.append(a["id"] or "")
        if tag == "a" and a.get("href", "").startswith("#"):
            self.hrefs.append(a["href"] or "")
        if tag == "img":
            self.imgs.append(a)


_FILE_NAME = re.compile(r"^[\w.-]+\.(png|gif|jpe?g|svg)$", re.I)


def page_problems(page_html: str) -> list[str]:
    """What is wrong with a rendered page: broken ``#`` links, duplicate/invalid ids, alts.

    An empty list means every internal link resolves to an element id, ids are unique and
    valid, and every image has an ``alt`` text that is not a file name.
    """
    p = _Collector()
    p.feed(page_html)
    problems = []
    seen: set[str] = set()
    for i in p.ids:
        if i in seen:
            problems.append(f"duplicate id {i!r}")
        seen.add(i)
        if not i or any(ch.isspace() for ch in i):
            problems.append(f"invalid id {i!r}")
    for h in p.hrefs:
        if h[1:] not in seen:
            problems.append(f"link {h!r} resolves to no id")
    for a in p.imgs:
        alt = (a.get("alt") or "").strip()
        if not alt or _FILE_NAME.match(alt):
            problems.append(f"image without a real alt text (alt={alt!r})")
    return problems

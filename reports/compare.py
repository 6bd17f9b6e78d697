"""Two designs side by side (``python -m analysis report --compare OTHER.toml``).

The other side may also be a ``results.json`` written elsewhere (another machine, another
checkout: ``--compare OTHER/results.json``, :func:`load_results`): its claim records are
compared as they are, nothing is recomputed for it.

The report's sections are computed for both configurations (same ``--quick`` and
``--only``); :func:`compare` pairs their claim records by ``(id, law)`` and lists, for every
statement, both verdicts and its key numbers (the scalar entries of ``numbers``), marking
what differs; :func:`render` writes ``compare.html`` (self-contained, differences
highlighted, unchanged statements collapsed) and the JSON document lists the differences.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from analysis.claims.registry import ClaimResult
from analysis.config import Config, validate
from reports import fingerprint as F
from reports import summary as S
from reports.html import _CSS, _JS, _Page, claim_anchor, esc, page_problems, slug, text, value
from reports.section import SectionResult

KEY_NUMBERS = 6
"""Key numbers shown per statement: those that differ first, then the first others."""
ECHOES = ("gains.", "tolerances.", "params.")
"""``numbers`` entries that echo the configuration (already listed under the configuration
differences): not key numbers."""
REL_TOL = 1e-9
"""Two numbers differ when their relative difference exceeds this."""


def flatten(d: Any, prefix: str = "", depth: int = 2) -> dict[str, Any]:
    """Scalar entries of a nested mapping as ``{"a.b": value}`` (``depth`` levels)."""
    out: dict[str, Any] = {}
    if not isinstance(d, dict):
        return out
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and depth > 1:
            out.update(flatten(v, key + ".", depth - 1))
        elif isinstance(v, (bool, int, float, str)) or v is None:
            if not (isinstance(v, str) and len(v) > 80):
                out[key] = v
    return out


def differ(a: Any, b: Any) -> bool:
    """Whether two key values differ (numbers by :data:`REL_TOL`, NaN equal to NaN)."""
    num = (int, float)
    if isinstance(a, num) and isinstance(b, num) and not isinstance(a, bool) \
            and not isinstance(b, bool):
        fa, fb = float(a), float(b)
        if math.isnan(fa) or math.isnan(fb):
            return math.isnan(fa) != math.isnan(fb)
        return abs(fa - fb) > REL_TOL * max(abs(fa), abs(fb), 1e-300)
    return a != b


def _key_numbers(c: ClaimResult | None) -> dict[str, Any]:
    if c is None:
        return {}
    return {k: v for k, v in flatten(c.numbers).items() if not k.startswith(ECHOES)}


def _index(sections: list[SectionResult]) -> dict[tuple[str, str | None], ClaimResult]:
    return {(c.id, c.law): c for c in S.statements(S.all_claims(sections))}


def config_differences(a: Config, b: Config) -> list[dict[str, Any]]:
    """Entries of the two effective configurations that differ."""
    fa, fb = flatten(a.to_document(), depth=3), flatten(b.to_document(), depth=3)
    return [{"key": k, "a": fa.get(k), "b": fb.get(k)}
            for k in dict.fromkeys([*fa, *fb]) if differ(fa.get(k), fb.get(k))]


TUNED = "tuned"
"""``--compare tuned``: the other design is this config with the tuned gains of
``sweep.tuned_hybrid`` (computed in this run, so the sweep section must be computed)."""


def tuned_config(config: Config, sections: list[SectionResult]) -> Config:
    """``config`` with the gains tuned by the sweep section (``sweep.tuned_hybrid``)."""
    c = S.find(S.all_claims(sections), "sweep.tuned_hybrid")
    gains = S.num(c, "tuned_gains")
    if not isinstance(gains, dict) or not gains:
        raise ValueError("--compare tuned: no tuned gains (the sweep section computes them: "
                         "include 'sweep' in --only)")
    doc = config.to_document()
    doc["gains"] = {**doc["gains"], **{k: float(v) for k, v in gains.items()
                                       if k in doc["gains"]}}
    doc["title"] = "tuned gains (sweep.tuned_hybrid)"
    return validate(doc, source="tuned gains")


@dataclass
class OtherResults:
    """A ``results.json`` from elsewhere: its path and document (:func:`load_results`)."""

    path: Path
    doc: dict[str, Any]

    def sections(self) -> list[SectionResult]:
        """One section per section key of its claim records (claims only)."""
        out: dict[str, SectionResult] = {}
        for c in self.doc["claims"]:
            rec = ClaimResult(**c)
            out.setdefault(rec.section, SectionResult(key=rec.section, title=rec.section))
            out[rec.section].claims.append(rec)
        return list(out.values())

    def config(self) -> Config | None:
        """Its configuration (``None`` when it does not validate here)."""
        try:
            return validate(self.doc.get("config") or {}, source=str(self.path))
        except ValueError:
            return None

    @property
    def label(self) -> str:
        return f"{self.path.parent.name or '.'}/{self.path.name}"


def load_results(path: str | Path) -> OtherResults:
    """Read a ``results.json`` for ``--compare``; ``ValueError`` naming the file if it is not
    one (missing, not JSON, or without claim records)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"--compare: cannot read {p} as a results.json ({exc})") from exc
    if not isinstance(doc, dict) or not isinstance(doc.get("claims"), list):
        raise ValueError(f"--compare: {p} is not a results.json of python -m analysis report "
                         "(no 'claims' list)")
    try:
        OtherResults(p, doc).sections()
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--compare: {p}: a claim record does not read back ({exc})") from exc
    return OtherResults(p, doc)


def label(config: Config, fallback: str) -> str:
    name = Path(config.source).name if config.source and config.source != "<dict>" else ""
    return name or fallback


def compare(a: list[SectionResult], b: list[SectionResult], config_a: Config | None = None,
            config_b: Config | None = None, labels: tuple[str, str] = ("A", "B")
            ) -> dict[str, Any]:
    """Both designs' verdicts and key numbers per statement, and the differences."""
    ia, ib = _index(a), _index(b)
    rows = []
    for key in dict.fromkeys([*ia, *ib]):
        ca, cb = ia.get(key), ib.get(key)
        na = _key_numbers(ca)
        nb = _key_numbers(cb)
        changed = [k for k in dict.fromkeys([*na, *nb]) if differ(na.get(k), nb.get(k))]
        shown = (changed + [k for k in na if k not in changed])[:KEY_NUMBERS]
        va, vb = (ca.verdict if ca else None), (cb.verdict if cb else None)
        rows.append({"id": key[0], "law": key[1], "statement": (ca or cb).statement,
                     "verdict_a": va, "verdict_b": vb, "verdict_differs": va != vb,
                     "numbers_differ": changed,
                     "numbers_a": {k: na.get(k) for k in shown},
                     "numbers_b": {k: nb.get(k) for k in shown}})
    diffs = [{"id": r["id"], "law": r["law"], "verdict_a": r["verdict_a"],
              "verdict_b": r["verdict_b"], "numbers": r["numbers_differ"]}
             for r in rows if r["verdict_differs"] or r["numbers_differ"]]
    return {
        "labels": list(labels),
        "config_differences": (config_differences(config_a, config_b)
                               if config_a is not None and config_b is not None else []),
        "bottom_line": {"a": S.bottom_line(S.all_claims(a)), "b": S.bottom_line(S.all_claims(b))},
        "fingerprints": {side: F.fingerprint([c.to_json() for c in S.all_claims(x)])["digest"]
                         for side, x in (("a", a), ("b", b))},
        "counts": {"statements": len(rows),
                   "verdict_changes": sum(r["verdict_differs"] for r in rows),
                   "number_changes_only": sum(bool(r["numbers_differ"]) and not
                                              r["verdict_differs"] for r in rows),
                   "same": sum(not (r["verdict_differs"] or r["numbers_differ"])
                               for r in rows)},
        "differences": diffs,
        "rows": rows,
    }


# ---------------------------------------------------------------- HTML


def _verdict(v: str | None, changed: bool) -> str:
    cls = f"v-{slug(v)}" if v else ""
    mark = " diff" if changed else ""
    return f'<td class="{cls}{mark}"><b>{esc(v or "not computed")}</b></td>'


def _numbers(nums: dict[str, Any], changed: list[str]) -> str:
    items = [f'<span class="{"diff" if k in changed else ""}">{text(k, sym=True)} = '
             f"{value(v)}</span>" for k, v in nums.items()]
    return "<td>" + "<br>".join(items) + "</td>"


def _rows(rows: list[dict[str, Any]], page: _Page) -> str:
    out = []
    for r in rows:
        rid = page.new_id("cmp-" + claim_anchor(r["id"], r["law"]))
        law = f' <span class="law">{esc(r["law"])}</span>' if r["law"] else ""
        cid = f'<code>{esc(r["id"])}</code>'
        if r["verdict_a"] is not None:  # its row in this design's report
            cid = f'<a href="index.html#{claim_anchor(r["id"], r["law"])}">{cid}</a>'
        out.append(f'<tr id="{rid}"><td>{cid}{law}</td><td>'
                   f'{text(r["statement"], sym=True)}</td>'
                   + _verdict(r["verdict_a"], r["verdict_differs"])
                   + _verdict(r["verdict_b"], r["verdict_differs"])
                   + _numbers(r["numbers_a"], r["numbers_differ"])
                   + _numbers(r["numbers_b"], r["numbers_differ"]) + "</tr>")
    return "".join(out)


def render(doc: dict[str, Any], title: str = "Design comparison") -> str:
    """``compare.html``: configuration differences, both bottom lines, the statements whose
    verdict or numbers differ (highlighted), the unchanged ones collapsed."""
    page = _Page()
    la, lb = (esc(x) for x in doc["labels"])
    cfg = "".join(f"<tr><td>{text(d['key'], sym=True)}</td><td class='diff'>{value(d['a'])}"
                  f"</td><td class='diff'>{value(d['b'])}</td></tr>"
                  for d in doc["config_differences"])
    cfg_html = (f"<div class='scroll'><table><thead><tr><th>setting</th><th>{la}</th><th>{lb}"
                f"</th></tr></thead><tbody>{cfg}</tbody></table></div>" if cfg
                else "<p>The two configurations are the same.</p>")
    bl = doc["bottom_line"]
    bottom = (f"<div class='scroll'><table><thead><tr><th>{la}</th><th>{lb}</th></tr></thead>"
              f"<tbody><tr><td>{text(' '.join(bl['a']), sym=True)}</td><td>"
              f"{text(' '.join(bl['b']), sym=True)}</td></tr></tbody></table></div>")
    head = (f"<thead><tr><th>claim</th><th>statement</th><th>verdict {la}</th><th>verdict {lb}"
            f"</th><th>key numbers {la}</th><th>key numbers {lb}</th></tr></thead>")
    changed = [r for r in doc["rows"] if r["verdict_differs"] or r["numbers_differ"]]
    same = [r for r in doc["rows"] if r not in changed]
    k = doc["counts"]
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{esc(title)}</title><style>{_CSS}</style><script>{_JS}</script></head><body>"
        f"<header><h1 id='top'>{esc(title)}: {la} against {lb}</h1>"
        f"<p class='meta'>{k['statements']} statements (once per law): {k['verdict_changes']} "
        f"change verdict, {k['number_changes_only']} change only numbers, {k['same']} "
        f"{'is' if k['same'] == 1 else 'are'} the same. Highlighted cells differ. "
        "Main report: <a href='index.html'>index.html</a>.</p></header>",
        f"<section id='summary'><h2>Bottom line of each design</h2>{bottom}</section>",
        f"<section><h2 id='config'>Configuration differences</h2>{cfg_html}</section>",
        "<section><h2 id='differences'>Statements that differ</h2>"
        + (f"<div class='scroll'><table class='claims'>{head}<tbody>{_rows(changed, page)}"
           "</tbody></table></div>" if changed else "<p>None.</p>") + "</section>",
    ]
    if same:
        parts.append(f"<section><h2 id='same'>Unchanged statements</h2><details><summary>"
                     f"{len(same)} statement{'s' if len(same) > 1 else ''} with the same "
                     "verdict and numbers</summary>"
                     f"<div class='scroll'><table class='claims'>{head}<tbody>"
                     f"{_rows(same, page)}</tbody></table></div></details></section>")
    parts.append("</body></html>")
    return "".join(parts)


def write(outdir: Path, doc: dict[str, Any]) -> Path:
    """Write ``compare.html`` into ``outdir``; returns its path (raises on a broken page)."""
    html_page = render(doc)
    problems = page_problems(html_page)
    if problems:
        raise ValueError(f"compare.html: {problems[:5]}")
    path = outdir / "compare.html"
    path.write_text(html_page)
    return path

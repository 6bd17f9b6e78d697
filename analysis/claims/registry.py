"""The claim registry: every statement of the paper that the suite checks.

A :class:`Claim` is a record (id, the paper's equation numbers, the statement
in words, the section of the report it belongs to, and the check that decides
it).  Running a check returns a :class:`ClaimResult` with a verdict from
:data:`VERDICTS`, the numbers behind it, a witness and the command that
reproduces it.  Later analyses add their claims with :func:`register`.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from analysis.claims import defects
from analysis.config.io import to_jsonable

if TYPE_CHECKING:
    from analysis.config import Config

Verdict = Literal["holds", "fails", "holds-after-correction", "inconclusive"]
VERDICTS: tuple[str, ...] = ("holds", "fails", "holds-after-correction", "inconclusive")

EVIDENCE_KINDS: tuple[str, ...] = ("symbolic", "certificate", "counterexample", "sampled",
                                   "simulated", "fit")
"""What a verdict rests on.

``symbolic``: an exact identity or sign by factorisation (sympy, no heuristic simplify);
``certificate``: an SOS or interval certificate with its own rigorous verification;
``counterexample``: a state, run or orbit where the claim fails (re-evaluated in high
precision where it is a state); ``sampled``: held at every one of N samples of a stated
box (never a proof); ``simulated``: runs at stated tolerances; ``fit``: a fitted law with
its residual.
"""

SEVERITIES = defects.SEVERITIES
"""How much a ``fails`` matters: the strongest severity among its root defects
(:mod:`analysis.claims.defects`), each decided from its computed effect -- it changes the
simulated/derived motion; it leaves the motion but a conclusion the paper draws depends on
it; or neither (a typo/convention with no effect)."""

KINDS: tuple[str, ...] = ("paper-claim", "suite-check", "suite-design")
"""What a record is about: ``paper-claim`` (a statement the paper makes, in an equation or in
words), ``suite-check`` (a check of the suite's own model or code: energy conservation of the
derived model, identities of the corrected law, consistency of its computations) or
``suite-design`` (a design the suite proposes: the LQR catch, the critically damped gains with
the catch, the tuned hybrid).  Declared once, with the claim's registration
(:func:`register`); the summary's verdict counts are of paper claims."""

CORRECTION_KINDS: tuple[str, ...] = ("typo", "sign", "missing term", "law change", "gain change",
                                     "added controller", "different Lyapunov function",
                                     "substituted equation", "restricted claim", "tuned gains")
"""What a correction needed (see :func:`correction_verdict` for which ones are local).

``typo`` (also a typo-level change of a weight or sign in a printed Lyapunov function),
``sign``, ``missing term``, ``law change`` (the suite's corrected law: the printed law with
its signs and missing terms corrected from the derived model), ``gain change`` (a gain value
meeting a requirement the paper itself states, e.g. the critical damping of Section 3);
``added controller`` (a controller the paper does not contain, e.g. the LQR catch),
``different Lyapunov function`` (beyond a typo-level change), ``substituted equation``,
``restricted claim`` (a narrower scope than stated), ``tuned gains`` (gains the paper does
not state a requirement for)."""

LOCAL_CORRECTIONS: tuple[str, ...] = ("typo", "sign", "missing term", "law change", "gain change")
"""The corrections of a printed step after which the paper's own argument or design stands."""


def correction_verdict(kind: str) -> str:
    """The verdict of a paper claim that holds only after a correction of ``kind``.

    ``holds-after-correction`` where the paper's own argument or design stands after a local
    correction of a printed step (:data:`LOCAL_CORRECTIONS`); ``fails`` where the claim needs
    something the paper does not contain (an added controller, another Lyapunov function, a
    substituted equation, a narrower scope, tuned gains): then the record carries a
    ``remedy`` (what the suite found that works, linked to its record).
    """
    if kind not in CORRECTION_KINDS:
        raise ValueError(f"correction kind must be one of {CORRECTION_KINDS}, got {kind!r}")
    return "holds-after-correction" if kind in LOCAL_CORRECTIONS else "fails"


REMEDY_RECORDS: dict[str, str] = {
    "added controller": "roa.hybrid.critically_damped",
    "tuned gains": "sweep.tuned_hybrid",
}
"""Correction kind -> the record of the suite's design that works, when the correction does
not name one itself (``correction["record"]``)."""


@dataclass
class ClaimResult:
    """Outcome of one claim's check (compare :class:`scipy.optimize.OptimizeResult`).

    Attributes
    ----------
    id : str
        Claim identifier, e.g. ``"audit.eq16"``.
    equations : list of str
        The paper's equation numbers.
    statement : str
        What the paper states, in words.
    verdict : str
        One of :data:`VERDICTS`.
    summary : str
        One line: why the verdict.
    numbers : dict
        Residuals, tolerances, sample counts...
    witness : dict or None
        A concrete state/input where printed and derived differ, with both values.
    differing_terms : list of dict
        Terms that differ, where they can be isolated.
    notes : list of str
    reproduce : str
        Shell command that reproduces this result.
    law : str or None
        Controller law the claim was checked under (later issues).
    section : str
        Report section key.
    evidence : list of str
        Kinds of evidence (:data:`EVIDENCE_KINDS`) the verdict rests on.
    severity : str or None
        On a ``fails``: one of :data:`SEVERITIES`, decided from computed effects.
    correction : dict or None
        On a ``holds-after-correction``: ``{"kind": one of CORRECTION_KINDS, "text": ...}``
        (a paper claim's: one of :data:`LOCAL_CORRECTIONS`; optionally ``"record"``).
    kind : str
        One of :data:`KINDS` (stamped from the registration).
    remedy : dict or None
        On a ``fails`` that holds only with something the paper does not contain
        (:func:`correction_verdict`): ``{"kind": ..., "text": ..., "record": <id of the
        record of what works>}``.
    defects : list of str
        The ids of the paper's root defects the record follows from
        (:mod:`analysis.claims.defects`; on every paper claim's ``fails``).
    high_precision : dict or None
        A counterexample state's quantity re-evaluated in high precision:
        ``{"value": str, "digits": int, "double": float, "sign_survives": bool}``.
    """

    id: str
    equations: list[str]
    statement: str
    verdict: str
    summary: str = ""
    numbers: dict[str, Any] = field(default_factory=dict)
    witness: dict[str, Any] | None = None
    differing_terms: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    reproduce: str = ""
    law: str | None = None
    section: str = "audit"
    evidence: list[str] = field(default_factory=list)
    severity: str | None = None
    correction: dict[str, str] | None = None
    high_precision: dict[str, Any] | None = None
    kind: str = "paper-claim"
    remedy: dict[str, str] | None = None
    defects: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict: must be one of {VERDICTS}, got {self.verdict!r}")
        bad = [e for e in self.evidence if e not in EVIDENCE_KINDS]
        if bad:
            raise ValueError(f"{self.id}: evidence {bad} not in {EVIDENCE_KINDS}")
        if self.severity is not None and self.severity not in SEVERITIES:
            raise ValueError(f"{self.id}: severity must be one of {SEVERITIES}, got "
                             f"{self.severity!r}")
        if self.correction is not None and self.correction.get("kind") not in CORRECTION_KINDS:
            raise ValueError(f"{self.id}: correction kind must be one of {CORRECTION_KINDS}, "
                             f"got {self.correction!r}")
        if self.kind not in KINDS:
            raise ValueError(f"{self.id}: kind must be one of {KINDS}, got {self.kind!r}")
        apply_rules(self)

    def problems(self) -> list[str]:
        """What this record lacks to be complete (empty when complete).

        Every record names its evidence; every ``fails`` carries a severity; every
        ``holds-after-correction`` says what was corrected; severity and correction appear
        only with those verdicts; a paper claim's ``holds-after-correction`` needs a local
        correction (:func:`correction_verdict`); a remedy appears only on a ``fails``; a
        paper claim's ``fails`` names the root defect(s) it follows from; a
        ``counterexample`` state witness on a ``fails`` carries its high-precision
        re-evaluation where ``high_precision`` applies.
        """
        v, c, paper = self.verdict, self.correction, self.kind == "paper-claim"
        non_local = (paper and v == "holds-after-correction" and c
                     and correction_verdict(c.get("kind", "")) != v)
        hp_lost = self.high_precision is not None and not self.high_precision.get(
            "sign_survives", True)
        rules = ((not self.evidence, "no evidence kind"),
                 (v == "fails" and self.severity is None, "fails without severity"),
                 (v != "fails" and self.severity is not None, f"severity on a {v}"),
                 (v == "holds-after-correction" and not c,
                  "holds-after-correction without correction"),
                 (v != "holds-after-correction" and c, f"correction on a {v}"),
                 (non_local, f"holds-after-correction on a non-local correction "
                             f"({(c or {}).get('kind')})"),
                 (self.remedy and v != "fails", f"remedy on a {v}"),
                 (paper and v == "fails" and not self.defects, "fails without a root defect"),
                 (hp_lost and v == "fails",
                  "fails on a counterexample whose sign did not survive high precision"))
        return [msg for bad, msg in rules if bad]

    def to_json(self) -> dict[str, Any]:
        """The record as JSON, settled (:func:`settle`: its registered kind, the correction
        rule, its defects) on a copy."""
        c = REGISTRY.get(self.id)
        return to_jsonable(asdict(settle(copy.deepcopy(self), c.kind if c else None)))


@dataclass
class Session:
    """What one run shares between claims, passed explicitly (never stored on the config).

    A :class:`~analysis.config.Config` is a pure value; the claim results a report has
    already computed and the studies several claims reuse live here, for one config and
    one mode.  A claim checked without a session gets a fresh one, so its result never
    depends on what ran before.

    Attributes
    ----------
    config : Config
    quick : bool
    results : dict
        Claim id -> its :class:`ClaimResult` (computed in this session or shared into it).
    memo : dict
        Study results keyed by the claim module's own keys (:meth:`memoised`).
    """

    config: Config
    quick: bool = False
    results: dict[str, ClaimResult] = field(default_factory=dict)
    memo: dict[Any, Any] = field(default_factory=dict)

    def share(self, records: Iterable[ClaimResult]) -> None:
        """Make computed records available to the claims that rest on them (a record whose
        law is neither absent nor part of its id is judged per law and is not shared)."""
        for c in records:
            if c.law is None or c.law in c.id.split("."):
                self.results[c.id] = c

    def memoised(self, key: Any, compute: Callable[[], Any]) -> Any:
        """``compute()`` once per session and ``key``."""
        if key not in self.memo:
            self.memo[key] = compute()
        return self.memo[key]


@dataclass(frozen=True)
class Claim:
    """A registered claim: metadata plus the function that decides it.

    ``run`` takes the :class:`Session`; :meth:`check` is the one way to call it.
    """

    id: str
    equations: tuple[str, ...]
    statement: str
    section: str
    run: Callable[[Session], ClaimResult]
    kind: str = "paper-claim"

    def check(self, config: Config, *, quick: bool = False,
              session: Session | None = None) -> ClaimResult:
        """The claim's record for ``config`` (``session``: the run's shared results), settled
        (:func:`settle`: its kind, the correction rule, its root defects)."""
        return settle(self.run(session if session is not None else Session(config, quick)),
                      self.kind)


def settle(r: ClaimResult, kind: str | None = None) -> ClaimResult:
    """Stamp the registered ``kind`` on a record and apply :func:`apply_rules` (in place;
    idempotent)."""
    if kind is not None:
        r.kind = kind
    return apply_rules(r)


def apply_rules(r: ClaimResult) -> ClaimResult:
    """The correction rule and the root defects, applied to a record (in place; idempotent;
    every record gets it at construction).

    A paper claim's ``holds-after-correction`` whose correction is not local
    (:func:`correction_verdict`) becomes a ``fails`` whose ``remedy`` is that correction
    (linked to the record of what works); a suite design keeps its verdict (it is the
    suite's design; its correction says how it departs from the paper's).  A ``fails`` or
    ``holds-after-correction`` gets the root defects its id maps to
    (:func:`analysis.claims.defects.defects_of`).
    """
    if r.kind == "paper-claim" and r.verdict == "holds-after-correction" and r.correction:
        ck = r.correction.get("kind", "")
        if correction_verdict(ck) == "fails":
            r.remedy = {"kind": ck, "text": r.correction.get("text", ""),
                        "record": r.correction.get("record") or REMEDY_RECORDS.get(ck, "")}
            r.verdict, r.correction = "fails", None
            r.summary = (f"fails as the paper states it; holds only with what the paper does "
                         f"not contain ({ck}; see the remedy): {r.summary}")
            if r.severity is None:
                r.severity = "changes-a-conclusion"
    if r.verdict in ("fails", "holds-after-correction") and not r.defects:
        r.defects = defects.defects_of(r.id, r.kind == "paper-claim" and r.verdict == "fails")
    return r


def contradictions(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Statements decided two ways among JSON ``records`` (``results.json``'s ``claims``).

    Two rules, over whatever records are given: a record that restates others
    (``numbers["restates"]``: the same equation and quantity) must have the verdict of every
    one of them present; records that share a witness and their equations must have one
    verdict.  Returns one ``{"rule", "verdicts"}`` per conflict (empty: none)."""
    recs = list(records)
    by_id: dict[str, list[dict[str, Any]]] = {}
    for r in recs:
        by_id.setdefault(r["id"], []).append(r)
    out = []
    for r in recs:
        restated = (r.get("numbers") or {}).get("restates") or []
        named = [o for i in restated for o in by_id.get(i, [])]
        verdicts = {f"{o['id']} [{o.get('law')}]": o["verdict"] for o in [r, *named]}
        if named and len(set(verdicts.values())) > 1:
            out.append({"rule": "restates", "verdicts": verdicts})
    shared: dict[tuple, dict[str, str]] = {}
    for r in recs:
        if r.get("witness"):
            key = (json.dumps(r["witness"], sort_keys=True, default=str),
                   tuple(r.get("equations") or ()))
            shared.setdefault(key, {})[f"{r['id']} [{r.get('law')}]"] = r["verdict"]
    out += [{"rule": "shared witness", "verdicts": v} for v in shared.values()
            if len(set(v.values())) > 1]
    return out


REGISTRY: dict[str, Claim] = {}


def registered_kind(id: str) -> str:
    """The kind ``id`` is registered with (``paper-claim`` if it is not registered)."""
    c = REGISTRY.get(id)
    return c.kind if c is not None else "paper-claim"


def register(id: str, equations: tuple[str, ...], statement: str, section: str, *,
             kind: str = "paper-claim"):
    """Decorator adding a check function ``fn(session)`` to the registry under ``id``.

    The function takes the :class:`Session` (its ``config`` and ``quick``, and the results
    other claims share) and returns the record; ``kind`` (one of :data:`KINDS`) says whether
    the claim is the paper's or the suite's.  This is the one way to register a claim.
    """
    if kind not in KINDS:
        raise ValueError(f"{id}: kind must be one of {KINDS}, got {kind!r}")

    def deco(fn: Callable[..., ClaimResult]) -> Callable[..., ClaimResult]:
        if id in REGISTRY:
            raise ValueError(f"claim id {id!r} registered twice")
        REGISTRY[id] = Claim(id, tuple(equations), statement, section, fn, kind)
        return fn

    return deco


def record(id: str, **fields: Any) -> ClaimResult:
    """The :class:`ClaimResult` of registered claim ``id``: its equations, statement and
    section stamped from the registration, the rest (verdict, evidence, numbers, witness,
    summary, reproduce...) from ``fields``."""
    c = REGISTRY[id]
    return ClaimResult(id=id, equations=list(c.equations), statement=c.statement,
                       section=c.section, kind=c.kind, **fields)


def claims(section: str | None = None) -> list[Claim]:
    """Registered claims, optionally of one report section, in registration order."""
    return [c for c in REGISTRY.values() if section is None or c.section == section]

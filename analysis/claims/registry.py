"""The claim registry: every statement of the paper that the suite checks.

A :class:`Claim` is a record (id, the paper's equation numbers, the statement
in words, the section of the report it belongs to, and the check that decides
it).  Running a check returns a :class:`ClaimResult` with a verdict from
:data:`VERDICTS`, the numbers behind it, a witness and the command that
reproduces it.  Later analyses add their claims with :func:`register`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Literal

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

SEVERITIES: tuple[str, ...] = ("changes-the-motion", "changes-a-conclusion", "cosmetic")
"""How much a ``fails`` matters, decided from computed effects: the error changes the
simulated/derived motion; it leaves the motion but breaks an argument or result the
paper builds on it; or it is a typo/convention with no effect."""

CORRECTION_KINDS: tuple[str, ...] = ("typo", "law change", "gain change", "restricted claim",
                                     "different Lyapunov function")
"""What a ``holds-after-correction`` needed."""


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
        On a ``holds-after-correction``: ``{"kind": one of CORRECTION_KINDS, "text": ...}``.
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

    def problems(self) -> list[str]:
        """What this record lacks to be complete (empty when complete).

        Every record names its evidence; every ``fails`` carries a severity; every
        ``holds-after-correction`` says what was corrected; severity and correction appear
        only with those verdicts; a ``counterexample`` state witness on a ``fails`` carries
        its high-precision re-evaluation where ``high_precision`` applies.
        """
        out = []
        if not self.evidence:
            out.append("no evidence kind")
        if self.verdict == "fails" and self.severity is None:
            out.append("fails without severity")
        if self.verdict != "fails" and self.severity is not None:
            out.append(f"severity on a {self.verdict}")
        if self.verdict == "holds-after-correction" and not self.correction:
            out.append("holds-after-correction without correction")
        if self.verdict != "holds-after-correction" and self.correction:
            out.append(f"correction on a {self.verdict}")
        if self.high_precision is not None and not self.high_precision.get("sign_survives", True) \
                and self.verdict == "fails":
            out.append("fails on a counterexample whose sign did not survive high precision")
        return out

    def to_json(self) -> dict[str, Any]:
        return to_jsonable(asdict(self))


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

    def check(self, config: Config, *, quick: bool = False,
              session: Session | None = None) -> ClaimResult:
        """The claim's record for ``config`` (``session``: the run's shared results)."""
        return self.run(session if session is not None else Session(config, quick))


REGISTRY: dict[str, Claim] = {}


def register(id: str, equations: tuple[str, ...], statement: str, section: str, *,
             session: bool = False):
    """Decorator adding a check function to the registry under ``id``.

    The function is ``fn(config, *, quick=False)``, or ``fn(session)`` with ``session``.
    """

    def deco(fn: Callable[..., ClaimResult]) -> Callable[..., ClaimResult]:
        if id in REGISTRY:
            raise ValueError(f"claim id {id!r} registered twice")
        run = fn if session else (lambda s: fn(s.config, quick=s.quick))
        REGISTRY[id] = Claim(id, tuple(equations), statement, section, run)
        return fn

    return deco


def record(id: str, **fields: Any) -> ClaimResult:
    """The :class:`ClaimResult` of registered claim ``id``: its equations, statement and
    section stamped from the registration, the rest (verdict, evidence, numbers, witness,
    summary, reproduce...) from ``fields``."""
    c = REGISTRY[id]
    return ClaimResult(id=id, equations=list(c.equations), statement=c.statement,
                       section=c.section, **fields)


def claims(section: str | None = None) -> list[Claim]:
    """Registered claims, optionally of one report section, in registration order."""
    return [c for c in REGISTRY.values() if section is None or c.section == section]

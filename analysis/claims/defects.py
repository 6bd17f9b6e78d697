"""The paper's root defects: each distinct error counted once, whatever records it breaks.

A :class:`Defect` is a row of :data:`DEFECTS`; :data:`RECORD_DEFECTS` maps record id
patterns to the defects a record follows from, whatever its verdict.  A defect's severity is
decided by one rule (:func:`severity_rule`) from its effect (:func:`effect`), read from the
records :func:`motion_sources` names (so a section command run alone computes those and gets
the report's severities: :func:`analysis.claims.severity.settle`); a record's severity is
the strongest among its defects' (:func:`record_severity`); :func:`assess` applies both.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the registry imports this module (its SEVERITIES, defects_of)
    from analysis.claims.registry import ClaimResult

SEVERITIES: tuple[str, ...] = ("changes-the-motion", "changes-a-conclusion", "cosmetic")
"""How much a defect (and a ``fails`` that follows from it) matters, strongest first; the
rule is :func:`severity_rule`."""


@dataclass(frozen=True)
class Defect:
    """One distinct defect of the paper: id, name, its equation numbers, what is ``wrong``,
    and the records whose numbers say whether correcting it alone changes a motion
    (``motion``: ``(record id, or two joined by "|", extractor key of MOTION_EFFECTS)``)."""

    id: str
    name: str
    equations: tuple[str, ...]
    wrong: str
    motion: tuple[tuple[str, str], ...] = ()


DEFECTS: tuple[Defect, ...] = (
    Defect("D-sign-23", "sign of the energy term from (23)", ("23", "24", "25", "30"),
           "the printed energy rate (23) leads to a_d with the wrong sign of the k_E term: "
           "under (24)/(30) V_E grows instead of decaying",
           (("simulate.law_change.a_d.energy_sign", "law_change"),)),
    Defect("D-centripetal-24", "centripetal term of a_d (24)", ("23", "24", "30"),
           "(24)/(30) carry the centripetal term l psidot^2 sin(theta) with a factor "
           "cos(theta): with k_E = 0 the swing-up energy is not conserved",
           (("simulate.law_change.a_d.centripetal", "law_change"),)),
    Defect("D-bob-centripetal-22", "missing bob centripetal term in (22)", ("22", "30", "40"),
           "(22) misses the bob's centripetal force m l psidot^2 sin(theta), so nu_1 of "
           "(30)/(40) does not give vdot = a_d",
           (("simulate.law_change.nu_1.centripetal", "law_change"),
            ("audit.eq22", "audit"))),
    Defect("D-coupling-19", "missing coupling term in (19)", ("19", "38"),
           "(19) misses m l psidot v sin(theta) in the yaw dynamics (and the torque (38) "
           "built on it)",
           (("simulate.law_change.tau.coupling", "law_change"), ("audit.eq19", "audit"))),
    Defect("D-heading-feedforward-38", "torque (38) without the psi_d ddot chain",
           ("33", "37", "38"),
           "the torque (38) uses a psi_d ddot that is not the rate of (32) along the motion: "
           "V_psi dot <= 0 fails, the LaSalle argument (39) has no premise",
           (("simulate.law_change.tau.feedforward", "law_change"),)),
    Defect("D-weight-36", "weight of the rate term of V_psi (36)", ("36", "37"),
           "(37) is the derivative of V_psi with unit weight on e_psidot^2, not of (36) "
           "(weight k_psidot): a typo-level change of a weight"),
    Defect("D-l-squared-16-17", "l^2 for l in (16)-(17)", ("16", "17", "22"),
           "(16)-(17) carry l^2 where the derivation has l (dimensionally wrong) and miss terms; "
           "(22) does not follow from them",
           (("audit.eq16", "audit"), ("audit.eq17", "audit"))),
    Defect("D-kinetic-energy-12", "kinetic energy (12)", ("12",),
           "the printed total kinetic energy differs from the derived one",
           (("audit.eq12", "audit"),)),
    Defect("D-input-map", "wheel-torque input map", ("F", "tau"),
           "F = (tau_l + tau_r)/2d, tau = tau_r - tau_l; derived F = (tau_l + tau_r)/R, "
           "tau = d (tau_r - tau_l)/R", (("audit.eqinput_map", "audit"),)),
    Defect("D-body-vectors-2-8", "bob position and velocity terms (2)-(4), (6)-(8)",
           ("2", "3", "4", "6", "7", "8"),
           "printed bob coordinates and kinetic-energy terms differ from the derivation (an "
           "axis or labelling convention)",
           tuple((f"audit.eq{n}", "audit") for n in (2, 3, 4, 6, 7, 8))),
    Defect("D-M-total-mass", "'M is the total mass of the WMR'", ("16", "17"),
           "the derived reduced model's M adds the wheels' spin inertia reflected to the "
           "base, 2 J_w1/R^2, to the total mass m_c + 2 m_w"),
    Defect("D-lambda", "constraint force lambda", ("lambda",),
           "the printed Lagrange multiplier (lateral constraint force) is not the derived one",
           (("audit.eqlambda", "audit"),)),
    Defect("D-underdamped-gains", "Section 4 PD gains under-damped", ("40", "41", "42"),
           "k_v = 0.16 gives a damping ratio about 0.09, while Section 3 asks for critical "
           "damping (k_v >= 1.88)",
           (("simulate.critically_damped.corrected.task|simulate.section4.corrected.regulation",
             "runs_differ"),)),
    Defect("D-heading-singularity-31", "heading singular at the origin", ("31", "32", "33"),
           "psi_d = atan2(y, x) is undefined at the origin and the law drives the robot "
           "through it: psi_d dot grows without bound; no continuous static law can stabilise "
           "the goal (Brockett)"),
    Defect("D-no-catch", "no linear catch designed", ("20", "24", "40"),
           "the Introduction describes a linear controller near upright; Sections 3-4 never "
           "design one, and energy shaping alone does not stabilise upright"),
    Defect("D-finite-time-E0", "'finite time' on E = 0", ("20",),
           "on E = 0 the time to upright diverges like sqrt(l/g) ln(1/eps): upright is "
           "reached only asymptotically"),
    Defect("D-exponential-energy", "'exponential' energy convergence", ("24", "25", "27"),
           "the decay rate of E falls over successive windows: convergence is not exponential"),
    Defect("D-set-D-28-29", "the feasible set D and S of (28)-(29)", ("26", "28", "29"),
           "V_E = E^2/2 is not positive definite in the state; D excludes the paper's own "
           "start; S is not a subset of D"),
    Defect("D-reduction-51", "the reduction (51)", ("47", "48", "49", "50", "51"),
           "(51) does not follow from (40) on the ray; the equation that does holds only for "
           "s > 0"),
    Defect("D-psi-d-ddot-46", "psi_d ddot -> 0 from (46)", ("32", "33", "43", "46"),
           "(46) makes psi_d dot = 0 but not psi_d ddot; psi need not tend to a constant"),
    Defect("D-floquet-homoclinic", "Floquet stability via [7]", ("51",),
           "every printed-law orbit near E = 0 is unstable and the target is homoclinic: "
           "Floquet theory of [7] gives no stability"),
    Defect("D-heading-away", "heading 'aiming away from the origin'", ("31", "34", "35"),
           "(31) fixes psi_d only modulo pi; at the Section 4 start the robot faces the "
           "origin"),
)
"""Every distinct defect of the paper."""

BY_ID: dict[str, Defect] = {d.id: d for d in DEFECTS}

_S4 = ("D-underdamped-gains", "D-heading-singularity-31")
_PRINTED = ("D-sign-23", "D-bob-centripetal-22", "D-coupling-19")

RECORD_DEFECTS: tuple[tuple[str, tuple[str, ...]], ...] = (
    *((source, (d.id,)) for d in DEFECTS for source, key in d.motion if key == "audit"),
    ("audit.eq22_from_16_17", ("D-l-squared-16-17", "D-bob-centripetal-22")),
    ("lyapunov.eq22", ("D-bob-centripetal-22",)),
    ("lyapunov.eq23", ("D-sign-23",)),
    ("lyapunov.printed.eq25", ("D-sign-23",)),
    ("lyapunov.*.eq30", ("D-bob-centripetal-22", "D-centripetal-24")),
    ("lyapunov.eq34_35", ("D-heading-away",)),
    ("lyapunov.eq36_37", ("D-weight-36",)),
    ("lyapunov.eq26", ("D-set-D-28-29",)),
    ("lyapunov.*.eq27", ("D-sign-23",)),
    ("lyapunov.eq28", ("D-set-D-28-29",)), ("lyapunov.eq29", ("D-set-D-28-29",)),
    ("lyapunov.*.eq29_lasalle", ("D-sign-23",)),
    ("lyapunov.printed.eq38", ("D-heading-feedforward-38", "D-coupling-19")),
    ("lyapunov.corrected.eq38", ("D-weight-36",)),
    ("lyapunov.printed.eq39", ("D-heading-feedforward-38",)),
    ("lyapunov.corrected.eq39", ("D-weight-36",)),
    ("lyapunov.pd_damping", ("D-underdamped-gains",)),
    ("lyapunov.*.eq43_46", ("D-psi-d-ddot-46",)),
    ("lyapunov.eq51", ("D-reduction-51",)), ("lyapunov.*.eq51", ("D-reduction-51",)),
    ("simulate.section4.printed.*", _PRINTED + _S4),
    ("simulate.section4.corrected.*", _S4),
    ("simulate.swing_up_only.printed.*", ("D-sign-23",)),
    ("simulate.critically_damped.printed.*", _PRINTED),
    ("roa.hybrid.section4", _S4),
    ("floquet.chung_hauser", ("D-floquet-homoclinic",)),
    ("lqr.linear_catch", ("D-no-catch",)),
    ("sweep.basin.printed", _PRINTED + ("D-no-catch",)),
    ("sweep.basin.corrected", ("D-no-catch", *_S4)),
    ("prose.abstract_swing_up_and_regulate", ("D-no-catch", *_S4)),
    ("prose.abstract_effectiveness_demonstrated", _PRINTED + _S4),
    ("prose.abstract_static_law_regulates", ("D-heading-singularity-31",)),
    ("prose.abstract_nonholonomic_planar_base", ("D-input-map",)),
    ("prose.intro_energy_shaping_almost_all_ic", ("D-no-catch", *_S4)),
    ("prose.intro_linear_catch", ("D-no-catch",)),
    ("prose.intro_energy_square_lyapunov", ("D-sign-23",)),
    ("prose.s3_energy_converges_exponentially", ("D-exponential-energy", "D-sign-23")),
    ("prose.s3_energy_converges_almost_all_ic", ("D-sign-23",)),
    ("prose.s3_E0_level_reaches_upright_in_finite_time", ("D-finite-time-E0",)),
    ("prose.s3_F_can_realise_al_for_any_kE", ("D-bob-centripetal-22", "D-centripetal-24")),
    ("prose.s3_VE_proves_energy_convergence", ("D-sign-23", "D-set-D-28-29")),
    ("prose.s3_feasible_set_D_matches_exceptions", ("D-set-D-28-29",)),
    ("prose.s3_lasalle_energy_all_D", ("D-sign-23", "D-set-D-28-29")),
    ("prose.s3_pd_terms_regulate_to_origin", _S4),
    ("prose.s3_heading_aims_away_from_origin", ("D-heading-away",)),
    ("prose.s3_heading_converges_asymptotically", ("D-heading-feedforward-38",)),
    ("prose.s3_Vpsi_for_positive_gains", ("D-weight-36", "D-heading-feedforward-38")),
    ("prose.s3_critical_damping_prevents_singularity", ("D-heading-singularity-31",)),
    ("prose.s3_pd_gains_used_satisfy_condition", ("D-underdamped-gains",)),
    ("prose.s4_fig2_state_evolution", _PRINTED + _S4),
    ("prose.s4_fig3_path_phase_energy", _PRINTED + _S4),
    ("prose.s4_fig3_total_energy", _PRINTED + _S4),
    ("audit.M_total_mass", ("D-M-total-mass",)),
    ("prose.s5_heading_tends_to_constant", ("D-psi-d-ddot-46",)),
    ("prose.s5_reduction_to_1d_cart_pole", ("D-reduction-51",)),
    ("prose.s5_stability_by_floquet_chung_hauser", ("D-floquet-homoclinic",)),
    ("prose.s5_task_achieved_by_the_argument",
     ("D-heading-feedforward-38", "D-psi-d-ddot-46", "D-reduction-51",
      "D-floquet-homoclinic")),
)
"""Record id pattern -> the defects a record of that id follows from (first match wins);
a printed equation's audit record follows from the defect whose motion effect it measures."""


UNLISTED = "D-unlisted:"
"""Prefix of the defect a failing paper claim names when its id maps to no registered defect
(``D-unlisted:<record id>``, e.g. under a mutated config; a test checks the report needs none)."""


def defects_of(record_id: str, fallback: bool = True) -> list[str]:
    """The defects a record of ``record_id`` follows from: the mapped ones, or (with
    ``fallback``: a paper claim's ``fails``) the record's own unlisted defect
    (:data:`UNLISTED`) if none is mapped."""
    for pattern, ids in RECORD_DEFECTS:
        if fnmatchcase(record_id, pattern):
            return list(dict.fromkeys(ids))
    return [f"{UNLISTED}{record_id}"] if fallback else []


def _unlisted(defect_id: str) -> Defect:
    """The unlisted defect ``defect_id`` of a record (:data:`UNLISTED`; else KeyError)."""
    if not defect_id.startswith(UNLISTED):
        raise KeyError(defect_id)
    return Defect(defect_id, f"the statement of {defect_id.removeprefix(UNLISTED)}", (),
                  "not in the defect registry: the record's own statement as printed")


def conclusions_of(defect_id: str) -> list[str]:
    """The paper's conclusions (``prose.*`` records) that depend on ``defect_id``: the ones
    :data:`RECORD_DEFECTS` maps to it (an unlisted defect of a prose record: that record)."""
    if defect_id.startswith(UNLISTED):
        return [r for r in [defect_id.removeprefix(UNLISTED)] if r.startswith("prose.")]
    return sorted({p for p, ids in RECORD_DEFECTS if p.startswith("prose.") and defect_id in ids})


def motion_sources(defect_ids: Iterable[str]) -> list[str]:
    """The ids of the records whose numbers give the motion effect of ``defect_ids``."""
    return list(dict.fromkeys(i for d in defect_ids if d in BY_ID
                              for source, _ in BY_ID[d].motion for i in source.split("|")))


# ---------------------------------------------------------------- effects
def _law_change(r: ClaimResult) -> dict[str, Any] | None:
    res, tol = r.numbers.get("printed_law_max_residual"), r.numbers.get("tolerance")
    if not isinstance(res, (int, float)) or not isinstance(tol, (int, float)):
        return None
    return {"quantity": "printed law's max |residual| of the corrected law's identity",
            "value": float(res), "tolerance": float(tol), "changed": bool(res > tol)}


def _audit(r: ClaimResult) -> dict[str, Any] | None:
    b = r.numbers.get("severity_basis")
    if not isinstance(b, dict) or "changes_motion_as_printed" not in b:
        return None
    moves = bool(b["changes_motion_as_printed"])
    typo_only = (b.get("dimensionally_consistent") is False
                 and b.get("changes_motion_after_typo_correction") is False)
    return {"quantity": "the printed equation changes the equations of motion",
            "value": moves, "typo_only": typo_only, "changed": moves and not typo_only}


def _runs_differ(a: ClaimResult, b: ClaimResult) -> dict[str, Any] | None:
    ka, kb = ((r.numbers.get("status"), r.numbers.get("t_end"), r.numbers.get("final_distance"))
              for r in (a, b))
    if None in ka[:2] or None in kb[:2]:
        return None
    changed = ka[0] != kb[0] or abs(float(ka[1]) - float(kb[1])) > 1e-6
    return {"quantity": f"{a.id} vs {b.id}: (status, t_end, final distance)",
            "value": [list(ka), list(kb)], "changed": bool(changed)}


MOTION_EFFECTS: dict[str, Callable[..., dict[str, Any] | None]] = {
    "law_change": _law_change, "audit": _audit, "runs_differ": _runs_differ}
"""Extractor key -> ``f(*records)`` (the records of a motion source): the motion effect read
from their numbers (None: they do not say)."""


@dataclass
class DefectRow:
    """A defect with its computed effect, severity and the records that follow from it."""

    defect: Defect
    effect: dict[str, Any]
    severity: str
    records: list[str] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        d = self.defect
        return {"id": d.id, "name": d.name, "equations": list(d.equations), "wrong": d.wrong,
                "effect": self.effect, "severity": self.severity, "records": self.records}


def effect(defect: Defect, records: Iterable[ClaimResult]) -> dict[str, Any]:
    """The computed effect of ``defect``: its motion sources (from the records' numbers)
    and the paper's conclusions that depend on it (:func:`conclusions_of`)."""
    by_id = {r.id: r for r in records}
    motion = []
    for source, key in defect.motion:
        found = [by_id.get(i) for i in source.split("|")]
        m = None if any(r is None for r in found) else MOTION_EFFECTS[key](*found)
        if m is not None:
            motion.append({"record": source, **m})
    return {"motion": motion, "conclusions": conclusions_of(defect.id)}


def severity_rule(eff: dict[str, Any]) -> str:
    """The one rule, on a defect's computed effect ``eff`` (:func:`effect`):
    ``changes-the-motion`` if correcting the defect alone changes a simulated or derived
    motion (a motion source of :data:`MOTION_EFFECTS` says so); else ``changes-a-conclusion``
    if a conclusion the paper draws (a ``prose.*`` paper claim) depends on it
    (:func:`conclusions_of`, the same data whatever ran); else ``cosmetic``."""
    if any(m.get("changed") for m in eff.get("motion", ())):
        return "changes-the-motion"
    if eff.get("conclusions"):
        return "changes-a-conclusion"
    return "cosmetic"


def record_severity(defect_ids: Iterable[str], severity_of: dict[str, str]) -> str | None:
    """A record's severity: the strongest among its defects' (None without defects)."""
    found = [severity_of[d] for d in defect_ids if d in severity_of]
    return min(found, key=SEVERITIES.index) if found else None


def assess(records: list[ClaimResult], *, apply: bool = True) -> list[DefectRow]:
    """Decide every defect's severity from ``records`` (their ``defects`` are set when they
    are built: :func:`analysis.claims.registry.apply_rules`); with ``apply``, set each
    ``fails``'s severity (in place; idempotent).  Returns the defects that at least one
    record follows from (an unlisted one: :data:`UNLISTED`), strongest first."""
    rows = []
    unlisted = sorted({i for r in records for i in r.defects if i not in BY_ID})
    for d in (*DEFECTS, *map(_unlisted, unlisted)):
        named = list(dict.fromkeys(r.id for r in records if d.id in r.defects))
        if not named:
            continue
        eff = effect(d, records)
        rows.append(DefectRow(d, eff, severity_rule(eff), named))
    sev = {row.defect.id: row.severity for row in rows}
    for r in records if apply else ():
        s = record_severity(r.defects, sev) if r.verdict == "fails" else None
        if s is not None and s != r.severity:
            r.numbers["severity_from_defects"] = {
                "check_estimate": r.severity, "defects": {d: sev.get(d) for d in r.defects},
                "rule": "the strongest severity among the record's defects"}
            r.severity = s
    return sorted(rows, key=lambda row: SEVERITIES.index(row.severity))


def counts(rows: list[DefectRow]) -> dict[str, int]:
    """Distinct defects by severity."""
    return {s: sum(row.severity == s for row in rows) for s in SEVERITIES}

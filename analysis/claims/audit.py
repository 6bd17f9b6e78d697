"""Claims of the equation audit (``audit.*``) and of the model self-checks (``model.*``).

Each ``decide_*`` function turns a study result of :mod:`analysis.studies.audit` or
:mod:`analysis.studies.model_checks` into a :class:`ClaimResult`; the registered
checks compute the study (cached) and decide.  The report section and the
``audit`` command call :func:`audit_claims` on one :class:`AuditStudy`.

Verdicts of a printed equation: ``holds`` (identical to the derivation, up to what
cannot matter: an additive constant in an energy or a position; evidence ``symbolic``),
``holds-after-correction`` (a listed typo hypothesis makes it identical; ``correction``
says which), ``fails`` (a symbolic difference, with the worst sample as a
``counterexample`` whose printed-minus-derived residual is re-evaluated in 50 digits),
``inconclusive`` (symbolic and numeric evidence disagree, or the residual at the witness
vanishes in high precision).  The severity of a ``fails`` is decided from the audit's
computed effect on the motion (:func:`equation_severity`).  The words of every summary
come from the reason templates :data:`REASONS`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import sympy as sp

from analysis.claims.registry import ClaimResult, record, register
from analysis.claims.section2 import (  # noqa: F401  (decide_* are part of this module's API)
    DIMENSIONS,
    LDA,
    TOTAL_MASS,
    decide_dimensions,
    decide_lagrange_dalembert,
    decide_total_mass,
    section2_claims,
)
from analysis.config import Config, reproduce_command
from analysis.config.sections.audit import AuditSettings
from analysis.studies.audit import (
    AuditStudy,
    Eq22Check,
    EquationAudit,
    SignConventionCheck,
    potential_sign_convention,
    run_audit,
)
from analysis.studies.model_checks import (
    CartpoleCheck,
    EnergyCheck,
    ReductionCheck,
    cartpole_check,
    energy_conservation_check,
    reduction_check,
)
from analysis.studies.section2 import dimensions_check, lagrange_dalembert_check, total_mass_check
from models import printed

SECTION = "audit"

REDUCTION = ("model.reduction", ("9", "10", "11", "16", "17", "18", "19"),
             "Eliminating the wheel angles with (10)-(11) turns the differential-drive "
             "model into the knife-edge-with-pendulum model (16)-(19)")
ENERGY = ("model.energy_conservation", ("16", "17", "18", "19"),
          "With zero inputs the derived model conserves the total energy and the "
          "nonholonomic constraint (suite self-check)")
CARTPOLE = ("model.cartpole_limit", ("16", "17", "18"),
            "With the heading frozen the model is the classical cart-pole (suite self-check)")
EQ22 = ("audit.eq22_from_16_17", ("16", "17", "22"),
        "(16) x cos(psi) + (17) x sin(psi) gives (22), as the paper says")
SIGN = ("audit.eq4_eq13_sign_convention", ("4", "13", "20"),
        "The potential (13), built on the bob height (4) as V = -m_p g z_bob, is the "
        "pendulum's potential with theta = 0 upright, the one in the swing-up energy (20) "
        "(equal up to a constant); so the sign conventions of (4) and (13) do not change "
        "the motion")

REASONS: dict[str, str] = {
    "eq.holds": "identical to the derivation (exact normal form)",
    "eq.holds_constant": "identical to the derivation (exact normal form) up to an additive "
                         "constant",
    "eq.inconsistent": "identical but dimensionally inconsistent",
    "eq.disagree": "symbolic and numeric comparison disagree (symbolic zero={zero}, max "
                   "relative residual {residual:.2e})",
    "eq.corrected": "fails as printed; holds after the typo correction: {fix}",
    "eq.vanishes": "symbolically different, but printed minus derived vanishes at the witness "
                   "state in 50-digit arithmetic",
    "eq.fails": "differs from the derivation (max relative residual {residual:.2e}; at the "
                "witness printed - derived = {at_witness:.6g} in 50 digits); {motion}"
                "{uncorrected}",
    "eq.uncorrected": "; no listed typo correction makes it identical{after}",
    "eq.after": " (after '{correction}' the remaining difference does not change the motion)",
    "motion.typo": "read literally (it is dimensionally inconsistent: a typo) the difference "
                   "would change the motion",
    "motion.changes": "the difference changes the motion",
    "motion.unchanged": "the difference does not change the motion",
    "motion.unchanged_vector": "the difference does not change the motion (T and V unchanged)",
    "motion.unchanged_bob": "the difference does not change the motion (T is unchanged, and "
                            "the potential (13) built on this height as V = -m_p g z is the "
                            "derived one up to a constant: see audit.eq4_eq13_sign_convention)",
    "effect.residual": "the equation has no constraint force: any difference on the "
                       "constraint manifold changes the accelerations",
    "effect.lambda": "lambda is the lateral constraint force: a wrong formula gives a wrong "
                     "lateral (friction) force, and wrong accelerations only if it is "
                     "substituted into (16)-(17) instead of being solved for",
    "effect.map": "a wrong input map gives wrong F and tau for given wheel torques",
    "eq22.holds": "the printed (22) follows from the printed (16)-(17) exactly",
    "eq22.vanishes": "symbolically nonzero, but the difference vanishes at the witness in "
                     "50-digit arithmetic",
    "eq22.fails": "the printed (22) does not follow from the printed (16)-(17): (16)cos + "
                  "(17)sin - (22) = {difference}; {effect}",
    "eq22.same_motion": "zero at the paper's parameters, so the motion of its example is the "
                        "same, but the derivation step is wrong",
    "eq22.other_motion": "nonzero at the paper's parameters: (22) and (16)-(17) disagree",
    "sign.holds": "(4) alone puts theta = 0 at the bottom of a z-up frame (z = l - l cos "
                  "theta); (13) writes V = -m_p g z instead of +m_p g z; the two signs cancel: "
                  "-m_p g z_bob(4) - V_derived = {with_printed_sign} (a constant) and "
                  "-m_p g z_bob(4) - V(20) = {minus_20}, so the motion is unchanged",
    "sign.vanishes": "the difference is not constant symbolically, but its slope vanishes at "
                     "the witness",
    "sign.not_20": "the potential built from (4) and (13) is the derived one, but not the "
                   "potential of (20)",
    "sign.not_derived": "the potential built from (4) and (13) is not the derived potential: "
                        "the conventions do not cancel",
    "reduction": "symbolic difference {symbolic}; max relative acceleration difference "
                 "{err:.2e} over {n} random states (tolerance {tol:g})",
    "reduction.exact": "0 (exact)",
    "reduction.nonzero": "nonzero",
    "cartpole": "exact symbolic match {symbolic_zero}, yaw decoupled {yaw_decoupled}; max "
                "relative acceleration error {err:.2e} over {n} random states (tolerance "
                "{tol:g})",
    "energy": "{runs}; max lateral velocity (paper form) {lateral:.2e} m/s (tolerance {tol:g}, "
              "{method} at rtol {rtol:g})",
    "energy.run": "{form}: max |dE/E0| = {drift:.2e}",
}
"""Reason code -> the template of a summary or of one of its parts (``eq.*``, ``motion.*``:
a printed equation; ``eq22.*``, ``sign.*``: the pair claims; the self-checks by name) or
(``effect.*``: per equation kind) of why a difference matters.  The Section 2 statements'
templates are :data:`analysis.claims.section2.REASONS`."""
_WITNESS_MEANINGS = {
    "residual": {"printed_value_meaning": "printed residual LHS - RHS at the derived motion",
                 "derived_value_meaning": "derived residual (zero along the motion)"},
    "map": {"printed_value_meaning": "(F, tau) from the printed map",
            "derived_value_meaning": "(F, tau) from the derived map (virtual work)"},
    "potential": {"printed_value_meaning": "V (compare differences between samples)"},
}


_CROSS_REFERENCES = {
    "4": "judges the printed position vector only; whether (4) with (13) and (20) gives the "
         "right potential (and so the motion) is audit.eq4_eq13_sign_convention",
    "19": "one defect, two statements: the missing m l psidot v sin(theta) reappears in the "
          "law (38), judged by simulate.law_change.tau.coupling (not an independent failure)",
    "22": "(22) as a model equation is judged here only (lyapunov.* uses it, does not re-judge "
          "it); whether the printed (22) follows from the printed (16)-(17) is "
          "audit.eq22_from_16_17",
}


def _say(code: str, **values: Any) -> str:
    """The words of :data:`REASONS` for ``code`` with ``values``."""
    return REASONS[code].format(**values)


def _reproduce(config: Config, *equations: str) -> str:
    return reproduce_command("audit", config, "--json",
                             *(f"--equation {key}" for key in equations))


def claim_id(key: str) -> str:
    """Claim id of the printed equation ``key`` (``"audit.eq16"``)."""
    return f"audit.eq{key}"


def equation_statement(eq: printed.PrintedEquation) -> str:
    """The statement of a printed equation's claim."""
    return f"{eq.title}: {eq.text}"


# ------------------------------------------------------------------ one printed equation
def _effect(a: EquationAudit) -> dict[str, Any]:
    effect = dict(a.effect)
    reason = REASONS.get(f"effect.{a.counterpart.mode}")
    if effect and reason is not None and (a.counterpart.mode != "residual"
                                          or a.counterpart.pair is None):
        rest = {k: v for k, v in effect.items() if k != "changes_motion"}
        effect = {"changes_motion": effect["changes_motion"], "reason": reason, **rest}
    return effect


def _notes(a: EquationAudit) -> list[str]:
    notes: list[str] = []
    dim = a.dimensions
    if not dim["consistent"]:
        notes.append("dimensionally inconsistent: " + "; ".join(
            f"{b['term'] if 'term' in b else 'component ' + str(b['component'])} has "
            f"{b['dimension']}, expected {b['expected']}"
            for b in dim.get("inconsistent_terms", []) or
            dim.get("F", {}).get("inconsistent_terms", []) +
            dim.get("tau", {}).get("inconsistent_terms", [])))
    cp = a.counterpart
    if a.comparison.zero and cp.mode == "potential":
        notes.append("equal to the derived potential up to an additive constant")
    if a.comparison.zero and cp.mode == "vector" and cp.kind == "position":
        notes.append("equal to the derived position up to a constant offset (height datum)")
    if a.equation.key in _CROSS_REFERENCES:
        notes.append(_CROSS_REFERENCES[a.equation.key])
    return notes


def _corrections(a: EquationAudit) -> list[dict[str, Any]]:
    out = []
    for c in a.corrections:
        entry = {"correction": c.description, "makes_it_hold": c.holds,
                 "max_relative_residual": c.max_rel_residual,
                 "remaining_difference": c.remaining_difference}
        if c.changes_motion_after_correction is not None:
            entry["changes_motion_after_correction"] = c.changes_motion_after_correction
        out.append(entry)
    return out


def _after_correction(a: EquationAudit) -> bool | None:
    """Whether the difference left by the first listed typo correction changes the motion."""
    return a.corrections[0].changes_motion_after_correction if a.corrections else None


def _typo(a: EquationAudit, effect: dict) -> bool:
    """Changes the motion only read literally: dimensionally inconsistent as printed, and
    the difference left by the typo correction does not change the motion."""
    return bool(effect.get("changes_motion")) and not a.dimensions["consistent"] \
        and _after_correction(a) is False


def _motion(a: EquationAudit, effect: dict) -> str:
    """The ``motion.*`` code of a failing equation's effect on the motion."""
    if _typo(a, effect):
        return "motion.typo"
    if effect.get("changes_motion"):
        return "motion.changes"
    if a.counterpart.mode == "vector" and effect.get("kinetic_energy_unchanged") \
            and a.counterpart.body != "bob":
        return "motion.unchanged_vector"
    if a.counterpart.body == "bob" and effect.get("potential_built_as_in_(13)"):
        return "motion.unchanged_bob"
    return "motion.unchanged"


def _equation_verdict(a: EquationAudit, effect: dict) -> tuple[str, str]:
    cmp_ = a.comparison
    numeric_ok = a.numeric_agreement
    if cmp_.zero and numeric_ok:
        if not a.dimensions["consistent"]:
            return "inconclusive", _say("eq.inconsistent")
        return "holds", _say("eq.holds_constant" if a.allow_constant else "eq.holds")
    if cmp_.zero != numeric_ok:
        return "inconclusive", _say("eq.disagree", zero=cmp_.zero,
                                    residual=cmp_.max_rel_residual)
    fix = next((c.description for c in a.corrections if c.holds), None)
    if fix is not None:
        return "holds-after-correction", _say("eq.corrected", fix=fix)
    hp = a.witness_residual
    if hp is None or not hp.value.violates("==0"):
        return "inconclusive", _say("eq.vanishes")
    uncorrected = "" if not a.corrections else _say("eq.uncorrected", after=_say(
        "eq.after", correction=a.corrections[0].description)
        if _after_correction(a) is False else "")
    return "fails", _say("eq.fails", residual=cmp_.max_rel_residual,
                         at_witness=float(hp.value.value), motion=_say(_motion(a, effect)),
                         uncorrected=uncorrected)


def equation_severity(a: EquationAudit, effect: dict) -> tuple[str, dict[str, Any]]:
    """Severity of a failing printed equation, from the audit's computed effect on the motion.

    * ``changes-the-motion``: the difference changes the equations of motion
      (``effect["changes_motion"]``), unless the next rule applies;
    * ``cosmetic``: the printed form is dimensionally inconsistent (it cannot be read
      literally) and after its listed typo correction the remaining difference leaves
      T and V unchanged; or the difference leaves T and V unchanged (a body vector: a
      labelling or axis convention);
    * ``changes-a-conclusion``: the motion is unchanged but the quantity the equation
      states (e.g. the lateral constraint force) is wrong.

    Returns the severity and its basis (the computed facts and the rule applied).
    """
    moves = bool(effect.get("changes_motion"))
    basis: dict[str, Any] = {
        "changes_motion_as_printed": moves,
        "dimensionally_consistent": a.dimensions["consistent"],
        "changes_motion_after_typo_correction": _after_correction(a),
        "equation_kind": a.counterpart.mode}
    if a.witness_residual is not None:
        # residual forms: the derived motion violates the printed equation by this much
        basis["printed_minus_derived_at_witness_50_digits"] = a.witness_residual.value.value
    if _typo(a, effect):
        return "cosmetic", {**basis, "rule": "dimensionally inconsistent as printed (a typo); "
                            "after the typo correction the remaining difference leaves T and V "
                            "unchanged"}
    if moves:
        return "changes-the-motion", {**basis, "rule": "the difference changes the equations "
                                      "of motion (effect_on_motion)"}
    if a.counterpart.mode == "vector":
        return "cosmetic", {**basis, "rule": "T and V are unchanged: a convention with no effect "
                            "on the motion"}
    return "changes-a-conclusion", {**basis, "rule": "the motion is unchanged, but the quantity "
                                    "the equation states is wrong at the witness"}


def _hp_record(hp, sense: str = "==0", **extra) -> dict[str, Any]:
    return {**hp.record(sense), "sense": sense, **extra}


def decide_equation(a: EquationAudit, config: Config) -> ClaimResult:
    """The claim ``audit.eq<key>`` of one audited printed equation.

    Parameters
    ----------
    a : EquationAudit
        The comparison (:func:`analysis.studies.audit.audit_equation`).
    config : Config
        Only for the ``reproduce`` command.

    Returns
    -------
    ClaimResult
        With the symbolic difference, the terms only the printed / only the derived
        form has, the worst numeric residual and witness (re-evaluated in 50 digits),
        whether the difference changes the motion and the severity decided from it, the
        dimension check and the decided typo hypotheses.
    """
    eq, cmp_ = a.equation, a.comparison
    effect = _effect(a)
    corrections = _corrections(a)
    verdict, summary = _equation_verdict(a, effect)
    numbers: dict[str, Any] = {
        "max_relative_residual": cmp_.max_rel_residual, "tolerance": a.tolerance,
        "n_samples": a.n_samples, "seed": a.seed, "symbolically_identical": cmp_.zero,
        "dimensions": a.dimensions, "effect_on_motion": effect, "corrections": corrections}
    differing = ([{"side": "printed only", "term": t} for t in cmp_.only_printed]
                 + [{"side": "derived only", "term": t} for t in cmp_.only_derived])
    witness = {**a.witness, **_WITNESS_MEANINGS.get(a.counterpart.mode, {})}
    evidence, severity, correction, high = ["symbolic"], None, None, None
    hp = a.witness_residual
    if hp is not None:
        high = _hp_record(hp.value, quantity="printed - derived at the witness",
                          expression=hp.expression, component=hp.component)
        witness["high_precision_point"] = hp.point
    if verdict == "fails":
        evidence.append("counterexample")
        severity, numbers["severity_basis"] = equation_severity(a, effect)
    elif verdict == "holds-after-correction":
        fix = next(c for c in a.corrections if c.holds)
        correction = {"kind": "typo", "text": fix.description}
    elif verdict == "inconclusive" and cmp_.zero != a.numeric_agreement:
        evidence.append("sampled")
    return record(
        claim_id(eq.key), verdict=verdict, summary=summary, numbers=numbers, witness=witness,
        differing_terms=differing, notes=_notes(a), reproduce=_reproduce(config, eq.key),
        evidence=evidence, severity=severity, correction=correction,
        high_precision=high if verdict in ("fails", "inconclusive") else None)


# ------------------------------------------------------------------ consistency of the paper
def decide_eq22(r: Eq22Check, config: Config) -> ClaimResult:
    """``audit.eq22_from_16_17``: does the printed (22) follow from the printed (16)-(17)?

    ``holds`` iff the difference is identically zero (exact normal form); ``fails`` when
    it is not and its value at the worst sample survives 50-digit re-evaluation
    (otherwise ``inconclusive``).  Severity: ``changes-a-conclusion`` if the difference
    vanishes at the paper's parameters (same motion there, wrong derivation step),
    else ``changes-the-motion`` (the printed (22) and (16)-(17) disagree on the motion of
    the paper's own example).
    """
    cid, eqs, statement = EQ22
    d = r.difference
    numbers: dict[str, Any] = {
        "difference": str(d), "max_abs_difference": r.max_abs_difference,
        "difference_at_paper_parameters": str(r.difference_at_paper_parameters)}
    high = severity = None
    survives = r.high_precision is not None and r.high_precision.violates("==0")
    verdict = "holds" if r.zero else ("fails" if survives else "inconclusive")
    evidence = ["symbolic", "counterexample"] if verdict == "fails" else ["symbolic"]
    if verdict != "fails":
        summary = _say("eq22.holds" if verdict == "holds" else "eq22.vanishes")
    else:
        summary = _say("eq22.fails", difference=d, effect=_say(
            "eq22.same_motion" if r.zero_at_paper_parameters else "eq22.other_motion"))
        severity = ("changes-a-conclusion" if r.zero_at_paper_parameters else
                    "changes-the-motion")
        numbers["severity_basis"] = {
            "zero_at_paper_parameters": r.zero_at_paper_parameters,
            "rule": "changes-a-conclusion if the difference vanishes at the paper's "
                    "parameters, else changes-the-motion"}
    if r.high_precision is not None:
        high = _hp_record(r.high_precision, quantity="(16)cos + (17)sin - (22) at the witness")
    return record(
        cid, verdict=verdict, summary=summary,
        numbers=numbers, witness=r.witness,
        differing_terms=[{"side": "(16)cos+(17)sin minus (22)", "term": str(t)}
                         for t in sp.Add.make_args(d) if t != 0],
        reproduce=_reproduce(config, "22"), evidence=evidence,
        severity=severity, high_precision=high)


def decide_sign_convention(r: SignConventionCheck, config: Config) -> ClaimResult:
    """``audit.eq4_eq13_sign_convention``: computed from the exact differences.

    ``holds`` iff (13) is ``-m_p g z_bob(4)`` up to a constant, and that equals both the
    derived potential and the potential part of (20) up to constants.  Otherwise
    ``fails`` (the theta-derivative of the offending difference is nonzero at the
    witness in 50 digits; else ``inconclusive``): ``changes-the-motion`` if the
    potential of the model is wrong, ``changes-a-conclusion`` if only (20) disagrees.
    """
    cid, eqs, statement = SIGN
    numbers: dict[str, Any] = {
        "V_minus_derived_with_printed_sign": str(r.with_printed_sign),
        "V_minus_derived_with_physical_sign": str(r.with_physical_sign),
        "errors_cancel": r.errors_cancel, "potential_sign_of_13": r.potential_sign_of_13,
        "minus_m_p_g_z4_minus_potential_of_20": str(r.minus_20),
        "consistent_with_20": r.consistent_with_20}
    severity = high = None
    evidence = ["symbolic"]
    if r.holds:
        verdict = "holds"
        summary = _say("sign.holds", with_printed_sign=r.with_printed_sign,
                       minus_20=r.minus_20)
    elif r.high_precision is None or not r.high_precision.violates("==0"):
        verdict = "inconclusive"
        summary = _say("sign.vanishes")
    else:
        verdict, evidence = "fails", ["symbolic", "counterexample"]
        model_ok = r.errors_cancel and r.potential_sign_of_13 == -1
        severity = "changes-a-conclusion" if model_ok else "changes-the-motion"
        summary = _say("sign.not_20" if model_ok else "sign.not_derived")
        numbers["severity_basis"] = {
            "model_potential_right": model_ok, "consistent_with_20": r.consistent_with_20,
            "rule": "changes-the-motion if the model's potential is wrong, else "
                    "changes-a-conclusion (only the energy (20) disagrees)"}
    if r.high_precision is not None:
        high = _hp_record(r.high_precision,
                          quantity="d/dtheta of the offending potential difference")
    return record(
        cid, verdict=verdict, summary=summary,
        numbers=numbers, witness=r.witness, reproduce=_reproduce(config, "4", "13"),
        evidence=evidence, severity=severity, high_precision=high)


# ------------------------------------------------------------------ model self-checks
def _self_check_verdict(symbolic_zero: bool, numeric_ok: bool, hp) -> str:
    """holds (both agree on zero), fails (both disagree and the witness survives 50 digits),
    inconclusive otherwise."""
    if symbolic_zero and numeric_ok:
        return "holds"
    if not symbolic_zero and not numeric_ok and hp is not None and hp.violates("==0"):
        return "fails"
    return "inconclusive"


def decide_reduction(r: ReductionCheck, config: Config) -> ClaimResult:
    """``model.reduction``: holds if the difference is exactly 0 and numerically small.

    ``fails`` if it is symbolically nonzero, the accelerations differ beyond the tolerance
    and the difference survives 50 digits at the witness (severity
    ``changes-the-motion``: the accelerations differ); ``inconclusive`` otherwise.
    """
    cid, eqs, statement = REDUCTION
    numeric_ok = r.max_err < r.tolerance
    verdict = _self_check_verdict(r.symbolic_zero, numeric_ok, r.high_precision)
    numbers: dict[str, Any] = {
        "symbolic_zero": r.symbolic_zero, "max_relative_acceleration_error": r.max_err,
        "max_lateral_acceleration_constraint_error": r.max_lateral_err,
        "n_states": r.n, "seed": r.seed, "tolerance": r.tolerance,
        "effective_M": str(r.M), "effective_J": str(r.J),
        "F_from_wheel_torques": str(r.F), "tau_from_wheel_torques": str(r.tau)}
    evidence, severity = ["symbolic", "sampled"], None
    if verdict == "fails":
        evidence.append("counterexample")
        severity = "changes-the-motion"
        numbers["severity_basis"] = {"max_relative_acceleration_error": r.max_err,
                                     "tolerance": r.tolerance,
                                     "rule": "the reduced accelerations differ from the full "
                                             "model's"}
        numbers["symbolic_difference"] = list(r.difference)
    high = None if r.high_precision is None else _hp_record(
        r.high_precision, quantity=f"row {r.high_precision_row} of the symbolic difference at "
        "the witness, with the full model's accelerations")
    return record(
        cid, verdict=verdict,
        summary=_say("reduction", err=r.max_err, n=r.n, tol=r.tolerance, symbolic=_say(
            "reduction.exact" if r.symbolic_zero else "reduction.nonzero")),
        numbers=numbers, witness=r.witness if verdict != "holds" else None,
        notes=[f"derived parameter map: M = {r.M}, J = {r.J}, m = m_p",
               f"derived input map: F = {r.F}, tau = {r.tau}"],
        reproduce=_reproduce(config), evidence=evidence, severity=severity,
        high_precision=high)


def decide_energy_conservation(r: EnergyCheck, config: Config) -> ClaimResult:
    """``model.energy_conservation``: both forms keep energy and (paper form) the constraint.

    ``holds`` if every run's relative energy drift and the paper form's lateral velocity
    stay below the tolerance; otherwise ``fails`` (the drifting run is the
    counterexample; severity ``changes-the-motion``: the unforced motion is not
    conservative).
    """
    cid, eqs, statement = ENERGY
    runs = r.runs
    paper = next(d for d in runs if d.form == "paper")
    ok = all(d.max_rel_drift < r.tolerance for d in runs) and paper.max_lateral < r.tolerance
    numbers: dict[str, Any] = {
        "t_final": r.t_final, "rtol": r.rtol, "atol": r.atol, "method": r.method,
        "tolerance": r.tolerance,
        **{f"{d.form}_max_rel_energy_drift": d.max_rel_drift for d in runs},
        **{f"{d.form}_nfev": d.nfev for d in runs},
        "paper_max_lateral_velocity": paper.max_lateral}
    severity, evidence, witness = None, ["simulated"], None
    if not ok:
        severity, evidence = "changes-the-motion", ["simulated", "counterexample"]
        bad = [d.form for d in runs if d.max_rel_drift >= r.tolerance]
        witness = {"drifting_runs": bad, "lateral_drift": paper.max_lateral >= r.tolerance}
        numbers["severity_basis"] = {"drifting_runs": bad,
                                     "rule": "the unforced motion does not conserve energy "
                                             "(or the constraint)"}
    return record(
        cid, verdict="holds" if ok else "fails",
        summary=_say("energy", runs=", ".join(_say("energy.run", form=d.form,
                                                   drift=d.max_rel_drift) for d in runs),
                     lateral=paper.max_lateral, tol=r.tolerance, method=r.method, rtol=r.rtol),
        numbers=numbers, witness=witness, reproduce=_reproduce(config), evidence=evidence,
        severity=severity)


def decide_cartpole(r: CartpoleCheck, config: Config) -> ClaimResult:
    """``model.cartpole_limit``: exact match, yaw decoupled and numeric agreement.

    ``fails`` needs a symbolic difference (or coupling), a numeric disagreement and a
    witness surviving 50 digits (severity ``changes-the-motion``); ``inconclusive`` when
    the symbolic and numeric evidence disagree.
    """
    cid, eqs, statement = CARTPOLE
    sym_ok = r.symbolic_zero and r.yaw_decoupled
    numeric_ok = r.max_err < r.tolerance
    hp = r.high_precision
    verdict = _self_check_verdict(sym_ok, numeric_ok, hp)
    numbers: dict[str, Any] = {
        "symbolic_zero": r.symbolic_zero, "yaw_decoupled_in_mass_matrix": r.yaw_decoupled,
        "max_relative_error": r.max_err, "n_states": r.n, "seed": r.seed,
        "tolerance": r.tolerance}
    evidence, severity = ["symbolic", "sampled"], None
    if verdict == "fails":
        evidence.append("counterexample")
        severity = "changes-the-motion"
        numbers["severity_basis"] = {"max_relative_error": r.max_err, "tolerance": r.tolerance,
                                     "rule": "the accelerations differ from the cart-pole's"}
    return record(
        cid, verdict=verdict,
        summary=_say("cartpole", symbolic_zero=r.symbolic_zero,
                     yaw_decoupled=r.yaw_decoupled, err=r.max_err, n=r.n, tol=r.tolerance),
        numbers=numbers, witness=r.witness if verdict != "holds" else None,
        reproduce=_reproduce(config), evidence=evidence, severity=severity,
        high_precision=None if hp is None else _hp_record(
            hp, quantity="largest entry of (cart-pole - model) equations at the witness"))


# ------------------------------------------------------------------ the whole audit
def audit_claims(study: AuditStudy, config: Config) -> list[ClaimResult]:
    """Every claim of an audit run, in report order (equations, consistency, self-checks)."""
    out = [decide_equation(a, config) for a in study.equations]
    if study.eq22 is not None:
        out.append(decide_eq22(study.eq22, config))
    if study.sign_convention is not None:
        out.append(decide_sign_convention(study.sign_convention, config))
    if study.reduction is not None:
        out.append(decide_reduction(study.reduction, config))
    if study.cartpole is not None:
        out.append(decide_cartpole(study.cartpole, config))
    if study.energy is not None:
        out.append(decide_energy_conservation(study.energy, config))
        out += section2_claims(config)
    return out


# ------------------------------------------------------------------ registry
def _audit(config: Config, quick: bool, key: str) -> AuditStudy:
    """The audit of the printed equation ``key`` alone, at the config's sample points."""
    return run_audit(AuditSettings.from_config(config, quick), keys=(key,), self_checks=False)


CLAIMS: tuple[tuple[str, tuple[str, ...], str, Callable[..., ClaimResult]], ...] = (
    *((claim_id(eq.key), eq.equations, equation_statement(eq),
       partial(lambda key, config, quick: decide_equation(
           _audit(config, quick, key).equations[0], config), eq.key))
      for eq in printed.ALL),
    (*EQ22, lambda config, quick: decide_eq22(_audit(config, quick, "22").eq22, config)),
    (*SIGN, lambda config, quick: decide_sign_convention(potential_sign_convention(), config)),
    (*REDUCTION, lambda config, quick: decide_reduction(reduction_check(), config)),
    (*CARTPOLE, lambda config, quick: decide_cartpole(cartpole_check(), config)),
    (*ENERGY, lambda config, quick: decide_energy_conservation(energy_conservation_check(),
                                                               config)),
    (*TOTAL_MASS, lambda config, quick: decide_total_mass(total_mass_check(), config)),
    (*DIMENSIONS, lambda config, quick: decide_dimensions(dimensions_check(), config)),
    (*LDA, lambda config, quick: decide_lagrange_dalembert(lagrange_dalembert_check(), config)),
)
"""Id, equations, statement and check ``(config, quick)`` of every audit and model claim."""

for _row in CLAIMS:
    register(*_row[:3], SECTION,
             kind="suite-check" if _row[0].startswith("model.") else "paper-claim")(
        lambda s, f=_row[3]: f(s.config, s.quick))

"""Claims of the equation audit (``audit.*``), of Section 2's statements and of the model
self-checks (``model.*``).

The ``decide_*`` functions turn a study result of :mod:`analysis.studies.audit`,
:mod:`analysis.studies.section2` or :mod:`analysis.studies.model_checks` into a record
(:func:`_result`); every claim is a row of :data:`CLAIMS`; :func:`audit_claims` gives the
records of one audit run (report, command).

A printed equation ``holds`` (identical to the derivation up to an additive constant in an
energy or a position), ``holds-after-correction`` (a listed typo hypothesis makes it
identical), ``fails`` (a symbolic difference, its worst sample a ``counterexample``
re-evaluated in 50 digits; the severity from its effect on the motion:
:func:`equation_severity`) or is ``inconclusive`` (symbolic and numeric evidence disagree,
or the residual at the witness vanishes in high precision).  Summaries: :data:`REASONS`.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import sympy as sp

from analysis.claims.registry import ClaimResult, record, register
from analysis.config import Config, reproduce_command
from analysis.config.sections.audit import AuditSettings
from analysis.studies import audit as aud
from analysis.studies import model_checks as mc
from analysis.studies import section2 as s2
from models import printed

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
    "eq22.inconclusive": "symbolically nonzero, but the difference vanishes at the witness in "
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
    "sign.inconclusive": "the difference is not constant symbolically, but its slope vanishes at "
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
    "mass.holds": "the derived M is {derived}: the total mass of chassis and wheels",
    "mass.fails": "the derived reduced model's M is {derived}, not the total mass {printed}: it "
                  "adds {difference} (the wheels' spin inertia reflected to the base; "
                  "{value:.4g} kg for the example wheels, {percent:.3g} % of the total mass "
                  "{total:.4g} kg)",
    "dimensions.holds": "every dimension agrees ({items})",
    "dimension": "{name}: printed {printed}, derived {derived}",
    "lda.holds": "with A(r, s) = {A} from (9)-(11), the printed combination (d/dt dL/dr' - "
                 "dL/dr - f) - A^T (d/dt dL/ds' - dL/ds) annihilates every constraint force "
                 "exactly (P A*^T = 0, rank {rank}) and the torques act only on r: it is the "
                 "projected equations of motion",
    "lda.fails": "the printed form does not eliminate the constraint forces: P A*^T = "
                 "{residual} (rank {rank}, forces only in r: {forces_only_in_r})",
}
"""Reason code -> the template of a summary or of a part of one (``eq.*``, ``motion.*``: a
printed equation; ``eq22.*``, ``sign.*``: the pair claims; the others: the Section 2
statements and the self-checks), or (``effect.*``) of why an equation's difference matters."""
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
    """The words of :data:`REASONS` for ``code`` with ``values`` (it may use only some)."""
    return REASONS[code].format(**values)


def _hp(hp, quantity: str, **extra: Any) -> dict[str, Any] | None:
    """The ``high_precision`` field of a 50-digit value (sense ``==0``); None without one."""
    return None if hp is None else {**hp.record("==0"), "sense": "==0", "quantity": quantity,
                                    **extra}


def _verdict(exact: bool, numeric_ok: bool, hp) -> str:
    """holds (exact and numeric comparison agree on zero), fails (both say nonzero and the
    50-digit value ``hp`` at the witness is nonzero), inconclusive otherwise."""
    if exact and numeric_ok:
        return "holds"
    if not exact and not numeric_ok and hp is not None and hp.violates("==0"):
        return "fails"
    return "inconclusive"


def _result(cid: str, config: Config, keys: tuple[str, ...] = (), *, verdict: str,
            numbers: dict[str, Any], severity: str, basis: dict[str, Any],
            evidence: tuple[str, ...] = ("symbolic",), on_fail: dict[str, Any] | None = None,
            **fields: Any) -> ClaimResult:
    """The record of ``cid`` with the ``verdict`` its decide function chose; on a ``fails``
    the evidence gains ``counterexample``, the numbers the ``severity_basis`` ``basis`` and
    ``on_fail``, the record ``severity``.  ``keys``: the ``--equation`` keys of ``reproduce``."""
    fails = verdict == "fails"
    return record(
        cid, verdict=verdict,
        numbers={**numbers, "severity_basis": basis, **(on_fail or {})} if fails else numbers,
        evidence=[*evidence, "counterexample"] if fails else list(evidence),
        severity=severity if fails else None, **fields,
        reproduce=reproduce_command("audit", config, "--json",
                                    *(f"--equation {key}" for key in keys)))


def claim_id(key: str) -> str:
    """Claim id of the printed equation ``key`` (``"audit.eq16"``)."""
    return f"audit.eq{key}"


# ------------------------------------------------------------------ one printed equation
def _effect(a: aud.EquationAudit) -> dict[str, Any]:
    """The audit's effect on the motion, led by the reason of the equation's kind."""
    cp = a.counterpart
    reason = REASONS.get(f"effect.{cp.mode}")
    if not a.effect or reason is None or (cp.mode == "residual" and cp.pair is not None):
        return dict(a.effect)
    return {"changes_motion": a.effect["changes_motion"], "reason": reason, **a.effect}


def _notes(a: aud.EquationAudit) -> list[str]:
    notes: list[str] = []
    dim, cp = a.dimensions, a.counterpart
    if not dim["consistent"]:
        notes.append("dimensionally inconsistent: " + "; ".join(
            f"{b['term'] if 'term' in b else 'component ' + str(b['component'])} has "
            f"{b['dimension']}, expected {b['expected']}"
            for b in dim.get("inconsistent_terms", []) or
            dim.get("F", {}).get("inconsistent_terms", []) +
            dim.get("tau", {}).get("inconsistent_terms", [])))
    if a.comparison.zero and cp.mode == "potential":
        notes.append("equal to the derived potential up to an additive constant")
    if a.comparison.zero and cp.mode == "vector" and cp.kind == "position":
        notes.append("equal to the derived position up to a constant offset (height datum)")
    if a.equation.key in _CROSS_REFERENCES:
        notes.append(_CROSS_REFERENCES[a.equation.key])
    return notes


# a CorrectionCheck's fields renamed in the record (a None, not evaluated, is left out)
_CORRECTION_KEYS = {"description": "correction", "holds": "makes_it_hold",
                    "max_rel_residual": "max_relative_residual"}


def _after_correction(a: aud.EquationAudit) -> bool | None:
    """Whether the difference left by the first listed typo correction changes the motion."""
    return a.corrections[0].changes_motion_after_correction if a.corrections else None


def _typo(a: aud.EquationAudit, effect: dict) -> bool:
    """Changes the motion only read literally: a dimensional typo, whose correction leaves
    a difference that does not change the motion."""
    return bool(effect.get("changes_motion")) and not a.dimensions["consistent"] \
        and _after_correction(a) is False


def _motion(a: aud.EquationAudit, effect: dict) -> str:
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


_SEVERITY_RULES: dict[str, tuple[str, str]] = {
    "typo": ("cosmetic", "dimensionally inconsistent as printed (a typo); after the typo "
                         "correction the remaining difference leaves T and V unchanged"),
    "moves": ("changes-the-motion", "the difference changes the equations of motion "
                                    "(effect_on_motion)"),
    "vector": ("cosmetic", "T and V are unchanged: a convention with no effect on the motion"),
    "other": ("changes-a-conclusion", "the motion is unchanged, but the quantity the equation "
                                      "states is wrong at the witness"),
}
"""Kind of a failing equation's difference -> its severity and the rule in words."""


def equation_severity(a: aud.EquationAudit, effect: dict) -> tuple[str, dict[str, Any]]:
    """Severity of a failing printed equation and its basis (the computed facts and the rule):
    the first kind of :data:`_SEVERITY_RULES` that fits its difference (:func:`_typo`; it
    changes the equations of motion; a body vector; other: the stated quantity is wrong)."""
    moves, hp = bool(effect.get("changes_motion")), a.witness_residual
    kind = ("typo" if _typo(a, effect) else "moves" if moves else
            "vector" if a.counterpart.mode == "vector" else "other")
    severity, rule = _SEVERITY_RULES[kind]
    return severity, {
        "changes_motion_as_printed": moves,
        "dimensionally_consistent": a.dimensions["consistent"],
        "changes_motion_after_typo_correction": _after_correction(a),
        "equation_kind": a.counterpart.mode,
        # residual forms: the derived motion violates the printed equation by this much
        **({} if hp is None else {"printed_minus_derived_at_witness_50_digits": hp.value.value}),
        "rule": rule}


def decide_equation(a: aud.EquationAudit, config: Config) -> ClaimResult:
    """The claim ``audit.eq<key>`` of one printed equation's audit
    (:func:`analysis.studies.audit.audit_equation`; ``config`` only for ``reproduce``)."""
    cmp_, hp, key = a.comparison, a.witness_residual, a.equation.key
    effect = _effect(a)
    fix = next((c.description for c in a.corrections if c.holds), None)
    if cmp_.zero and a.numeric_agreement and not a.dimensions["consistent"]:
        verdict = "inconclusive"
        summary = _say("eq.inconsistent")
    elif cmp_.zero and a.numeric_agreement:
        verdict = "holds"
        summary = _say("eq.holds_constant" if a.allow_constant else "eq.holds")
    elif cmp_.zero != a.numeric_agreement:
        verdict = "inconclusive"
        summary = _say("eq.disagree", zero=cmp_.zero, residual=cmp_.max_rel_residual)
    elif fix is not None:
        verdict = "holds-after-correction"
        summary = _say("eq.corrected", fix=fix)
    elif hp is None or not hp.value.violates("==0"):
        verdict = "inconclusive"
        summary = _say("eq.vanishes")
    else:
        verdict = "fails"
        after = _say("eq.after", correction=a.corrections[0].description) \
            if _after_correction(a) is False else ""
        summary = _say("eq.fails", residual=cmp_.max_rel_residual,
                       at_witness=float(hp.value.value), motion=_say(_motion(a, effect)),
                       uncorrected=_say("eq.uncorrected", after=after) if a.corrections else "")
    severity, basis = equation_severity(a, effect)
    disagree = verdict == "inconclusive" and cmp_.zero != a.numeric_agreement
    return _result(
        claim_id(key), config, (key,), verdict=verdict, summary=summary,
        numbers={"max_relative_residual": cmp_.max_rel_residual, "tolerance": a.tolerance,
                 "n_samples": a.n_samples, "seed": a.seed, "symbolically_identical": cmp_.zero,
                 "dimensions": a.dimensions, "effect_on_motion": effect,
                 "corrections": [{_CORRECTION_KEYS.get(k, k): v for k, v in asdict(c).items()
                                  if v is not None} for c in a.corrections]},
        evidence=("symbolic", "sampled") if disagree else ("symbolic",), severity=severity,
        basis=basis,
        witness={**a.witness, **_WITNESS_MEANINGS.get(a.counterpart.mode, {}),
                 **({} if hp is None else {"high_precision_point": hp.point})},
        differing_terms=[{"side": "printed only", "term": t} for t in cmp_.only_printed]
        + [{"side": "derived only", "term": t} for t in cmp_.only_derived],
        notes=_notes(a),
        correction={"kind": "typo", "text": fix} if verdict == "holds-after-correction" else None,
        high_precision=None if hp is None or verdict not in ("fails", "inconclusive") else _hp(
            hp.value, "printed - derived at the witness", expression=hp.expression,
            component=hp.component))


# ------------------------------------------------------------------ consistency of the paper
def decide_eq22(r: aud.Eq22Check, config: Config) -> ClaimResult:
    """``audit.eq22_from_16_17``: ``holds`` iff the printed (22) follows exactly from the
    printed (16)-(17), else by :func:`_verdict`; the severity by whether the difference
    vanishes at the paper's parameters (a wrong derivation step, the same motion) or not."""
    d, same = r.difference, r.zero_at_paper_parameters
    verdict = _verdict(r.zero, r.zero, r.high_precision)
    return _result(
        "audit.eq22_from_16_17", config, ("22",), verdict=verdict,
        summary=_say(f"eq22.{verdict}", difference=d,
                     effect=_say("eq22.same_motion" if same else "eq22.other_motion")),
        numbers={"difference": str(d), "max_abs_difference": r.max_abs_difference,
                 "difference_at_paper_parameters": str(r.difference_at_paper_parameters)},
        severity="changes-a-conclusion" if same else "changes-the-motion",
        basis={"zero_at_paper_parameters": same, "rule": "changes-a-conclusion if the "
               "difference vanishes at the paper's parameters, else changes-the-motion"},
        witness=r.witness,
        differing_terms=[{"side": "(16)cos+(17)sin minus (22)", "term": str(t)}
                         for t in sp.Add.make_args(d) if t != 0],
        high_precision=_hp(r.high_precision, "(16)cos + (17)sin - (22) at the witness"))


def decide_sign_convention(r: aud.SignConventionCheck, config: Config) -> ClaimResult:
    """``audit.eq4_eq13_sign_convention``: ``holds`` iff (13) is ``-m_p g z_bob(4)`` up to a
    constant, and that equals the derived potential and the potential part of (20) up to
    constants (exact differences); else by :func:`_verdict` (on the difference's d/dtheta)."""
    verdict = _verdict(r.holds, r.holds, r.high_precision)
    model_ok = r.errors_cancel and r.potential_sign_of_13 == -1
    fail_code = "sign.not_20" if model_ok else "sign.not_derived"
    return _result(
        "audit.eq4_eq13_sign_convention", config, ("4", "13"), verdict=verdict,
        summary=_say(fail_code if verdict == "fails" else f"sign.{verdict}",
                     with_printed_sign=r.with_printed_sign, minus_20=r.minus_20),
        numbers={"V_minus_derived_with_printed_sign": str(r.with_printed_sign),
                 "V_minus_derived_with_physical_sign": str(r.with_physical_sign),
                 "errors_cancel": r.errors_cancel,
                 "potential_sign_of_13": r.potential_sign_of_13,
                 "minus_m_p_g_z4_minus_potential_of_20": str(r.minus_20),
                 "consistent_with_20": r.consistent_with_20},
        severity="changes-a-conclusion" if model_ok else "changes-the-motion",
        basis={"model_potential_right": model_ok, "consistent_with_20": r.consistent_with_20,
               "rule": "changes-the-motion if the model's potential is wrong, else "
                       "changes-a-conclusion (only the energy (20) disagrees)"},
        witness=r.witness,
        high_precision=_hp(r.high_precision, "d/dtheta of the offending potential difference"))


# ------------------------------------------------------------------ Section 2 statements
def decide_total_mass(r: s2.TotalMassCheck, config: Config) -> ClaimResult:
    """``audit.M_total_mass``: the derived reduced ``M`` equals ``m_c + 2 m_w`` exactly, or
    not (the difference, exact, and its value at a wheel-level robot)."""
    verdict = "holds" if r.equal else "fails"
    return _result(
        "audit.M_total_mass", config, verdict=verdict,
        summary=_say("mass.holds", derived=r.derived) if r.equal else _say(
            "mass.fails", derived=r.derived, printed=r.printed, difference=r.difference,
            value=r.value, percent=100 * r.value / r.printed_value, total=r.printed_value),
        numbers={"derived_M": r.derived, "printed_M": r.printed, "difference": r.difference,
                 "difference_at_example": r.value, "example_wheel_params": r.params},
        severity="cosmetic", basis={"rule": "a parameter reading: the simulated motion with "
                                            "the paper's M = 1 kg is unchanged"},
        witness=None if r.equal else {"wheel_params": r.params, "difference_kg": r.value})


def _dimension_words(items: dict[str, dict[str, Any]]) -> str:
    return "; ".join(_say("dimension", name=k, printed=v["printed"], derived=v["derived"])
                     for k, v in items.items())


def decide_dimensions(r: s2.DimensionsCheck, config: Config) -> ClaimResult:
    """``audit.dimensions``: every printed dimension equals the derived model's."""
    bad = {k: v for k, v in r.items.items() if not v["agree"]}
    shown = {k: v for k, v in r.items.items()
             if not isinstance(v["printed"], list) or k != "state_vector"}
    verdict = "fails" if bad else "holds"
    return _result(
        "audit.dimensions", config, verdict=verdict,
        summary=_dimension_words(bad) if bad else _say("dimensions.holds",
                                                       items=_dimension_words(shown)),
        numbers={"items": r.items}, severity="cosmetic", basis={"rule": "a dimension count"},
        witness=bad or None)


def decide_lagrange_dalembert(r: s2.LagrangeDAlembertCheck, config: Config) -> ClaimResult:
    """``audit.lagrange_dalembert``: the printed form eliminates the constraint forces
    exactly, has full rank and the forces enter only through r."""
    verdict = "holds" if r.holds else "fails"
    return _result(
        "audit.lagrange_dalembert", config, verdict=verdict,
        summary=_say(f"lda.{verdict}", A=r.A, rank=r.rank, residual=r.residual,
                     forces_only_in_r=r.forces_only_in_r),
        numbers={"sign": r.sign, "P_times_A_star_T": r.residual, "rank": r.rank,
                 "forces_only_in_r": r.forces_only_in_r, "A": r.A},
        severity="changes-the-motion", basis={"rule": "the printed form keeps constraint forces"},
        witness=None if r.holds else {"P_times_A_star_T": r.residual})


# ------------------------------------------------------------------ model self-checks
def decide_reduction(r: mc.ReductionCheck, config: Config) -> ClaimResult:
    """``model.reduction``: the reduced model's accelerations against the full model's (exact
    difference, random states, the witness in 50 digits: :func:`_verdict`)."""
    verdict = _verdict(r.symbolic_zero, r.max_err < r.tolerance, r.high_precision)
    return _result(
        "model.reduction", config, verdict=verdict,
        summary=_say("reduction", err=r.max_err, n=r.n, tol=r.tolerance, symbolic=_say(
            "reduction.exact" if r.symbolic_zero else "reduction.nonzero")),
        numbers={"symbolic_zero": r.symbolic_zero, "max_relative_acceleration_error": r.max_err,
                 "max_lateral_acceleration_constraint_error": r.max_lateral_err,
                 "n_states": r.n, "seed": r.seed, "tolerance": r.tolerance,
                 "effective_M": str(r.M), "effective_J": str(r.J),
                 "F_from_wheel_torques": str(r.F), "tau_from_wheel_torques": str(r.tau)},
        evidence=("symbolic", "sampled"), severity="changes-the-motion",
        basis={"max_relative_acceleration_error": r.max_err, "tolerance": r.tolerance,
               "rule": "the reduced accelerations differ from the full model's"},
        on_fail={"symbolic_difference": list(r.difference)},
        witness=r.witness if verdict != "holds" else None,
        notes=[f"derived parameter map: M = {r.M}, J = {r.J}, m = m_p",
               f"derived input map: F = {r.F}, tau = {r.tau}"],
        high_precision=_hp(r.high_precision, f"row {r.high_precision_row} of the symbolic "
                           "difference at the witness, with the full model's accelerations"))


def decide_energy_conservation(r: mc.EnergyCheck, config: Config) -> ClaimResult:
    """``model.energy_conservation``: ``holds`` if every run's relative energy drift and the
    paper form's lateral velocity stay below the tolerance, else ``fails``."""
    runs, tol = r.runs, r.tolerance
    paper = next(d for d in runs if d.form == "paper")
    ok = all(d.max_rel_drift < tol for d in runs) and paper.max_lateral < tol
    verdict = "holds" if ok else "fails"
    bad = [d.form for d in runs if d.max_rel_drift >= tol]
    return _result(
        "model.energy_conservation", config, verdict=verdict,
        summary=_say("energy", runs=", ".join(_say("energy.run", form=d.form,
                                                   drift=d.max_rel_drift) for d in runs),
                     lateral=paper.max_lateral, tol=tol, method=r.method, rtol=r.rtol),
        numbers={"t_final": r.t_final, "rtol": r.rtol, "atol": r.atol, "method": r.method,
                 "tolerance": tol,
                 **{f"{d.form}_max_rel_energy_drift": d.max_rel_drift for d in runs},
                 **{f"{d.form}_nfev": d.nfev for d in runs},
                 "paper_max_lateral_velocity": paper.max_lateral},
        evidence=("simulated",), severity="changes-the-motion",
        basis={"drifting_runs": bad,
               "rule": "the unforced motion does not conserve energy (or the constraint)"},
        witness=None if ok else {"drifting_runs": bad,
                                 "lateral_drift": paper.max_lateral >= tol})


def decide_cartpole(r: mc.CartpoleCheck, config: Config) -> ClaimResult:
    """``model.cartpole_limit``: exact match with the yaw decoupled, and numeric agreement
    (:func:`_verdict`)."""
    verdict = _verdict(r.symbolic_zero and r.yaw_decoupled, r.max_err < r.tolerance,
                       r.high_precision)
    return _result(
        "model.cartpole_limit", config, verdict=verdict,
        summary=_say("cartpole", symbolic_zero=r.symbolic_zero,
                     yaw_decoupled=r.yaw_decoupled, err=r.max_err, n=r.n, tol=r.tolerance),
        numbers={"symbolic_zero": r.symbolic_zero,
                 "yaw_decoupled_in_mass_matrix": r.yaw_decoupled,
                 "max_relative_error": r.max_err, "n_states": r.n, "seed": r.seed,
                 "tolerance": r.tolerance},
        evidence=("symbolic", "sampled"), severity="changes-the-motion",
        basis={"max_relative_error": r.max_err, "tolerance": r.tolerance,
               "rule": "the accelerations differ from the cart-pole's"},
        witness=r.witness if verdict != "holds" else None,
        high_precision=_hp(r.high_precision,
                           "largest entry of (cart-pole - model) equations at the witness"))


# ------------------------------------------------------------------ the claims
def _audit(config: Config, quick: bool, key: str) -> aud.AuditStudy:
    """The audit of the printed equation ``key`` alone, at the config's sample points."""
    return aud.run_audit(AuditSettings.from_config(config, quick), keys=(key,),
                         self_checks=False)


SECTION2 = (
    ("audit.M_total_mass", ("16", "17"),
     "M is the total mass of the WMR (Sec. 2): the M of (16)-(19) is m_c + 2 m_w",
     lambda *_: s2.total_mass_check(), decide_total_mass),
    ("audit.dimensions", ("14",),
     "The configuration space is SE(2) x S^1 x S^1 x S^1 with the 12-entry state vector [x, "
     "y, psi, phi_r, phi_l, theta, and their rates]; A*(q) of (14) is a 3 x 6 matrix and q a "
     "6 x 1 vector; the reduced system's manifold is SE(2) x S^1 (Sec. 2)",
     lambda *_: s2.dimensions_check(), decide_dimensions),
    ("audit.lagrange_dalembert", ("14",),
     "The Lagrange-d'Alembert equations as printed: with q = (r, s), delta s + A delta r = 0 "
     "and the forces only on r, d/dt dL/dr' - dL/dr - f = A(r, s) (d/dt dL/ds' - dL/ds) are "
     "the equations of motion (Sec. 2)",
     lambda *_: s2.lagrange_dalembert_check(), decide_lagrange_dalembert),
)
"""The rows of Section 2's statements (listed after the model self-checks)."""

CLAIMS = (
    *((claim_id(eq.key), eq.equations, f"{eq.title}: {eq.text}",
       lambda config, quick, key=eq.key: _audit(config, quick, key).equations[0],
       decide_equation) for eq in printed.ALL),
    ("audit.eq22_from_16_17", ("16", "17", "22"),
     "(16) x cos(psi) + (17) x sin(psi) gives (22), as the paper says",
     lambda config, quick: _audit(config, quick, "22").eq22, decide_eq22),
    ("audit.eq4_eq13_sign_convention", ("4", "13", "20"),
     "The potential (13), built on the bob height (4) as V = -m_p g z_bob, is the pendulum's "
     "potential with theta = 0 upright, the one in the swing-up energy (20) (equal up to a "
     "constant); so the sign conventions of (4) and (13) do not change the motion",
     lambda *_: aud.potential_sign_convention(), decide_sign_convention),
    ("model.reduction", ("9", "10", "11", "16", "17", "18", "19"),
     "Eliminating the wheel angles with (10)-(11) turns the differential-drive model into the "
     "knife-edge-with-pendulum model (16)-(19)", lambda *_: mc.reduction_check(),
     decide_reduction),
    ("model.cartpole_limit", ("16", "17", "18"),
     "With the heading frozen the model is the classical cart-pole (suite self-check)",
     lambda *_: mc.cartpole_check(), decide_cartpole),
    ("model.energy_conservation", ("16", "17", "18", "19"),
     "With zero inputs the derived model conserves the total energy and the nonholonomic "
     "constraint (suite self-check)", lambda *_: mc.energy_conservation_check(),
     decide_energy_conservation),
    *SECTION2,
)
"""Every audit and model claim as a row (id, equations, statement, study ``(config, quick)``,
decide function), in registration order (``model.*``: suite checks)."""

for _id, _equations, _statement, _study, _decide in CLAIMS:
    register(_id, _equations, _statement, "audit",
             kind="suite-check" if _id.startswith("model.") else "paper-claim")(
        lambda s, study=_study, decide=_decide: decide(study(s.config, s.quick), s.config))


def audit_claims(study: aud.AuditStudy, config: Config) -> list[ClaimResult]:
    """Every claim of an audit run, in report order (equations, consistency, self-checks;
    with the energy self-check, the Section 2 statements)."""
    out = [decide_equation(a, config) for a in study.equations]
    out += [decide(check, config) for check, decide in (
        (study.eq22, decide_eq22), (study.sign_convention, decide_sign_convention),
        (study.reduction, decide_reduction), (study.cartpole, decide_cartpole),
        (study.energy, decide_energy_conservation)) if check is not None]
    if study.energy is not None:
        out += [decide(check(config, False), config) for *_, check, decide in SECTION2]
    return out

"""Verdicts of the Section 3 stability claims (energy (21)-(27), D (28), S (29)), and helpers.

Each ``decide_*`` function turns a study result of :mod:`analysis.studies.lyapunov.energy`
(exact identities of :mod:`analysis.studies.lyapunov.symbolic`, sampled sign checks,
LaSalle runs) into the claim's :class:`~analysis.claims.registry.ClaimResult`: the
verdict is an expression of the computed values, every record names its evidence, every
``fails`` its severity (with the computed ``severity_basis`` in ``numbers``), every
``holds-after-correction`` its correction, and every counterexample *state* of a failing
sign or identity check is re-evaluated in 50 digits from the exact sympy expression
(``high_precision``): the fail stands only if the sign survives, else ``inconclusive``.
The claims are registered in :mod:`analysis.claims.lyapunov`; the helpers here are
shared with :mod:`analysis.claims.lyapunov.heading`.
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from analysis.claims.registry import REGISTRY, ClaimResult
from analysis.config import Config, reproduce_command
from analysis.config.sections.lyapunov import LyapunovSettings
from analysis.numerics import signcheck as sc
from analysis.numerics.lasalle import LaSalleResult
from analysis.numerics.signcheck import SignCheckResult
from analysis.studies.lyapunov import energy as est
from analysis.studies.lyapunov import symbolic as sym
from analysis.studies.lyapunov.context import Context, context
from models import printed as pr

SECTION = "lyapunov"
LAW_DEPENDENT = ("eq25", "eq30", "eq27", "eq29_lasalle", "eq38", "eq39", "eq43_46",
                 "trajectory")
"""Claim keys judged once per control law (ids ``lyapunov.<law>.<key>``); every other key
is one law-independent statement (id ``lyapunov.<key>``)."""


def claim_id(key: str, law: str | None) -> str:
    """The registry id of claim ``key`` (``law`` only for :data:`LAW_DEPENDENT` keys)."""
    return f"lyapunov.{law}.{key}" if key in LAW_DEPENDENT else f"lyapunov.{key}"


def study_context(config: Config, law: str, quick: bool = False) -> Context:
    """The study context of ``law``, the ``[lyapunov]`` settings resolved once for ``quick``.

    Parameters
    ----------
    config : Config
    law : str
        ``"printed"`` or ``"corrected"``.
    quick : bool
        Use the quick presets of :class:`~analysis.config.sections.lyapunov.LyapunovSettings`.
    """
    return context(config, law, LyapunovSettings.from_config(config, quick))


# --------------------------------------------------------------------------- helpers
def check_json(r: SignCheckResult) -> dict[str, Any]:
    """A sign check as the JSON record every claim's numbers use."""
    return {"claim": r.claim, "sense": r.sense, "verdict": r.verdict, "max_vdot": r.max_vdot,
            "sampled_max": r.sampled_max, "min_vdot": r.min_vdot,
            "violation_fraction": r.violation_fraction, "n_violations": r.n_violations,
            "n_nonfinite": r.n_nonfinite, "n_samples": r.n_samples, "seed": r.seed,
            "tolerance": r.tolerance, "counterexample": r.counterexample, "V": r.V,
            "vdot": r.vdot, "terms": r.terms, "positive_terms": r.positive_terms,
            "box": r.box, "constraint": r.constraint, "local_starts": r.local_starts}


def lasalle_json(r: LaSalleResult) -> dict[str, Any]:
    """A LaSalle run as JSON (the first ten equilibria)."""
    return {"largest_invariant": r.largest_invariant, "n_equilibria": r.n_equilibria,
            "n_equilibria_in_set": r.n_equilibria_in_set, "equilibria": r.equilibria[:10],
            "n_on_set": r.n_on_set, "n_left": r.n_left, "n_stayed": r.n_stayed,
            "fraction_left": r.fraction_left, "t_leave_median": r.t_leave_median,
            "t_leave_max": r.t_leave_max, "stayed": r.stayed, "band": r.band,
            "t_max": r.t_max, "n_exited_region": r.n_exited_region,
            "n_roots_in_excluded_disc": r.n_equilibria_outside_region}


def identity_json(i: sym.Identity) -> dict[str, Any]:
    """An exact identity as JSON: its text, whether it is proved, the residual (sympy)."""
    return {"identity": i.text, "proved": i.proved,
            "residual": "0" if i.proved else sp.sstr(i.residual)[:400],
            "method": "exact: trig of theta, psi as symbols, one fraction, remainder modulo "
                      "s^2 + c^2 - 1 (analysis.control.corrected.reduce_trig)"}


def witness_of(r: SignCheckResult) -> dict[str, Any]:
    """The witness of a failing sign check: worst state, V, Vdot and its terms."""
    return {"state": r.counterexample, "V": r.V, "Vdot": r.vdot, "terms": r.terms,
            "positive_terms": r.positive_terms}


def format_state(d: dict[str, float] | None) -> str:
    """``"x=1, y=2, ..."`` of the numeric entries of a state (``"-"`` if empty)."""
    if not d:
        return "-"
    return ", ".join(f"{k}={v:.4g}" for k, v in d.items() if isinstance(v, (int, float)))


def hp(ctx: Context, expr: sp.Expr, r: SignCheckResult, k=None) -> dict[str, Any] | None:
    """50-digit re-evaluation of ``expr`` at the worst state of ``r`` (in ``r.sense``)."""
    return sym.high_precision(expr, r.counterexample, ctx.p, ctx.k if k is None else k,
                             r.sense, double=r.vdot)


def survives(h: dict[str, Any] | None) -> bool:
    """Whether a high-precision record confirms the violation (False without a record)."""
    return bool(h and h.get("sign_survives"))


def fail_or_inconclusive(h: dict[str, Any] | None) -> str:
    """``fails`` if the counterexample's sign survives 50 digits, else ``inconclusive``."""
    return "fails" if survives(h) else "inconclusive"


def result(ctx: Context, key: str, verdict: str, summary: str, numbers: dict, *,
           evidence: list[str], witness: dict | None = None, notes: list[str] | None = None,
           primary: SignCheckResult | None = None, differing_terms: list[dict] | None = None,
           severity: tuple[str, Any] | None = None, correction: tuple[str, str] | None = None,
           high_precision: dict | None = None) -> ClaimResult:
    """The :class:`ClaimResult` of claim ``key`` (``"eq27"``) for the context's law.

    ``primary`` (the check the verdict rests on) fills the top-level ``max_vdot``,
    ``violation_fraction`` and ``counterexample`` numbers unless given, and the witness
    when it failed.  ``severity = (kind, basis)`` is kept only on a ``fails`` (basis into
    ``numbers["severity_basis"]``); ``correction = (kind, text)`` only on a
    ``holds-after-correction``.  ``reproduce`` is the ``lyapunov --claim --json`` command.
    """
    law = ctx.law if key in LAW_DEPENDENT else None
    cid = claim_id(key, law)
    c = REGISTRY[cid]
    nums = dict(numbers)
    if primary is not None:
        nums.setdefault("max_vdot", primary.max_vdot)
        nums.setdefault("violation_fraction", primary.violation_fraction)
        nums.setdefault("counterexample", primary.counterexample)
        if witness is None and primary.verdict == sc.FAILS:
            witness = witness_of(primary)
    sev = None
    if verdict == "fails":
        if severity is None:
            raise ValueError(f"{cid}: a fails needs a computed severity")
        sev = severity[0]
        nums["severity_basis"] = severity[1]
    corr = None
    if verdict == "holds-after-correction":
        if correction is None:
            raise ValueError(f"{cid}: a holds-after-correction needs its correction")
        corr = {"kind": correction[0], "text": correction[1]}
    opts = [f"--law {law}"] if law else []
    return ClaimResult(id=cid, equations=list(c.equations), statement=c.statement, kind=c.kind,
                       verdict=verdict, summary=summary, numbers=nums, witness=witness,
                       differing_terms=differing_terms or [], notes=notes or [],
                       reproduce=reproduce_command("lyapunov", ctx.config, *opts,
                                                   f"--claim {cid}", "--json"),
                       law=law, section=SECTION, evidence=evidence, severity=sev,
                       correction=corr, high_precision=high_precision)


def passed(r: SignCheckResult) -> bool:
    """The check did not fail (holds on the sampled box, or to rounding)."""
    return r.verdict != sc.FAILS


def identity_verdict(i: sym.Identity, h: dict | None) -> str:
    """``holds`` for a proved identity; else ``fails`` if the witness survives 50 digits."""
    return "holds" if i.proved else fail_or_inconclusive(h)


def proof_text(i: sym.Identity) -> str:
    return "proved (exact)" if i.proved else "not an identity"


LAW_CHANGE = ("law change", "the corrected law (analysis/control/corrected.py): a_d, nu_1 and "
              "tau solved from the derived model so that the intended identities hold exactly")


def energy_severity(ctx: Context) -> tuple[str, dict[str, Any]]:
    """Severity of an error in the energy rate: does the printed law's swing-up run move E
    away from 0 (the motion changes), or only the argument?"""
    pctx = study_context(ctx.config, "printed", ctx.st.quick)
    run = est.swing_simulation(pctx, pctx.st.swing_t_final)
    away = abs(run["E_end"]) > abs(run["E0"])
    return ("changes-the-motion" if away else "changes-a-conclusion",
            {"printed_law_swing_up_run": dict(run), "E_moves_away_from_0": away,
             "rule": "changes-the-motion if the printed law (30), designed on this rate, takes "
                     "|E| up from the configured start; else changes-a-conclusion"})


# --------------------------------------------------------------------------- energy
def decide_eq21(ctx: Context, res: est.ResidualStudy, ident: sym.Identity) -> ClaimResult:
    """(21) is the chain rule of (20): proved exactly, or a counterexample state."""
    r = res.residual
    h = None if ident.proved else hp(ctx, sym.with_loop(ident.residual, sym.closed_loop(ctx.law)),
                                     r)
    verdict = identity_verdict(ident, h)
    return result(
        ctx, "eq21", verdict,
        f"d/dt E (20) = (21) for every thetaddot: {proof_text(ident)}; the AD Edot along the "
        f"closed loop matches (21) to {r.max_vdot:.2e} on {r.n_samples} Sobol states.",
        {"identity": identity_json(ident), "residual_check": check_json(r)},
        evidence=["symbolic"] + ([] if ident.proved else ["counterexample"]), primary=r,
        severity=energy_severity(ctx) if verdict == "fails" else None, high_precision=h)


def decide_eq22(ctx: Context, res: est.ResidualStudy,
                step: tuple[sym.Identity, sym.Identity, bool],
                at: SignCheckResult | None = None) -> ClaimResult:
    """The derivation step (21) -> (23) from (18) and (22): exact.

    ``at``: the check whose worst state is the counterexample state (default: (22)'s).
    """
    ident, flipped, uses_F = step
    r = res.residual
    h = None
    if not ident.proved:
        state = (at or r).counterexample
        h = sym.high_precision(sym.with_loop(ident.residual, sym.closed_loop(ctx.law)), state,
                              ctx.p, ctx.k, "==0")
        h = h if h is None else {**h, "quantity": "(21)|(18) - (23) at the state, accelerations "
                                 "of the closed loop"}
    verdict = identity_verdict(ident, h)
    summary = (f"Substituting thetaddot from the printed (18) into (21): the printed (23) "
               f"{proof_text(ident)}; the result is (23) with the overall sign flipped, "
               f"{'proved exactly' if flipped.proved else 'not even that'}. The step does "
               f"{'' if uses_F else 'not '}use (22) (the result has {'' if uses_F else 'no '}F). "
               f"(22) itself, as a model equation, is audit.eq22: it misses m l psidot^2 sin "
               f"theta, {res.alternative.max_vdot:.1e} N after adding it vs {r.max_vdot:.3g} N.")
    return result(
        ctx, "eq22", verdict, summary,
        {"derivation_step": identity_json(ident), "sign_flipped_step": identity_json(flipped),
         "step_uses_22": uses_F, "eq22_residual_check": check_json(r),
         "eq22_with_centripetal_term": check_json(res.alternative)},
        evidence=["symbolic"] + ([] if ident.proved else ["counterexample"]),
        severity=energy_severity(ctx) if verdict == "fails" else None, high_precision=h,
        notes=["Statement of this record: the algebra from (21), (18) and (22) to (23). The "
               "model equation (22) is judged once, by audit.eq22."])


def decide_eq23(ctx: Context, res: est.ResidualStudy,
                ids: tuple[sym.Identity, sym.Identity]) -> ClaimResult:
    """(23) along the derived model (any input): exact, with the sign-flipped form."""
    ident, flipped = ids
    r = res.residual
    h = None if ident.proved else hp(ctx, sym.with_loop(ident.residual, sym.closed_loop(ctx.law)),
                                     r)
    verdict = identity_verdict(ident, h)
    return result(
        ctx, "eq23", verdict,
        f"Along the derived model, for any force (a_l = vdot), Edot = (23) "
        f"{proof_text(ident)} (AD residual up to {r.max_vdot:.3g} J/s); Edot = -m l [a_l - "
        f"l psidot^2 sin theta] cos theta thetadot (sign flipped) "
        f"{'proved exactly' if flipped.proved else 'fails too'}.",
        {"identity": identity_json(ident), "sign_flipped": identity_json(flipped),
         "residual_check": check_json(r), "sign_flipped_check": check_json(res.alternative),
         "correction_hypothesis": pr.STABILITY_CORRECTIONS["23"][0].description},
        evidence=["symbolic"] + ([] if ident.proved else ["counterexample"]), primary=r,
        severity=energy_severity(ctx) if verdict == "fails" else None, high_precision=h,
        notes=["The sign error propagates: (24) chosen for the printed (23) makes the printed "
               "law pump |E| up (severity basis: its swing-up run). See lyapunov.eq22 for the "
               "derivation step and simulate.law_change.a_d.energy_sign for (24)."])


def decide_eq25(ctx: Context, res: est.Eq25Study,
                ids: tuple[sym.Identity, sym.Identity]) -> ClaimResult:
    """(25) under F of (30): exact as printed, exact with the factor E, or a counterexample."""
    printed, factor_E = ids
    r, rc, rs = res.residual, res.with_factor_E, res.sign_Edot
    corrected = ctx.law == "corrected"
    h = None
    if printed.proved:
        verdict = "holds-after-correction" if corrected else "holds"
    elif factor_E.proved:
        verdict = "holds-after-correction"
    else:
        h = hp(ctx, printed.residual, r, ctx.k_swing)
        verdict = fail_or_inconclusive(h)
    corr = ("typo", f"{pr.STABILITY_CORRECTIONS['25'][0].description}"
            + (" (under the corrected law's F)" if corrected else ""))
    if printed.proved:
        corr = LAW_CHANGE
    return result(
        ctx, "eq25", verdict,
        f"With F of (30) ({ctx.law} law, k_p = k_v = 0): Edot = (25) {proof_text(printed)} "
        f"(AD residual {r.max_vdot:.3g} J/s); Edot = -m l k_E E thetadot^2 cos^2 theta (the "
        f"factor E) {proof_text(factor_E)} (AD residual {rc.max_vdot:.2e}). The sign (25) "
        f"states, Edot <= 0, {rs.verdict} (max {rs.max_vdot:.3g} J/s at E = {rs.V:.3g} J): "
        f"Edot <= 0 could not bring E < 0 up to 0 (start E = {res.E_initial:.3g} J).",
        {"identity_25": identity_json(printed), "identity_with_factor_E": identity_json(factor_E),
         "residual_check": check_json(r), "with_factor_E": check_json(rc),
         "sign_Edot_nonpositive": check_json(rs),
         "sign_Edot_high_precision": hp(ctx, sym.no_pd(sym.energy_rate(sym.closed_loop(ctx.law))),
                                        rs, ctx.k_swing) if rs.verdict == sc.FAILS else None,
         "E_initial": res.E_initial, "gains": dict(res.gains)},
        evidence=["symbolic"] + (["counterexample"] if verdict in ("fails", "inconclusive")
                                 else []),
        primary=rc if verdict == "holds-after-correction" else r,
        severity=energy_severity(ctx) if verdict == "fails" else None, correction=corr,
        high_precision=h,
        notes=["Checked with k_p = k_v = 0 (the law (30), before the PD terms of (40)). "
               "Whether E converges is judged by lyapunov.<law>.eq27 and .eq29_lasalle.",
               "simulate.law_change.Edot.factor_E is the correction record of this claim."])


def decide_eq30(ctx: Context, res: est.ResidualStudy, ident: sym.Identity) -> ClaimResult:
    """(30) gives ``a_l = a_d`` exactly, or a counterexample state."""
    r, rc = res.residual, res.alternative
    h = None if ident.proved else hp(ctx, ident.residual, r, ctx.k_swing)
    verdict = identity_verdict(ident, h)
    if verdict == "holds" and ctx.law == "corrected":
        verdict = "holds-after-correction"
    summary = (f"Along the derived closed loop with k_p = k_v = 0, vdot = a_d "
               f"{proof_text(ident)} (AD: |vdot - a_d| up to {r.max_vdot:.3g} m/s^2).")
    if not ident.proved:
        summary += (f" The gap is the bob's centripetal force that (22) omits, "
                    f"m l psidot^2 sin theta / (M + m sin^2 theta), to {rc.max_vdot:.1e}.")
    return result(
        ctx, "eq30", verdict, summary,
        {"identity": identity_json(ident), "residual_check": check_json(r),
         "gap_explained": check_json(rc)},
        evidence=["symbolic"] + ([] if ident.proved else ["counterexample"]), primary=r,
        severity=("changes-the-motion", {"max_abs_vdot_minus_a_d": r.max_vdot,
                                         "rule": "the realised forward acceleration differs "
                                                 "from the commanded one: the closed loop "
                                                 "changes"}) if verdict == "fails" else None,
        correction=LAW_CHANGE, high_precision=h,
        notes=["The corrected law's nu_1 is solved from the derived equations; its a_d differs "
               "from (24) (sign of the k_E term, no cos theta on the centripetal term)."])


def decide_eq26(ctx: Context, res: est.Eq26Study) -> ClaimResult:
    """(26) fails if V_E vanishes exactly at a state other than the upright one."""
    w = res.witness
    zero = res.exact_zero
    verdict = "fails" if zero else "inconclusive"
    return result(
        ctx, "eq26", verdict,
        (f"V_E vanishes exactly (sympy) at (theta, thetadot) = ({w['theta_exact']}, "
         f"{w['thetad_exact']}), a state of the homoclinic curve E = 0 other than the upright "
         f"one, and on all {res.n_zeros} sampled points of that curve (max |V_E| "
         f"{res.max_abs_V_E:.1e}): positive semidefinite, not definite, in (theta, thetadot)."
         if zero else
         f"No zero of V_E off the upright state found (exact witness V_E = {w['V_exact']}); "
         f"positive definiteness is not proved by this check."),
        {"exact_witness": {k: str(v) for k, v in w.items()}, "exact_zero": zero,
         "zeros_checked": res.n_zeros, "max_V_E_on_curve": res.max_abs_V_E,
         "m": res.m, "l": res.l, "g": res.g},
        evidence=["symbolic", "counterexample"] if zero else ["symbolic"],
        witness={k: str(v) for k, v in w.items()},
        severity=("changes-a-conclusion", {"exact_zero_off_upright": zero,
                                           "zeros_on_sampled_curve": res.n_zeros,
                                           "rule": "LaSalle with V_E then gives convergence to "
                                                   "the level E = 0, not to the upright state"})
        if verdict == "fails" else None,
        notes=["V_E is positive definite as a function of E, enough for E -> 0; it is no "
               "Lyapunov function of the upright state. The witness is exact, so no "
               "floating-point re-evaluation is needed."])


def decide_eq27(ctx: Context, res: est.Eq27Study, ident: sym.Identity) -> ClaimResult:
    """(27): the closed form exactly and its sign by factorisation, else the sampled sign."""
    r, rpd = res.sign, res.with_pd
    c, _ = sym.eq27_sign_factor()
    c_val = sym.coefficient_value(c, ctx.p, ctx.k)
    loop = sym.closed_loop(ctx.law)
    E = pr.LAW20.expr
    vdot_exact = E * sym.no_pd(sym.energy_rate(loop))
    h = h_pd = None
    if rpd.verdict == sc.FAILS:
        h_pd = hp(ctx, E * sym.energy_rate(loop), rpd)
    if ident.proved:
        sign_ok = c_val >= 0
        verdict = "holds" if sign_ok else "fails"
        sign_text = (f"proved: V_E dot = -(m l k_E) (E thetadot cos theta)^2 with m l k_E = "
                     f"{c_val:.4g} {'>= 0' if sign_ok else '< 0'}")
    else:
        h = hp(ctx, vdot_exact, r, ctx.k_swing) if r.verdict == sc.FAILS else None
        verdict = fail_or_inconclusive(h) if r.verdict == sc.FAILS else "fails"
        sign_text = (f"{r.verdict} (max {r.max_vdot:.3g} W*J, violations "
                     f"{100 * r.violation_fraction:.1f} % of {r.n_samples})")
    if verdict == "holds" and ctx.law == "corrected":
        verdict = "holds-after-correction"
    pd_text = (f"With the PD terms of (40) V_E dot <= 0 {rpd.verdict} (max {rpd.max_vdot:.3g}, "
               f"{100 * rpd.violation_fraction:.1f} % of the samples)")
    summary = (f"Under F of (30) ({ctx.law} law, k_p = k_v = 0): V_E dot = (27) "
               f"{proof_text(ident)}; V_E dot <= 0 {sign_text}. {pd_text}: the claim is "
               f"restricted to k_p = k_v = 0.")
    if r.verdict == sc.FAILS and not ident.proved:
        summary += f" Worst state: {format_state(r.counterexample)}; driven by " + \
            ", ".join(r.positive_terms) + "."
    sev_basis = {"V_E_dot_violation_fraction": r.violation_fraction,
                 "max_V_E_dot": r.max_vdot, "closed_form_proved": ident.proved,
                 "rule": "V_E dot <= 0 is the premise of the LaSalle argument (29): "
                         "changes-a-conclusion if it fails; cosmetic if only the closed form "
                         "is wrong and the sign holds"}
    sign_failed = (ident.proved and c_val < 0) or (not ident.proved and r.verdict == sc.FAILS)
    return result(
        ctx, "eq27", verdict, summary,
        {"identity": identity_json(ident), "sign_coefficient_m_l_k_E": c_val,
         "sign_check": check_json(r), "closed_form_check": check_json(res.closed_form),
         "with_pd_terms": check_json(rpd), "with_pd_terms_high_precision": h_pd},
        evidence=(["symbolic", "sampled"] if ident.proved
                  else ["sampled", "counterexample"]),
        primary=r,
        severity=("changes-a-conclusion" if sign_failed else "cosmetic", sev_basis)
        if verdict == "fails" else None,
        correction=("law change",
                    f"corrected law; (27) is stated for F of (30), i.e. k_p = k_v = 0 (with the "
                    f"PD terms of "
                    f"(40) V_E dot > 0 on {100 * rpd.violation_fraction:.0f} % of the samples "
                    f"(max {rpd.max_vdot:.3g})"),
        high_precision=h,
        notes=["V_E dot is affine in (k_E, k_p, k_v); the terms are k_E dVdot/dk_E, "
               "k_p dVdot/dk_p + k_v dVdot/dk_v (AD) and the gain-free rest.",
               "Section 5 concedes that the PD terms of (40) change Edot; the PD check "
               "quantifies how much (with_pd_terms, its worst state re-evaluated in 50 "
               "digits)."])


# --------------------------------------------------------------------------- D, S
def decide_eq28(ctx: Context, res: est.Eq28Study) -> ClaimResult:
    """(28): the paper's initial condition is in D (exact membership), with both runs."""
    th0, thd0, in_D = res.theta0, res.thetad0, res.in_D
    runs = "; ".join(f"{law} law E {r['E0']:.3f} J -> {r['E_end']:.3g} J in {r['t_final']:g} s"
                     for law, r in res.swing_up_runs.items())
    return result(
        ctx, "eq28", "holds" if in_D else "fails",
        f"The paper's own initial condition (theta, thetadot) = ({th0:.4f}, {thd0:g}) is "
        f"{'inside' if in_D else 'outside'} D (exact: {pr.STAB28.text}). From it the law (30) "
        f"runs: {runs}.",
        {"initial_theta": th0, "initial_thetadot": thd0, "initial_in_D": in_D,
         "swing_up_runs": {k: dict(v) for k, v in res.swing_up_runs.items()},
         "D": pr.STAB28.text},
        evidence=["symbolic", "simulated"],
        witness={"theta": th0, "thetadot": thd0, "in_D": in_D},
        severity=("changes-a-conclusion", {"initial_in_D": in_D,
                                           "rule": "the paper's experiment starts outside the "
                                                   "domain its convergence claim assumes"})
        if not in_D else None,
        notes=["thetadot = 0 is excluded by D although trajectories leave thetadot = 0 at once "
               "(gravity); only the equilibria (theta = 0 or pi, thetadot = 0) are fixed."])


def decide_eq29(ctx: Context, res: est.Eq29Study) -> ClaimResult:
    """(29): S = {V_E dot = 0} and S subset of D, at exact test points."""
    a, b, c = res.S_not_in_D, res.zeros_outside_S, res.S_with_nonzero_vdot
    bad = bool(a or b or c)
    parts = []
    if a:
        parts.append(f"S is not a subset of D: (theta, thetadot) = ({a[0]['theta']}, "
                     f"{a[0]['thetadot']}) is in S but not in D")
    if b:
        parts.append(f"S misses zeros of V_E dot (27): at ({b[0]['theta']}, {b[0]['thetadot']}) "
                     f"E = 0 exactly, V_E dot = 0, but the state is not in S")
    if c:
        parts.append(f"S contains ({c[0]['theta']}, {c[0]['thetadot']}) where V_E dot != 0")
    summary = ("; ".join(parts) + " (exact, sympy)." if bad else
               f"S = {{V_E dot = 0}} and S subset of D at all {res.n_points} exact test points "
               f"(one on each piece of the zero set): never a proof.")
    return result(
        ctx, "eq29", "fails" if bad else "holds", summary,
        {"points": res.points, "S_not_in_D": a, "zeros_of_VE_dot_outside_S": b,
         "S_points_with_nonzero_VE_dot": c, "n_points": res.n_points,
         "S_not_subset_of_D": bool(a), "correction_hypothesis":
             pr.STAB29.corrections[0].description},
        evidence=["symbolic", "counterexample"] if bad else ["sampled"],
        witness={"in_S_not_in_D": a[0] if a else None,
                 "VE_dot_zero_not_in_S": b[0] if b else None} if bad else None,
        severity=("changes-a-conclusion", {"S_not_subset_of_D": bool(a),
                                           "zeros_outside_S": len(b),
                                           "rule": "LaSalle is applied to the wrong set: the "
                                                   "invariant level E = 0 is omitted"})
        if bad else None,
        notes=["V_E dot here is (27) (the form (29) is derived from; proved for the corrected "
               "law, lyapunov.corrected.eq27). The test points are exact, so no floating-point "
               "re-evaluation is needed."])


def decide_eq29_lasalle(ctx: Context, res: est.Eq29LaSalleStudy,
                        ident27: sym.Identity) -> ClaimResult:
    """LaSalle on ``{V_E dot = 0}``: the premise V_E dot <= 0, then the starts that stay."""
    lres, sign, E_st = res.lasalle, res.sign, res.stayed_abs_E
    c, _ = sym.eq27_sign_factor()
    c_val = sym.coefficient_value(c, ctx.p, ctx.k)
    proved = ident27.proved and c_val >= 0
    h = None
    if proved or passed(sign):
        prereq = "proved (lyapunov.<law>.eq27)" if proved else "holds on the sampled box"
        decided = lres.n_left + lres.n_stayed > 0
        if not decided or not E_st:
            verdict, why = "inconclusive", ("no start stayed on the set: the claimed invariant "
                                            "part E = 0 is not observed" if decided else
                                            "no non-equilibrium start left or stayed")
        else:
            on_E0 = max(E_st) < 1e-3
            verdict, why = ("holds" if on_E0 else "fails"), ""
    else:
        h = hp(ctx, pr.LAW20.expr * sym.no_pd(sym.energy_rate(sym.closed_loop(ctx.law))), sign,
               ctx.k_swing)
        prereq = f"fails (max {sign.max_vdot:.3g})"
        verdict = fail_or_inconclusive(h)
        why = "" if verdict == "fails" else "the premise's counterexample did not survive"
    if verdict == "holds" and ctx.law == "corrected":
        verdict = "holds-after-correction"
    summary = (f"Premise V_E dot <= 0: {prereq}. Largest invariant subset of {{V_E dot = 0}} "
               f"(closed loop (30), {ctx.law} law): {lres.largest_invariant}. Non-equilibrium "
               f"starts that stay: {lres.n_stayed}, max |E| among them "
               f"{max(E_st) if E_st else float('nan'):.2e} J; equilibria at |theta| in "
               f"{res.equilibrium_theta_abs}." + (f" Inconclusive: {why}." if why else ""))
    basis = {"premise": prereq, "premise_high_precision_survives": survives(h),
             "stayed_max_abs_E": max(E_st) if E_st else None,
             "rule": "the LaSalle conclusion E -> 0 does not follow"}
    stayed = lres.stayed
    return result(
        ctx, "eq29_lasalle", verdict, summary,
        {"lasalle": lasalle_json(lres), "stayed_abs_E": E_st,
         "stayed_on_E0": bool(E_st) and max(E_st) < 1e-3,
         "prerequisite_VE_dot_nonpositive": prereq, "n_left": res.n_left,
         "equilibrium_theta_abs": res.equilibrium_theta_abs, "max_vdot": sign.max_vdot,
         "violation_fraction": sign.violation_fraction,
         "counterexample": sign.counterexample if sign.verdict == sc.FAILS else None},
        evidence=(["symbolic", "simulated"] if proved else
                  ["sampled", "simulated"] + (["counterexample"] if h else [])),
        witness=({"stayed_state": stayed[0]} if stayed else None) if h is None
        else witness_of(sign),
        severity=("changes-a-conclusion", basis) if verdict == "fails" else None,
        correction=("law change", "corrected law; the invariant part of {V_E dot = 0} in D is "
                                  "the level E = 0, which the printed S (29) omits"),
        high_precision=h,
        notes=["LaSalle needs V_E dot <= 0 and bounded trajectories; V_E bounds only (theta, "
               "thetadot), and with the corrected law that pair is an autonomous subsystem "
               "(the psidot terms cancel), so the principle applies to it.",
               "The invariant part of {V_E dot = 0} is the level E = 0 (the homoclinic orbit) "
               "plus the equilibria, which the printed S (29) omits (lyapunov.eq29)."])

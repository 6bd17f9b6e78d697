"""Verdicts of the Section 3 stability claims (energy (21)-(27), D (28), S (29)), and helpers.

Each ``decide_*`` function turns a study result of :mod:`analysis.studies.lyapunov.energy`
(exact identities of :mod:`analysis.studies.lyapunov.symbolic`, sampled sign checks, LaSalle
runs) into the claim's :class:`~analysis.claims.registry.ClaimResult`: every record names its
evidence, every ``fails`` its computed severity, every ``holds-after-correction`` its
correction, and every counterexample *state* of a failing sign or identity check is
re-evaluated in 50 digits from the exact sympy expression (``high_precision``): the fail
stands only if the sign survives, else ``inconclusive``.  The summaries are the templates of
:data:`REASONS`; the helpers are shared with :mod:`analysis.claims.lyapunov.heading`.
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from analysis.claims.registry import ClaimResult, record
from analysis.config import Config, reproduce_command
from analysis.config.sections.lyapunov import LyapunovSettings
from analysis.numerics.lasalle import LaSalleResult
from analysis.numerics.signcheck import FAILS, SignCheckResult
from analysis.studies.lyapunov import energy as est
from analysis.studies.lyapunov import symbolic as sym
from analysis.studies.lyapunov.context import Context, context
from models import printed as pr

SECTION = "lyapunov"
LAW_DEPENDENT = ("eq25", "eq30", "eq27", "eq29_lasalle", "eq38", "eq39", "eq43_46",
                 "trajectory")
"""Keys judged once per control law (``lyapunov.<law>.<key>``); others: ``lyapunov.<key>``."""

REASONS: dict[str, str] = {
    "proved": "proved (exact)",
    "not_identity": "not an identity",
    "exact": "proved exactly",
    "eq21": "d/dt E (20) = (21) for every thetaddot: {proof}; the AD Edot along the closed loop "
            "matches (21) to {r.max_vdot:.2e} on {r.n_samples} Sobol states.",
    "eq22": "Substituting thetaddot from the printed (18) into (21): the printed (23) {proof}; "
            "the result is (23) with the overall sign flipped, {flipped}. The step does {uses}. "
            "(22) itself, as a model equation, is audit.eq22: it misses m l psidot^2 sin theta, "
            "{alt.max_vdot:.1e} N after adding it vs {r.max_vdot:.3g} N.",
    "eq22.not_flipped": "not even that",
    "eq22.uses_F": "use (22) (the result has F)",
    "eq22.no_F": "not use (22) (the result has no F)",
    "eq23": "Along the derived model, for any force (a_l = vdot), Edot = (23) {proof} (AD "
            "residual up to {r.max_vdot:.3g} J/s); Edot = -m l [a_l - l psidot^2 sin theta] cos "
            "theta thetadot (sign flipped) {flipped}.",
    "eq23.not_flipped": "fails too",
    "eq25": "With F of (30) ({law} law, k_p = k_v = 0): Edot = (25) {proof} (AD residual "
            "{r.max_vdot:.3g} J/s); Edot = -m l k_E E thetadot^2 cos^2 theta (the factor E) "
            "{proof_E} (AD residual {rc.max_vdot:.2e}). The sign (25) states, Edot <= 0, "
            "{rs.verdict} (max {rs.max_vdot:.3g} J/s at E = {rs.V:.3g} J): Edot <= 0 could not "
            "bring E < 0 up to 0 (start E = {E0:.3g} J).",
    "eq30": "Along the derived closed loop with k_p = k_v = 0, vdot = a_d {proof} (AD: |vdot - "
            "a_d| up to {r.max_vdot:.3g} m/s^2).{gap}",
    "eq30.gap": " The gap is the bob's centripetal force that (22) omits, m l psidot^2 sin theta "
                "/ (M + m sin^2 theta), to {rc.max_vdot:.1e}.",
    "eq26.zero": "V_E vanishes exactly (sympy) at (theta, thetadot) = ({w[theta_exact]}, "
                 "{w[thetad_exact]}), a state of the homoclinic curve E = 0 other than the "
                 "upright one, and on all {r.n_zeros} sampled points of that curve (max |V_E| "
                 "{r.max_abs_V_E:.1e}): positive semidefinite, not definite, in (theta, "
                 "thetadot).",
    "eq26.none": "No zero of V_E off the upright state found (exact witness V_E = "
                 "{w[V_exact]}); positive definiteness is not proved by this check.",
    "eq27": "Under F of (30) ({law} law, k_p = k_v = 0): V_E dot = (27) {proof}; V_E dot <= 0 "
            "{sign}. With the PD terms of (40) V_E dot <= 0 {pd.verdict} (max {pd.max_vdot:.3g}, "
            "{pd_pct:.1f} % of the samples): the claim is restricted to k_p = k_v = 0.{worst}",
    "eq27.proved": "proved: V_E dot = -(m l k_E) (E thetadot cos theta)^2 with m l k_E = "
                   "{c:.4g} {rel}",
    "eq27.sampled": "{r.verdict} (max {r.max_vdot:.3g} W*J, violations {pct:.1f} % of "
                    "{r.n_samples})",
    "eq27.worst": " Worst state: {state}; driven by {terms}.",
    "eq28": "The paper's own initial condition (theta, thetadot) = ({theta:.4f}, {thetad:g}) is "
            "{where} D (exact: {D}). From it the law (30) runs: {runs}.",
    "eq28.in": "inside",
    "eq28.out": "outside",
    "eq28.run": "{law} law E {r[E0]:.3f} J -> {r[E_end]:.3g} J in {r[t_final]:g} s",
    "eq29": "S = {{V_E dot = 0}} and S subset of D at all {n} exact test points (one on each "
            "piece of the zero set): never a proof.",
    "eq29.bad": "{parts} (exact, sympy).",
    "eq29.not_in_D": "S is not a subset of D: (theta, thetadot) = ({p[theta]}, {p[thetadot]}) "
                     "is in S but not in D",
    "eq29.missed": "S misses zeros of V_E dot (27): at ({p[theta]}, {p[thetadot]}) E = 0 "
                   "exactly, V_E dot = 0, but the state is not in S",
    "eq29.extra": "S contains ({p[theta]}, {p[thetadot]}) where V_E dot != 0",
    "eq29_lasalle": "Premise V_E dot <= 0: {premise}. Largest invariant subset of {{V_E dot = "
                    "0}} (closed loop (30), {law} law): {L.largest_invariant}. Non-equilibrium "
                    "starts that stay: {L.n_stayed}, max |E| among them {E:.2e} J; equilibria "
                    "at |theta| in {eq}.{why}",
    "premise.proved": "proved (lyapunov.<law>.eq27)",
    "premise.sampled": "holds on the sampled box",
    "premise.fails": "fails (max {r.max_vdot:.3g})",
    "why.not_observed": " Inconclusive: no start stayed on the set: the claimed invariant part "
                        "E = 0 is not observed.",
    "why.undecided": " Inconclusive: no non-equilibrium start left or stayed.",
    "why.not_survived": " Inconclusive: the premise's counterexample did not survive.",
}
"""Reason code -> the template of a summary or of one of its parts (``premise.*``: the
premise V_E dot <= 0 of (29) as stated in its record, ``why.*``: why it is inconclusive)."""


def _say(code: str, **values: Any) -> str:
    """The words of :data:`REASONS` for ``code`` with ``values``."""
    return REASONS[code].format(**values)


def claim_id(key: str, law: str | None) -> str:
    """The registry id of claim ``key`` (``law`` only for :data:`LAW_DEPENDENT` keys)."""
    return f"lyapunov.{law}.{key}" if key in LAW_DEPENDENT else f"lyapunov.{key}"


def study_context(config: Config, law: str, quick: bool = False) -> Context:
    """The study context of ``law`` (``[lyapunov]`` settings; the quick presets if ``quick``)."""
    return context(config, law, LyapunovSettings.from_config(config, quick))


# --------------------------------------------------------------------------- helpers
Pair = tuple[sym.Identity, sym.Identity]
"""A claim's exact identity and its variant's (the correction, or the other equation)."""
CHECK_FIELDS = ("claim", "sense", "verdict", "max_vdot", "sampled_max", "min_vdot",
                "violation_fraction", "n_violations", "n_nonfinite", "n_samples", "seed",
                "tolerance", "counterexample", "V", "vdot", "terms", "positive_terms", "box",
                "constraint", "local_starts")


def check_json(r: SignCheckResult) -> dict[str, Any]:
    """A sign check as the JSON record every claim's numbers use (:data:`CHECK_FIELDS`)."""
    return {f: getattr(r, f) for f in CHECK_FIELDS}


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


def loop_hp(ctx: Context, ident: sym.Identity, r: SignCheckResult) -> dict[str, Any] | None:
    """:func:`hp` of an unproved ``ident``'s residual on the closed loop (None if proved)."""
    if ident.proved:
        return None
    return hp(ctx, sym.with_loop(ident.residual, sym.closed_loop(ctx.law)), r)


def survives(h: dict[str, Any] | None) -> bool:
    """Whether a high-precision record confirms the violation (False without a record)."""
    return bool(h and h.get("sign_survives"))


def fail_or_inconclusive(h: dict[str, Any] | None) -> str:
    """``fails`` if the counterexample's sign survives 50 digits, else ``inconclusive``."""
    return "fails" if survives(h) else "inconclusive"


def result(ctx: Context, key: str, *, verdict: str, summary: str, numbers: dict,
           witness: dict | None = None, primary: SignCheckResult | None = None,
           severity: tuple[str, Any] | None = None, correction: tuple[str, str] | None = None,
           **fields: Any) -> ClaimResult:
    """The :class:`ClaimResult` of claim ``key`` for the context's law (other record ``fields``
    as given).  ``primary``, the check the verdict rests on, fills the top-level ``max_vdot``,
    ``violation_fraction`` and ``counterexample`` numbers unless given, and the witness when it
    failed; ``severity = (kind, basis)`` is kept only on a ``fails`` (the basis as
    ``numbers["severity_basis"]``), ``correction = (kind, text)`` only on a
    ``holds-after-correction``."""
    law = ctx.law if key in LAW_DEPENDENT else None
    cid = claim_id(key, law)
    nums = dict(numbers)
    if primary is not None:
        for f in ("max_vdot", "violation_fraction", "counterexample"):
            nums.setdefault(f, getattr(primary, f))
        if witness is None and primary.verdict == FAILS:
            witness = witness_of(primary)
    sev = corr = None
    if verdict == "fails":
        if severity is None:
            raise ValueError(f"{cid}: a fails needs a computed severity")
        sev, nums["severity_basis"] = severity
    if verdict == "holds-after-correction":
        if correction is None:
            raise ValueError(f"{cid}: a holds-after-correction needs its correction")
        corr = {"kind": correction[0], "text": correction[1]}
    opts = [f"--law {law}"] if law else []
    return record(cid, verdict=verdict, summary=summary, numbers=nums, witness=witness, law=law,
                  reproduce=reproduce_command("lyapunov", ctx.config, *opts, f"--claim {cid}",
                                              "--json"),
                  severity=sev, correction=corr, **fields)


def proof_text(i: sym.Identity) -> str:
    """The words of :data:`REASONS` for whether ``i`` is proved."""
    return _say("proved" if i.proved else "not_identity")


def _swing_hp(ctx: Context, r: SignCheckResult, factor: sp.Expr = 1) -> dict[str, Any] | None:
    """:func:`hp` of ``factor`` Edot along the closed loop under F of (30) (k_p = k_v = 0)."""
    return hp(ctx, factor * sym.no_pd(sym.energy_rate(sym.closed_loop(ctx.law))), r, ctx.k_swing)


LAW_CHANGE = ("law change", "the corrected law (analysis/control/corrected.py): a_d, nu_1 and "
              "tau solved from the derived model so that the intended identities hold exactly")


def energy_severity(ctx: Context) -> tuple[str, dict[str, Any]]:
    """Severity of an error in the energy rate, from the printed law's swing-up run."""
    pctx = study_context(ctx.config, "printed", ctx.st.quick)
    run = est.swing_simulation(pctx, pctx.st.swing_t_final)
    away = abs(run["E_end"]) > abs(run["E0"])
    return ("changes-the-motion" if away else "changes-a-conclusion",
            {"printed_law_swing_up_run": dict(run), "E_moves_away_from_0": away,
             "rule": "changes-the-motion if the printed law (30), designed on this rate, takes "
                     "|E| up from the configured start; else changes-a-conclusion"})


# --------------------------------------------------------------------------- energy
def identity_claim(ctx: Context, key: str, ident: sym.Identity, h: dict | None, summary: str,
                   numbers: dict, severity: tuple | None = None, **kw: Any) -> ClaimResult:
    """The record of an identity: ``holds`` if ``ident`` is proved, else as its 50-digit
    residual ``h`` decides; a fail's severity defaults to :func:`energy_severity`."""
    verdict = "holds" if ident.proved else fail_or_inconclusive(h)
    return result(ctx, key, verdict=verdict, summary=summary, numbers=numbers, high_precision=h,
                  **kw, evidence=["symbolic"] + ([] if ident.proved else ["counterexample"]),
                  severity=(severity or energy_severity(ctx)) if verdict == "fails" else None)


def decide_eq21(ctx: Context, res: est.ResidualStudy, ident: sym.Identity) -> ClaimResult:
    """(21) is the chain rule of (20): proved exactly, or a counterexample state."""
    r = res.residual
    return identity_claim(ctx, "eq21", ident, loop_hp(ctx, ident, r),
                          _say("eq21", proof=proof_text(ident), r=r),
                          {"identity": identity_json(ident), "residual_check": check_json(r)},
                          primary=r)


def decide_eq22(ctx: Context, res: est.ResidualStudy,
                step: tuple[sym.Identity, sym.Identity, bool],
                at: SignCheckResult | None = None) -> ClaimResult:
    """The step (21) -> (23) from (18) and (22): exact, or not at ``at``'s worst state
    (default (22)'s)."""
    ident, flipped, uses_F = step
    r = res.residual
    h = None if ident.proved else sym.high_precision(
        sym.with_loop(ident.residual, sym.closed_loop(ctx.law)), (at or r).counterexample, ctx.p,
        ctx.k, "==0")
    h = h and {**h, "quantity": "(21)|(18) - (23) at the state, accelerations of the closed loop"}
    return identity_claim(
        ctx, "eq22", ident, h,
        _say("eq22", proof=proof_text(ident), r=r, alt=res.alternative,
             flipped=_say("exact" if flipped.proved else "eq22.not_flipped"),
             uses=_say("eq22.uses_F" if uses_F else "eq22.no_F")),
        {"derivation_step": identity_json(ident), "sign_flipped_step": identity_json(flipped),
         "step_uses_22": uses_F, "eq22_residual_check": check_json(r),
         "eq22_with_centripetal_term": check_json(res.alternative)},
        notes=["Statement of this record: the algebra from (21), (18) and (22) to (23). The "
               "model equation (22) is judged once, by audit.eq22."])


def decide_eq23(ctx: Context, res: est.ResidualStudy, ids: Pair) -> ClaimResult:
    """(23) along the derived model (any input): exact, with the sign-flipped form."""
    ident, flipped = ids
    r = res.residual
    return identity_claim(
        ctx, "eq23", ident, loop_hp(ctx, ident, r),
        _say("eq23", proof=proof_text(ident), r=r,
             flipped=_say("exact" if flipped.proved else "eq23.not_flipped")),
        {"identity": identity_json(ident), "sign_flipped": identity_json(flipped),
         "residual_check": check_json(r), "sign_flipped_check": check_json(res.alternative),
         "correction_hypothesis": pr.STABILITY_CORRECTIONS["23"][0].description},
        primary=r,
        notes=["The sign error propagates: (24) chosen for the printed (23) makes the printed "
               "law pump |E| up (severity basis: its swing-up run). See lyapunov.eq22 for the "
               "derivation step and simulate.law_change.a_d.energy_sign for (24)."])


def decide_eq25(ctx: Context, res: est.Eq25Study, ids: Pair) -> ClaimResult:
    """(25) under F of (30): exact as printed, exact with the factor E, or a counterexample."""
    printed, factor_E = ids
    r, rc, rs = res.residual, res.with_factor_E, res.sign_Edot
    corrected = ctx.law == "corrected"
    h = None if printed.proved or factor_E.proved else hp(ctx, printed.residual, r, ctx.k_swing)
    if printed.proved:
        verdict = "holds-after-correction" if corrected else "holds"
    elif factor_E.proved:
        verdict = "holds-after-correction"
    else:
        verdict = fail_or_inconclusive(h)
    corr = LAW_CHANGE if printed.proved else (
        "typo", pr.STABILITY_CORRECTIONS["25"][0].description
        + (" (under the corrected law's F)" if corrected else ""))
    return result(
        ctx, "eq25", verdict=verdict,
        summary=_say("eq25", law=ctx.law, proof=proof_text(printed), r=r,
                     proof_E=proof_text(factor_E), rc=rc, rs=rs, E0=res.E_initial),
        numbers={"identity_25": identity_json(printed),
                 "identity_with_factor_E": identity_json(factor_E),
                 "residual_check": check_json(r), "with_factor_E": check_json(rc),
                 "sign_Edot_nonpositive": check_json(rs),
                 "sign_Edot_high_precision": _swing_hp(ctx, rs) if rs.verdict == FAILS else None,
                 "E_initial": res.E_initial, "gains": dict(res.gains)},
        evidence=["symbolic"] + ([] if printed.proved or factor_E.proved else ["counterexample"]),
        primary=rc if verdict == "holds-after-correction" else r, high_precision=h,
        severity=energy_severity(ctx) if verdict == "fails" else None, correction=corr,
        notes=["Checked with k_p = k_v = 0 (the law (30), before the PD terms of (40)). "
               "Whether E converges is judged by lyapunov.<law>.eq27 and .eq29_lasalle.",
               "simulate.law_change.Edot.factor_E is the correction record of this claim."])


def decide_eq30(ctx: Context, res: est.ResidualStudy, ident: sym.Identity) -> ClaimResult:
    """(30) gives ``a_l = a_d`` exactly, or a counterexample state."""
    r, rc = res.residual, res.alternative
    h = None if ident.proved else hp(ctx, ident.residual, r, ctx.k_swing)
    verdict = fail_or_inconclusive(h) if not ident.proved else (
        "holds-after-correction" if ctx.law == "corrected" else "holds")
    return result(
        ctx, "eq30", verdict=verdict,
        summary=_say("eq30", proof=proof_text(ident), r=r,
                     gap="" if ident.proved else _say("eq30.gap", rc=rc)),
        numbers={"identity": identity_json(ident), "residual_check": check_json(r),
                 "gap_explained": check_json(rc)},
        evidence=["symbolic"] + ([] if ident.proved else ["counterexample"]), primary=r,
        severity=("changes-the-motion", {
            "max_abs_vdot_minus_a_d": r.max_vdot,
            "rule": "the realised forward acceleration differs from the commanded one: the "
                    "closed loop changes"}),
        correction=LAW_CHANGE, high_precision=h,
        notes=["The corrected law's nu_1 is solved from the derived equations; its a_d differs "
               "from (24) (sign of the k_E term, no cos theta on the centripetal term)."])


def decide_eq26(ctx: Context, res: est.Eq26Study) -> ClaimResult:
    """(26) fails if V_E vanishes exactly at a state other than the upright one."""
    w, zero = res.witness, res.exact_zero
    verdict = "fails" if zero else "inconclusive"
    exact = {k: str(v) for k, v in w.items()}
    return result(
        ctx, "eq26", verdict=verdict,
        summary=_say("eq26.zero" if zero else "eq26.none", w=w, r=res),
        numbers={"exact_witness": exact, "exact_zero": zero, "zeros_checked": res.n_zeros,
                 "max_V_E_on_curve": res.max_abs_V_E, "m": res.m, "l": res.l, "g": res.g},
        evidence=["symbolic", "counterexample"] if zero else ["symbolic"], witness=dict(exact),
        severity=("changes-a-conclusion", {
            "exact_zero_off_upright": zero, "zeros_on_sampled_curve": res.n_zeros,
            "rule": "LaSalle with V_E then gives convergence to the level E = 0, not to the "
                    "upright state"}),
        notes=["V_E is positive definite as a function of E, enough for E -> 0; it is no "
               "Lyapunov function of the upright state. The witness is exact, so no "
               "floating-point re-evaluation is needed."])


def decide_eq27(ctx: Context, res: est.Eq27Study, ident: sym.Identity) -> ClaimResult:
    """(27): the closed form exactly and its sign by factorisation, else the sampled sign."""
    r, rpd = res.sign, res.with_pd
    c_val = sym.coefficient_value(sym.eq27_sign_factor()[0], ctx.p, ctx.k)
    sampled_fail = r.verdict == FAILS and not ident.proved
    h = _swing_hp(ctx, r, pr.LAW20.expr) if sampled_fail else None
    h_pd = hp(ctx, pr.LAW20.expr * sym.energy_rate(sym.closed_loop(ctx.law)), rpd) \
        if rpd.verdict == FAILS else None
    if ident.proved:
        verdict = ("holds-after-correction" if ctx.law == "corrected" else "holds") \
            if c_val >= 0 else "fails"
        sign = _say("eq27.proved", c=c_val, rel=">= 0" if c_val >= 0 else "< 0")
    else:
        verdict = fail_or_inconclusive(h) if r.verdict == FAILS else "fails"
        sign = _say("eq27.sampled", r=r, pct=100 * r.violation_fraction)
    worst = _say("eq27.worst", state=format_state(r.counterexample),
                 terms=", ".join(r.positive_terms)) if sampled_fail else ""
    return result(
        ctx, "eq27", verdict=verdict,
        summary=_say("eq27", law=ctx.law, proof=proof_text(ident), sign=sign, pd=rpd,
                     pd_pct=100 * rpd.violation_fraction, worst=worst),
        numbers={"identity": identity_json(ident), "sign_coefficient_m_l_k_E": c_val,
                 "sign_check": check_json(r), "closed_form_check": check_json(res.closed_form),
                 "with_pd_terms": check_json(rpd), "with_pd_terms_high_precision": h_pd},
        evidence=["symbolic", "sampled"] if ident.proved else ["sampled", "counterexample"],
        primary=r, high_precision=h,
        severity=("changes-a-conclusion" if ident.proved or r.verdict == FAILS else "cosmetic",
                  {"V_E_dot_violation_fraction": r.violation_fraction,
                   "max_V_E_dot": r.max_vdot, "closed_form_proved": ident.proved,
                   "rule": "V_E dot <= 0 is the premise of the LaSalle argument (29): "
                           "changes-a-conclusion if it fails; cosmetic if only the closed form "
                           "is wrong and the sign holds"}),
        correction=("law change",
                    f"corrected law; (27) is stated for F of (30), i.e. k_p = k_v = 0 (with the "
                    f"PD terms of (40) V_E dot > 0 on {100 * rpd.violation_fraction:.0f} % of the "
                    f"samples (max {rpd.max_vdot:.3g})"),
        notes=["V_E dot is affine in (k_E, k_p, k_v); the terms are k_E dVdot/dk_E, "
               "k_p dVdot/dk_p + k_v dVdot/dk_v (AD) and the gain-free rest.",
               "Section 5 concedes that the PD terms of (40) change Edot; the PD check "
               "quantifies how much (with_pd_terms, its worst state re-evaluated in 50 "
               "digits)."])


# --------------------------------------------------------------------------- D, S
def decide_eq28(ctx: Context, res: est.Eq28Study) -> ClaimResult:
    """(28): the paper's initial condition is in D (exact membership), with both runs."""
    th0, thd0, in_D = res.theta0, res.thetad0, res.in_D
    runs = "; ".join(_say("eq28.run", law=law, r=r) for law, r in res.swing_up_runs.items())
    return result(
        ctx, "eq28", verdict="holds" if in_D else "fails",
        summary=_say("eq28", theta=th0, thetad=thd0, where=_say("eq28.in" if in_D else "eq28.out"),
                     D=pr.STAB28.text, runs=runs),
        numbers={"initial_theta": th0, "initial_thetadot": thd0, "initial_in_D": in_D,
                 "swing_up_runs": {k: dict(v) for k, v in res.swing_up_runs.items()},
                 "D": pr.STAB28.text},
        evidence=["symbolic", "simulated"],
        witness={"theta": th0, "thetadot": thd0, "in_D": in_D},
        severity=("changes-a-conclusion", {
            "initial_in_D": in_D,
            "rule": "the paper's experiment starts outside the domain its convergence claim "
                    "assumes"}),
        notes=["thetadot = 0 is excluded by D although trajectories leave thetadot = 0 at once "
               "(gravity); only the equilibria (theta = 0 or pi, thetadot = 0) are fixed."])


def decide_eq29(ctx: Context, res: est.Eq29Study) -> ClaimResult:
    """(29): S = {V_E dot = 0} and S subset of D, at exact test points."""
    a, b, c = res.S_not_in_D, res.zeros_outside_S, res.S_with_nonzero_vdot
    bad = bool(a or b or c)
    parts = [_say(code, p=pts[0]) for code, pts in
             (("eq29.not_in_D", a), ("eq29.missed", b), ("eq29.extra", c)) if pts]
    return result(
        ctx, "eq29", verdict="fails" if bad else "holds",
        summary=_say("eq29.bad", parts="; ".join(parts)) if bad else _say("eq29", n=res.n_points),
        numbers={"points": res.points, "S_not_in_D": a, "zeros_of_VE_dot_outside_S": b,
                 "S_points_with_nonzero_VE_dot": c, "n_points": res.n_points,
                 "S_not_subset_of_D": bool(a), "correction_hypothesis":
                     pr.STAB29.corrections[0].description},
        evidence=["symbolic", "counterexample"] if bad else ["sampled"],
        witness={"in_S_not_in_D": a[0] if a else None,
                 "VE_dot_zero_not_in_S": b[0] if b else None} if bad else None,
        severity=("changes-a-conclusion", {
            "S_not_subset_of_D": bool(a), "zeros_outside_S": len(b),
            "rule": "LaSalle is applied to the wrong set: the invariant level E = 0 is omitted"}),
        notes=["V_E dot here is (27) (the form (29) is derived from; proved for the corrected "
               "law, lyapunov.corrected.eq27). The test points are exact, so no floating-point "
               "re-evaluation is needed."])


def decide_eq29_lasalle(ctx: Context, res: est.Eq29LaSalleStudy,
                        ident27: sym.Identity) -> ClaimResult:
    """LaSalle on ``{V_E dot = 0}``: the premise V_E dot <= 0, then the starts that stay."""
    lres, sign, E_st = res.lasalle, res.sign, res.stayed_abs_E
    c_val = sym.coefficient_value(sym.eq27_sign_factor()[0], ctx.p, ctx.k)
    proved = ident27.proved and c_val >= 0
    failed = not proved and sign.verdict == FAILS
    h = _swing_hp(ctx, sign, pr.LAW20.expr) if failed else None
    prereq = _say(f"premise.{'fails' if failed else 'proved' if proved else 'sampled'}", r=sign)
    why = ""
    if failed:
        verdict = fail_or_inconclusive(h)
        why = "" if verdict == "fails" else _say("why.not_survived")
    elif not lres.decided:
        verdict = "inconclusive"
        why = _say("why.undecided")
    elif not E_st:
        verdict = "inconclusive"
        why = _say("why.not_observed")
    else:
        verdict = ("holds-after-correction" if ctx.law == "corrected" else "holds") \
            if max(E_st) < 1e-3 else "fails"
    return result(
        ctx, "eq29_lasalle", verdict=verdict,
        summary=_say("eq29_lasalle", premise=prereq, law=ctx.law, L=lres,
                     E=max(E_st) if E_st else float("nan"), eq=res.equilibrium_theta_abs, why=why),
        numbers={"lasalle": lasalle_json(lres), "stayed_abs_E": E_st,
                 "stayed_on_E0": bool(E_st) and max(E_st) < 1e-3,
                 "prerequisite_VE_dot_nonpositive": prereq, "n_left": res.n_left,
                 "equilibrium_theta_abs": res.equilibrium_theta_abs, "max_vdot": sign.max_vdot,
                 "violation_fraction": sign.violation_fraction,
                 "counterexample": sign.counterexample if sign.verdict == FAILS else None},
        evidence=(["symbolic", "simulated"] if proved else
                  ["sampled", "simulated"] + (["counterexample"] if h else [])),
        witness=({"stayed_state": lres.stayed[0]} if lres.stayed else None) if h is None
        else witness_of(sign), high_precision=h,
        severity=("changes-a-conclusion",
                  {"premise": prereq, "premise_high_precision_survives": survives(h),
                   "stayed_max_abs_E": max(E_st) if E_st else None,
                   "rule": "the LaSalle conclusion E -> 0 does not follow"}),
        correction=("law change", "corrected law; the invariant part of {V_E dot = 0} in D is "
                                  "the level E = 0, which the printed S (29) omits"),
        notes=["LaSalle needs V_E dot <= 0 and bounded trajectories; V_E bounds only (theta, "
               "thetadot), and with the corrected law that pair is an autonomous subsystem "
               "(the psidot terms cancel), so the principle applies to it.",
               "The invariant part of {V_E dot = 0} is the level E = 0 (the homoclinic orbit) "
               "plus the equilibria, which the printed S (29) omits (lyapunov.eq29)."])

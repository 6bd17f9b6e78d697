"""Verdicts of the Section 5 stability claims: heading (31)-(39), PD (40), (43)-(51), the run.

Each ``decide_*`` function turns a study result of :mod:`analysis.studies.lyapunov.heading`
(or the trajectory of :mod:`analysis.studies.lyapunov.energy`) into the claim's record, with
the conventions and helpers of :mod:`analysis.claims.lyapunov.energy`.  The summaries are the
templates of :data:`REASONS`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import sympy as sp

from analysis.claims.lyapunov import energy as ecl
from analysis.claims.registry import ClaimResult
from analysis.numerics import signcheck as sc
from analysis.studies.lyapunov import heading as hst
from analysis.studies.lyapunov import symbolic as sym
from analysis.studies.lyapunov.context import STATE, Context
from analysis.studies.lyapunov.energy import TRAJ_TOL, ResidualStudy, TrajectoryStudy
from models import printed as pr
from models import symbols as s

REASONS: dict[str, str] = {
    "eq32_33": "(32) = d/dt atan2(y, x) {p32}, (33) = d/dt (32) {p33} (xdot, ydot, xddot, yddot "
               "free; x^2 + y^2 > 0). AD along the closed loop: {r32.max_vdot:.1e} rad/s, "
               "{r33.max_vdot:.1e} rad/s^2 (x^2 + y^2 >= {min_radius:g}).",
    "eq34_35": "e_psidot (35) is the rate of e_psi (34): {proof} (psi_d dot = (32); AD "
               "{r.max_vdot:.1e} rad/s). (31) fixes psi_d only modulo pi: read as arctan(y/x) the "
               "heading points at the origin on {pct:.0f} % of the sampled box (x < 0); the laws "
               "read psi_d = atan2(y, x) and wrap e_psi to (-pi, pi].",
    "eq36_37": "(37) = d/dt (36) {p36} at k_psidot = {k_psidot:g} (residual {residual}; AD up to "
               "{r.max_vdot:.3g}); (37) = d/dt (1/2 k_psi e^2 + 1/2 e'^2) {pu} (AD "
               "{ru.max_vdot:.1e}).",
    "premise.proved": "proved: V_psi dot = -k_psidot e_psidot^2, k_psidot = {kd:g} >= 0",
    "premise.sampled": "holds on the sampled box (max {r.max_vdot:.3g})",
    "premise.fails": "fails (max {r.max_vdot:.3g}, {pct:.1f} % of the samples)",
    "eq38": "V_psi (36): Vdot <= 0 {r.verdict} (max {r.max_vdot:.3g}, violations {pct:.1f} %; "
            "50-digit value at the worst state {digits}); unit-weight V (what (37) "
            "differentiates): {premise}.{worst}",
    "eq38.worst": " Worst state (unit V): {state}; driven by {terms}.",
    "eq38.correction": "a weight (typo level): unit-weight V_psi = 1/2 k_psi e^2 + 1/2 e'^2 (what "
                       "(37) differentiates){torque}",
    "eq38.torque": " with the corrected torque ({law_change})",
    "eq39": "Premise V_psi dot <= 0 (unit weight): {premise}. Starts on S^1 = {{e_psidot = 0}}: "
            "{S1.n_left} left (median {S1.t_leave_median:.2g} s), {S1.n_stayed} stayed up to "
            "t_max{stayed}; of {n_aligned} aligned starts (psi = psi_d) {n_left} left, {n_stay} "
            "stayed until t_max or until they reached the origin disc{exits}. Zeros of V_psi dot "
            "with |e_psidot| > 1e-3 (outside S^1): {n_extra} of {n_on_set}. Equilibria of the "
            "closed loop outside the disc r < {disc:g} m from {S1.n_seeds} seeds: "
            "{S1.n_equilibria} ({S1.n_equilibria_outside_region} roots converged to the singular "
            "origin).{why}",
    "eq39.stayed": ", all with |e_psi| <= {max:.1e} rad{misaligned}",
    "eq39.misaligned": " (NOT all aligned)",
    "eq39.exits": " (at t = {first:.2g} ... {last:.2g} s)",
    "eq39.empty": " Inconclusive: no start on {{V_psi dot = 0}}, S^1 or psi = psi_d to judge.",
    "pd_damping": "zeta = k_v / (2 sqrt(k_p M_eff)) = {hi:.4f} ... {lo:.4f} for M_eff in [{M:g}, "
                  "{Mm:g}] kg (AD: M_eff = M + m sin^2 theta to {ad:.1e} kg); exactly, k_v^2 - 4 "
                  "k_p (M + m) = {disc:.4g} {damping}; zeta >= 1 needs k_v >= {k_v_req:.3f} N s/m "
                  "(paper: {k_v:g}).",
    "pd_damping.over": ">= 0: critically/over damped",
    "pd_damping.under": "< 0: under-damped",
    "eq43_46": "On psi = psi_d (atan2) with xdot = v cos psi: (43), (44), (46) and psi_d dot = 0 "
               "{proofs}; on {r.n_states} seeded ray states (psidot = 0) psi_d ddot and psiddot "
               "<= {rates:.1e} (the ray is invariant). With psi = psi_d but psidot = 0.5 rad/s, "
               "psi_d ddot reaches {r.max_psi_d_ddot_off_ray:.3g} rad/s^2: (46) alone does not "
               "give psi_d ddot = 0 (tolerance {r.tolerance:.1e}).{run}",
    "eq43_46.proof": "({key}) {proof}",
    "eq43_46.run": " Section 4 run ({law}): |e_psi| = {final[abs_e_psi]:.2e} rad, |xdot y - ydot "
                   "x| = {final[abs_cross]:.2e} m^2/s at t = {t:.4g} s ({stop}).",
    "eq51": "At {r.n_states} seeded ray states (xddot from the printed law (40) on the derived "
            "model) (51) as printed has residual up to {r.max_abs_residual_printed:.3g} m/s^2 (50 "
            "digits at the worst state: {digits}); the equation that does follow (residual "
            "{follows:.1e}): (xddot + (k_v xdot + k_p x)/(M + m sin^2 theta)) / cos psi = -k_E E "
            "thetadot cos theta (hypothesis: {hypothesis}).",
    "trajectory": "AD Vdot vs central differences of V(x(t)) along the Section 4 run, max "
                  "relative error: {errors} (tolerance {tol:g}); run: {stop} (the comparison "
                  "covers the part run).",
    "trajectory.error": "{name} {value:.1e}",
    "trajectory.none": "the Section 4 simulation or its dense re-integration failed: nothing to "
                       "compare",
}
"""Reason code -> the template of a summary or of one of its parts (``premise.*``: the
unit-weight heading premise of (38) and (39)), or of the correction of (38)."""


def _say(code: str, **values: Any) -> str:
    """The words of :data:`REASONS` for ``code`` with ``values``."""
    return REASONS[code].format(**values)


def _digits(h: dict | None) -> str:
    """The first 12 characters of a 50-digit value, or ``-`` without one."""
    return h["value"][:12] if h else "-"


def _identity_severity(r: sc.SignCheckResult, what: str) -> tuple[str, dict]:
    return ("changes-a-conclusion" if r.max_vdot > r.tolerance else "cosmetic",
            {"max_abs_residual": r.max_vdot, "tolerance": r.tolerance,
             "rule": "changes-a-conclusion if the residual exceeds the tolerance on the box "
                     f"({what} uses it), else cosmetic"})


def decide_eq32_33(ctx: Context, res: ResidualStudy, ids: ecl.Pair) -> ClaimResult:
    """(32) and (33) are the derivatives of atan2(y, x): exact, or a counterexample."""
    (i32, i33), r1, r2 = ids, res.residual, res.alternative
    bad, worst = (i32, r1) if not i32.proved else (i33, r2)
    return ecl.identity_claim(
        ctx, "eq32_33", bad, ecl.loop_hp(ctx, bad, worst),
        _say("eq32_33", p32=ecl.proof_text(i32), p33=ecl.proof_text(i33), r32=r1, r33=r2,
             min_radius=ctx.st.min_radius),
        {"identity_32": ecl.identity_json(i32), "identity_33": ecl.identity_json(i33),
         "eq32": ecl.check_json(r1), "eq33": ecl.check_json(r2)},
        primary=worst, severity=_identity_severity(worst, "the heading law (38)"),
        notes=["Both are singular at the origin, the regulation target: |psi_d ddot| grows like "
               "v^2 / r."])


def decide_eq34_35(ctx: Context, res: hst.Eq35Study, ident: sym.Identity) -> ClaimResult:
    """(35) is the rate of (34) (exact); (31) read as atan2 points away from the origin."""
    r, frac = res.rate, res.fraction_towards_origin
    h = ecl.loop_hp(ctx, ident, r)
    if not ident.proved:
        verdict = ecl.fail_or_inconclusive(h)
    elif not math.isfinite(frac):
        verdict = "inconclusive"
    else:
        verdict = "holds" if frac == 0.0 else "holds-after-correction"
    return ecl.result(
        ctx, "eq34_35", verdict=verdict,
        summary=_say("eq34_35", proof=ecl.proof_text(ident), r=r, pct=100 * frac),
        numbers={"identity": ecl.identity_json(ident), "rate_check": ecl.check_json(r),
                 "fraction_towards_origin_with_arctan": frac},
        evidence=["symbolic", "sampled" if ident.proved else "counterexample"], high_precision=h,
        primary=r, severity=_identity_severity(r, "the heading Lyapunov function (36)"),
        correction=("typo", "(31) read as psi_d = atan2(y, x) (the heading away from the origin, "
                            "as the text says), e_psi wrapped to (-pi, pi]"),
        notes=["Without wrapping, e_psi = psi - psi_d counts whole turns of psi (an angle on S^1) "
               "and the torque would unwind them.",
               "e_psi jumps by 2 pi where psi - psi_d crosses pi; V_psi is continuous there but "
               "not differentiable."])


def decide_eq36_37(ctx: Context, res: hst.Eq37Study, ids: ecl.Pair) -> ClaimResult:
    """(37) is d/dt (36) exactly, or of the unit-weight V (a different V), or neither."""
    (i36, iu), r, ru = ids, res.vs_36, res.vs_unit_weight
    h = None
    if i36.proved:
        verdict = "holds"
    elif iu.proved:
        verdict = "holds-after-correction"
    else:
        x = np.array([r.counterexample[n] for n in STATE])
        atoms = {pr.e_psidot_s: float(ctx.fn("e_psidot")(x)), s.psidd: float(ctx.fn("psidd")(x)),
                 pr.psi_d_ddot_s: float(ctx.fn("psi_d_ddot")(x))}
        h = sym.high_precision(i36.residual, r.counterexample, ctx.p, ctx.k, "==0", extra=atoms)
        verdict = ecl.fail_or_inconclusive(h)
    return ecl.result(
        ctx, "eq36_37", verdict=verdict,
        summary=_say("eq36_37", p36=ecl.proof_text(i36), k_psidot=res.k_psidot,
                     residual=sp.sstr(sp.factor(i36.residual)), r=r, pu=ecl.proof_text(iu), ru=ru),
        numbers={"identity_36": ecl.identity_json(i36),
                 "identity_unit_weight": ecl.identity_json(iu),
                 "vs_36": ecl.check_json(r), "vs_unit_weight": ecl.check_json(ru),
                 "k_psidot": res.k_psidot},
        evidence=["symbolic"] + (["counterexample"] if h else []),
        primary=ru if verdict == "holds-after-correction" else r,
        witness=ecl.witness_of(r) if not i36.proved else None,
        severity=_identity_severity(r, "the sign claim (38)"),
        correction=("typo", pr.STABILITY_CORRECTIONS["36"][0].description), high_precision=h,
        notes=["simulate.law_change.V_psi.weight is the correction record of this claim (D6)."])


def _heading_premise(ctx: Context, iu: sym.Identity, ru: sc.SignCheckResult) -> tuple:
    """V_psi dot <= 0 (unit weight): proved, sampled or failed as ``(holds, 50-digit h, words)``."""
    kd = float(ctx.k[4])
    if iu.proved and kd >= 0:
        return True, None, _say("premise.proved", kd=kd)
    if ru.verdict != sc.FAILS:
        return True, None, _say("premise.sampled", r=ru)
    h = ecl.hp(ctx, sym.unit_heading_rate(sym.closed_loop(ctx.law)), ru)
    return False, h, _say("premise.fails", r=ru, pct=100 * ru.violation_fraction)


def decide_eq38(ctx: Context, res: hst.Eq38Study, iu: sym.Identity) -> ClaimResult:
    """(38): V_psi dot <= 0 for (36), or for the unit-weight V (proved), or a counterexample."""
    r36, ru = res.V36, res.V_unit_weight
    ok_u, h_u, utext = _heading_premise(ctx, iu, ru)
    ok36 = r36.verdict != sc.FAILS
    h36 = None if ok36 else ecl.hp(ctx, sym.v36_rate(sym.closed_loop(ctx.law)), r36)
    if ok36 and ctx.law != "corrected":
        verdict = "holds"
    elif ok36 or ok_u:
        verdict = "holds-after-correction"
    else:
        verdict = ecl.fail_or_inconclusive(h_u)
    worst = "" if ok_u else _say("eq38.worst", state=ecl.format_state(ru.counterexample),
                                 terms=", ".join(ru.positive_terms[:2]))
    return ecl.result(
        ctx, "eq38", verdict=verdict,
        summary=_say("eq38", r=r36, pct=100 * r36.violation_fraction, digits=_digits(h36),
                     premise=utext, worst=worst),
        numbers={"identity_unit_weight": ecl.identity_json(iu), "V36": ecl.check_json(r36),
                 "V_unit_weight": ecl.check_json(ru), "V36_high_precision": h36},
        evidence=(["symbolic", "sampled"] if iu.proved else ["sampled"])
        + (["counterexample"] if (h_u or h36) else []),
        primary=ru if verdict != "holds" else r36, high_precision=h_u,
        witness=ecl.witness_of(ru) if not ok_u else (ecl.witness_of(r36) if not ok36 else None),
        severity=("changes-a-conclusion", {
            "unit_weight_violation_fraction": ru.violation_fraction,
            "high_precision_survives": ecl.survives(h_u),
            "rule": "V_psi dot <= 0 is the premise of the LaSalle argument (39)"}),
        correction=("typo", _say("eq38.correction", torque=_say(
            "eq38.torque", law_change=ecl.LAW_CHANGE[1]) if ctx.law == "corrected" else "")),
        notes=["The terms are exact: k_psi e e' + w e' (psidd - psi_d ddot) split into the "
               "commanded feedback, the plant-mismatch part (the same law on the printed plant "
               "(16)-(19)) and the missing/incorrect psi_d ddot feedforward; w = k_psidot for "
               "(36), 1 for the unit-weight V.",
               f"Box without the disc x^2 + y^2 < {ctx.st.min_radius:g}^2 m^2 (psi_d is singular "
               "at the origin).",
               "With the corrected torque e'' = -k_psi e - k_psidot e', so the rate of (36) is "
               "k_psi (1 - k_psidot) e e' - k_psidot^2 e'^2: indefinite unless k_psidot = 1."])


def decide_eq39(ctx: Context, res: hst.Eq39Study, iu: sym.Identity) -> ClaimResult:
    """LaSalle on S^1: the premise, S^1 = {V_psi dot = 0}, and only aligned starts stay."""
    r_set, r_vdot, ru = res.on_set, res.on_vdot_zero, res.prerequisite
    stayed_e, extra, exits = res.stayed_abs_e_psi, res.zeros_outside_S1, res.aligned_exit_times
    ok_u, h, utext = _heading_premise(ctx, iu, ru)
    stayed_misaligned = [e for e in stayed_e if e > 1e-6]
    why = ""
    if not ok_u:
        verdict = ecl.fail_or_inconclusive(h)
    elif r_vdot.n_on_set == 0 or r_set.n_left + r_set.n_stayed == 0 or res.n_aligned == 0:
        verdict = "inconclusive"
        why = _say("eq39.empty")
    elif extra or stayed_misaligned:
        verdict = "fails"
    else:
        verdict = "holds-after-correction" if ctx.law == "corrected" else "holds"
    stayed = _say("eq39.stayed", max=max(stayed_e), misaligned=_say("eq39.misaligned")
                  if stayed_misaligned else "") if stayed_e else ""
    summary = _say("eq39", premise=utext, S1=r_set, stayed=stayed, n_aligned=res.n_aligned,
                   n_left=res.n_aligned_left, n_stay=res.n_aligned - res.n_aligned_left,
                   exits=_say("eq39.exits", first=min(exits), last=max(exits)) if exits else "",
                   n_extra=len(extra), n_on_set=r_vdot.n_on_set,
                   disc=0.5 * ctx.st.min_radius, why=why)
    return ecl.result(
        ctx, "eq39", verdict=verdict, summary=summary,
        numbers={"lasalle_S1": ecl.lasalle_json(r_set),
                 "lasalle_Vdot_zero": ecl.lasalle_json(r_vdot),
                 "stayed_abs_e_psi": stayed_e, "aligned_starts": res.n_aligned,
                 "aligned_starts_that_left": res.n_aligned_left, "aligned_exit_times": exits,
                 "zeros_outside_S1": len(extra), "prerequisite": utext,
                 "max_vdot": ru.max_vdot, "violation_fraction": ru.violation_fraction,
                 "counterexample": ru.counterexample if not ok_u else None},
        evidence=(["symbolic", "simulated"] if iu.proved else ["sampled", "simulated"])
        + (["counterexample"] if h else []),
        witness={"zero_of_Vdot_outside_S1": extra[0], "e_psidot": res.first_outside_e_psidot}
        if extra else (None if ok_u else ecl.witness_of(ru)), high_precision=h,
        severity=("changes-a-conclusion", {
            "premise": utext, "zeros_outside_S1": len(extra),
            "misaligned_starts_that_stayed": len(stayed_misaligned),
            "rule": "the LaSalle conclusion psi -> psi_d does not follow"}),
        correction=("typo", "a weight (typo level): unit-weight V_psi with the corrected torque; "
                            "the invariant part psi = psi_d holds while r > 0 (the runs stop at "
                            "the origin disc)"),
        notes=["The claimed invariant part psi = psi_d is a manifold of moving states (the robot "
               "on a ray), not an equilibrium; the closed loop with the PD terms has no "
               "equilibrium away from the origin."])


def decide_pd_damping(ctx: Context, res: hst.PDStudy) -> ClaimResult:
    """zeta >= 1 on M_eff in [M, M + m], exactly: k_v^2 >= 4 k_p (M + m) (k_p > 0)."""
    lo, hi, M_, m_ = res.at_M, res.at_M_plus_m, res.M, res.m
    q_v, q_p, q_M, q_m = (sp.Rational(repr(float(v))) for v in (res.k_v, res.k_p, M_, m_))
    disc = q_v**2 - 4 * q_p * (q_M + q_m)
    ok = bool(disc >= 0)
    return ecl.result(
        ctx, "pd_damping", verdict="holds" if ok else "fails",
        summary=_say("pd_damping", hi=hi["zeta"], lo=lo["zeta"], M=M_, Mm=M_ + m_,
                     ad=res.M_eff_AD_max_error, disc=float(disc),
                     damping=_say("pd_damping.over" if ok else "pd_damping.under"),
                     k_v_req=res.k_v_required, k_v=res.k_v),
        numbers={"k_p": res.k_p, "k_v": res.k_v, "at_M": lo, "at_M_plus_m": hi,
                 "zeta_min": res.zeta_min, "k_v_required": res.k_v_required,
                 "discriminant_exact": str(disc), "M_eff_AD_range": list(res.M_eff_AD_range),
                 "M_eff_AD_max_error": res.M_eff_AD_max_error},
        evidence=["symbolic"],
        witness={"k_p": res.k_p, "k_v": res.k_v, "M_eff": M_ + m_, "zeta": hi["zeta"]},
        severity=("changes-the-motion", {
            "eigenvalues_at_M_plus_m": hi["eigenvalues"],
            "oscillatory": any(abs(e[1]) > 0 for e in hi["eigenvalues"]),
            "rule": "complex eigenvalues: the position channel oscillates instead of the claimed "
                    "critically damped motion"}),
        notes=["On the ray (psidot = 0) the forward channel is M_eff (vdot - a_d) = -k_v e_v - "
               "k_p e_p with M_eff = M + m sin^2 theta (the coefficient of a_d in (30)).",
               "In the unit-mass form of (51) the damping ratio is k_v / (2 sqrt(k_p)) = "
               f"{res.k_v / (2 * math.sqrt(res.k_p)) if res.k_p > 0 else float('inf'):.4f}."])


def decide_eq43_46(ctx: Context, res: hst.Eq43Study) -> ClaimResult:
    """(43)-(46) on the ray: the algebra exactly, the invariance of the ray sampled."""
    traj = res.trajectory
    ids = {k: sym.ray_identity(f"({k}) on the ray psi = atan2(y, x)", e)
           for k, e in res.expressions.items()}
    ids["32"] = sym.ray_identity("psi_d dot (32) on the ray", pr.LAW32.expr)
    rates = max(res.max_psi_d_dot, res.max_psi_d_ddot, res.max_psiddot_on_ray)
    bad = [k for k, i in ids.items() if not i.proved and k in res.worst_states]
    h = sym.high_precision(res.expressions[bad[0]], res.worst_states[bad[0]], ctx.p, ctx.k,
                           "==0") if bad and res.n_states else None
    if res.n_states == 0:
        verdict = "inconclusive"
    elif bad:
        verdict = ecl.fail_or_inconclusive(h)
    elif (rates >= res.tolerance or not ids["32"].proved
          # the statement's "psi_d ddot -> 0" from (46): the same witness as
          # prose.s5_heading_tends_to_constant (one statement, one verdict)
          or not res.max_psi_d_ddot_off_ray < res.tolerance):
        verdict = "fails"
    else:
        verdict = "holds"
    run = "" if traj is None else _say("eq43_46.run", law=ctx.law, final=traj.final,
                                       t=traj.t[-1], stop=traj.stop)
    return ecl.result(
        ctx, "eq43_46", verdict=verdict,
        summary=_say("eq43_46", proofs=", ".join(
            _say("eq43_46.proof", key=k, proof=ecl.proof_text(i)) for k, i in ids.items()),
            r=res, rates=rates, run=run),
        numbers={"identities": {k: ecl.identity_json(i) for k, i in ids.items()},
                 **{f: getattr(res, f) for f in ("residual_43", "residual_44", "residual_46",
                                                  "max_psi_d_dot", "max_psi_d_ddot",
                                                  "max_psiddot_on_ray",
                                                  "max_psi_d_ddot_off_ray", "n_states",
                                                  "tolerance")},
                 "section4_final": dict(traj.final) if traj is not None else None},
        evidence=["symbolic", "sampled"] + (["counterexample"] if h else []), high_precision=h,
        severity=("changes-a-conclusion", {
            "not_identities": bad, "max_rate_on_ray": rates,
            "max_psi_d_ddot_off_ray": res.max_psi_d_ddot_off_ray,
            "rule": "the steady-state reduction (47)-(51) rests on these relations"}),
        notes=["The algebra holds on the invariant ray; the premise psi -> psi_d rests on "
               "lyapunov.<law>.eq38/eq39, and the equalities (45)-(46) only hold in the limit.",
               "(43) needs xdot != 0 and (44)-(50) 'tan psi finite' exclude the y axis."])


def decide_eq51(ctx: Context, res: hst.Eq51Study) -> ClaimResult:
    """(51) as printed follows from (40) on the ray, or not (a validated ray state)."""
    ok = res.max_abs_residual_printed < 1e-9
    cdesc = ("; ".join(pr.EQ51.corrections[j].description for j in res.matching)
             if res.matching else "none")
    h = None if ok else sym.high_precision(sym.eq51_residual(res.expr, ctx.law),
                                           res.witness["state"], ctx.p, ctx.k, "==0")
    verdict = "holds" if ok else ecl.fail_or_inconclusive(h)
    return ecl.result(
        ctx, "eq51", verdict=verdict,
        summary=_say("eq51", r=res, digits=_digits(h), hypothesis=cdesc,
                     follows=min(res.max_abs_residual_corrections)),
        numbers={"max_abs_residual_printed": res.max_abs_residual_printed,
                 "max_abs_residual_corrections": list(res.max_abs_residual_corrections),
                 "matching_correction": cdesc, "n_states": res.n_states,
                 "M_eff_range": list(res.M_eff_range)},
        evidence=["sampled"] + (["counterexample"] if h else []),
        witness=dict(res.witness), high_precision=h,
        severity=("changes-a-conclusion", {
            "max_abs_residual": res.max_abs_residual_printed, "equation_that_follows": cdesc,
            "rule": "Section 5's stability argument analyses (51), not the equation that "
                    "follows"}),
        differing_terms=[
            {"term": "k_v xdot + k_p x", "printed": "not divided by M + m sin^2 theta",
             "derived": "divided by M + m sin^2 theta"},
            {"term": "E thetadot cos theta",
             "printed": "-E thetadot cos theta / (M + m sin^2 theta), no k_E",
             "derived": "-k_E E thetadot cos theta"},
            {"term": "sqrt(k^2+1)", "printed": "+sqrt(k^2+1)",
             "derived": "1/cos psi = sign(x) sqrt(k^2+1) for psi = atan2(y, x)"}],
        notes=["Statement of this record: (51) as printed follows from the printed law (40) on "
               "the ray. The corrected 1-D system the Floquet study uses is a different statement "
               "(floquet.*, D1).",
               "(51) and its hypotheses are models.printed.EQ51 (shared with the Floquet "
               "analysis)."])


def decide_trajectory(ctx: Context, tr: TrajectoryStudy | None) -> ClaimResult:
    """Holds if AD Vdot and the central differences agree along the run for every V."""
    if tr is None:
        return ecl.result(ctx, "trajectory", verdict="inconclusive",
                          summary=_say("trajectory.none"), numbers={},
                          evidence=["simulated"])
    errs = {k: tr.series[k].max_rel_error for k in ("V_E", "Vunit", "V36")}
    ok = all(tr.series[k].agrees for k in errs)
    return ecl.result(
        ctx, "trajectory", verdict="holds" if ok else "fails",
        summary=_say("trajectory", errors=", ".join(_say("trajectory.error", name=k, value=v)
                                                    for k, v in errs.items()),
                     tol=TRAJ_TOL, stop=tr.stop),
        numbers={"max_rel_error": errs, "method": tr.series["V_E"].method,
                 "t_final": float(tr.t[-1]),
                 "source": tr.source, "final": dict(tr.final), "stop": tr.stop,
                 "reintegration_max_rel_difference": tr.reintegration_max_rel_difference,
                 "min_radius_along": tr.min_radius_along},
        evidence=["simulated"],
        severity=("changes-a-conclusion", {
            "max_rel_error": errs, "tolerance": TRAJ_TOL,
            "rule": "the suite's sign checks use these AD derivatives"}))

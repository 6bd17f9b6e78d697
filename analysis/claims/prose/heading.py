"""Prose claims of Section 3 (control design), part 2: heading and PD terms (l.181-l.221)."""

from __future__ import annotations

import math

import sympy as sp

from analysis.claims.prose import common as pc
from analysis.claims.prose.common import HAC, OK, S4_SINGULAR, claim, per_law, record, rest, restate
from analysis.claims.registry import ClaimResult, Session
from analysis.numerics.highprec import reevaluate
from analysis.studies import prose as pst
from analysis.studies import prose_runs as runs
from models import symbols as s

HEADING_TOL = 1e-6
"""Agreement of the simulated heading error with the closed form [rad]."""


def _track(session: Session, law: str) -> runs.HeadingTrack:
    return session.memoised(("track", law), lambda: runs.heading_track(session.config, law))


@claim("prose.s3_pd_terms_regulate_to_origin",
       lambda session: (per_law(session, "simulate.section4.{law}.regulation"),
                        per_law(session, "simulate.critically_damped.{law}.task")))
def decide_pd_regulate(cid: str, s4: pc.Pair, damped: pc.Pair) -> ClaimResult:
    """``s4`` = Section 4 regulation (printed, corrected); ``damped`` = critically damped."""
    rests = (*s4, *damped)
    if s4[0].verdict == "holds":
        return record(cid, verdict="holds", summary=f"{s4[0].id} holds", evidence=["simulated"],
                      rests=rests)
    txt = f"at the paper's gains: {s4[0].id} {s4[0].verdict}, {s4[1].id} {s4[1].verdict}"
    for r, kind, text in ((damped[0], "gain change", "k_v raised to critical damping"),
                          (damped[1], "law change", "the corrected law with k_v raised to "
                                                    "critical damping")):
        # the claim is regulation to the origin: the regulation part of the damped task
        if (r.numbers.get("parts") or {}).get("regulation", r.verdict) == "holds":
            return record(cid, verdict="holds-after-correction",
                          summary=f"{txt}; with {text}: {r.id} holds ({r.summary[:200]})",
                          evidence=["simulated"], rests=rests,
                          correction={"kind": kind, "text": text + "; only the distance is "
                                      "regulated (the final heading is free)"})
    reg = [(r.numbers.get("parts") or {}).get("regulation", r.verdict) for r in damped]
    dtxt = f"{txt}; critically damped regulation: {reg[0]} / {reg[1]}"
    return restate(
        cid, rests, False, False,
        {"inconclusive": f"{dtxt}: the runs stop (bound or singular radius) before the claim "
                         "is decided, and none reaches the origin regulated", "fails": dtxt},
        open_=any(r.verdict == "inconclusive" for r in s4) or "inconclusive" in reg,
        evidence=["simulated"], more={"fails": ["counterexample"]}, severity="changes-a-conclusion",
        severity_basis="no run with the paper's structure reaches the origin")


@claim("prose.s3_F_alone_cannot_regulate",
       lambda session: (pst.lateral_offset_rate(), rest(session, "lqr.linear_catch")))
def decide_F_alone(cid: str, chk: pst.SymbolicCheck, catch: ClaimResult) -> ClaimResult:
    ok = chk.holds and chk.facts.get("F_in_rate") == "False"
    return record(
        cid, verdict="holds" if ok else "fails",
        summary=(
            "on the constraint (9), d/dt(-x sin psi + y cos psi) = -psidot (x cos psi + y sin psi) "
            "exactly, with no F in it: with psidot = 0 the sideways offset of the heading line "
            "from the origin is constant, so F alone regulates only the measure-zero set of "
            f"starts whose heading line passes through the origin; consistent with {catch.id} "
            f"({catch.verdict}: the sideways offset is the uncontrollable direction)" if ok else
            f"the sideways offset rate is not -psidot e_p on the constraint: {chk.residuals}"),
        evidence=["symbolic"], numbers={"residuals": chk.residuals, **chk.facts}, rests=(catch,),
        severity="changes-a-conclusion", severity_basis="the steering design (31)-(38) is "
        "motivated by this statement")


@claim("prose.s3_heading_aims_away_from_origin",
       lambda session: (_track(session, "corrected"), {k: session.config.initial_state_dict()[k]
                                                        for k in ("x", "y", "psi")},
                        rest(session, "lyapunov.eq34_35", "corrected")))
def decide_aims_away(cid: str, track: runs.HeadingTrack, x0: dict[str, float],
                     eq35: ClaimResult) -> ClaimResult:
    # "always aiming away": cos(psi - atan2(y, x)) >= 0 (50 digits)
    rec = reevaluate(sp.cos(s.psi - sp.atan2(s.y, s.x)), {s.psi: x0["psi"], s.x: x0["x"],
                     s.y: x0["y"]}, double=track.aimed_away_t0).record(">=0")
    return restate(
        cid, (eq35,), track.aimed_away_t0 >= 0 and track.aimed_away_share == 1.0, False,
        {"holds": "the robot is aimed away from the origin at every sample",
         "inconclusive": "the sign at t = 0 does not survive 50 digits",
         "fails": f"at the Section 4 start cos(psi - atan2(y, x)) = {track.aimed_away_t0:.4g} "
                  f"(50 digits: {rec['value'][:12]}), e_p = {track.e_p0:.4g} m: the robot is "
                  f"aimed towards the origin; along the {track.law} run it is aimed away on "
                  f"{100 * track.aimed_away_share:.1f} % of the samples; (31) fixes psi_d only "
                  f"modulo pi ({eq35.id}: {eq35.verdict})"},
        open_=not rec["sign_survives"], evidence=[],
        more={"holds": ["sampled", "simulated"], "inconclusive": ["counterexample"],
              "fails": ["counterexample", "simulated"]},
        numbers=pc.attrs(track, "cos_aim_t0=aimed_away_t0 e_p0 aimed_away_share_of_samples="
                         "aimed_away_share run_law=law run_status=status run_t_end=t_end run"),
        only={"inconclusive": {"high_precision": rec},
              "fails": {"witness": {"state": x0, "cos_aim": track.aimed_away_t0},
                        "high_precision": rec, "notes": [
                            "Holds after restriction: psi_d = atan2(y, x) points away, and psi "
                            "follows it after the heading transient."]}},
        severity="changes-a-conclusion",
        severity_basis=(f"Section 5 assumes the aligned ray (e_p = s > 0); the paper's own start "
                        f"has e_p = {track.e_p0:.3g} m < 0"))


@claim("prose.s3_heading_converges_asymptotically",
       lambda session: (per_law(session, "lyapunov.eq39"), per_law(session, "lyapunov.eq38"),
                        _track(session, "corrected")))
def decide_heading(cid: str, eq39: pc.Pair, eq38: pc.Pair, track: runs.HeadingTrack) -> ClaimResult:
    rests, exact = (*eq39, *eq38), track.closed_form_max_dev <= HEADING_TOL
    return restate(
        cid, rests, pc.hold(eq39[0], eq38[0]), eq39[1].verdict in OK and exact,
        {"holds": "V_psi dot <= 0 and LaSalle hold for the printed law",
         HAC: f"printed law: {eq38[0].id} {eq38[0].verdict}, {eq39[0].id} {eq39[0].verdict}; "
              f"corrected law: the heading error follows e'' + k_psidot e' + k_psi e = 0 "
              f"exactly (max deviation from the closed form {track.closed_form_max_dev:.2g} "
              f"rad along the Section 4 run), so it converges exponentially while the solution "
              f"exists; that run stops ({track.status}; outcome "
              f"{(track.run or {}).get('outcome', 'not classified')}) at t = "
              f"{track.t_end:.4g} s, {track.final_distance:.3g} m from the origin, with e_psi = "
              f"{track.final_error:.3g} rad",
         "fails": f"printed: {eq39[0].verdict}; corrected: {eq39[1].verdict}, closed-form "
                  f"deviation {track.closed_form_max_dev:.3g} rad"},
        open_=pc.undecided(rests) and exact, evidence=["sampled"],
        more={v: ["simulated"] for v in (HAC, "inconclusive", "fails")},
        numbers={"closed_form_max_dev": track.closed_form_max_dev, "tolerance": HEADING_TOL,
                 **pc.attrs(track, "e0 e0_dot final_error run_status=status run_t_end=t_end "
                            "final_distance run")},
        correction={"kind": "law change", "text": "corrected torque (38) with the psi_d ddot "
                    "feed-forward and the yaw coupling; convergence holds while r > 0 (the "
                    "desired heading is undefined at the origin)"},
        notes=["Sec. 5, l.248 restates this claim ('we have also shown that the actual "
               "orientation asymptotically converges'); it is judged here once."])


@claim("prose.s3_Vpsi_for_positive_gains",
       lambda session: (pst.heading_lyapunov_rate(session.config.gains, "k_psidot"),
                        pst.heading_lyapunov_rate(session.config.gains, "1"),
                        (rest(session, "lyapunov.eq36_37", "corrected"),
                         rest(session, "lyapunov.eq38", "corrected"))))
def decide_vpsi(cid: str, printed_w: pst.HeadingRate, unit_w: pst.HeadingRate,
                rests: tuple[ClaimResult, ...]) -> ClaimResult:
    num = {"vdot_with_36": printed_w.vdot, "vdot_unit_weight": unit_w.vdot,
           "positive_definite_V": printed_w.positive_definite_V}
    if printed_w.nsd and printed_w.positive_definite_V:
        return record(cid, verdict="holds", summary=f"with (36) V dot = {printed_w.vdot} <= 0",
                      evidence=["symbolic"], numbers=num, rests=rests)
    w = printed_w.witness
    hp = reevaluate(printed_w.expr, dict(zip(pst.HEADING_SYMBOLS, (w["e"], 1.0), strict=True)),
                    double=w["vdot"]).record("<=0") if w else None
    return restate(
        cid, rests, False, unit_w.nsd,
        {HAC: f"V_psi > 0 for positive gains, but with (36) as printed and the closed heading "
              f"loop V dot = {printed_w.vdot} is indefinite unless k_psidot = 1 (e.g. V dot = "
              f"{(w or {}).get('vdot')} at (e, e') = ({(w or {}).get('e')}, 1)); with the unit "
              f"weight that (37) differentiates V dot = {unit_w.vdot} <= 0",
         "fails": f"V dot = {printed_w.vdot} (36) and {unit_w.vdot} (unit weight): neither is "
                  "negative semidefinite"},
        open_=False, evidence=["symbolic", "counterexample"], numbers=num, witness=w,
        high_precision=hp, severity="changes-a-conclusion",
        severity_basis="no Lyapunov argument for the heading loop remains",
        correction={"kind": "typo", "text": "a typo-level change of a weight: V_psi = 1/2 k_psi "
                    "e^2 + 1/2 e'^2 (unit weight on the rate term, the function (37) "
                    "differentiates)"})


@claim("prose.s3_critical_damping_prevents_singularity",
       lambda session: (pst.critical_crossing(session.config.gains["k_p"],
                                              session.config.params.M + session.config.params.m),
                        rest(session, "simulate.critically_damped.corrected.task"),
                        rest(session, S4_SINGULAR)))
def decide_critical(cid: str, cc: pst.CriticalCrossing, damped: ClaimResult,
                    s4: ClaimResult) -> ClaimResult:
    crossing = next((c for c in cc.crossings if c["t_cross"] is not None), None)
    num = {"lambda": cc.lam, "solution_verified": cc.solution_ok, "starts": cc.crossings}
    if crossing is None:
        return record(cid, verdict="holds", summary="no critically damped start crosses the origin",
                      evidence=["symbolic"], numbers=num, rests=(damped, s4))
    at = (crossing["t_cross"], cc.lam, crossing["s0"], crossing["s0_dot"])  # (t, lam, s0, s0')
    hp = reevaluate(cc.speed_expr, dict(zip(pst.CROSS_SYMBOLS, at, strict=True)),
                    double=crossing["speed_at_cross"]).record("==0")
    return restate(
        cid, (damped, s4), False, False,
        {"inconclusive": "the crossing speed vanishes in 50 digits",
         "fails": f"critical damping s'' + 2 lam s' + lam^2 s = 0 (lam = sqrt(k_p/M_eff) = "
                  f"{cc.lam:.4g} 1/s) has s(t) = (s0 + (s0' + lam s0) t) e^(-lam t) (verified: "
                  f"{cc.solution_ok}); from s0 = {crossing['s0']:g} m, s0' = "
                  f"{crossing['s0_dot']:.4g} m/s it reaches the origin at t = "
                  f"{crossing['t_cross']:.4g} s with speed {crossing['speed_at_cross']:.4g} m/s "
                  f"(50 digits: {hp['value'][:12]}): critical damping alone does not prevent "
                  f"crossing the origin with nonzero speed (it also needs s0' > -lam s0); at "
                  f"the Section 4 start with critical gains: {damped.id} {damped.verdict}; "
                  f"with the paper's under-damped gains: {s4.id} {s4.verdict}"},
        open_=not hp["sign_survives"], evidence=["counterexample"],
        more={"fails": ["symbolic", "simulated"]}, numbers=num, high_precision=hp,
        only={"fails": {"witness": crossing}}, severity="changes-a-conclusion",
        severity_basis="the only gain condition the paper states does not guarantee the "
                       "well-posedness it is stated for")


@claim("prose.s3_pd_gains_used_satisfy_condition",
       lambda session: (rest(session, "lyapunov.pd_damping"),
                        rest(session, S4_SINGULAR),
                        rest(session, "simulate.critically_damped.corrected.task")))
def decide_gains_used(cid: str, damping: ClaimResult, s4: ClaimResult, damped: ClaimResult
                      ) -> ClaimResult:
    rests = (damping, s4, damped)
    n = damping.numbers
    zeta = [n.get("zeta_min"), (n.get("at_M") or {}).get("zeta")]
    kv_req = n.get("k_v_required", float("nan"))
    if damping.verdict == "holds":
        return record(cid, verdict="holds", summary=f"zeta in {zeta} >= 1", evidence=["symbolic"],
                      rests=rests)
    if damping.verdict == "inconclusive":
        return restate(cid, (damping,), False, False, {}, evidence=["symbolic"])
    s_st, d_st = s4.numbers.get("status"), damped.numbers.get("status")
    differ = s4.verdict != damped.verdict or s_st != d_st
    return record(
        cid, verdict="fails",
        summary=f"{damping.id}: {damping.summary[:220]}; needs k_v >= "
                f"{kv_req:.4g} N s/m (paper: k_v = {n.get('k_v')})",
        evidence=["symbolic", "simulated"], numbers={"zeta_range": zeta, "k_v_required": kv_req},
        rests=rests, severity="changes-the-motion" if differ else "cosmetic",
        severity_basis=(f"corrected law at the paper's gains: {s_st} ({s4.verdict}); with "
                        f"critical gains: {d_st} ({damped.verdict})"))


@claim("prose.s3_error_terms_radial",
       lambda session: (pst.radial_error_terms(), rest(session, "floquet.eq51_reduction")))
def decide_radial(cid: str, chk: pst.SymbolicCheck, ray: ClaimResult) -> ClaimResult:
    return record(
        cid, verdict="holds" if chk.holds else "fails",
        summary=(
            "exactly: e_p = r cos(psi - phi), e_v = v on the constraint, rdot = v cos(psi - phi); "
            "so on the aligned ray psi = phi = atan2(y, x) e_p = r and e_v = rdot (the PD terms "
            f"act on the radial motion); on the arctan branch psi = phi + pi, e_p = -r ({ray.id}: "
            f"{ray.verdict}); 'the next section' is Section 5" if chk.holds else
            f"a residual is not zero: {chk.residuals}"),
        evidence=["symbolic"], numbers={"residuals": chk.residuals, **chk.facts}, rests=(ray,),
        severity="changes-a-conclusion", severity_basis="(51) uses e_p, e_v as radial terms")


def start_lateral_velocity(x8: dict[str, float]):
    """``-xdot sin psi + ydot cos psi`` at the start, re-evaluated in 50 digits."""
    return reevaluate(-s.xd * sp.sin(s.psi) + s.yd * sp.cos(s.psi),
                      {s.xd: x8["xdot"], s.yd: x8["ydot"], s.psi: x8["psi"]})


def energy_at(theta: float, thetad: float, p) -> float:
    return 0.5 * p.m * p.l**2 * thetad**2 - p.m * p.g * p.l * (1 - math.cos(theta))

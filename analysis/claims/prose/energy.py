"""Prose claims of Section 3 (control design), part 1: energy shaping (l.126-l.175), each
decided from studies of :mod:`analysis.studies.prose` / :mod:`analysis.studies.prose_runs`
and the records it rests on."""

from __future__ import annotations

import math

import sympy as sp

from analysis.claims.prose import common as pc
from analysis.claims.prose.common import HAC, OK, attrs, claim, per_law, record, rest, restate
from analysis.claims.registry import ClaimResult, Session
from analysis.studies import prose as pst
from analysis.studies import prose_runs as runs
from models import printed as pr
from models import symbols as s

BASIN_SHARE = 0.99
"""Share of grid starts that must converge for "almost all initial conditions"."""
RATE_RATIO = 0.5
"""Exponential decay: the last window's rate must be at least this share of the first's."""


def _basin(session: Session) -> runs.PendulumBasin:
    n = (12, 13) if session.quick else (24, 25)
    return session.memoised("basin", lambda: runs.pendulum_basin(
        session.config, "corrected", n_theta=n[0], n_thetad=n[1]))


# ---------------------------------------------------------------- l.126
@claim("prose.s3_goal_at_origin_wlog", lambda session: (pst.translation_equivariance(),))
def decide_goal_wlog(cid: str, chk: pst.SymbolicCheck) -> ClaimResult:
    return record(
        cid, verdict="holds" if chk.holds else "fails",
        summary=(
            "the projected equations of motion (16)-(19) contain x and y only through their "
            "rates (d/dx, d/dy of mass and right-hand side are exactly 0), and the law uses x, y "
            "only in psi_d (31) and e_p (42): shifting (x, y) by the goal maps solutions to "
            "solutions, so the origin is no loss of generality" if chk.holds else
            "the equations of motion depend on the position itself: " + str(chk.residuals)),
        evidence=["symbolic"], numbers={"residuals": chk.residuals, "zero": chk.zero},
        severity="changes-a-conclusion",
        severity_basis="the results at the origin would not carry over to other goals",
        notes=["No desired final heading is specified; the final heading is whatever ray the "
               "robot arrives on."])


# ---------------------------------------------------------------- l.131
@claim("prose.s3_E_zero_at_upright_rest", lambda session: (pr.LAW20.expr,))
def decide_E_zero_upright(cid: str, energy: sp.Expr) -> ClaimResult:
    val = sp.simplify(energy.subs({s.theta: 0, s.thetad: 0}))
    ok = val == 0
    return record(
        cid, verdict="holds" if ok else "fails",
        summary=f"E(theta = 0, thetadot = 0) = {sp.sstr(val)} exactly"
                + ("; but E also vanishes on the whole homoclinic curve, so E = 0 does not single "
                   "out the upright state (see lyapunov.eq26)" if ok else ""),
        evidence=["symbolic"], numbers={"E_at_upright_rest": sp.sstr(val),
                                        "energy": sp.sstr(energy)},
        severity="changes-a-conclusion",
        severity_basis="the target level E = 0 of (24)-(30) would not contain the goal")


@claim("prose.s3_E0_level_reaches_upright_in_finite_time",
       lambda session: (pst.separatrix_time(session.config.params),
                        rest(session, "floquet.homoclinic_limit"), paper_has_catch()))
def decide_finite_time(cid: str, sep: pst.SeparatrixTime, homoclinic: ClaimResult,
                       paper_has_catch: bool) -> ClaimResult:
    times = ", ".join(f"{v:.3g} s to {k} rad" for k, v in sep.times.items())
    return restate(
        cid, (homoclinic,), sep.finite_time, False,
        {"holds": f"on the level thetadot ~ theta^{sep.exponent:g} with exponent < 1: the time "
                  f"to upright is finite ({times})",
         "fails": f"on E = 0, thetadot = {sep.speed} ~ theta^{sep.exponent:g} near upright, so "
                  f"t(theta0 -> theta) = T(theta0) - T(theta) with T = {sep.antiderivative} "
                  f"(verified by differentiation: {sep.antiderivative_ok}) and lim T = "
                  f"{sep.limit_at_upright} at theta -> 0: the upright state is reached only as "
                  f"t -> infinity ({times} from theta0 = {sep.theta0:.4g}); {homoclinic.id} "
                  f"({homoclinic.verdict}) shows the same divergence as orbit periods"},
        open_=False, evidence=["symbolic"], more={"fails": ["fit"]},
        numbers={**attrs(sep, "speed_on_level=speed on_level_residual exponent antiderivative "
                         "antiderivative_verified=antiderivative_ok limit_at_upright theta0 "
                         "times_to_eps=times"), "paper_has_catch": paper_has_catch},
        severity="cosmetic" if paper_has_catch else "changes-a-conclusion",
        severity_basis=("the paper's design has no catch, so its route to upright relies on "
                        "the swing-up alone, which never arrives" if not paper_has_catch else
                        "a catch takes over near upright, so the infinite time is not used"),
        only={"fails": {"notes": [
            "Holds with 'asymptotically (as t -> infinity)' in place of 'in a finite time'. For "
            "the corrected law E = 0 is invariant (Edot has the factor E), so the free-pendulum "
            "separatrix applies exactly."]}})


def paper_has_catch() -> bool:
    """Does the printed controller switch anywhere (a catch would be a piecewise law)?"""
    return any(sp.sympify(pr.LAWS_PRINTED_BY_KEY[k].expr).has(sp.Piecewise)
               for k in pr.PRINTED_CONTROLLER)


# ---------------------------------------------------------------- l.146-151
@claim("prose.s3_al_is_forward_acceleration",
       lambda session: (pst.forward_acceleration_identity(),))
def decide_al(cid: str, chk: pst.SymbolicCheck) -> ClaimResult:
    return record(
        cid, verdict="holds" if chk.holds else "fails",
        summary=("d/dt (xdot cos psi + ydot sin psi) = xddot cos psi + yddot sin psi + psidot "
                 "(-xdot sin psi + ydot cos psi), and the bracket is the constraint (9): exactly "
                 "a_l = vdot on the constraint manifold (off it the difference is "
                 f"{chk.facts.get('off_manifold')})" if chk.holds else
                 f"vdot - a_l is not a multiple of the constraint: {chk.residuals}"),
        evidence=["symbolic"], numbers={"residuals": chk.residuals, **chk.facts},
        severity="changes-a-conclusion",
        severity_basis="(23)-(30) identify a_l with the forward acceleration")


@claim("prose.s3_F_can_realise_al_for_any_kE", lambda session: per_law(session, "lyapunov.eq30"))
def decide_F_realises_al(cid: str, printed: ClaimResult, corrected: ClaimResult) -> ClaimResult:
    return restate(
        cid, (printed, corrected), printed.verdict == "holds", corrected.verdict in OK,
        {"holds": f"{printed.id} holds for the printed (30)",
         HAC: f"the printed F (30) does not give vdot = a_d ({printed.id} [printed]: "
              f"{printed.verdict}; {printed.summary[:160]}); the corrected force does "
              f"({corrected.id} [corrected]: {corrected.verdict})",
         "fails": f"neither the printed nor the corrected F realises a_l ({printed.verdict} / "
                  f"{corrected.verdict})"},
        evidence=["sampled"], fallback="changes-the-motion",
        more={"holds": ["symbolic"], HAC: ["symbolic", "counterexample"],
              "fails": ["counterexample"]},
        correction={"kind": "law change", "text": "add the bob's centripetal force to nu_1 (the "
                    "corrected law's F = (M + m sin^2 theta) a_d + nu_1 solved from the derived "
                    "forward and pendulum equations)"},
        notes=["The residual vdot - a_d is affine in k_E and the gap m l psidot^2 sin theta / "
               "(M + m sin^2 theta) is free of k_E, so the verdict is the same for every k_E > 0; "
               "M + m sin^2 theta > 0, so any a_l can be commanded."])


def _exponential_inputs(session: Session) -> tuple:
    pr_run = rest(session, "simulate.swing_up_only.printed.energy")
    pdec = runs.energy_decay(session.config, "printed") if pr_run.verdict == "holds" else None
    return pr_run, runs.energy_decay(session.config, "corrected"), pdec


@claim("prose.s3_energy_converges_exponentially", _exponential_inputs)
def decide_exponential(cid: str, pr_run: ClaimResult, decay: runs.EnergyDecay,
                       printed_decay: runs.EnergyDecay | None = None) -> ClaimResult:
    """Printed law: E must converge at all (``simulate.swing_up_only.printed.energy``); then
    the window rates of ``ln|E|`` must not fall below :data:`RATE_RATIO` of the first."""
    num = {**attrs(decay, "law_fitted=law windows rate_ratio"), "rate_ratio_required": RATE_RATIO,
           **attrs(decay, "fit_linear_in_t=fit_t fit_linear_in_sqrt_t=fit_sqrt_t floor_J=floor"),
           "tolerances": {"rtol": decay.rtol, "atol": decay.atol},
           **attrs(decay, "e_ref energy_final run")}
    if decay.rate_ratio is None:
        return record(cid, verdict="inconclusive",
                      summary=f"fewer than two windows of {decay.window:g} s above "
                              f"the floor {decay.floor:.2g} J (run {decay.status})",
                      evidence=["fit"], numbers=num, rests=(pr_run,))
    expo = decay.rate_ratio >= RATE_RATIO and all(w["rate"] < 0 for w in decay.windows)
    rtxt = ", ".join(f"{-w['rate']:.3g}" for w in decay.windows)
    fits = (f"ln|E| fitted linear in t: RMS {decay.fit_t['rms']:.3g}; linear in sqrt(t): RMS "
            f"{decay.fit_sqrt_t['rms']:.3g}")
    return restate(
        cid, (pr_run,), pr_run.verdict == "holds" and printed_decay is not None
        and (printed_decay.rate_ratio or 0) >= RATE_RATIO, pr_run.verdict != "holds" and expo,
        {"holds": "the printed law's energy decays at a steady rate",
         HAC: f"the printed law does not bring E to 0 ({pr_run.id}: {pr_run.verdict}); with the "
              f"corrected law the decay rate of |E| stays steady (1/s per window: {rtxt}; "
              f"last/first {decay.rate_ratio:.3g} >= {RATE_RATIO}); {fits}",
         "fails": f"printed law: {pr_run.id} {pr_run.verdict} ({pr_run.summary[:120]}); "
                  f"corrected law: the rate d ln|E|/dt falls window by window ({rtxt} 1/s over "
                  f"{decay.window:g} s windows; last/first {decay.rate_ratio:.3g} < "
                  f"{RATE_RATIO}), so the convergence is slower than any exponential: {fits} "
                  f"(the per-swing loss is fixed while the swing period grows like ln(1/|E|))"},
        open_=False, evidence=["simulated", "fit"], numbers=num,
        correction={"kind": "law change", "text": "the corrected swing-up law (factor E in (25)) "
                    "gives an exponential decay of E"},
        severity="changes-a-conclusion",
        severity_basis=(f"the corrected law converges only asymptotically (rate ratio "
                        f"{decay.rate_ratio:.3g}); the printed law not at all"),
        only={"fails": {"notes": ["Holds with 'asymptotically' in place of 'exponentially' for "
                                  "the corrected law."]}})


def _almost_all_inputs(session: Session) -> tuple:
    p, g = session.config.params, dict(session.config.gains, k_p=0.0, k_v=0.0)
    return (pst.equilibrium_spectrum("printed", p, g, "bottom"),
            pst.equilibrium_spectrum("corrected", p, g, "bottom"), _basin(session))


@claim("prose.s3_energy_converges_almost_all_ic", _almost_all_inputs)
def decide_almost_all(cid: str, bp: pst.EquilibriumSpectrum, bc: pst.EquilibriumSpectrum,
                      basin: runs.PendulumBasin) -> ClaimResult:
    """``bp``, ``bc``: the bottom equilibrium under the printed, the corrected law."""
    corr_ok = bc.kind == "repelling" and basin.share >= BASIN_SHARE and basin.failures_near_bottom
    grid = f"{100 * basin.share:.1f} %"
    return restate(
        cid, (), bp.kind == "repelling" and corr_ok, bp.kind == "attracting" and corr_ok,
        {"holds": "the bottom repels under both laws and the grid converges",
         HAC: f"printed law: the bottom is an attracting focus (eigenvalues "
              f"{bp.eigenvalues[0]:.4g}, conj.), so an open set of starts ends hanging at rest, "
              f"not on E = 0; corrected law: the bottom is a repelling focus "
              f"({bc.eigenvalues[0]:.4g}, conj.) whose stable set is the point itself, and "
              f"{basin.n_converged} of {basin.n} grid starts ({grid}) reach |E| <= "
              f"{basin.energy_tol:g} J by t = {basin.t_final:g} s",
         "fails": f"the printed law's bottom equilibrium attracts an open set ({bp.kind}); "
                  f"corrected: bottom {bc.kind}, {grid} of the grid converge",
         "inconclusive": f"the printed bottom is {bp.kind} (no open attracting set) but the "
                         f"printed loop is not a closed 2-state system, so no sampled basin; "
                         f"corrected: bottom {bc.kind}, {grid} converge"},
        open_=bp.kind != "attracting", evidence=["symbolic", "sampled"],
        more={HAC: ["counterexample"], "fails": ["counterexample"]},
        numbers={"bottom_eigenvalues_printed": [str(e) for e in bp.eigenvalues],
                 "bottom_eigenvalues_corrected": [str(e) for e in bc.eigenvalues],
                 "bottom_kind": {"printed": bp.kind, "corrected": bc.kind},
                 "jacobian": {"printed": bp.jacobian, "corrected": bc.jacobian},
                 "basin": {**attrs(basin, "law n n_converged share"),
                           "grid": [basin.n_theta, basin.n_thetad],
                           **attrs(basin, "thetad_range t_final energy_tol"),
                           "tolerances": [basin.rtol, basin.atol],
                           "failures": basin.failures[:10], **attrs(basin, "failures_near_bottom")},
                 "share_required": BASIN_SHARE},
        correction={"kind": "law change", "text": "the corrected swing-up law (sign of the "
                    "energy term of (24)); the exception set is the bottom equilibrium only"},
        severity="changes-a-conclusion",
        severity_basis="an open set of starts (the Section 4 start among them) does not reach "
                       "E = 0")


@claim("prose.s3_VE_proves_energy_convergence",
       lambda session: (per_law(session, "lyapunov.eq26"), per_law(session, "lyapunov.eq27"),
                        per_law(session, "lyapunov.eq29_lasalle")))
def decide_VE_proof(cid: str, eq26: pc.Pair, eq27: pc.Pair, lasalle: pc.Pair) -> ClaimResult:
    """From ``lyapunov.eq26``, ``lyapunov.eq27`` and ``lyapunov.eq29_lasalle`` per law."""
    return restate(
        cid, (*eq26, *eq27, *lasalle), pc.hold(eq26[0], eq27[0], lasalle[0]),
        eq27[1].verdict in OK and lasalle[1].verdict in OK,
        {"holds": "V_E is positive definite, non-increasing, and LaSalle gives E -> 0 for the "
                  "printed law",
         HAC: f"printed law: {eq27[0].id} {eq27[0].verdict}, {lasalle[0].id} "
              f"{lasalle[0].verdict}; corrected law: {eq27[1].id} {eq27[1].verdict}, "
              f"{lasalle[1].id} {lasalle[1].verdict}; V_E = E^2/2 is positive definite in E "
              f"but only semidefinite in the state ({eq26[0].id}: {eq26[0].verdict})",
         "fails": "V_E dot <= 0 fails for both laws or LaSalle does not apply"},
        evidence=["sampled"], more={HAC: ["counterexample"], "fails": ["counterexample"]},
        correction={"kind": "law change", "text": "with the corrected swing-up law V_E dot <= 0 "
                    "and LaSalle gives E -> 0; 'positive definite' holds as a function of E "
                    "only"})


def in_D(x8: dict[str, float]) -> bool:
    """Is the start in the paper's feasible set D (28): thetadot != 0, not at the bottom?"""
    return bool(x8["thetadot"] != 0 and abs(math.cos(x8["theta"]) + 1) > 1e-12)


@claim("prose.s3_feasible_set_D_matches_exceptions",
       lambda session: (rest(session, "lyapunov.eq28", "corrected"), _basin(session),
                        in_D(session.config.initial_state_dict())))
def decide_D(cid: str, eq28: ClaimResult, basin: runs.PendulumBasin,
             start_in_D: bool) -> ClaimResult:
    out_n = basin.n - basin.in_D["n"]
    out_conv = basin.n_converged - basin.in_D["n_converged"]
    return restate(
        cid, (eq28,), out_conv == 0 and eq28.verdict == "holds", False,
        {"holds": "no start outside D converges",
         "fails": f"D excludes the whole line thetadot = 0, yet {out_conv} of the {out_n} grid "
                  f"starts outside D converge to E = 0 under the corrected law ({basin.law}); "
                  f"the paper's own Section 4 start (thetadot = 0) is outside D ({eq28.id}: "
                  f"{eq28.verdict}); the exception set of l.151 (the bottom at rest) is the "
                  "right one"},
        open_=out_conv == 0 and eq28.verdict == "inconclusive", evidence=["sampled"],
        more={"fails": ["counterexample"]},
        numbers={"grid_starts_outside_D": out_n, "converged_outside_D": out_conv,
                 "section4_start_in_D": start_in_D},
        severity="changes-a-conclusion" if not start_in_D else "cosmetic",
        severity_basis=("the paper's experiment starts outside D, so its LaSalle argument on "
                        "D does not cover its own experiment" if not start_in_D else
                        "the Section 4 start is in D"))


@claim("prose.s3_lasalle_energy_all_D",
       lambda session: (*per_law(session, "lyapunov.eq29_lasalle"), _basin(session)))
def decide_lasalle_D(cid: str, printed: ClaimResult, corrected: ClaimResult,
                     basin: runs.PendulumBasin) -> ClaimResult:
    rests = (printed, corrected)
    nD, cD = basin.in_D["n"], basin.in_D["n_converged"]
    num = {"grid_starts_in_D": nD, "converged_in_D": cD}
    if nD == 0:
        return record(cid, verdict="inconclusive", summary="no grid start lies in D",
                      evidence=["sampled"],
                      numbers=num, rests=rests)
    return restate(
        cid, rests, printed.verdict == "holds", corrected.verdict in OK and cD == nD,
        {"holds": f"{printed.id} holds for the printed law",
         HAC: f"printed law: {printed.id} {printed.verdict}; corrected law: {corrected.id} "
              f"{corrected.verdict}, and all {nD} grid starts in D converge to E = 0",
         "fails": f"{printed.id}: {printed.verdict}; corrected: {corrected.verdict}; {cD} of "
                  f"{nD} starts in D converge"},
        evidence=["simulated", "sampled"], more={"fails": ["counterexample"]}, numbers=num,
        correction={"kind": "law change", "text": "corrected swing-up law, k_p = k_v = 0 "
                    "((theta, thetadot) is then autonomous and {|E| <= c} is compact on "
                    "S^1 x R)"})

"""Claims the paper makes in prose (report section ``prose``).

Every statement the paper makes in words (abstract, introduction, Sections 3-5; the paper
has no conclusion section) that the suite can decide is a registered claim ``prose.*``
whose statement is the paper's own words (quote, section, line), decided from the records
it rests on (:mod:`analysis.claims.prose.common`) and the computations of
:mod:`analysis.studies.prose` / :mod:`analysis.studies.prose_runs`.  The claims are defined
here (abstract, introduction), in :mod:`analysis.claims.prose.energy`,
:mod:`analysis.claims.prose.heading` (Section 3) and :mod:`analysis.claims.prose.experiment`
(Sections 4-5); literature, opinion and aliases are listed in :data:`NOT_REGISTERED`.
"""

from __future__ import annotations

from analysis.claims.prose import common as pc
from analysis.claims.prose.common import HAC, NOT_REGISTERED, OK, claim, record, rest, restate
from analysis.claims.prose.energy import paper_has_catch
from analysis.claims.prose.experiment import from_section4
from analysis.claims.prose.heading import energy_at
from analysis.claims.registry import REGISTRY, ClaimResult, Session
from analysis.control.linearize import brockett_gap
from analysis.studies import prose as pst
from analysis.studies import prose_runs as runs

# The twelve headline claims, in rank order.
HEADLINE_IDS: tuple[str, ...] = (
    "prose.abstract_swing_up_and_regulate",
    "prose.abstract_effectiveness_demonstrated",
    "prose.s3_energy_converges_exponentially",
    "prose.s3_energy_converges_almost_all_ic",
    "prose.s3_E0_level_reaches_upright_in_finite_time",
    "prose.s3_heading_converges_asymptotically",
    "prose.s3_pd_terms_regulate_to_origin",
    "prose.s3_critical_damping_prevents_singularity",
    "prose.intro_linear_catch",
    "prose.abstract_time_invariant_law",
    "prose.s5_reduction_to_1d_cart_pole",
    "prose.s5_stability_by_floquet_chung_hauser",
)

ORDER: tuple[str, ...] = tuple(pc.PROSE)
"""Every registered prose claim id, in the paper's order."""
__all__ = ["HEADLINE_IDS", "NOT_REGISTERED", "ORDER", "run_claims"]


def run_claims(session: Session) -> list[ClaimResult]:
    """Every prose claim, in the paper's order, sharing ``session``'s results."""
    return [REGISTRY[cid].check(session.config, quick=session.quick, session=session)
            for cid in ORDER]


# ---------------------------------------------------------------- abstract
@claim("prose.abstract_swing_up_and_regulate",
       lambda session: ({f"{law}.{k}": rest(session, f"simulate.section4.{law}.{k}")
                         for law in ("printed", "corrected") for k in ("upright", "regulation")},
                        rest(session, "roa.hybrid.critically_damped")))
def decide_swing_up_and_regulate(cid: str, s4: dict[str, ClaimResult], h: ClaimResult
                                 ) -> ClaimResult:
    """``s4``: ``"<law>.<kind>"`` -> the Section 4 upright/regulation claims; ``h``: the
    critically damped hybrid."""
    txt = pc.listing(s4.values(), lambda r: r.id)
    return restate(
        cid, (*s4.values(), h), pc.hold(s4["printed.upright"], s4["printed.regulation"]),
        pc.hold(h),
        {"holds": "the printed law from the Section 4 start ends upright at the origin",
         HAC: f"{txt}; with the corrected law, critically damped PD gains and a linear catch: "
              f"{h.id} holds ({h.summary[:200]})",
         "fails": f"{txt}; {h.id}: {h.verdict}"},
        evidence=["simulated"], severity="changes-a-conclusion",
        severity_basis="no run of the paper's design, corrected or not, achieves the task the "
                       "paper proposes",
        correction={"kind": "added controller", "record": h.id,
                    "text": "corrected swing-up and heading law, k_v raised to critical "
                    "damping, LQR catch near upright (the catch the Introduction describes and "
                    "Section 3 never designs)"},
        notes=["roa.hybrid.section4 (the hybrid from the Section 4 start, paper gains) uses the "
               "same runs as the Section 4 claims (the catch never engages before the runs stop), "
               "so it is not counted again."])


@claim("prose.abstract_nonholonomic_planar_base",
       lambda session: (rest(session, "audit.eq9"), rest(session, "model.energy_conservation")))
def decide_planar_base(cid: str, eq9: ClaimResult, conservation: ClaimResult) -> ClaimResult:
    lat = conservation.numbers.get("paper_max_lateral_velocity")
    txt = (f"{eq9.id}: {eq9.verdict} (the constraint (9) is the derived one); {conservation.id}: "
           f"{conservation.verdict}, max lateral velocity along the 8-state run {lat} m/s")
    return restate(cid, (eq9, conservation), pc.hold(eq9, conservation), False,
                   {"holds": txt, "fails": txt}, evidence=["symbolic", "simulated"], terse=True,
                   numbers={"max_lateral_velocity": lat}, fallback="changes-the-motion")


@claim("prose.abstract_time_invariant_law", lambda session: (pst.law_time_invariance("printed"),))
def decide_time_invariant(cid: str, ti: pst.TimeInvariance) -> ClaimResult:
    return record(
        cid, verdict="holds" if ti.time_free else "fails",
        summary=(
            f"every equation of the {ti.law} law ((20), (30)-(35), (38), (40)-(42)) is a function "
            f"of the state, the parameters and the gains only (free symbols: "
            f"{', '.join(ti.symbols)}): no time, no clock" if ti.time_free else
            f"the {ti.law} law contains time explicitly ({ti.symbols})"),
        evidence=["symbolic"], numbers={"symbols": ti.symbols},
        severity="changes-a-conclusion", severity_basis="the abstract contrasts the law with "
        "time-varying designs",
        notes=["That a static law cannot be continuous and stabilise the goal is the separate "
               "claim prose.abstract_static_law_regulates."])


@claim("prose.abstract_static_law_regulates",
       lambda session: (pst.law_time_invariance("printed"),
                        brockett_gap(session.config.params, n_starts=4 if session.quick else 20),
                        rest(session, pc.S4_SINGULAR)))
def decide_static_regulates(cid: str, ti: pst.TimeInvariance, gap,
                            well_posed: ClaimResult) -> ClaimResult:
    ok = ti.continuous_at_goal and gap.min_distance <= 0
    return record(
        cid, verdict="holds" if ok else "fails",
        summary=(
            "the law is continuous at the goal and Brockett's condition is not violated" if ok else
            f"psi_d = atan2(y, x) has no limit at the goal (0 along +x, "
            f"{ti.psi_d_limits['along +y']:.4g} along +y), so the law is discontinuous exactly "
            f"there; and no continuous time-invariant law can stabilise the goal: the image of "
            f"f(x, u) near it misses a sideways velocity of size {gap.eta:g} by at least "
            f"{gap.min_distance:.3g} (analytic bound {gap.bound:.3g}); the paper's law reaches the "
            f"goal region only through its singularity ({well_posed.id}: {well_posed.verdict})"),
        evidence=["symbolic", "sampled"], rests=(well_posed,),
        numbers={"psi_d_limits_at_goal": ti.psi_d_limits, **pc.attrs(
            gap, "brockett_min_distance=min_distance brockett_bound=bound eta radius n_starts")},
        severity="changes-a-conclusion",
        severity_basis="a static stabiliser of the goal needs a discontinuity or a switch "
                       "(the suite's working designs are hybrid)")


@claim("prose.abstract_effectiveness_demonstrated",
       lambda session: (pc.section4(session, ("bounded", "avoids_singularity", "heading_converges",
                                              "swing_up", "upright", "regulation")),))
def decide_effectiveness(cid: str, s4: dict[str, list[ClaimResult]]) -> ClaimResult:
    """``s4``: law -> that law's Section 4 claims (the ones the statement needs)."""
    ends = {law: (rs[0].numbers.get("status"), rs[0].numbers.get("t_end"))
            for law, rs in s4.items()}
    return from_section4(
        cid, s4, "the printed law's Section 4 run achieves the task",
        "from the Section 4 data neither law achieves the task",
        "the only evidence the paper offers for its law is this experiment",
        "The paper's figures are empty, so what the author plotted cannot be compared.",
        "; the runs end " + ", ".join(f"{law} {st_} at t = {t:.4g} s"
                                      for law, (st_, t) in ends.items() if t is not None),
        numbers={"run_ends": ends,
                 "figures_in_paper": "empty \\includegraphics{ } (nothing to compare with)"})


# ---------------------------------------------------------------- introduction
@claim("prose.intro_energy_shaping_almost_all_ic",
       lambda session: (tuple(rest(session, f"sweep.basin.{k}")
                              for k in ("printed", "corrected", "hybrid")),
                        rest(session, "sweep.tuned_hybrid")))
def decide_almost_all_ic(cid: str, basins: tuple[ClaimResult, ...],
                         tuned: ClaimResult) -> ClaimResult:
    """``basins``: ``sweep.basin.{printed,corrected,hybrid}``."""
    txt = "; ".join(f"{r.id}: {r.verdict} ({r.summary[:90]})" for r in basins)
    unknown = all(r.verdict == "inconclusive" for r in basins)
    return restate(
        cid, (*basins, tuned), any(r.verdict == "holds" for r in basins),
        not unknown and tuned.verdict in OK,
        {"holds": txt, "inconclusive": txt,
         HAC: f"at the paper's gains: {txt}; {tuned.id}: {tuned.verdict} "
              f"({tuned.summary[:160]})",
         "fails": f"at the paper's gains: {txt}; {tuned.id}: {tuned.verdict}"},
        open_=unknown, evidence=["sampled"],
        more={v: ["simulated"] for v in ("holds", HAC, "fails")},
        correction={"kind": "tuned gains", "record": tuned.id, "text": "gains and switch level "
                    "tuned (sweep.tuned_hybrid), corrected law with a catch"},
        severity="changes-a-conclusion",
        severity_basis="the basin of the paper's design is (nearly) empty on the sweep maps")


@claim("prose.intro_linear_catch",
       lambda session: (paper_has_catch(), rest(session, "lqr.linear_catch"),
                        rest(session, "roa.hybrid.section4" if paper_has_catch()
                             else "roa.hybrid.critically_damped")))
def decide_linear_catch(cid: str, has_catch: bool, linear: ClaimResult, hybrid: ClaimResult
                        ) -> ClaimResult:
    """``hybrid``: the hybrid run of the paper's design if it has a catch
    (``roa.hybrid.section4``), else the corrected design with a catch
    (``roa.hybrid.critically_damped``)."""
    txt, works = pc.listing((linear, hybrid), lambda r: r.id), hybrid.verdict == "holds"
    return restate(
        cid, (linear, hybrid), has_catch and works,
        not has_catch and linear.verdict in OK and works,
        {"holds": txt, "fails": f"paper has a catch: {has_catch}; {txt}",
         HAC: f"the paper's controller (Sections 3-4) contains no linear catch (no switched or "
              f"piecewise part); a linear catch is feasible for 6 of 7 coordinates and, added "
              f"to the corrected law, it works: {txt}"},
        evidence=["simulated"], more={HAC: ["symbolic"]},
        numbers={"paper_law_has_catch": has_catch,
                 "sub_claims": {"(a) linear stabilisability": linear.id,
                                "(b) catch region": "roa.catch_region",
                                "(c) hybrid from the Section 4 start": "roa.hybrid.section4",
                                "(d) hybrid, critically damped": "roa.hybrid.critically_damped"}},
        correction={"kind": "added controller", "record": hybrid.id,
                    "text": "add the LQR catch near upright (stabilises upright and the "
                    "distance along the heading; the sideways offset is uncontrollable)"},
        severity="changes-a-conclusion",
        severity_basis="without a working catch the upright state is not stabilised")


@claim("prose.intro_E0_is_homoclinic",
       lambda session: (pst.separatrix_time(session.config.params),
                        energy_at(0.0, 0.0, session.config.params) == 0.0,
                        rest(session, "floquet.homoclinic_limit")))
def decide_homoclinic(cid: str, sep: pst.SeparatrixTime, upright_eq: bool,
                      homoclinic: ClaimResult) -> ClaimResult:
    ok, hom = sep.on_level_residual == "0" and upright_eq, homoclinic
    return restate(
        cid, (hom,), ok and hom.verdict in OK, False,
        {"holds": f"E = 0 is exactly the upright equilibrium and the two branches thetadot = "
                  f"+-{sep.speed} (residual {sep.on_level_residual}), which leave and return "
                  f"to upright; {hom.id}: {hom.verdict} ({hom.summary[:140]})",
         "fails": f"the level E = 0 is not the homoclinic orbit ({sep.on_level_residual}; "
                  f"{hom.verdict})",
         "inconclusive": f"{hom.id}: {hom.verdict}"},
        open_=ok and hom.verdict != "fails", evidence=["symbolic"],
        more={"holds": ["fit"], "fails": ["fit"]},
        numbers={"branch": f"thetadot = +-{sep.speed}", "on_level_residual": sep.on_level_residual,
                 "upright_on_level": upright_eq},
        severity="changes-a-conclusion",
        severity_basis="the swing-up target would not lead to upright")


@claim("prose.intro_energy_square_lyapunov",
       lambda session: (pc.per_law(session, "lyapunov.eq27"),
                        pc.per_law(session, "simulate.swing_up_only.{law}.energy")))
def decide_energy_square(cid: str, eq27: pc.Pair, runs_: pc.Pair) -> ClaimResult:
    """``lyapunov.eq27`` and ``simulate.swing_up_only.*`` per law."""
    txt = pc.listing((*eq27, *runs_), pc.tagged)
    return restate(
        cid, (*eq27, *runs_), pc.hold(eq27[0], runs_[0]),
        eq27[1].verdict in OK and pc.hold(runs_[1]),
        {"holds": txt, HAC: f"printed law fails, corrected holds: {txt}", "fails": txt},
        evidence=["sampled", "simulated"],
        more={HAC: ["counterexample"], "fails": ["counterexample"]},
        correction={"kind": "law change", "text": "the corrected swing-up law (k_p = k_v = 0)"},
        only={HAC: {"notes": ["As a statement about [4] it is literature, not decided here."]}})


@claim("prose.intro_homoclinic_orbit_not_stabilising",
       lambda session: (pst.equilibrium_spectrum("corrected", session.config.params, dict(
           session.config.gains, k_p=0.0, k_v=0.0), "upright"),
                        runs.upright_escape(session.config, "corrected")))
def decide_not_stabilising(cid: str, spec: pst.EquilibriumSpectrum, esc: runs.UprightEscape
                           ) -> ClaimResult:
    ok = spec.max_real > 0
    return record(
        cid, verdict="holds" if ok else "fails",
        summary=(f"with the energy law alone ({spec.law}, k_p = k_v = 0) the exact Jacobian of "
                 f"(theta, thetadot) at upright is {spec.jacobian} (the k_E term is cubic there), "
                 f"eigenvalues {', '.join(f'{e.real:.4g}' for e in spec.eigenvalues)}: a saddle, "
                 f"not stable; from {esc.start} the pendulum leaves |theta| < {esc.radius:g} at "
                 f"t = {esc.t_leave} s and " + ("completes a full revolution" if esc.revolution
                                                 else f"reaches |theta| = {esc.max_abs_theta:.3g}"))
                if ok else f"the equilibrium is {spec.kind} (max Re {spec.max_real:.3g})",
        evidence=["symbolic", "simulated"],
        numbers={"jacobian": spec.jacobian, "eigenvalues": [str(e) for e in spec.eigenvalues],
                 "kind": spec.kind, "decoupled": spec.coupling_zero, "escape": pc.attrs(
                     esc, "start E0=energy_initial t_leave radius max_abs_theta "
                     "full_revolution=revolution")},
        severity="changes-a-conclusion",
        severity_basis="the paper's reason for a catch would be void")


@claim("prose.intro_closer_to_cart_pole_chung_hauser",
       lambda session: (rest(session, "model.cartpole_limit"),))
def decide_cart_pole(cid: str, cartpole: ClaimResult) -> ClaimResult:
    txt = (f"(a) with the heading frozen the model is the cart-pole: {cartpole.id} "
           f"{cartpole.verdict} ({cartpole.summary[:120]})")
    return restate(cid, (cartpole,), cartpole.verdict == "holds", False,
                   {"holds": txt, "fails": txt}, evidence=["symbolic", "sampled"], terse=True,
                   severity_basis="the severity of model.cartpole_limit",
                   notes=["(b) what [7] does (pendulum energy plus a PD term on the cart) is "
                          "literature, not decided here."])

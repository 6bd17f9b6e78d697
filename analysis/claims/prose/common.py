"""Shared parts of the prose claims: the paper's words, dependency look-ups, records.

A prose claim that restates claims of other topics decides from *their* results: it calls
their registered checks through :data:`analysis.claims.registry.REGISTRY` (once per
:class:`~analysis.claims.registry.Session`, :func:`rest`), and names them in
``numbers["rests_on"]``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from typing import Any

# the other topics' modules, imported (unused: noqa) for their @register side effects
from analysis.claims import audit, floquet, lqr, lyapunov, registry, roa, simulate, sweep  # noqa
from analysis.claims.registry import EVIDENCE_KINDS, REGISTRY, ClaimResult, Session, register

SECTION = "prose"
S4_SINGULAR = "simulate.section4.corrected.avoids_singularity"
"""The corrected Section 4 run's well-posedness claim."""
HAC = "holds-after-correction"
OK = ("holds", HAC)
"""Verdicts that count as "the statement is right (possibly after its correction)"."""
Pair = tuple[ClaimResult, ClaimResult]
"""A claim's (printed, corrected) records (:func:`per_law`)."""

# id -> (the paper's words, where, its equations separated by spaces)
PROSE: dict[str, tuple[str, str, str]] = {
    "prose.abstract_swing_up_and_regulate": (
        "we propose a nonlinear control strategy for swinging up a pendulum to its upright "
        "equilibrium position by shaping its swinging energy along with regulating the cart to a "
        "desired location", "Abstract, l.27 (restated Sec. 3, l.126)", "20 24 30 38 40 41 42"),
    "prose.abstract_nonholonomic_planar_base": (
        "the present system is allowed to move in the x-y plane with a nonholonomic consraint "
        "that its allowable velocity is only along its orientation", "Abstract, l.27", "9 10 11"),
    "prose.abstract_time_invariant_law": (
        "A simple time invariant control law has been presented", "Abstract, l.27",
        "24 30 31 32 33 34 35 38 40 41 42"),
    "prose.abstract_static_law_regulates": (
        "A simple time invariant control law has been presented [...] Most of the controllers "
        "that are derived for nonholonomic systems are either time dependent or at kinematic "
        "level -- read as: this static law achieves the regulation task",
        "Abstract, l.27, with Introduction, l.31", "31 38 40"),
    "prose.abstract_effectiveness_demonstrated": (
        "its effectiveness has been demonstrated using numerical experiments",
        "Abstract, l.27 (data of Sec. 4, l.227)", "20 24 30 38 40"),
    "prose.intro_energy_shaping_almost_all_ic": (
        "This ensures bringing the states of the system close to the desire states from almost "
        "all initial conditions", "Introduction, l.33", "20 24 30 40"),
    "prose.intro_linear_catch": (
        "Once the system is put in the orbit (of that particular energy level), a linear "
        "controller is implemented once the states of the system come close to the desired "
        "states. [...] Therefore, a need to use a linear controller near the unstable equilibrium "
        "point arises", "Introduction, l.33", "16 17 18 19"),
    "prose.intro_E0_is_homoclinic": (
        "the energy of the whole system is converged to this energy level, which basically is "
        "same as bringing the states of the system onto a homoclinic orbit which starts and ends "
        "at the same unstable equilibrium point", "Introduction, l.33", "20"),
    "prose.intro_energy_square_lyapunov": (
        "A lyapunov function can be constructed by taking the square of the error in the desired "
        "energy and by deriving a control law based on the error in the energy, it can be shown "
        "that the error asymptotically converges to zero", "Introduction, l.33", "26 27 29"),
    "prose.intro_homoclinic_orbit_not_stabilising": (
        "just bringing the states of the pendulum to the homoclinic orbit does not stabilize the "
        "system about its upright equilibrium point, since any small disturbance would make the "
        "control law to converge the system back to the homoclinic orbit which might require the "
        "pendulum to complete one full revolution", "Introduction, l.33", "20 24"),
    "prose.intro_closer_to_cart_pole_chung_hauser": (
        "our present system is closer to a cart-pole [7] where the pendulum's energy alone is "
        "considered and a pd controller is added to regulate the position of the cart",
        "Introduction, l.35", "16 17 18"),
    "prose.s3_goal_at_origin_wlog": (
        "Without loss of generality we assume the desired position to be the origin in our "
        "further discussions", "Sec. 3, l.126", "16 17 18 19 31 40 42"),
    "prose.s3_E_zero_at_upright_rest": (
        "It can easily be seen that the swing up energy when the pendulum is stationary with "
        "respect to the WMR at its upright position E = 0", "Sec. 3, l.131", "20"),
    "prose.s3_E0_level_reaches_upright_in_finite_time": (
        "Once the states of the pendulum are such that they are on this swing up energy level E = "
        "0, the pendulum reaches its upright position with with zero velocity in a finite time",
        "Sec. 3, l.131", "20 24 30"),
    "prose.s3_al_is_forward_acceleration": (
        "It is easy to see that xddot cos psi + yddot sin psi is the acceleration of the WMR "
        "along the direction of its orientation (a_l)", "Sec. 3, l.146", "9 23"),
    "prose.s3_F_can_realise_al_for_any_kE": (
        "F can be applied in such a way that [a_l = (24)] for any positive value k_E. [...] An F "
        "defined in the following way makes a_l equal to (24)", "Sec. 3, l.146-150, l.175",
        "22 24 30"),
    "prose.s3_energy_converges_exponentially": (
        "Such a value ensures that the swing up energy exponentially converges to the orbit E = 0",
        "Sec. 3, l.151", "24 25 27 30"),
    "prose.s3_energy_converges_almost_all_ic": (
        "for almost all initial conditions except the ones starting at the downright position "
        "with zero velocity with respect to the WMR", "Sec. 3, l.151", "24 25 30"),
    "prose.s3_VE_proves_energy_convergence": (
        "Constructing a lyapunov function in the following way proves that the swing up energy "
        "converges to zero. [...] The lyapunov function here is a simple quadratic function of "
        "the energy which is a positive definite function", "Sec. 3, l.155 and l.159", "26 27"),
    "prose.s3_feasible_set_D_matches_exceptions": (
        "Let D be the set of feasible initial conditions for the above control law to work",
        "Sec. 3, l.164 (against l.151)", "28 29"),
    "prose.s3_lasalle_energy_all_D": (
        "There are no trajectories in S that also lie in D apart from the trivial trajectory E=0, "
        "therefore by LaSalle's invariance principle, the swing up energy asymptotically "
        "converges to the desired energy level for all conditions in D", "Sec. 3, l.174",
        "26 27 28 29"),
    "prose.s3_pd_terms_regulate_to_origin": (
        "We can now add a PD term to F defined above to regulate the cart to the origin. [...] We "
        "now define the PD terms to be added to F so that the system is regulated to the origin",
        "Sec. 3, l.181 and l.214", "38 40 41 42"),
    "prose.s3_F_alone_cannot_regulate": (
        "Since the nonholonomic constraints allow F to be only in the direction of orientation of "
        "the WMR, modifying F alone does not regulate the system to the origin", "Sec. 3, l.181",
        "9 16 17 18 19"),
    "prose.s3_heading_aims_away_from_origin": (
        "Therefore we design tau in such a way that the orientation of WMR is always aiming away "
        "from the origin", "Sec. 3, l.181", "31 34 35 38"),
    "prose.s3_heading_converges_asymptotically": (
        "a controller that can asymptotically converge the orientation to the desired orientation "
        "[...] by LaSalle's invariance principle psi converges to psi_d asymptotically",
        "Sec. 3, l.196 and l.213 (restated Sec. 5, l.248)", "31 32 33 34 35 36 37 38 39"),
    "prose.s3_Vpsi_for_positive_gains": (
        "for some positive k_psi and k_psidot [...] To make V_psi dot to be negative semi "
        "definite, we define [tau (38)]", "Sec. 3, l.200 and l.204", "36 37 38"),
    "prose.s3_critical_damping_prevents_singularity": (
        "We restrict the PD gains to be in such a way that the dynamics is critically/over damped "
        "to prevent psi_d dot from becoming infinity when the WMR approaches the origin with "
        "nonzero velocity", "Sec. 3, l.214-215", "32 40 41 42 51"),
    "prose.s3_pd_gains_used_satisfy_condition": (
        "for some k_v and k_p satisfying the above mentioned conditions [with Sec. 4: "
        "[k_E,k_p,k_v,k_psi,k_psidot] = [1,0.8,0.16,1,2]]", "Sec. 3, l.219, with Sec. 4, l.227",
        "40 51"),
    "prose.s3_error_terms_radial": (
        "The velocity and position like error terms are defined as follows in a slightly "
        "unconventional way, the relevance of which will be understood in the next section",
        "Sec. 3, l.221", "41 42 47 48 49 50 51"),
    "prose.s4_initial_state_admissible": (
        "initial conditions [x,y,psi,xdot,ydot,psidot.theta,thetadot] = "
        "[20,30,pi,0.5,0,-1.5,pi/4,0]", "Sec. 4, l.227", "9 20 28"),
    "prose.s4_fig2_state_evolution": (
        "Evolution of states with time", "Sec. 4, l.231 (caption of Fig. 2; the figure is empty)",
        "16 17 18 19 38 40"),
    "prose.s4_fig3_path_phase_energy": (
        "Plots showing the path, phase portrait, total system energy versus time and the swing up "
        "energy versus time", "Sec. 4, l.237 (caption of Fig. 3; the figure is empty)", "20 40"),
    "prose.s4_fig3_total_energy": (
        "Plots showing [...] total system energy versus time",
        "Sec. 4, l.237 (caption of Fig. 3; the figure is empty) -- read as: the total system "
        "energy T + V along the Section 4 run (printed law), over the experiment, changing only "
        "by the inputs' work", "12 13 16 17 18 19"),
    "prose.s5_pd_terms_break_energy_lyapunov": (
        "Since modifying F in (40) also modifies the way E evolves with time, it is not trivial "
        "to show that the desired task is achieved using Lyapunov analysis", "Sec. 5, l.242",
        "27 40"),
    "prose.s5_heading_tends_to_constant": (
        "Substituting (46) in (32), we obtain that psi_d dot and psi_d ddot both converge to "
        "zero, implying that, psi_d and therefore psi tend to a constant value", "Sec. 5, l.260",
        "32 33 46"),
    "prose.s5_reduction_to_1d_cart_pole": (
        "Substituting (47) through (50) in the control law, at steady state we obtain [(51)] "
        "which is an equation in one dimension and is analogous to the motion of cart pole",
        "Sec. 5, l.268-272", "18 40 47 48 49 50 51"),
    "prose.s5_stability_by_floquet_chung_hauser": (
        "The proof of stability of this system has been presented using Floquet theory in [7] "
        "which the reader is encouraged to refer", "Sec. 5, l.272", "51"),
    "prose.s5_task_achieved_by_the_argument": (
        "[the argument of Sec. 5: heading convergence -> ray -> (51) -> [7]] shows that the "
        "desired task is achieved", "Sec. 5, l.242-272", "38 39 43 44 45 46 51"),
}

RESTATES: dict[str, tuple[str, ...]] = {
    "prose.s5_heading_tends_to_constant": ("lyapunov.printed.eq43_46",
                                           "lyapunov.corrected.eq43_46"),
    "prose.s3_pd_gains_used_satisfy_condition": ("lyapunov.pd_damping",),
    "prose.s5_stability_by_floquet_chung_hauser": ("floquet.chung_hauser",),
    "prose.intro_closer_to_cart_pole_chung_hauser": ("model.cartpole_limit",),
    "prose.s5_reduction_to_1d_cart_pole": ("lyapunov.eq51",),
    "prose.intro_linear_catch": ("lqr.linear_catch",),
}
"""Prose claims that state what other records decide (the same equation and quantity), in
``numbers["restates"]``: :func:`analysis.claims.registry.contradictions` wants one verdict."""

NOT_REGISTERED: tuple[tuple[str, str, str], ...] = (
    ("prose.intro_prior_work_time_dependent_or_kinematic", "Introduction, l.31",
     "Most of the controllers that are derived for nonholonomic systems are either time "
     "dependent or at kinematic level -- a literature survey statement."),
    ("prose.intro_kinematic_control_futile", "Introduction, l.31",
     "kinematic level models and control strategies prove to be futile -- a methodological "
     "opinion (a kinematic law has no pendulum objective, so an experiment would be trivial)."),
    ("prose.intro_related_work_descriptions", "Introduction, l.33-35",
     "descriptions of [4], [5], [6], [8]-[11] (energy shaping, Acrobot, Pendubot, Furuta "
     "pendulum, inertia wheel) -- literature."),
    ("prose.intro_closer_to_cart_pole_chung_hauser (b)", "Introduction, l.35",
     "what [7] (Chung & Hauser) does: literature; only part (a), the cart-pole limit of the "
     "model, is computed."),
    ("prose.s5_heading_convergence_restated", "Sec. 5, l.248",
     "'In section 3, we have also shown that the actual orientation asymptotically converges "
     "to the desired orientation' -- the same statement as "
     "prose.s3_heading_converges_asymptotically (an alias, judged there once)."),
)
"""Prose statements not registered as claims: literature, opinion, or an alias."""


def claim(cid: str, inputs: Callable[[Session], tuple]):
    """Register the prose claim ``cid`` (statement from :data:`PROSE`), decided by the decorated
    ``decide(cid, *inputs(session))`` (the studies and records it rests on); returns ``decide``
    with ``cid`` bound (name and docstring kept)."""
    def deco(decide: Callable[..., ClaimResult]) -> Callable[..., ClaimResult]:
        quote, where, equations = PROSE[cid]
        register(cid, tuple(equations.split()), f'"{quote}" ({where})', SECTION)(
            lambda session: decide(cid, *inputs(session)))
        return functools.update_wrapper(functools.partial(decide, cid), decide)

    return deco


def resolve(cid: str, law: str | None = None) -> str:
    """The registered id that judges ``cid`` for ``law``: ``head.<law>.tail``, else ``cid``
    itself (one id checked per law)."""
    head, _, tail = cid.partition(".")
    if law is not None and tail and f"{head}.{law}.{tail}" in REGISTRY:
        return f"{head}.{law}.{tail}"
    if cid in REGISTRY:
        return cid
    raise KeyError(f"no registered claim for {cid!r} (law {law})")


def rest(session: Session, cid: str, law: str | None = None) -> ClaimResult:
    """The session's record of claim ``cid`` for ``law`` (:func:`resolve`), checked if missing."""
    real = resolve(cid, law)
    if real not in session.results:
        session.results[real] = REGISTRY[real].check(session.config, quick=session.quick,
                                                     session=session)
    return session.results[real]


def per_law(session: Session, cid: str) -> Pair:
    """The (printed, corrected) records of ``cid`` (:func:`rest`): ``cid`` with its ``{law}``
    field filled in if it has one, else ``cid`` judged per law."""
    return tuple(rest(session, cid.format(law=law)) if "{law}" in cid
                 else rest(session, cid, law) for law in ("printed", "corrected"))


def section4(session: Session, kinds: tuple[str, ...]) -> dict[str, list[ClaimResult]]:
    """Law -> the Section 4 claims of ``kinds``."""
    return {law: [rest(session, f"simulate.section4.{law}.{k}") for k in kinds]
            for law in ("printed", "corrected")}


def ref(r: ClaimResult) -> str:
    """``id``, or ``id [law]`` (:func:`tagged`) where one lyapunov id is judged once per law."""
    return r.id if not r.id.startswith("lyapunov.") or r.law in r.id.split(".") else tagged(r)


def tagged(r: ClaimResult) -> str:
    """``id [law]`` for every record with a law (unlike :func:`ref`)."""
    return f"{r.id}{' [' + r.law + ']' if r.law else ''}"


def listing(rests: Iterable[ClaimResult], name: Callable[[ClaimResult], str] = ref) -> str:
    """``name: verdict`` of each record of ``rests``, joined by semicolons."""
    return "; ".join(f"{name(r)}: {r.verdict}" for r in rests)


def record(cid: str, *, verdict: str, summary: str, evidence: list[str],
           numbers: dict[str, Any] | None = None, rests: tuple[ClaimResult, ...] = (),
           severity: str | None = None, severity_basis: str | None = None,
           correction: dict[str, str] | None = None, notes: list[str] | None = None,
           **fields: Any) -> ClaimResult:
    """A prose claim's record (``fields``: ``witness``, ``high_precision``); ``severity`` (with
    ``severity_basis``) and ``correction`` are kept only with the verdict they belong to.  A
    record resting on others names them, inherits their evidence kinds and its summary cites
    the weakest link (:func:`weakest_link`)."""
    nums = dict(numbers or {})
    rests = tuple({(r.id, r.law if ref(r) != r.id else None): r for r in rests}.values())
    runs = run_records(nums.get("run"), *(r.numbers.get("run") for r in rests))
    if runs:
        nums["run"] = runs
    if rests:
        nums["rests_on"] = [ref(r) for r in rests]
        nums["rests_on_verdicts"] = {ref(r): r.verdict for r in rests}
        nums["rests_on_evidence"] = {ref(r): list(r.evidence) for r in rests}
        weak = weakest_link(rests)
        nums["weakest_link"] = {"record": ref(weak), "evidence": list(weak.evidence),
                                "verdict": weak.verdict}
        summary = (f"{summary} [weakest link: {ref(weak)}, {weak.verdict} on "
                   f"{', '.join(weak.evidence) or 'no evidence'}]")
        evidence = [k for k in EVIDENCE_KINDS
                    if k in evidence or any(k in r.evidence for r in rests)]
    if verdict == "fails" and severity_basis:
        nums["severity_basis"] = severity_basis
    if cid in RESTATES:
        nums["restates"] = list(RESTATES[cid])
    return registry.record(
        cid, verdict=verdict, summary=summary, numbers=nums, notes=list(notes or []),
        reproduce="python -m analysis report --only prose", evidence=list(evidence),
        severity=severity if verdict == "fails" else None,
        correction=correction if verdict == HAC else None, **fields)


def restate(cid: str, rests: tuple[ClaimResult, ...], as_printed: bool, corrected: bool,
            words: dict[str, str], *, evidence: list[str],
            more: dict[str, list[str]] | None = None, open_: bool | None = None,
            only: dict[str, dict[str, Any]] | None = None, terse: bool = False,
            severity: str | None = None, fallback: str = "changes-a-conclusion",
            severity_basis: str = "the severity of the claims it rests on",
            **kw: Any) -> ClaimResult:
    """The record of a claim decided from ``rests``: ``holds`` if ``as_printed``, else
    ``holds-after-correction`` if ``corrected``, else ``inconclusive`` if ``open_`` (by default
    :func:`undecided`), else ``fails`` (``severity`` by default the worst of ``rests``, else
    ``fallback``).  ``words``, ``more`` (evidence kinds added) and ``only`` (fields of
    :func:`record`) are keyed by verdict; an inconclusive summary by default lists the rested
    verdicts; ``terse``: an inconclusive record has none of ``kw``."""
    if open_ is None:
        open_ = undecided(rests)
    if as_printed:
        verdict = "holds"
    elif corrected:
        verdict = HAC
    elif open_:
        verdict = "inconclusive"
    else:
        verdict = "fails"
    summary = words.get(verdict) or f"the claims it rests on do not decide it: {listing(rests)}"
    if terse and verdict == "inconclusive":
        kw = {}
    return record(cid, verdict=verdict, summary=summary,
                  evidence=evidence + (more or {}).get(verdict, []),
                  rests=rests, severity=severity or worst_severity(rests, fallback),
                  severity_basis=severity_basis, **kw, **(only or {}).get(verdict, {}))


def attrs(obj: Any, names: str) -> dict[str, Any]:
    """``{key: obj.key}`` for each ``key`` (or ``{key: obj.attr}`` for ``key=attr``) of the
    space-separated ``names``, in their order: a study's fields in a record's numbers."""
    return {k: getattr(obj, a or k) for k, _, a in (n.partition("=") for n in names.split())}


def run_records(*items) -> list[dict[str, Any]]:
    """The run outcomes (``numbers["run"]``: one or a list) of ``items``, each run once."""
    out: dict[tuple, dict[str, Any]] = {}
    for it in items:
        for r in ([it] if isinstance(it, dict) else list(it or [])):
            if isinstance(r, dict) and "outcome" in r:
                key = (repr(r.get("start")), r.get("law"), repr(r.get("gains")),
                       r.get("plant"), r.get("t_final"))
                out.setdefault(key, r)
    return list(out.values())


def weakest_link(rests) -> ClaimResult:
    """The record among ``rests`` whose strongest evidence is the weakest (the first such;
    :data:`EVIDENCE_KINDS` is strongest first)."""
    return max(rests, key=lambda r: min((EVIDENCE_KINDS.index(k) for k in r.evidence),
                                        default=len(EVIDENCE_KINDS)))


def hold(*rs: ClaimResult) -> bool:
    """Every one of ``rs`` holds (as the paper states it)."""
    return all(r.verdict == "holds" for r in rs)


def undecided(rests) -> bool:
    """None of ``rests`` fails and at least one is inconclusive (then so is the restatement)."""
    return (not any(r.verdict == "fails" for r in rests)
            and any(r.verdict == "inconclusive" for r in rests))


def worst_severity(rs: Iterable[ClaimResult], default: str = "changes-a-conclusion") -> str:
    """The strongest severity among the failing records ``rs`` (``default`` if none has one)."""
    order = ("changes-the-motion", "changes-a-conclusion", "cosmetic")
    found = [r.severity for r in rs if r.verdict == "fails" and r.severity in order]
    return min(found, key=order.index) if found else default

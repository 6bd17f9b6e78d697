"""Claims of the "Controller and the paper's experiment" section (report key ``simulate``),
each decided from a study result of :mod:`analysis.studies.simulate`:

* ``simulate.<experiment>.<law>.<kind>`` for :data:`EXPERIMENTS` -- the claims of one law's
  robust run (:func:`decide_experiment`): the Section 4 run (:data:`RUN_KINDS`), the energy
  law alone (``swing_up_only``, kind ``energy``) and critically damped PD gains
  (``critically_damped``, kind ``task``);
* ``simulate.law_change.<id>`` for :data:`LAW_CHANGE_CLAIMS` -- an identity the suite's
  corrected law is derived for, proved symbolically (:func:`decide_law_changes`).

A run claim is decided on each robustness run (base, tighter tolerances, 8-state form) by
:func:`decide_run`; it is ``inconclusive`` if they disagree (:func:`robust_decision`).  Every
run's outcome is classified once by :mod:`analysis.simulation.outcome` (the same rule for
favourable and unfavourable early stops): a confirmed finite-time escape fails every claim
of the run (with ``counterexample`` evidence), a numerical stop is ``inconclusive`` with its
reason, and a run that ran to the horizon or ended early in its end state (the goal at rest)
is decided from the end state.  Every record carries the outcome as ``numbers["run"]``.

The printed statements these checks touch are judged elsewhere, once: the damping of the
Section 4 PD gains by ``lyapunov.pd_damping``, the printed (25) by ``lyapunov.printed.eq25``,
F of (30) by ``lyapunov.printed.eq30``, (36)/(37) by ``lyapunov.eq36_37`` and
``lyapunov.printed.eq38``."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import partial
from typing import Any

import numpy as np

from analysis.claims.registry import ClaimResult, Session, record, register
from analysis.config import Config, reproduce_command
from analysis.control import laws
from analysis.numerics.highprec import reevaluate
from analysis.simulation.single import BOUND_KEYS, SimulationResult
from analysis.studies import simulate as sst
from analysis.studies.law_changes import IdentityCheck, LawChange, LawTerms, witness_point
from models.dynamics import MINIMAL_STATE

SECTION_KEY = "simulate"
RUN_CLAIMS: dict[str, tuple[tuple[str, ...], str, tuple[str, ...]]] = {
    "swing_up": (("20", "24", "25", "27", "30"),
                 "Section 4: from the Section 4 initial state the swing-up energy converges to "
                 "E = 0, i.e. the pendulum reaches the homoclinic orbit",
                 ("energy_initial", "energy_final", "energy_extreme", "t_energy_extreme",
                  "t_energy_converged", "energy_max_deviation", "energy_escape_bound",
                  "energy_tol")),
    "upright": (("20", "28", "29"),
                "Section 3/4: the pendulum is brought to its upright position (at rest)",
                ("final_theta", "final_thetad", "time_near_upright", "upright_tol", "rest_tol",
                 "energy_max_deviation")),
    "regulation": (("40", "41", "42", "51"), "Section 3/4: the robot is regulated to the origin",
                   ("min_distance", "t_min_distance", "final_distance", "final_v",
                    "origin_tol")),
    "bounded": (("30", "38", "40"),
                "Section 3/4: the closed loop stays bounded (no state or input reaches its bound "
                "over the horizon)", ()),
    "avoids_singularity": (("31", "32", "33"),
                           "Section 3/4: the closed loop stays away from the heading "
                           "singularity at the origin, where psi_d of (31)-(33) is undefined",
                           ("min_distance", "final_distance", "psi_d_dot_final",
                            "singular_radius", "rate_bound")),
    "heading_converges": (("34", "35", "38", "39"),
                          "Section 3/4: the heading converges to psi_d (psi - psi_d -> 0, "
                          "psidot - psi_d dot -> 0)", ("final_heading", "final_heading_error")),
    "energy": (("24", "25", "26", "27", "29"),
               "(24)-(29): with the energy law alone (k_p = k_v = 0) V_E = E^2/2 is "
               "non-increasing and E converges to 0 from the Section 4 initial state",
               ("energy_initial", "energy_final", "energy_extreme", "energy_final_level",
                "energy_monotone", "t_energy_converged")),
    "task": (("24", "30", "38", "40", "51"),
             "With PD gains that satisfy the paper's stated condition (critically damped, k_v = "
             "2 sqrt(k_p (M + m))) and otherwise the Section 4 values, the law achieves the "
             "task: the robot is regulated to the origin and the pendulum is at rest upright",
             ("k_v", "final_distance", "final_v", "final_theta", "final_thetad", "energy_final",
              "energy_final_level", "min_distance", "upright_at_rest", "reached_goal")),
}
"""Claim kind -> (equations, statement, numbers) of ``simulate.<experiment>.<law>.<kind>``; the
numbers its record adds are named: a key of the base run's settings (a tolerance) or gains,
else an attribute of its :class:`~analysis.studies.simulate.Assessment`."""

RUN_KINDS: tuple[str, ...] = ("swing_up", "upright", "regulation", "bounded",
                              "avoids_singularity", "heading_converges")

EXPERIMENTS: dict[str, tuple[tuple[str, ...], str, str, str, str]] = {
    "section4": (RUN_KINDS, "paper-claim", "", "{summary}",
                 "The six claims of this run rest on the same three runs (base, tight, 8-state); "
                 "roa.hybrid.section4 starts from the same state, and where the hybrid never "
                 "switches its run is this one (the same evidence)."),
    "swing_up_only": (("energy",), "paper-claim", "  # with [gains] k_p = k_v = 0", "{summary}",
                      ""),
    "critically_damped": (("task",), "suite-design", "  # with [gains] k_v = {k_v:.6g}",
                          "k_v = {k_v:.4g}: {summary}",
                          "Whether the Section 4 gains k_p = 0.8, k_v = 0.16 meet the damping "
                          "condition is judged by lyapunov.pd_damping (they do not)."),
}
"""Experiment -> (its claim kinds, their record kind, the comment on their reproduce command,
the template of their summary, their note); ``{k_v}`` is the run's gain."""

# ---------------------------------------------------------------- decisions of one run
REASONS: dict[str, str] = {
    "escaped": "the run escapes in finite time: {message}; no solution exists beyond "
               "t = {t_confirm:.6g} s",
    "numerical": "{message}",
    "energy.holds": "|E - e_ref| <= {energy_tol:g} J from t = {t_energy_converged:.4g} s to the "
                    "end ({where})",
    "energy.fails": "{where} |E - e_ref| = {dev:.4g} J > {energy_tol:g} J",
    "energy.rises": "|E - e_ref| rises by {rise:.4g} J above its running minimum (V_E "
                    "increases)",
    "energy.monotone": "V_E non-increasing (max rise {rise:.3g} J); {then}",
    "upright.holds": "{where} theta = {final_theta:.3g} rad, thetadot = {final_thetad:.3g} rad/s",
    "upright.fails": "{where} theta = {final_theta:.3g} rad, thetadot = {final_thetad:.3g} "
                     "rad/s (tolerances {upright_tol:g}, {rest_tol:g})",
    "regulation.holds": "{where} distance {final_distance:.3g} m, speed {final_v:.3g} m/s",
    "regulation.fails": "{where} distance {final_distance:.4g} m, speed {final_v:.3g} m/s "
                        "(tolerances {origin_tol:g} m, {rest_tol:g} m/s)",
    "bounded.holds": "no state or input reached its bound up to the end ({outcome} at t = "
                     "{t_end:.4g} s)",
    "singularity.fails": "{message}; at the stop the distance is {distance:.4g} m, inside "
                         "|v| / rate bound = {zone:.3g} m where (32) can exceed the rate bound "
                         "(|psi_d dot| = {psi_d_dot:.4g} rad/s); run outcome: {outcome}",
    "singularity.holds": "minimum distance to the origin {min_distance:.4g} m (singular radius "
                         "{singular_radius:g} m)",
    "heading.holds": "{where} e_psi = {final_heading_error:.3g} rad",
    "heading.fails": "{where} e_psi = {final_heading_error:.3g} rad (tolerance "
                     "{upright_tol:g})",
    "task": "{parts}",
    "disagree": "the robustness runs disagree ({verdicts}); base run: {then}",
}
"""Reason code -> the template of a run decision's words (the values come with the code; an
end-state claim's are the run's settings and its assessment's fields)."""


@dataclass
class RunDecision:
    """A verdict on one run, a reason ``code`` of :data:`REASONS` with its ``values`` and, on a
    ``fails``, the basis of the severity (``exceeds``: the deviation passes its tolerance)."""

    verdict: str
    code: str
    values: dict[str, Any] = field(default_factory=dict)
    basis: dict[str, Any] = field(default_factory=dict)
    parts: dict[str, str] = field(default_factory=dict)

    @property
    def reason(self) -> str:
        """The words of :data:`REASONS` for ``code`` with ``values``."""
        return REASONS[self.code].format(**self.values)


def _end_state(kind: str, a: sst.Assessment, res: SimulationResult) -> RunDecision:
    """Claim ``kind`` by the outcome rule of the module docstring; from the end state
    ``<stem>.holds`` or ``<stem>.fails`` with its basis."""
    o, st = a.outcome, res.settings
    if o.escaped:
        e = o.escape
        return RunDecision("fails", "escaped", {"message": o.message, "t_confirm": e.t_confirm},
                           {"quantity": f"|{e.quantity}| [{e.unit}] after the continuation",
                            "value": e.after, "tolerance": e.before, "growth": e.growth,
                            "t_stop": e.t_stop, "t_confirm": e.t_confirm, "exceeds": True})
    if not o.decided:
        return RunDecision("inconclusive", "numerical", {"message": o.message})
    v = {**st, **vars(a), "outcome": o.outcome, "dev": abs(a.energy_final - res.e_ref),
         "where": "at the horizon" if o.outcome == "horizon" else
         f"at the end state (t = {a.t_end:.4g} s, {o.outcome})"}
    if kind in ("bounded", "avoids_singularity"):  # (no singular approach: decide_run)
        return RunDecision("holds", "bounded.holds" if kind == "bounded" else
                           "singularity.holds", v)
    stem, ok, quantity, value, tol = {  # reason stem, met, severity basis
        "swing_up": ("energy", a.energy_converged, "|E(end) - e_ref| [J]", v["dev"],
                     st["energy_tol"]),
        "upright": ("upright", a.upright_at_rest, "max(|theta|/upright_tol, |thetad|/rest_tol)",
                    max(abs(a.final_theta) / st["upright_tol"],
                        abs(a.final_thetad) / st["rest_tol"]), 1.0),
        "regulation": ("regulation", a.regulated, "max(distance/origin_tol, |v|/rest_tol)",
                       max(a.final_distance / st["origin_tol"], abs(a.final_v) / st["rest_tol"]),
                       1.0),
        "heading_converges": ("heading", a.heading_converged, "|e_psi(end)| [rad]",
                              abs(a.final_heading_error), st["upright_tol"])}[kind]
    if ok:
        return RunDecision("holds", f"{stem}.holds", v)
    return RunDecision("fails", f"{stem}.fails", v, {"quantity": quantity, "value": value,
                                                     "tolerance": tol, "exceeds": value > tol})


def decide_run(kind: str, a: sst.Assessment, res: SimulationResult) -> RunDecision:
    """The verdict of claim ``kind`` (:data:`RUN_CLAIMS`) on one run."""
    st = res.settings
    if kind == "avoids_singularity" and a.singular_approach:
        # decided by the approach itself, whatever follows the stop
        zone = abs(a.final_v) / st["rate_bound"]
        return RunDecision("fails", "singularity.fails", {
            "message": res.message, "distance": a.final_distance, "zone": zone,
            "psi_d_dot": abs(a.psi_d_dot_final), "outcome": a.outcome.outcome},
            {"quantity": "distance at the stop [m]", "value": a.final_distance,
             "speed": a.final_v, "psi_d_dot": a.psi_d_dot_final, "rate_bound": st["rate_bound"],
             "zone_radius_v_over_rate_bound": zone, "singular_radius": st["singular_radius"],
             "exceeds": a.singular_approach})
    if kind == "energy":
        tol = st["energy_tol"]
        _, rise = sst.energy_monotonicity(res.E, res.e_ref, tol)
        if rise > tol:
            return RunDecision("fails", "energy.rises", {"rise": rise}, {
                "quantity": "max rise of |E - e_ref| [J]", "value": rise, "tolerance": tol,
                "exceeds": rise > tol})
        d = _end_state("swing_up", a, res)
        return RunDecision(d.verdict, "energy.monotone", {"rise": rise, "then": d.reason},
                           d.basis)
    if kind == "task":
        parts = {k: _end_state(k, a, res) for k in ("regulation", "upright")}
        verdicts = {d.verdict for d in parts.values()}
        verdict = ("fails" if "fails" in verdicts else "holds" if verdicts == {"holds"}
                   else "inconclusive")
        text = "; ".join(f"{k}: {d.verdict} ({d.reason})" for k, d in parts.items())
        basis = next((d.basis for d in parts.values() if d.verdict == "fails"), {})
        return RunDecision(verdict, "task", {"parts": text}, basis,
                           {k: d.verdict for k, d in parts.items()})
    return _end_state(kind, a, res)


def robust_decision(kind: str, rr: sst.RobustRun) -> tuple[RunDecision, dict[str, str]]:
    """The base run's decision if every robustness run gives the same verdict, else
    ``inconclusive`` naming the verdicts; and the verdict per run."""
    runs = {"base": rr.base, **rr.variants}
    per = {key: decide_run(kind, rr.assessments[key], runs[key]) for key in runs}
    verdicts = {key: d.verdict for key, d in per.items()}
    if len(set(verdicts.values())) > 1:
        return RunDecision("inconclusive", "disagree", {
            "verdicts": ", ".join(f"{k}: {v}" for k, v in verdicts.items()),
            "then": per["base"].reason}), verdicts
    return per["base"], verdicts


# ---------------------------------------------------------------- run claims
def decide_experiment(config: Config, rr: sst.RobustRun, experiment: str = "section4",
                      damping: sst.PDDamping | None = None) -> list[ClaimResult]:
    """The claims of one law's robust run of ``experiment`` (its kinds in :data:`EXPERIMENTS`),
    each decided by :func:`robust_decision`, with the numbers of its :data:`RUN_CLAIMS` row;
    the ``task`` claim adds ``damping`` (:func:`~analysis.studies.simulate.pd_damping`)."""
    kinds, _, comment, summary, note = EXPERIMENTS[experiment]
    a, res, t = rr.assessments["base"], rr.base, rr.variants["tight"]
    st, k_v, p = res.settings, res.gains["k_v"], res.params
    runs = {"base": rr.base, **rr.variants}
    added = {"bounded": {"bounds": {k: st[k] for k in BOUND_KEYS},
                         "events": [asdict(e) for e in res.events if e.name == "diverged"]},
             "energy": {"bottom_energy": -2 * p["m"] * p["g"] * p["l"]},
             "task": {} if damping is None else {
                 "zeta_range_section4_gains": [min(damping.zetas), max(damping.zetas)],
                 "k_v_for_critical_damping": damping.k_v_critical}}
    out = []
    for kind in kinds:
        d, per = robust_decision(kind, rr)
        numbers = {"status": a.status, "stop_reason": a.stop_reason, "t_end": a.t_end,
                   "message": res.message, "run": a.outcome.as_record(),
                   "verdict_per_run": per, "reason": d.reason, "reason_code": d.code,
                   "tolerances": {"method": "DOP853", "rtol": res.rtol, "atol": res.atol,
                                  "tight_rtol": t.rtol, "tight_atol": t.atol,
                                  "forms": ["minimal", "paper"]},
                   "robustness": {key: {
                       "form": runs[key].form, "rtol": runs[key].rtol, "atol": runs[key].atol,
                       "status": b.status, "stop_reason": b.stop_reason, "t_end": b.t_end,
                       **{k: v for k, v in b.conclusion().items() if k != "status"}}
                       for key, b in rr.assessments.items()},
                   **({"parts": d.parts} if d.parts else {}), "gains": res.gains,
                   **{k: st[k] if k in st else res.gains[k] if k in res.gains else getattr(a, k)
                      for k in RUN_CLAIMS[kind][2]}, **added.get(kind, {})}
        severity = None
        if d.verdict == "fails":
            numbers["severity_basis"] = d.basis
            severity = "changes-the-motion" if d.basis.get("exceeds") else "cosmetic"
        c = record(
            f"simulate.{experiment}.{rr.law}.{kind}", verdict=d.verdict, summary=d.reason,
            numbers=numbers, law=rr.law, severity=severity,
            witness={"t": res.t_end, "state": res.final_state()["minimal"],
                     "initial_state": dict(zip(MINIMAL_STATE, res.x0.tolist(), strict=True))},
            reproduce=reproduce_command("simulate", config, f"--law {rr.law}", "--json")
            + comment.format(k_v=k_v),
            evidence=["simulated"] + (["counterexample"] if d.verdict == "fails" else []))
        c.summary = summary.format(summary=c.summary, k_v=k_v)
        if note:
            c.notes.append(note)
        out.append(c)
    return out


# ---------------------------------------------------------------- law-change claims
LAW_CHANGE_CLAIMS: dict[str, tuple[tuple[str, ...], tuple[str, ...], str, str]] = {
    "a_d.energy_sign": (
        ("23", "24", "25", "30"), ("energy_rate",),
        "The suite's corrected law (a_d with + k_E thetadot cos(theta) E, the sign opposite "
        "to (24)/(30)) gives, on the derived plant with k_p = k_v = 0, Edot = -m l k_E E "
        "thetadot^2 cos^2 theta at every state (exact identity)",
        "lyapunov.printed.eq25 judges the printed (25); lyapunov.eq23 the sign of (23)"),
    "a_d.centripetal": (
        ("23", "24", "30"), ("energy_conserved",),
        "The suite's corrected law, with the centripetal term l psidot^2 sin(theta) in a_d "
        "(no factor cos(theta) as in (24)/(30)), conserves the swing-up energy on the derived "
        "plant when k_E = k_p = k_v = 0: Edot = 0 at every state (exact identity)",
        "lyapunov.printed.eq25 judges the printed energy rate under (24)"),
    "nu_1.centripetal": (
        ("22", "30", "40"), ("forward_acceleration",),
        "With the suite's corrected nu_1 (printed nu_1 - m l psidot^2 sin(theta)), the force "
        "(40) with the PD terms gives vdot = a_d - (k_v e_v + k_p e_p)/(M + m sin^2 theta) on "
        "the derived plant at every state (exact identity)",
        "lyapunov.printed.eq30 judges the printed F of (30); audit.eq22 the printed (22)"),
    "tau.coupling": (
        ("19", "38"), ("yaw_compensation",),
        "The suite's corrected torque compensates the derived plant's yaw coupling exactly: "
        "with tau_c = m l^2 psidot thetadot sin(2 theta) + m l psidot v sin(theta), (J + m l^2 "
        "sin^2 theta) psiddot = tau - tau_c for every tau and state (exact identity)",
        "audit.eq19 judges the printed (19), which misses m l psidot v sin(theta)"),
    "tau.feedforward": (
        ("33", "37", "38"), ("heading_error", "psi_d_ddot_chain"),
        "With the suite's corrected torque (feedforward psi_d ddot: (33) with the derived "
        "accelerations), the heading error e = psi - atan2(y, x) obeys e'' + k_psi e + "
        "k_psidot e' = 0 along the derived closed loop, at every state with x^2 + y^2 > 0 "
        "(exact identities: the error dynamics and (33) = d/dt (32) along the motion)",
        "lyapunov.printed.eq38 and lyapunov.printed.eq39 judge the printed (38) and its "
        "Lyapunov argument"),
}
"""id -> (equations, identity keys, statement, where the printed statement is judged).

The changes ``V_psi.weight`` and ``Edot.factor_E`` of the list restate printed analysis
((36)/(37) and (25)); their verdicts are ``lyapunov.eq36_37``/``lyapunov.printed.eq38`` and
``lyapunov.printed.eq25``."""


def decide_law_change(config: Config, cid: str, checks: dict[str, IdentityCheck],
                      change: LawChange | None, n_states: int) -> ClaimResult:
    """One law-change claim from the identity checks of a law (corrected or mutated):
    ``holds`` if every identity is exactly 0 (symbolic) and the implemented corrected law's
    residual at the sample states is within ``1e3 * CHECK_TOL``; ``fails`` if an identity is
    not 0, with a witness state whose residual survives 50-digit re-evaluation (else
    ``inconclusive``), ``changes-the-motion`` if the residual at the samples exceeds the
    tolerance, else ``cosmetic``."""
    _, keys, _, elsewhere = LAW_CHANGE_CLAIMS[cid]
    tol = laws.CHECK_TOL * 1e3
    cs = [checks[k] for k in keys]
    impl = change.residual_corrected if change is not None else float("nan")
    numbers: dict[str, Any] = {
        "identities": {c.key: {"law": c.law, "exact_zero": c.zero, "reduced_numerator": c.reduced,
                               "max_abs_at_samples": c.max_abs} for c in cs},
        "implemented_corrected_max_residual": impl, "n_states": n_states,
        "seed": laws.CHECK_SEED, "tolerance": tol,
        **({} if change is None else {"printed_law_max_residual": change.residual_printed})}
    c = next((c for c in cs if c.zero is False), None)
    evidence, severity, hp, witness = ["symbolic"], None, None, None
    if c is not None:
        hp = reevaluate(c.expr, witness_point(c), double=c.witness["residual"]).record("==0")
        witness = {"state": c.witness["point"], "identity": c.key, "residual": c.witness[
            "residual"]}
        evidence.append("counterexample")
        if hp["sign_survives"]:
            verdict = "fails"
            numbers["severity_basis"] = {"max_abs_residual_at_samples": c.max_abs,
                                         "tolerance": tol, "exceeds": c.max_abs > tol}
            severity = "changes-the-motion" if c.max_abs > tol else "cosmetic"
            summary = (f"law '{c.law}': identity {c.key} is not 0 (reduced numerator "
                       f"{c.reduced[:120]}); at the witness the residual is "
                       f"{c.witness['residual']:.4g} ({hp['value'][:12]} in 50 digits)")
        else:
            verdict = "inconclusive"
            summary = (f"identity {c.key} does not reduce to 0, but the witness residual "
                       f"{c.witness['residual']:.3g} is 0 in 50-digit arithmetic")
    elif any(c.zero is None for c in cs):
        verdict = "inconclusive"
        summary = "the exact zero test could not decide (non-polynomial trig terms remain)"
    elif not impl <= tol:
        verdict = "inconclusive"
        evidence.append("sampled")
        summary = (f"the derived law satisfies {', '.join(keys)} exactly, but the implemented "
                   f"law's residual {impl:.3g} exceeds {tol:g} at the sample states")
    else:
        verdict = "holds"
        evidence.append("sampled")
        summary = (f"{', '.join(keys)}: exactly 0 (sympy, trig on the unit circle, no "
                   f"heuristic simplify); the implemented law's max |residual| at {n_states} "
                   f"seeded states is {impl:.3g}")
    terms, notes = [], [f"The printed statement is judged elsewhere: {elsewhere}."]
    if change is not None:
        summary += (f". Changed from the printed '{change.printed}' (printed law's max "
                    f"|residual| {change.residual_printed:.3g})")
        terms = [{"side": "printed", "term": change.printed},
                 {"side": "corrected", "term": change.corrected}]
        notes.insert(0, change.reason)
    return record(
        f"simulate.law_change.{cid}", verdict=verdict, summary=summary, numbers=numbers,
        witness=witness, differing_terms=terms, notes=notes, law=cs[0].law,
        reproduce=reproduce_command("simulate", config, "--law-changes", "--json"),
        evidence=evidence, severity=severity, high_precision=hp)


def decide_law_changes(config: Config, changes: list[LawChange],
                       checks: dict[str, IdentityCheck], n_states: int) -> list[ClaimResult]:
    """Every law-change claim (order :data:`LAW_CHANGE_CLAIMS`)."""
    by_id = {c.id: c for c in changes}
    return [decide_law_change(config, cid, checks, by_id.get(cid), n_states)
            for cid in LAW_CHANGE_CLAIMS]


def runs_differ(a: SimulationResult, b: SimulationResult) -> dict[str, Any]:
    """How far two runs from the same start differ: max |state difference| over the samples
    both have (same output grid), and their statuses and end times."""
    n = max(min(len(a.t), len(b.t)) - 1, 1)  # the last sample may be a stop time
    same_grid = bool(np.allclose(a.t[:n], b.t[:n]))
    diff = float(np.max(np.abs(a.x_min[:n] - b.x_min[:n]))) if same_grid else float("nan")
    return {"max_state_difference": diff, "over_t": [0.0, float(a.t[n - 1])],
            "status": [a.status, b.status], "t_end": [a.t_end, b.t_end]}


def decide_all(config: Config, ex: sst.ExperimentResult) -> list[ClaimResult]:
    """Every claim of the section from one experiment study, in the report's order; on a
    printed-law ``fails`` of a run claim the severity basis adds the corrected law's verdict on
    the same claim and how the two runs differ (the printed law's effect on the motion)."""
    groups = {"section4": ex.paper, "swing_up_only": ex.swing_up_only,
              "critically_damped": ex.damped}
    out = [c for name, group in groups.items() for law in laws.LAW_NAMES
           for c in decide_experiment(config, group[law], name, ex.damping)]
    by_id = {c.id: c for c in out}
    for c in out:
        other = by_id.get(c.id.replace(".printed.", ".corrected."))
        if c.law == "printed" and c.verdict == "fails" and other is not None:
            group = groups[c.id.split(".")[1]]
            c.numbers["severity_basis"]["corrected_law"] = {
                "verdict": other.verdict,
                **runs_differ(group["printed"].base, group["corrected"].base)}
    return out + decide_law_changes(config, ex.changes, ex.identities,
                                    ex.settings.law_change_states)


# ---------------------------------------------------------------- registry
def _run_check(cid: str, experiment: str, law: str, session: Session) -> ClaimResult:
    """The check of claim ``cid``: the experiment's robust run, decided once per session."""
    cfg = session.config

    def run():
        rr = sst.experiment_run(cfg, experiment, law,
                                sst.ExperimentSettings.from_config(cfg, session.quick))
        damping = sst.pd_damping(cfg) if experiment == "critically_damped" else None
        return {c.id: c for c in decide_experiment(cfg, rr, experiment, damping)}
    return session.memoised(("simulate", experiment, law), run)[cid]


def law_change_check(config: Config, cid: str, n_states: int,
                     terms: LawTerms | None = None) -> ClaimResult:
    """One law-change claim for the corrected law, or for ``terms`` (a mutated law)."""
    changes = {c.id: c for c in sst.config_law_changes(config, n_states)}
    return decide_law_change(config, cid, sst.config_identity_checks(config, n_states, terms),
                             changes.get(cid), n_states)


for _ex, (_kinds, _rkind, *_) in EXPERIMENTS.items():
    for _law in laws.LAW_NAMES:
        for _kind in _kinds:
            _id, (_eqs, _stmt, _) = f"simulate.{_ex}.{_law}.{_kind}", RUN_CLAIMS[_kind]
            register(_id, _eqs, f"{_stmt} ({_law} law)", SECTION_KEY, kind=_rkind)(
                partial(_run_check, _id, _ex, _law))

for _cid, (_ceqs, _keys, _cst, _) in LAW_CHANGE_CLAIMS.items():
    register(f"simulate.law_change.{_cid}", _ceqs, _cst, SECTION_KEY, kind="suite-check")(
        lambda s, cid=_cid: law_change_check(s.config, cid, sst.ExperimentSettings.from_config(
            s.config, s.quick).law_change_states))

"""Claims of the region of attraction and the hybrid controller (:mod:`analysis.studies.roa`).

* ``roa.catch_region`` -- there is a region around the upright equilibrium from which the
  linear catch converges (its size: the SOS level, or "no certificate" and why);
* ``roa.catch_robustness`` -- the nominal coupled certificate keeps ``Vdot < 0`` on its set
  for the plant with ``M, m, J, l`` off by up to ``[roa] robust_box`` (sampled);
* ``roa.hybrid.section4`` / ``roa.hybrid.critically_damped`` -- swing-up plus the linear catch
  ends upright at the origin from the Section 4 start with the paper's gains / with ``k_v``
  critically damped (decided by the run outcomes: :func:`_hybrid_record`).

Each claim is a row of :data:`CLAIMS`; a study that raises one of :data:`CHECK_ERRORS` makes
its claims ``inconclusive`` with the error as the reason (no traceback reaches the user).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from analysis.claims.lqr import LYAPUNOV_FIELDS, UNSTABLE_TOL
from analysis.claims.registry import ClaimResult, Session, record, register
from analysis.config import Config, reproduce_command
from analysis.config.sections.hybrid import HybridSettings
from analysis.config.sections.roa import ROASettings
from analysis.numerics import sos_level, sos_verify
from analysis.studies import roa as roa_study
from analysis.studies.roa import HybridRun, ROAAnalysis
from analysis.studies.roa.robust import ROBUST_PARAMS, Robustness

CATCH_REGION_ID = "roa.catch_region"
ROBUST_ID = "roa.catch_robustness"
SECTION4_ID = "roa.hybrid.section4"
DAMPED_ID = "roa.hybrid.critically_damped"
CHECK_ERRORS = (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError)
"""Failures of a method (solver, singular factor) that make a check ``inconclusive``."""


def sos_status(cert) -> dict[str, Any]:
    """The SOS level as the record states it: the certified level, or "no certificate" and why."""
    if cert is None:
        return {"rho_certified": None, "certificate": "no certificate: not computed"}
    lev, ver = cert.level, cert.level.verification
    return {
        "rho_certified": cert.rho if cert.certified else None,
        "certificate": ("certified" if cert.certified else f"no certificate: {cert.reason}"),
        "rho_numerical": cert.rho_numerical,
        "rigorous_check": None if ver is None else {
            "passed": ver.ok, "method": ver.method, "rho_exact_scaled": ver.rho_exact,
            "min_pivot": ver.min_pivot, "min_eigenvalue": ver.min_eigenvalue,
            "interior_t": ver.interior_t, "correction": ver.correction, "reason": ver.reason},
        "levels_tried": [a.rho * cert.rho_cap for a in lev.attempts],
        "rejections": [{"rho": a.rho * cert.rho_cap, "why": a.rejection,
                        "settings_tried": [t["setting"] for t in a.tries]}
                       for lv in cert.levels for a in lv.attempts if not a.ok],
        "rejection_counts": {k: sum(sos_level.rejections(lv)[k] for lv in cert.levels)
                             for k in sos_verify.REJECTIONS},
        "certificate_source": [
            f"stored certificate {lv.stored}, verified exactly on load (no solver)"
            if getattr(lv, "stored", "") else "searched (sos_level.grid_level)"
            for lv in cert.levels],
        "search_environment": [getattr(lv, "environment", {}) or None for lv in cert.levels],
        "scs_cross_solve": None if lev.cross is None else {
            "status": lev.cross.status, "accepted": lev.cross.accepted,
            "note": "reported cross-solve, not a veto"}}


REASONS: dict[str, str] = {
    "failure": "The check could not decide: {error}",
    # roa.catch_region: the size of the region, per subsystem
    "sos.none": "no SOS certificate ({error})",
    "sos.certified": "{subsystem}: SOS-certified level rho = {rho:.4g} of V = z_c^T P z_c (exact "
                     "rational projection and rigorous LDL^T; smallest pivot {min_pivot:.3g})",
    "sos.uncertified": "{subsystem}: no SOS certificate of a level (Clarabel accepted rho = "
                       "{rho_numerical:.4g} within tolerances, but {reason})",
    # roa.catch_region: the verdict ("inconclusive": the reasons that apply, joined by "; ")
    "region": "Closed loop of the LQR catch: {why}. Size of the region: {sos}; sampled level "
              "{rho_sampled:.4g} ({n_samples} samples, a violation at that level), simulated "
              "{rho_simulated:.4g}. The paper gives no catch region and no linear controller.",
    "region.fails": "the closed loop linearised at the upright equilibrium has an eigenvalue "
                    "with real part {lin_max:.4g} > 0 (unstable: no region of attraction), and "
                    "every simulated start diverged, down to the smallest level tried",
    "region.holds": "the closed loop of z linearised at the upright equilibrium is certified "
                    "Hurwitz (exact LDL^T; max Re {lin_max:.4f}), so a region of attraction "
                    "exists (Lyapunov's indirect method); starts converged in simulation up to "
                    "V = {forward:.4g} (forward) / {coupled:.4g} (coupled){inside}{slices}",
    "region.holds.inside": "; no start inside the SOS-certified set diverged",
    "region.holds.slices": " (nor any of the {n} simulated slice states inside it and on its "
                           "boundary)",
    "region.inside_diverged": "{inside_div} simulated starts inside the SOS-certified set "
                              "diverged (certificate and simulation disagree)",
    "region.slice_diverged": "{slice_div} simulated slice states inside or on the boundary of "
                             "the SOS-certified set did not converge (certificate and simulated "
                             "basin disagree; {subsystem} slice {coords}, first at {witness})",
    "region.not_hurwitz": "the linearisation is not certified Hurwitz{lin_reason}",
    "region.not_hurwitz.reason": " ({reason})",
    "region.unstable_converged": "the linearisation is unstable (max Re {lin_max:.4g}) but some "
                                 "simulated level converged",
    "region.none_converged": "no simulated level converged",
    "region.undecided": "the checks did not decide",
    # roa.catch_robustness
    "robust": "Coupled certificate under parameter error: {why}. Largest measured box without "
              "a violation: +-{clean:g} % (of {scalings} %).{forward}",
    "robust.no_coupled": "No coupled certificate: there is no certified set whose survival "
                         "under parameter error could be measured.",
    "robust.holds": "no sample of {{V <= {rho:.4g}}} shows Vdot >= 0 on any of {sets} plants "
                    "with M, m, J, l off by up to +-{box:g} % ({n_samples} seeded samples per "
                    "plant; holds on the sampled box, not a proof)",
    "robust.fails": "on the plant {label} (factors {factors}) the state {witness} of the nominal "
                    "certified set has Vdot = {Vdot:.3g} >= 0 at V = {V:.4g} <= {rho:.4g}: the "
                    "nominal certificate does not carry over to +-{scaling:g} % (box +-{box:g} "
                    "%)",
    "robust.forward": " The forward certificate (level {rho:.4g}, {ratio:.3g} x the coupled "
                      "one) shows no sampled violation up to +-{clean:g} %{first}.",
    "robust.forward.first": ", the first on {label}",
    # roa.hybrid.*: the verdict of the runs (:func:`_hybrid_record`), then each run
    "run.escaped": "a run escapes in finite time ({message})",
    "run.off_goal": "a run decided at its end state does not end upright at the origin",
    "run.stopped": "the run stopped ({status}: {message}) at t = {t_end:.4g} s for a numerical "
                   "reason, before the end state the claim is about ({why})",
    "run.holds": "every run ends upright at the origin",
    "caught": "caught at t = {switch_time:.4g} s",
    "caught.none": "no catch",
    "section4": "{why}. {runs}",
    "section4.run": "{label}: {status} at t = {t_end:.4g} s, {caught}, {ends}",
    "ends": "ends upright at the origin",
    "ends.not": "does not end upright at the origin",
    "damped": "{label}: {why}. {runs}",
    "damped.run": "{label}: {status}, {caught}, final distance {final_distance_to_origin:.3g} m, "
                  "sideways offset {sideways_offset:.3g} m",
}
"""Reason code -> the template of a summary or of one of its parts (an optional part has one
of its own)."""


def _say(code: str, **values: Any) -> str:
    """The words of :data:`REASONS` for ``code`` with ``values``."""
    return REASONS[code].format(**values)


def _failed(exc: BaseException, repro: str, evidence: str, law: str | None = None) -> dict:
    """The fields but the verdict of a record whose study raised ``exc``: it is the reason."""
    error = f"{type(exc).__name__}: {exc}"
    return {"summary": _say("failure", error=error), "numbers": {"error": error},
            "notes": ["no traceback: the failure is recorded as the reason"],
            "reproduce": repro, "evidence": [evidence], "law": law}


def _sos_text(cert, err: str) -> str:
    if cert is None:
        return _say("sos.none", error=err or "not computed")
    if cert.certified:
        return _say("sos.certified", subsystem=cert.subsystem, rho=cert.rho,
                    min_pivot=cert.level.verification.min_pivot)
    return _say("sos.uncertified", subsystem=cert.subsystem, rho_numerical=cert.rho_numerical,
                reason=cert.reason)


def decide_catch_region(an: ROAAnalysis | BaseException, config: Config) -> ClaimResult:
    """``roa.catch_region`` from the ROA study (an existence claim) or the exception it raised
    (``inconclusive``): ``holds`` if the linearised closed loop of the full ``z`` is certified
    Hurwitz (a region exists by Lyapunov's indirect method), some simulated level converged
    and no simulated start inside an SOS-certified set diverged; ``fails`` if the equilibrium
    is unstable and no simulated level converged; else ``inconclusive`` with the reasons."""
    repro = reproduce_command("roa", config, "--json")
    if isinstance(an, BaseException):
        return record(CATCH_REGION_ID, verdict="inconclusive",
                      **_failed(an, repro, "simulated", "lqr"))
    fw, co = an.forward, an.coupled
    cert, lin, lin_max = fw.certificate, co.linear_certificate, co.linear_max_real
    certified = bool(cert is not None and cert.certified and cert.rho > 0)
    lin_ok = bool(lin is not None and lin.ok)
    unstable = bool(math.isfinite(lin_max) and lin_max > UNSTABLE_TOL)
    inside_div = sum(c.inside_diverged for r in (fw, co) for c in r.confusion
                     if c.label == "certified")
    slices = [sl.summary() for sl in an.slices]
    slice_div = sum(sm["certified_diverged"] for sm in slices)
    sim_levels = [r.simulated.rho for r in (fw, co)]
    sim_ok = any(x > 0 or math.isinf(x) for x in sim_levels)
    evidence = ["sampled", "simulated"]
    if unstable and not sim_ok:
        verdict = "fails"
        evidence = ["counterexample", "simulated"]
        why = _say("region.fails", lin_max=lin_max)
    elif lin_ok and not unstable and sim_ok and inside_div == 0 and slice_div == 0:
        n_slice = sum(sm["n_certified_grid"] + sm["n_boundary"] for sm in slices)
        verdict = "holds"
        evidence = ["certificate", *evidence]
        why = _say(
            "region.holds", lin_max=lin_max, forward=fw.simulated.rho, coupled=co.simulated.rho,
            inside=_say("region.holds.inside") if certified else "",
            slices=_say("region.holds.slices", n=n_slice) if certified and slices else "")
    else:
        w = next((sm for sm in slices if sm["certified_diverged"]), {})
        values = {"inside_div": inside_div, "slice_div": slice_div, "lin_max": lin_max,
                  "subsystem": w.get("subsystem"), "coords": tuple(w.get("coords", ())),
                  "witness": w.get("witness"), "lin_reason": "" if lin is None else _say(
                      "region.not_hurwitz.reason", reason=lin.reason)}
        applies = {"region.inside_diverged": inside_div, "region.slice_diverged": slice_div,
                   "region.not_hurwitz": not lin_ok and not unstable,
                   "region.unstable_converged": unstable and sim_ok,
                   "region.none_converged": not sim_ok and not unstable}
        verdict = "inconclusive"
        why = "; ".join(_say(code, **values) for code, on in applies.items() if on) or _say(
            "region.undecided")
    summary = _say("region", why=why,
                   sos="; ".join(_sos_text(r.certificate, r.certificate_error) for r in (fw, co)),
                   rho_sampled=fw.sampled.rho, n_samples=fw.sampled.n_samples,
                   rho_simulated=fw.simulated.rho)
    numbers = {**sos_status(cert), "rho_sampled": fw.sampled.rho,
               "rho_simulated": fw.simulated.rho, "ratios": roa_study.ratios(fw),
               "coupled": sos_status(co.certificate) | {"ratios": roa_study.ratios(co)},
               "coupled_rho_sampled": co.sampled.rho, "coupled_rho_simulated": co.simulated.rho,
               "n_samples": fw.sampled.n_samples, "n_simulated_starts": fw.simulated.n_starts,
               "linear_max_real": lin_max, "linear_certificate": None if lin is None else {
                   k: getattr(lin, k) for k in LYAPUNOV_FIELDS},
               "inside_certified_diverged": inside_div,
               "slices": slices, "slice_certified_diverged": slice_div,
               "run_outcomes": {r.sub.name: r.run_outcomes for r in (fw, co)}
               | {"rule": "the catch loop's boundary and confusion starts: converged / not "
                          "converged at the horizon / stopped at the divergence bound on V / "
                          "numerical stop (undecided; counted as not converged by the "
                          "confusion table, so the estimates stay conservative)"}}
    witness = fw.sampled.witness
    if verdict == "fails":
        witness = fw.simulated.witness or co.simulated.witness
        numbers["severity_basis"] = {"linear_max_real": lin_max,
                                     "simulated_levels": sim_levels,
                                     "effect": "starts arbitrarily close to upright diverge "
                                               "under the catch"}
    notes = [f"theta extent of the SOS-certified set on the slice p = v = 0: "
             f"{fw.sub.theta_extent(cert.rho):.4f} rad" if certified else
             "no SOS-certified set: the size of the region is only sampled and simulated "
             "(never a proof)", *([fw.certificate_error] if fw.certificate_error else []),
             *(f"{r.sub.name}: {r.batch_note}" for r in (fw, co) if r.batch_note)]
    return record(
        CATCH_REGION_ID, verdict=verdict, summary=summary, numbers=numbers, witness=witness,
        reproduce=repro, law="lqr", notes=notes, evidence=evidence,
        severity="changes-the-motion" if verdict == "fails" else None)


def decide_catch_robustness(rob: dict[str, Robustness] | BaseException, config: Config,
                            box: float | None = None) -> ClaimResult:
    """``roa.catch_robustness`` from :func:`analysis.studies.roa.robustness_study` or the
    exception it raised (``inconclusive``): ``holds`` (sampled) if no sample of the coupled
    certified set shows ``Vdot >= 0`` on a plant perturbed up to ``+-box`` (by default
    ``[roa] robust_box``); ``fails`` with the first violation (smallest scaling, then smallest
    ``V``) if one does; ``inconclusive`` without a coupled certificate."""
    repro = reproduce_command("roa", config, "--json")
    if isinstance(rob, BaseException):
        return record(ROBUST_ID, verdict="inconclusive", **_failed(rob, repro, "sampled", "lqr"))
    box = ROASettings.from_config(config).robust_box if box is None else box
    co = rob.get("coupled")
    numbers: dict[str, Any] = {"box": box, "parameters": list(ROBUST_PARAMS),
                               "measurements": {k: r.to_json() for k, r in rob.items()},
                               "law": "the nominal catch (gain, yaw compensation at the "
                                      "nominal parameters), V and level"}
    if co is None:
        return record(
            ROBUST_ID, verdict="inconclusive", law="lqr", reproduce=repro, numbers=numbers,
            evidence=["sampled"], summary=_say("robust.no_coupled"))
    numbers |= {"largest_clean_box": co.largest_clean, "n_samples": co.n_samples,
                "seed": co.seed, "rho": co.rho}
    fwd = rob.get("forward")
    ffv = None if fwd is None else fwd.first_violation()
    fwd_txt = "" if fwd is None else _say(
        "robust.forward", rho=fwd.rho, ratio=fwd.rho / co.rho, clean=100 * fwd.largest_clean,
        first="" if ffv is None else _say("robust.forward.first", label=ffv.label))
    sets = 1 + 24 * sum(1 for s in co.scalings if s <= box)
    if co.clean_up_to(box):
        verdict = "holds"
        severity = witness = None
        evidence = ["sampled"]
        why = _say("robust.holds", rho=co.rho, sets=sets, box=100 * box, n_samples=co.n_samples)
    else:
        fv = co.first_violation()
        verdict = "fails"
        severity = "changes-a-conclusion"
        witness = fv.witness
        evidence = ["counterexample", "sampled"]
        why = _say("robust.fails", label=fv.label, factors=fv.factors, witness=fv.witness,
                   Vdot=fv.witness["Vdot"], V=fv.witness["V"], rho=co.rho,
                   scaling=100 * fv.scaling, box=100 * box)
        numbers["severity_basis"] = {
            "first_violation": {"set": fv.label, "scaling": fv.scaling, "state": fv.witness},
            "effect": "the certified set of the nominal model is not shown to be a region of "
                      "attraction of the perturbed plant (the certificate's conclusion)"}
    summary = _say("robust", why=why, clean=100 * co.largest_clean, forward=fwd_txt,
                   scalings=", ".join(f"{100 * s:g}" for s in co.scalings))
    return record(ROBUST_ID, verdict=verdict, summary=summary, numbers=numbers, witness=witness,
                  reproduce=repro, law="lqr", evidence=evidence, severity=severity,
                  notes=["sampled evidence: a box without a violation is never called a proof; "
                         "no exact check of the perturbed polynomial model was run"])


def _caught(o: dict) -> str:
    return _say("caught.none") if o["switch_time"] is None else _say("caught", **o)


def _outcome_of(o: dict) -> str:
    return (o.get("run") or {}).get("outcome", "numerical")


def _hybrid_record(cid: str, outcomes: list[dict], summary: Callable[[str], str],
                   **fields: Any) -> ClaimResult:
    """The record of a ``roa.hybrid.*`` claim, decided by its runs' ``outcomes`` (of
    :mod:`analysis.simulation.outcome`; ``summary`` of the verdict's words, :data:`REASONS`
    ``run.*``): ``fails`` if a run escapes in finite time (a bound or the heading singularity
    at speed, confirmed past the stop) or a run decided at its end state (horizon, or reached
    early) does not end upright at the origin, ``changes-the-motion`` with the first such run
    as its basis; else ``inconclusive`` if a run stopped for a numerical reason (step size,
    budget, the switch cap, an unconfirmed escape candidate); else ``holds``."""
    escaped = [o for o in outcomes if _outcome_of(o) == "escaped"]
    failing = [o for o in outcomes if _outcome_of(o) == "escaped" or (
        _outcome_of(o) in ("horizon", "reached") and not o["ends_upright_at_origin"])]
    stopped = [o for o in outcomes if _outcome_of(o) == "numerical"]
    if escaped:
        verdict = "fails"
        why = _say("run.escaped", message=escaped[0]["run"]["message"])
    elif failing:
        verdict = "fails"
        why = _say("run.off_goal")
    elif stopped:
        o = stopped[0]
        verdict = "inconclusive"
        why = _say("run.stopped", status=o["status"], message=o["message"], t_end=o["t_end"],
                   why=o["run"]["message"] if o.get("run") else "no outcome")
    else:
        verdict = "holds"
        why = _say("run.holds")
    if failing:
        o = failing[0]
        fields["numbers"]["severity_basis"] = {
            "final_distance_to_origin": o["final_distance_to_origin"],
            "ends_upright_at_origin": o["ends_upright_at_origin"],
            "switch_time": o["switch_time"], "run_outcome": _outcome_of(o),
            "effect": "the simulated motion does not end upright at the origin"}
    return record(cid, verdict=verdict, summary=summary(why),
                  severity="changes-the-motion" if failing else None,
                  evidence=["simulated"] + (["counterexample"] if failing else []), **fields)


def decide_hybrid_section4(runs: list[HybridRun] | BaseException, config: Config
                           ) -> ClaimResult:
    """``roa.hybrid.section4`` from the paper-gains runs of
    :func:`analysis.studies.roa.section4_runs` (:func:`_hybrid_record`), or the exception of
    computing them (``inconclusive``)."""
    repro = reproduce_command("simulate", config, "--law hybrid")
    if isinstance(runs, BaseException):
        return record(SECTION4_ID, verdict="inconclusive", **_failed(runs, repro, "simulated"))
    paper = [r for r in runs if r.gains_label == "paper"]
    main = paper[0]
    lv = main.result.levels
    numbers = {"rho_in": lv.rho_in, "rho_out": lv.rho_out, "levels_source": lv.source,
               "runs": {r.label: {k: r.outcome[k] for k in (
                   "status", "t_end", "switch_time", "n_switches", "sideways_offset",
                   "final_distance_to_origin", "final_heading")} | {
                   "peak_tau_l": r.outcome["peak_tau_l"]["abs"],
                   "peak_tau_r": r.outcome["peak_tau_r"]["abs"]} for r in paper},
               "run": [r.outcome["run"] for r in paper]}
    return _hybrid_record(
        SECTION4_ID, [r.outcome for r in paper], numbers=numbers, reproduce=repro,
        summary=lambda why: _say("section4", why=why[0].upper() + why[1:], runs="; ".join(
            _say("section4.run", label=r.label, caught=_caught(r.outcome),
                 ends=_say("ends" if r.outcome["ends_upright_at_origin"] else "ends.not"),
                 **r.outcome) for r in paper)),
        witness={"final_state": main.outcome["final_state"], "message": main.outcome["message"]},
        law=f"hybrid/{main.result.law}", notes=[f"switch levels: {lv.source}"])


def decide_hybrid_critically_damped(runs: list[HybridRun] | BaseException, config: Config
                                    ) -> ClaimResult:
    """``roa.hybrid.critically_damped`` from the first non-paper-gains run of
    :func:`analysis.studies.roa.section4_runs` (the configured swing-up law; the other law's
    run reported; :func:`_hybrid_record`) or the exception of computing them (``inconclusive``)."""
    repro = reproduce_command("simulate", config, "--law hybrid")
    if isinstance(runs, BaseException):
        return record(DAMPED_ID, verdict="inconclusive", **_failed(runs, repro, "simulated"))
    damped = [r for r in runs if r.gains_label != "paper"]
    dm = damped[0]
    numbers = {r.label: {k: r.outcome[k] for k in (
        "status", "switch_time", "final_distance_to_origin", "sideways_offset",
        "final_heading", "ends_upright_at_origin")} for r in damped}
    numbers["run"] = [r.outcome["run"] for r in damped]
    return _hybrid_record(
        DAMPED_ID, [dm.outcome], numbers=numbers,
        summary=lambda why: _say("damped", label=dm.label, why=why, runs="; ".join(
            _say("damped.run", label=r.label, caught=_caught(r.outcome), **r.outcome)
            for r in damped)),
        witness={"final_state": dm.outcome["final_state"]},
        reproduce=repro + f"  # with [gains] k_v = {dm.result.gains['k_v']:.6g}",
        law=f"hybrid/{dm.result.law}")


def decide(an: ROAAnalysis, runs: list[HybridRun], config: Config) -> list[ClaimResult]:
    """Every claim of the ``roa`` topic from the ROA study and the Section 4 hybrid runs."""
    out = [decide_catch_region(an, config),
           decide_catch_robustness(an.robustness, config, an.settings.robust_box),
           decide_hybrid_section4(runs, config)]
    if any(r.gains_label != "paper" for r in runs):
        out.append(decide_hybrid_critically_damped(runs, config))
    return out


def undecided(config: Config, exc: BaseException) -> list[ClaimResult]:
    """Every claim of the topic when the study itself could not run (``inconclusive``)."""
    return [row[-1](exc, config) for row in CLAIMS]


def _runs(config: Config, quick: bool) -> list[HybridRun]:
    """The Section 4 hybrid runs with the settings of ``quick`` mode (levels from the ROA)."""
    hst = HybridSettings.from_config(config, quick)
    lv = roa_study.resolve_levels(config, hst, ROASettings.from_config(config, quick))
    return roa_study.section4_runs(config, hst, lv)


CLAIMS = (
    (CATCH_REGION_ID, (), "suite-design",
     "Once the states come close to the desired states a linear controller is implemented "
     "(Introduction): there is a region around the upright equilibrium from which the linear "
     "catch converges.",
     lambda c, q: roa_study.analyse(c, ROASettings.from_config(c, q)),
     decide_catch_region),
    (ROBUST_ID, (), "suite-check",
     "The suite's coupled catch certificate (nominal LQR gain, V = z_c^T P z_c and certified "
     "level) keeps Vdot < 0 on its set {V <= rho_certified} for a plant whose M, m, J, l are "
     "each off by up to the configured box [roa] robust_box (one at a time and at the box's "
     "corners; sampled).",
     lambda c, q: roa_study.robustness_study(c, ROASettings.from_config(c, q)),
     decide_catch_robustness),
    (SECTION4_ID, ("40",), "suite-design",
     "Swing-up followed by a linear controller once the states come close to the desired "
     "states (Introduction) brings the pendulum upright with the robot at the origin from the "
     "Section 4 initial state, gains and parameters.", _runs, decide_hybrid_section4),
    (DAMPED_ID, ("40", "41", "42"), "suite-design",
     "With the PD gains restricted to a critically damped choice (Section 3) the swing-up "
     "plus linear catch ends upright at the origin from the Section 4 initial state.",
     _runs, decide_hybrid_critically_damped),
)
"""Id, equations, kind, statement, study ``(config, quick)`` and decide ``(study result or
the exception it raised, config)`` of every claim, in registration order."""


def _study(study: Callable[[Config, bool], Any], session: Session) -> Any:
    """The study for the session's config and mode, or the exception of a failed method."""
    try:
        return study(session.config, session.quick)
    except CHECK_ERRORS as exc:
        return exc


for _cid, _eqs, _kind, _stmt, _run_study, _decide in CLAIMS:
    register(_cid, _eqs, _stmt, "roa", kind=_kind)(
        lambda s, st=_run_study, d=_decide: d(_study(st, s), s.config))

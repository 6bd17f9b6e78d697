"""Claims of the sweep: basins of attraction of the paper's controllers and the tuned hybrid.

* ``sweep.basin.<controller>`` (printed, corrected, hybrid): "upright at the origin from
  almost all initial conditions", judged on the ``(theta0, thetad0)`` map around the
  Section 4 start with the paper's gains (:func:`basin_verdict`, :func:`decide_basin`);
* ``sweep.tuned_hybrid``: with gains and switch level tuned for it, the hybrid controller
  catches at least :data:`SUCCESS_THRESHOLD` of held-out seeded starts within the
  wheel-torque bound (:func:`tuned_verdict`, :func:`decide_tuned`).

The verdicts are functions of :class:`analysis.studies.sweep.SweepStudy`: the report section
and the ``sweep`` command call :func:`decide_all` on the study they computed, the registered
checks (:data:`CLAIMS`) decide on the report's study (:func:`report_study`).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from analysis.claims.registry import ClaimResult, record, register
from analysis.config import Config, reproduce_command
from analysis.config.names import GAIN_NAMES, STATE_NAMES
from analysis.studies.sweep import SweepStudy, report_study
from analysis.studies.sweep.basins import TIGHT, Recheck

SUCCESS_THRESHOLD = 0.95
"""Success rate at or above which 'from almost all initial conditions' counts as holding."""
REASONS: dict[str, str] = {
    "basin": "{controller}: {pct:.1f} % of {n} starts on the (theta0, thetadot0) map around the "
             "Section 4 start are caught upright at the origin within {t_final:g} s (threshold "
             "{threshold:.0f} %); diverged {cnt[diverged]}, reached the heading singularity "
             "{cnt[singular]} (escapes confirmed past the stop {oc[escaped]}), undecided "
             "{n_undecided} (not caught in the horizon {cnt[horizon]}, numerical stops "
             "{oc[numerical]}); {reason}.",
    "basin.empty": "the map has no starts",
    "basin.holds": "success share at or above the threshold",
    "basin.undecided": "{n_undecided} runs stopped undecided; counted as successes they would "
                       "reach the threshold",
    "basin.witness": "the witness changes its outcome under the tight integrator",
    "basin.fails": "below the threshold even with every undecided run counted a success",
    "tuned": "Tuned hybrid ({law} swing-up law, gains and switch level by seeded differential "
             "evolution on {n_starts} starts): {pct:.1f} % of {n} held-out seeded starts caught "
             "upright at the origin within {t_final:g} s with wheel torques <= "
             "{torque_bound:g} N m; with the paper's gains {paper:.1f} %{robust}; {reason}.",
    "tuned.robust": "; under +-{error:.0f} % in M, m, J, l {success:.1f} % (worst {worst_set}: "
                    "{worst:.1f} %)",
    "tuned.empty": "no validation starts",
    "tuned.paper": "the paper's gains already reach the threshold",
    "tuned.tuned": "the tuned gains reach the threshold",
    "tuned.none": "the search found no gains reaching the threshold (no proof that none exist)",
    "correction.corrected": "the printed law (40), (38) replaced by the law derived from the "
                            "model (analysis/control/laws.py, corrected)",
    "correction.hybrid": "swing-up by the {law} law until V_c <= rho_in = {rho_in:.4g}, then the "
                         "catch LQR (back to swing-up at V > rho_out = {rho_out:.4g})",
    "gain": "{name} = {value:.4g}",
    "correction.tuned": "tuned gains {tuned}, rho_in = {rho_in:.4g}, rho_out = "
                        "{rho_out:.4g} (paper: {paper}, rho_in = {paper_rho_in:.4g})",
}
"""Reason code -> the template of a summary, of a verdict's reason or (``correction.*``:
per basin controller, and the tuned gains) of a holds-after-correction's change."""
BASIN_NOTES = (
    "The witness is the first decided failure in grid order (else the first start that is no "
    "success), re-simulated with DOP853 at rtol = atol = 1e-10 (verdict inconclusive if its "
    "outcome changes).",
    "Every run's outcome follows the one table of analysis.simulation.outcome: a run that "
    "leaves the bounds, or reaches the heading singularity at speed, is a decided failure only "
    "when its continuation past the stop (tight tolerance, bounds lifted) confirms the escape; "
    "otherwise it is a numerical stop and counts as undecided; a run at the singular radius at "
    "rest has reached its end state.")
TUNED_NOTES = (
    "Correction = different gains (the law's structure is the corrected law plus the LQR "
    "catch of analysis/control/hybrid.py).",
    "A search that finds no gains above the threshold gives 'inconclusive' (it is no proof "
    "that none exist); the witness is re-simulated with DOP853 at rtol = atol = 1e-10.",
    "The robust rate runs the tuned design (catch LQR at its nominal design) on the 16 corners "
    "and seeded samples of +-robust_error in M, m, J, l; it is reported, not part of the "
    "verdict.")
"""The notes of the basin and of the tuned-hybrid records."""


def reproduce(config: Config, quick: bool) -> str:
    """The ``sweep`` command of this config and mode (the claims append their options)."""
    return reproduce_command("sweep", config, "--quick" if quick else "")


def _say(code: str, **values: Any) -> str:
    """The words of :data:`REASONS` for ``code`` with ``values``."""
    return REASONS[code].format(**values)


def _tolerances(st) -> dict[str, Any]:
    return {"method": st.method, "rtol": st.rtol, "atol": st.atol}


def _integrator(ctx) -> dict[str, Any]:
    return {**_tolerances(ctx.settings), "horizon": ctx.settings.t_final,
            "tight_recheck": dict(TIGHT)}


def _state(x) -> dict[str, float]:
    return dict(zip(STATE_NAMES, np.asarray(x).tolist(), strict=True))


class Decision(NamedTuple):
    """A verdict of :func:`basin_verdict` or :func:`tuned_verdict` and the words of its reason."""

    verdict: str
    reason: str


def _run(r: Recheck | None) -> list[dict[str, Any]]:
    """The outcome record of a re-simulated start (``[]`` without one)."""
    return [] if r is None or r.outcome is None else [r.outcome.as_record()]


def basin_verdict(n: int, n_success: int, n_undecided: int, witness_consistent: bool,
                  corrected: bool, threshold: float = SUCCESS_THRESHOLD) -> Decision:
    """Verdict of a basin claim and its reason from the counts (``n`` starts, ``n_success``
    successes, ``n_undecided`` runs not decided): ``holds`` (``holds-after-correction`` if
    ``corrected``: not the printed law) when at least ``threshold`` of the starts succeed;
    ``inconclusive`` on an empty map, when the undecided runs counted as successes would reach
    it, or when the witness changes its outcome under the tight integrator (not
    ``witness_consistent``); else ``fails``."""
    if n == 0:
        verdict = "inconclusive"
        reason = _say("basin.empty")
    elif n_success / n >= threshold and corrected:
        verdict = "holds-after-correction"
        reason = _say("basin.holds")
    elif n_success / n >= threshold:
        verdict = "holds"
        reason = _say("basin.holds")
    elif (n_success + n_undecided) / n >= threshold:
        verdict = "inconclusive"
        reason = _say("basin.undecided", n_undecided=n_undecided)
    elif not witness_consistent:
        verdict = "inconclusive"
        reason = _say("basin.witness")
    else:
        verdict = "fails"
        reason = _say("basin.fails")
    return Decision(verdict=verdict, reason=reason)


def decide_basin(study: SweepStudy, controller: str, repro: str) -> ClaimResult:
    """Verdict of ``sweep.basin.<controller>`` from the study's map and its re-checks
    (:func:`basin_verdict`; undecided: not caught within the horizon, and every numerical stop
    of :mod:`analysis.simulation.outcome`, an unconfirmed escape too; the severity of a
    ``fails``: the ``rule`` of its ``severity_basis``).  ``KeyError`` if the study has no
    ``theta`` map of ``controller`` with the paper's gains."""
    ctx, m, chk = study.ctx, study.basin_maps()[controller], study.map_checks[controller]
    s, oc = m.summary, chk.outcome_counts()
    cnt, n = s["status_counts"], int(s["n"])
    n_success = int(np.sum(m.result.success))
    n_undecided = int(cnt.get("horizon", 0) + oc["numerical"])
    witness, consistent = None, True
    if chk.index is not None:
        i, rc = chk.index, chk.recheck
        status = m.result.status_names()[i]
        witness = {"start": _state(m.starts[i]), "status": status,
                   "t_end": float(m.result.t_end[i]), "final_state": _state(m.result.x_final[i]),
                   "peak_wheel_torque": m.result.peak_wheel_torque[i].tolist(),
                   "integrator": _tolerances(ctx.settings), "tight_recheck": rc.as_dict()}
        consistent = rc.status == status and not rc.success
    d = basin_verdict(n, n_success, n_undecided, consistent, controller != "printed")
    counterexample = witness is not None and not chk.recheck.success
    base = chk.base
    n_switched = int(np.sum(np.asarray(m.result.n_switches) > 0))
    numbers = {"success_rate": s["success_rate"], "n": n, "n_success": n_success,
               "n_undecided": n_undecided, "status_counts": cnt, "outcome_counts": oc,
               "run": _run(base), "threshold": SUCCESS_THRESHOLD, "horizon": ctx.settings.t_final,
               "integrator": _integrator(ctx), "verdict_reason": d.reason,
               "median_peak_wheel_torque": s["peak_wheel_torque"]["median"],
               "mean_time_to_catch": s["time_to_catch"]["mean"], "rho_in": m.rho_in,
               "catch_level": ctx.catch.catch_level, "n_switched_to_catch": n_switched,
               "sample": {"grid": [f"{a.name}0 in [{a.lo:g}, {a.hi:g}], {a.n} values"
                                   for a in m.grid.axes], "n": n,
                          "other_coordinates": "from the base start"},
               "base_start": (None if base is None else
                              {"state": _state(ctx.settings.resolved_base_state),
                               **base.as_dict()})}
    severity = correction = None
    if d.verdict == "fails":
        base_ok = bool(base is not None and base.success)
        severity = "changes-a-conclusion" if base_ok else "changes-the-motion"
        numbers["severity_basis"] = {
            "base_start_success": base_ok,
            "base_start_status": None if base is None else base.status,
            "rule": "changes-the-motion when the base start (the Section 4 experiment) is no "
                    "success under the tight integrator, else changes-a-conclusion ('almost "
                    "all initial conditions' is wrong, the experiment stands)"}
    elif d.verdict == "holds-after-correction":
        correction = {"kind": "law change", "text": _say(
            f"correction.{controller}", law=ctx.swing_law, rho_in=m.rho_in,
            rho_out=m.rho_in * ctx.catch.rho_out / ctx.catch.rho_in)}
    return record(
        f"sweep.basin.{controller}", verdict=d.verdict,
        summary=_say("basin", controller=controller, pct=100 * s["success_rate"], n=n,
                     t_final=ctx.settings.t_final, threshold=100 * SUCCESS_THRESHOLD, cnt=cnt,
                     oc=oc, n_undecided=n_undecided, reason=d.reason),
        numbers=numbers, witness=witness, severity=severity, correction=correction,
        notes=(["No run of this map switched to the LQR catch: the runs are those of the "
                "corrected law (sweep.basin.corrected has the same counts), not an independent "
                "confirmation."] if controller == "hybrid" and n_switched == 0 else [])
        + list(BASIN_NOTES), reproduce=repro + f" --grid theta --controller {controller}",
        law=controller,
        evidence=["simulated", "sampled"] + (["counterexample"] if counterexample else []))


def _gains(items) -> str:
    return ", ".join(_say("gain", name=k, value=g) for k, g in items)


def tuned_verdict(n_validate: int, paper_rate: float, tuned_rate: float,
                  threshold: float = SUCCESS_THRESHOLD) -> Decision:
    """Verdict of the tuned-hybrid claim from the validation rates, and the reason: ``holds``
    if the paper's gains reach ``threshold``, ``holds-after-correction`` (a gain change) if the
    tuned ones do; ``inconclusive`` without validation starts and when the search found no
    such gains (no proof that none exist; never ``fails``)."""
    if n_validate == 0:
        verdict = "inconclusive"
        reason = _say("tuned.empty")
    elif paper_rate >= threshold:
        verdict = "holds"
        reason = _say("tuned.paper")
    elif tuned_rate >= threshold:
        verdict = "holds-after-correction"
        reason = _say("tuned.tuned")
    else:
        verdict = "inconclusive"
        reason = _say("tuned.none")
    return Decision(verdict=verdict, reason=reason)


def decide_tuned(study: SweepStudy, repro: str) -> ClaimResult:
    """Verdict of ``sweep.tuned_hybrid`` from the tuned gains' validation run
    (:func:`tuned_verdict`); ``ValueError`` if the study did not tune."""
    ctx, t, v = study.ctx, study.run.tuned, study.tuned_check
    if t is None or v is None:
        raise ValueError("sweep.tuned_hybrid: the study has no tuned gains (run with --tune)")
    st = ctx.settings
    witness = tight_ok = None
    if v.index is not None:
        i, rc, res = v.index, v.recheck, v.result
        tight_ok = bool(rc.success and rc.peak_wheel_torque <= st.torque_bound)
        witness = {"start": _state(v.starts[i]), "status": res.status_names()[i],
                   "t_end": float(res.t_end[i]), "final_radius": float(res.final_radius[i]),
                   "peak_wheel_torque": res.peak_wheel_torque[i].tolist(),
                   "integrator": _tolerances(st),
                   "tight_recheck": {**rc.as_dict(), "success_within_torque_bound": tight_ok}}
    n_validate = int(v.starts.shape[0])
    paper = t.validation["paper"]["success_within_torque_bound"]
    d = tuned_verdict(n_validate, paper, v.rate)
    correction = None
    if d.verdict == "holds-after-correction":
        correction = {"kind": "tuned gains", "text": _say(
            "correction.tuned", tuned=_gains(t.gains.items()), rho_in=t.rho_in,
            rho_out=ctx.hysteresis * t.rho_in, paper_rho_in=ctx.catch.rho_in,
            paper=_gains(zip(GAIN_NAMES, ctx.gains, strict=True)))}
    rob = t.robust.get("tuned", {}) if t.robust else {}
    damp = t.damping.get("tuned", {}) if t.damping else {}
    return record(
        "sweep.tuned_hybrid", verdict=d.verdict,
        summary=_say("tuned", law=ctx.swing_law, n_starts=t.settings.get("n_starts"),
                     pct=100 * v.rate, n=n_validate, t_final=st.t_final,
                     torque_bound=st.torque_bound, paper=100 * paper, reason=d.reason,
                     robust=_say("tuned.robust", error=100 * rob["error"],
                                 success=100 * rob["robust_success"], worst_set=rob["worst_set"],
                                 worst=100 * rob["worst"]) if rob else ""),
        numbers={"validation_success_within_torque_bound": v.rate, "paper_gains_rate": paper,
                 "n_validate": n_validate, "tuned_gains": t.gains, "rho_in": t.rho_in,
                 "rho_out": ctx.hysteresis * t.rho_in, "threshold": SUCCESS_THRESHOLD,
                 "torque_bound": st.torque_bound, "objective": t.objective,
                 "integrator": _integrator(ctx), "verdict_reason": d.reason,
                 "sample": {"n": n_validate, "seed": st.validation_seed,
                            "box": f"x, y in [-{st.start_xy:g}, {st.start_xy:g}] m, psi, theta "
                                   f"in [-pi, pi], v, psid, thetad in [-{st.start_rate:g}, "
                                   f"{st.start_rate:g}]"},
                 "robust": {k: {kk: vv for kk, vv in r.items() if kk not in ("per_set", "labels")}
                            for k, r in (t.robust or {}).items()},
                 "damping": t.damping or {}, "zeta_min_tuned": damp.get("zeta_min"),
                 "stopping": t.settings.get("stopping"),
                 "generations": t.settings.get("generations"),
                 "outcome_counts": v.outcome_counts(), "run": _run(v.recheck)},
        witness=witness, notes=list(TUNED_NOTES),
        reproduce=repro + " --grid theta,xy --controller hybrid --tune --json", law="hybrid",
        evidence=["simulated", "sampled"] + (["counterexample"] if tight_ok is False else []),
        correction=correction)


def decide_all(study: SweepStudy, repro: str) -> list[ClaimResult]:
    """Every sweep claim the study can decide: the basin claims of its ``theta`` maps with
    the paper's gains (in map order), then the tuned-hybrid claim if it tuned."""
    out = [decide_basin(study, c, repro) for c in study.basin_maps()]
    if study.run.tuned is not None:
        out.append(decide_tuned(study, repro))
    return out


BASIN_EQUATIONS = ("40", "38")
CLAIMS = (
    ("sweep.basin.printed", BASIN_EQUATIONS, "paper-claim",
     "The printed controller (40), (38) brings the pendulum upright and the robot to the "
     "origin from the Section 4 start and from 'almost all initial conditions' (energy "
     "shaping, Introduction).", lambda study, repro: decide_basin(study, "printed", repro)),
    ("sweep.basin.corrected", BASIN_EQUATIONS, "paper-claim",
     "With the law corrected to the derived model the same holds: upright at the origin from "
     "almost all starts near the Section 4 experiment.",
     lambda study, repro: decide_basin(study, "corrected", repro)),
    ("sweep.basin.hybrid", BASIN_EQUATIONS, "suite-design",
     "Energy shaping plus a linear controller near the upright (as the Introduction "
     "prescribes) catches the pendulum upright at the origin from almost all starts near the "
     "Section 4 experiment (paper gains).",
     lambda study, repro: decide_basin(study, "hybrid", repro)),
    ("sweep.tuned_hybrid", ("20", "30", "38", "40"), "suite-design",
     "Energy shaping with a linear controller near the upright (Introduction) brings the "
     "system upright at the origin from almost all initial conditions -- with gains chosen "
     "for it.", decide_tuned),
)
"""Id, equations, kind, statement and decide ``(report study, reproduce)`` of every claim."""

for _cid, _eqs, _kind, _stmt, _decide in CLAIMS:
    register(_cid, _eqs, _stmt, "sweep", kind=_kind)(
        lambda s, d=_decide: d(report_study(s.config, s.quick), reproduce(s.config, s.quick)))

"""Claims of the Floquet section: the ray reduction, Chung & Hauser, the homoclinic limit.

Registered: ``floquet.eq51_reduction`` (the suite's 1-D reduction on the ray, the prerequisite
of the Floquet study; (51) *as printed* is judged by ``lyapunov.eq51``), ``floquet.chung_hauser``
and ``floquet.homoclinic_limit``.  Each verdict is decided from a study result of
:mod:`analysis.studies.eq51` / :mod:`analysis.studies.floquet` by a ``decide_*`` function, as an
expression of the computed numbers; the report section and the ``floquet`` command call the same
functions on the results they computed, and the registered ``check`` runs the smallest study
that decides the claim."""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

from analysis.claims.registry import ClaimResult, record, register
from analysis.config import Config, reproduce_command
from analysis.config.sections.floquet import FloquetSettings
from analysis.control import laws
from analysis.studies import floquet as fq
from analysis.studies.eq51 import CHECK_TOL, ReductionStudy, reduction_study
from analysis.studies.reduced_loop import STATE, target_level

SECTION = "floquet"
WITNESS_STATE: tuple[str, ...] = ("s", "s_dot", "theta", "theta_dot")
"""Field names of the orbit point in the ``floquet.chung_hauser`` witness (the record's published
names), in the order of :data:`~analysis.studies.reduced_loop.STATE`."""
SLOPE_TOL = 0.01
"""Largest relative error of the fitted period slopes for ``floquet.homoclinic_limit`` (the
neglected terms of ``K(m) ~ ln(4/sqrt(1-m))`` are ``O((1-m) ln(1-m))``: below 1 % in the fit
window ``|E_ref| <= 0.02 m g l``)."""
RESIDUAL_TOL = 0.01
"""Largest relative residual ``|T - a ln(m g l/|E_ref|) - b| / T`` of the fitted law."""

REASONS: dict[str, str] = {
    "eq51.empty": "No sampled states: nothing checked.",
    "eq51": "At {n} sampled ray states (s > 0, all headings) the full closed loop has max "
            "|psi_ddot| = {worst_pdd:.2g} rad/s^2 and differs from the 1-D field ({fields}) by "
            "{worst_rel:.2g} (relative, tolerance {tol:g}): {reduction}. {symbolic}. For s < 0 "
            "the ray is not invariant (|psi_ddot| up to {neg:.3g}{turns}). (51) as printed is "
            "another system (relative residual up to {printed:.3g}; verdict in lyapunov.eq51).",
    "eq51.reduction": "the ray is invariant and the 1-D system is the reduction, for both laws",
    "eq51.not_reduction": "NOT the reduction for the {bad} law",
    "eq51.proved": "Symbolically (sympy, exact, every s > 0 and heading): tau = 0 and psi_ddot "
                   "= 0 on the ray for both laws",
    "eq51.unproved": "No symbolic proof obtained",
    "eq51.turns": "; e_psi = pi exactly",
    "ch": "{law} law, {n} periodic E_ref orbits: {n_u} unstable, {n_s} stable, {n_i} "
          "inconclusive (max nontrivial |mu| from {lo:.4g} to {hi:.4g}); the target E = "
          "{e_target_mgl:g} m g l {target}. Counts per variant: {variants}.",
    "ch.homoclinic": "is homoclinic (it contains the upright saddle, E(upright) = "
                     "{energy_upright_exact} exactly; infinite period): no periodic orbit to "
                     "apply Floquet theory to",
    "ch.periodic": "is a periodic orbit (period {period:.6g} s)",
    "ch.no_period": "has no periodic orbit",
    "ch.variant": "{variant}: {stable} stable, {unstable} unstable, {inconclusive} inconclusive",
    "ch.inconclusive": "Inconclusive: {why}. {summary}",
    "ch.no_orbit": "no orbit of the {law} law",
    "ch.undecided": "{n_i} of {n} orbits undecided: {reasons}",
    "ch.restricted": "Floquet theory gives orbital stability of the periodic E_ref orbits (E_ref "
                     "!= {e_target_mgl:g} m g l, {n_s} checked, all stable) only; the target "
                     "level itself is homoclinic (no period), so it is not covered.",
    "hom": "T = a ln(m g l/|E_ref|) + b fitted for |E_ref| <= {fit_max:g} m g l: {sides}; "
           "shooting periods equal the elliptic periods to {maxdef:.1e} (relative).",
    "hom.fit": "{side}: slope {slope:.4f} s vs {theory_slope:.4f} s (relative error "
               "{relative_error:.1e}, tolerance {tol:g}; {n_points} points, fit residual max "
               "{max_relative_residual:.1e} relative)",
    "hom.no_fit": "{side}: {n_points} point(s), no fit",
}
"""Reason code -> the template of a summary or of one of its parts (``eq51.*``: the ray
reduction, ``ch.*``: Chung & Hauser, ``hom.*``: the homoclinic limit) or of a correction."""


def _say(code: str, **values: Any) -> str:
    """The words of :data:`REASONS` for ``code`` with ``values``."""
    return REASONS[code].format(**values)


def _record(cid: str, config: Config, option: str, numbers: dict[str, Any],
            severity: tuple[str, dict[str, Any] | None], *, verdict: str,
            **fields: Any) -> ClaimResult:
    """The record of claim ``cid`` with its reproducing ``floquet <option> --json`` command;
    ``severity = (kind, basis)`` is kept only on a ``fails`` (the basis into ``numbers``)."""
    if verdict == "fails":
        numbers["severity_basis"] = severity[1]
    return record(cid, verdict=verdict, numbers=numbers,
                  severity=severity[0] if verdict == "fails" else None,
                  reproduce=reproduce_command(fq.COMMAND, config, option, "--json"), **fields)


# ------------------------------------------------------------------ the ray reduction
def decide_eq51(study: ReductionStudy, config: Config) -> ClaimResult:
    """Decide the ray reduction from :func:`~analysis.studies.eq51.reduction_study`: ``holds``
    if, for both laws, the full loop on the ray (s > 0) has ``psi_ddot = 0`` and equals the 1-D
    field under test at every sampled state (relative :data:`~analysis.studies.eq51.CHECK_TOL`),
    ``fails`` at a state where it does not (the witness), ``inconclusive`` without states;
    evidence ``symbolic`` where :func:`~analysis.studies.eq51.ray_invariance_symbolic` proved
    ``tau = 0`` and ``psi_ddot = 0`` on the ray for both laws."""
    red, n, sym = study.check, int(study.check["n_states"]), study.symbolic

    def per_law(key):
        return {law: red[law][key] for law in laws.LAW_NAMES}

    inv, negative = per_law("ray_invariance"), per_law("negative_s")
    bad = [law for law in laws.LAW_NAMES if not inv[law]["holds"]]
    worst_pdd = max(v["max_abs_psi_ddot"] for v in inv.values())
    worst_rel = max(max(v["max_rel_diff_s_ddot"], v["max_rel_diff_theta_ddot"])
                    for v in inv.values())
    neg = max(v["max_abs_psi_ddot"] for v in negative.values())
    proved = bool(sym) and all(sym[law]["s_pos"]["holds"] for law in laws.LAW_NAMES)
    turns = bool(sym) and all(sym[law]["s_neg"]["turns_round"] for law in laws.LAW_NAMES)
    if n == 0:
        verdict = "inconclusive"
    elif bad:
        verdict = "fails"
    else:
        verdict = "holds"
    summary = _say("eq51.empty") if n == 0 else _say(
        "eq51", n=n, worst_pdd=worst_pdd, worst_rel=worst_rel, tol=CHECK_TOL, neg=neg,
        fields=", ".join(sorted({v.get("reduced_function", "") for v in inv.values()})),
        printed={e["form"]: e for e in red["printed"]["eq51"]}["printed"]["max_rel_residual"],
        reduction=_say("eq51.not_reduction" if bad else "eq51.reduction", bad=", ".join(bad)),
        symbolic=_say("eq51.proved" if proved else "eq51.unproved"),
        turns=_say("eq51.turns") if turns else "")
    return _record(
        "floquet.eq51_reduction", config, "--check-reduction",
        {"n_states": n, "seed": red["seed"], "tolerance": red["tolerance"],
         "sampling": red["sampling"], "ray_invariance": inv, "symbolic": sym,
         "symbolic_proved": proved, "negative_s": negative,
         "eq51_as_printed": {"note": "informational; the verdict on (51) as printed is "
                                     "lyapunov.eq51", "eq51": per_law("eq51"),
                             "printed51_vs_reduction": per_law("printed51_vs_reduction"),
                             "dimensions": study.dimensions}},
        ("changes-the-motion" if worst_rel > CHECK_TOL else "changes-a-conclusion",
         {"max_rel_diff_s_ddot_theta_ddot": worst_rel, "max_abs_psi_ddot": worst_pdd,
          "tolerance": CHECK_TOL,
          "rule": "changes-the-motion if the 1-D field's s_ddot or theta_ddot differ from the "
                  "full loop's (relative > tolerance), else changes-a-conclusion (only "
                  "psi_ddot != 0: the ray is not invariant)"}), verdict=verdict,
        summary=summary, witness=inv[bad[0]]["witness"] | {"law": bad[0]} if bad else None,
        notes=[
            "Reduction: the minimal state x7 = (s cos psi, s sin psi, psi, theta, s_dot, 0, "
            "theta_dot) with the law's F and tau = 0 on the derived plant; compared with "
            "analysis.control.laws.closed_loop (which includes the heading law) at the "
            "sampled states (evidence: sampled, not a proof).",
            "On the ray the laws differ only in the sign of the energy term of a_d (psidot = "
            "0 removes the centripetal corrections): s_ddot = -+k_E thetadot cos(theta) (E - "
            "e_ref) - (k_v s_dot + k_p s)/(M + m sin^2 theta).",
            "For s < 0, psi_d = atan2(y, x) = psi + pi: the heading law turns the robot round "
            "(numbers.negative_s), so the 1-D system is a reduction only on the half-line "
            "s > 0; its periodic orbits (s = 0) sit at the origin, where (31)-(33) are "
            "undefined."],
        evidence=(["symbolic"] if proved else []) + (["sampled"] if n else []))


# ------------------------------------------------------------------ Chung & Hauser
def _fields(r: fq.OrbitResult, names: str, **given: Any) -> dict[str, Any]:
    """The attributes ``names`` (space-separated) of orbit ``r``, in order, or the ``given``."""
    return {k: given[k] if k in given else getattr(r, k) for k in names.split()}


def decide_chung_hauser(study: fq.OrbitStudy, config: Config, *, law: str = "printed",
                        e_target: float = 0.0) -> ClaimResult:
    """Decide the appeal to Chung & Hauser from the multipliers of the orbits of ``law`` (both
    reduced models) and the target level: ``fails`` if any is unstable (a nontrivial multiplier
    outside the unit circle beyond the error margin), ``inconclusive`` if none is stable or some
    are undecided (accuracy checks failed, no orbit found, margin below the error); all stable:
    ``holds`` if the target level ``E = e_target`` (the paper's: 0) is a periodic orbit,
    ``holds-after-correction`` (restricted to the periodic orbits) if it is homoclinic
    (:func:`target_level`: it contains the upright saddle, infinite period)."""
    laws.check_law(law)
    st = FloquetSettings.from_config(config)
    orbits = study.table + study.sweep
    target = target_level(e_target, config.params, config.gains, st.ray_angle, law)
    tally = Counter((r.law, r.model, r.verdict) for r in orbits)
    counts = {f"{lw}/{md}": {v: tally[lw, md, v] for v in ("stable", "unstable", "inconclusive")}
              for lw, md in sorted({(r.law, r.model) for r in orbits})}
    judged = [r for r in orbits if r.law == law]
    unstable = [r for r in judged if r.verdict == "unstable"]
    n_s, n_u = sum(r.verdict == "stable" for r in judged), len(unstable)
    n_i = len(judged) - n_s - n_u
    found = [r for r in judged if r.period is not None]
    worst = max(unstable or found, key=lambda r: r.max_nontrivial_modulus, default=None)
    basis = None
    if n_u:
        verdict = "fails"
        basis = {"unstable_orbits": n_u, "max_nontrivial_modulus": worst.max_nontrivial_modulus,
                 "rule": "the paper concludes stability from Floquet theory; a computed "
                         "multiplier outside the unit circle contradicts that conclusion (the "
                         "argument's result), whatever the target level"}
    elif n_s == 0 or n_i:
        verdict = "inconclusive"
    elif target["homoclinic"] or not target["period_finite"]:
        verdict = "holds-after-correction"
    else:
        verdict = "holds"
    rhos = [r.max_nontrivial_modulus for r in found]
    tgt = _say("ch.homoclinic" if target["homoclinic"] else
               "ch.periodic" if target["period_finite"] else "ch.no_period", **target)
    summary = _say("ch", law=law, n=len(judged), n_u=n_u, n_s=n_s, n_i=n_i,
                   lo=min(rhos, default=math.nan), hi=max(rhos, default=math.nan),
                   e_target_mgl=target["e_target_mgl"], target=tgt,
                   variants="; ".join(_say("ch.variant", variant=k, **v)
                                      for k, v in counts.items()))
    if verdict == "inconclusive":
        why = (_say("ch.undecided", n_i=n_i, n=len(judged), reasons="; ".join(sorted(
            {"; ".join(r.reasons) for r in judged if r.verdict == "inconclusive"}))[:300])
               if judged else _say("ch.no_orbit", law=law))
        summary = _say("ch.inconclusive", why=why, summary=summary)
    return _record(
        "floquet.chung_hauser", config, f"--law {law}",
        {"judged_law": law, "counts": counts,
         "judged": {"stable": n_s, "unstable": n_u, "inconclusive": n_i},
         "target": target, "settings": st.numerics(),
         "orbits": [_fields(r, "e_ref_mgl law model gains period max_nontrivial_modulus "
                            "trivial_defect liouville_residual fd_error deflation_discrepancy "
                            "intended_orbit verdict reasons error",
                            intended_orbit=r.orbit_check.get("intended")) for r in orbits]},
        ("changes-a-conclusion", basis), verdict=verdict, summary=summary,
        witness=None if worst is None else _fields(
            worst, "e_ref e_ref_mgl law model period multipliers orbit_point trivial_defect "
            "liouville_residual fd_error verdict", orbit_point={
                w: worst.x0[k] for w, k in zip(WITNESS_STATE, STATE, strict=True)}),
        notes=["Evidence: simulated (multipliers from the monodromy of the variational "
               "equations at the stated CVODES tolerances, with the trivial-multiplier, "
               "Liouville and FD-vs-AD checks of each orbit in numbers.orbits); symbolic (E = 0 "
               "at the upright rest state, exactly); counterexample (the witness orbit) on a "
               "fails. The orbit's multipliers are not exact expressions, so there is no "
               "high-precision re-evaluation of a state.",
               "The orbits studied are those of the energy-reference variant of the law (E "
               "replaced by E - E_ref); they are the free pendulum with the cart at rest at "
               "s = 0 (checked per orbit), i.e. at the origin where the heading law is "
               "undefined.",
               "A Chung-Hauser-type Floquet argument gives orbital stability of periodic "
               "orbits; it says nothing about a homoclinic target or the full 3-D closed loop "
               "away from the ray (see floquet.homoclinic_limit)."],
        evidence=["simulated", "symbolic"] + (["counterexample"] if verdict == "fails" else []),
        correction={"kind": "restricted claim", "text": _say(
            "ch.restricted", e_target_mgl=target["e_target_mgl"], n_s=n_s)}
        if verdict == "holds-after-correction" else None)


# ------------------------------------------------------------------ homoclinic limit
def decide_homoclinic(study: fq.HomoclinicStudy, config: Config) -> ClaimResult:
    """Decide the homoclinic limit from the E_ref sweep's period slopes: ``holds`` if on both
    sides the fitted slope of ``T`` against ``ln(m g l/|E_ref|)`` is within :data:`SLOPE_TOL` of
    the elliptic-integral theory and the fit's relative residuals within :data:`RESIDUAL_TOL`,
    ``inconclusive`` if a side has fewer than two points, else ``fails``."""
    slopes = study.slopes
    enough = all("slope" in s_ for s_ in slopes.values())
    ok = enough and all(s_["relative_error"] <= SLOPE_TOL
                        and s_["max_relative_residual"] <= RESIDUAL_TOL for s_ in slopes.values())
    verdict = "holds" if ok else ("inconclusive" if not enough else "fails")
    found = [r for r in study.sweep if r.period is not None]
    maxdef = max((abs(r.orbit_check.get("period_defect", 0.0)) / r.elliptic_period
                  for r in found), default=float("nan"))
    parts = [_say("hom.fit", side=k, tol=SLOPE_TOL, **v) for k, v in slopes.items()
             if "slope" in v]
    parts += [_say("hom.no_fit", side=k, **v) for k, v in slopes.items() if "slope" not in v]
    fit_max = next(iter(slopes.values()))["fit_max_mgl"] if slopes else float("nan")
    return _record(
        "floquet.homoclinic_limit", config, "--e-ref 1e-4",
        {"slopes": slopes, "slope_tolerance": SLOPE_TOL, "residual_tolerance": RESIDUAL_TOL,
         "max_relative_period_defect": maxdef,
         "periods": [{"e_ref_mgl": r.e_ref_mgl, "period": r.period,
                      "elliptic_period": r.elliptic_period} for r in found
                     if r.law == "corrected" and r.model == "reduction"]},
        ("changes-a-conclusion", None if verdict != "fails" else {
            "relative_slope_errors": {k: v["relative_error"] for k, v in slopes.items()},
            "max_relative_residuals": {k: v["max_relative_residual"] for k, v in slopes.items()},
            "rule": "the ln(1/|E_ref|) divergence is what makes the target's period infinite "
                    "(no Floquet theory, no finite-time arrival); a slope off the theory "
                    "leaves those conclusions unconfirmed"}), verdict=verdict,
        summary=_say("hom", fit_max=fit_max, sides="; ".join(parts), maxdef=maxdef),
        notes=["Theory (closed form): T = 4 sqrt(l/g) K(k^2) (swinging), 2 sqrt(l/g) "
               "K(1/k^2)/k (rotating), k^2 = 1 + E_ref/(2 m g l); K(m) ~ ln(4/sqrt(1-m)) gives "
               "slopes 2 sqrt(l/g) and sqrt(l/g).",
               "Evidence: fit (slope and residuals of T against ln(m g l/|E_ref|)) and "
               "simulated (shooting periods at the stated tolerances, checked against the "
               "closed form)."],
        evidence=["fit", "simulated"])


# ------------------------------------------------------------------ registered checks
CLAIMS = (
    ("floquet.eq51_reduction", ("40", "47", "48", "49", "50"),
     "On every ray y = x tan psi with s > 0 (s the distance along the heading psi) and the "
     "heading converged (psi = psi_d, psidot = 0), the full closed loop (40) keeps the ray "
     "invariant (psi_ddot = 0), and its s_ddot and theta_ddot are those of the suite's 1-D "
     "reduced system, the one the Floquet study integrates (a prerequisite derived by the suite, "
     "not (51) as printed: that is judged in lyapunov.eq51).",
     lambda c, st: decide_eq51(reduction_study(c, st), c)),  # at n_check seeded ray states
    ("floquet.chung_hauser", ("51",),  # decided from the multiplier table alone
     "The stability of the 1-D system (51) follows by Floquet theory, as in Chung & Hauser (1995) "
     "[7].",
     lambda c, st: decide_chung_hauser(fq.OrbitStudy(fq.multiplier_table(c, st)), c)),
    ("floquet.homoclinic_limit", ("20", "51"),  # the corrected law's E_ref sweep
     "The paper's target E = 0 is a homoclinic orbit: the periods of the E_ref orbits diverge "
     "like ln(1/|E_ref|) as E_ref -> 0 (suite check; Floquet theory needs a finite period).",
     lambda c, st: decide_homoclinic(fq.homoclinic_study(c, st), c)),
)
"""Id, equations, statement and decide ``(config, [floquet] settings)`` of every claim."""

for _cid, _eqs, _stmt, _decide in CLAIMS:
    register(_cid, _eqs, _stmt, SECTION)(
        lambda s, d=_decide: d(s.config, FloquetSettings.from_config(s.config, s.quick)))

"""Report section "Stability claims" (``lyapunov``) and the text rendering of its claims.

The claim results come from :func:`analysis.claims.lyapunov.run_claims`; the
figures use the same (cached) study results: the Section 4 trajectories and the
sign slices through the worst counterexamples of the failing sign checks.
"""

from __future__ import annotations

import time

from analysis.claims.lyapunov import SECTION, run_claims
from analysis.claims.lyapunov.energy import format_state, study_context
from analysis.claims.registry import ClaimResult
from analysis.config import Config
from analysis.config.names import LAW_NAMES
from analysis.config.sections.lyapunov import LyapunovSettings
from analysis.studies.lyapunov import energy as est
from analysis.studies.lyapunov import heading as hst
from analysis.studies.lyapunov.context import STATE, box_of
from reports.section import FigureData, SectionResult, Table


# --------------------------------------------------------------------------- text
def _brief(w: dict) -> str:
    parts = []
    for k, v in w.items():
        if isinstance(v, dict):
            numeric = all(isinstance(x, (int, float)) for x in v.values())
            parts.append(f"{k}: {format_state(v) if numeric else _brief(v)}")
        elif isinstance(v, float):
            parts.append(f"{k}={v:.4g}")
        else:
            parts.append(f"{k}={v}")
    return "; ".join(parts)


def closing_note(results: list[ClaimResult]) -> str:
    """Each verdict, and the worst counterexample (or witness) of each failing claim."""
    lines = ["Closing note (verdicts; worst counterexample of each failing claim):"]
    for r in results:
        lines.append(f"  {r.id}: {r.verdict}")
        if r.verdict == "fails":
            w = r.numbers.get("counterexample") if r.numbers.get("max_vdot") is not None \
                else None
            if w:
                lines.append(f"      worst: {format_state(w)} (value "
                             f"{r.numbers['max_vdot']:.4g})")
            elif r.witness:
                lines.append(f"      witness: {_brief(r.witness)}")
    return "\n".join(lines)


def render_text(results: list[ClaimResult]) -> str:
    """The ``python -m analysis lyapunov`` text: each claim, then the closing note."""
    lines = []
    for r in results:
        lines.append(f"{r.id} [{', '.join(r.equations)}] law={r.law or 'any'}: {r.verdict}"
                     f" (evidence: {', '.join(r.evidence)}"
                     + (f"; severity: {r.severity}" if r.severity else "")
                     + (f"; correction: {r.correction['kind']}" if r.correction else "") + ")")
        lines.append(f"    {r.summary}")
        n = r.numbers
        if n.get("max_vdot") is not None:
            lines.append(f"    max_vdot={n['max_vdot']:.4g}  violation_fraction="
                         f"{n.get('violation_fraction', float('nan')):.4g}")
        if r.verdict == "fails" and n.get("counterexample"):
            lines.append(f"    counterexample: {format_state(n['counterexample'])}")
        lines.append(f"    reproduce: {r.reproduce}")
    lines.append("")
    lines.append(closing_note(results))
    return "\n".join(lines)


# --------------------------------------------------------------------------- report
STATE_UNITS = {"x": "m", "y": "m", "psi": "rad", "theta": "rad", "v": "m/s", "psid": "rad/s",
               "thetad": "rad/s"}
"""Units of the minimal state's coordinates."""
STATE_WORDS = {"psi": "heading psi", "psid": "yaw rate psidot", "thetad": "thetadot"}
"""How the text names a coordinate (``psid`` is the yaw rate psidot, never the desired
heading psi_d)."""
VALUE_UNITS = {"eq22": "J/s", "eq23": "J/s", "eq25": "J/s", "eq27": "W J",
               "eq29_lasalle": "W J", "eq30": "m/s^2", "eq38": "rad^2/s^3",
               "eq39": "rad^2/s^3", "eq51": "m/s^2"}
"""Unit of the closing note's value by statement (law-free id without ``lyapunov.``): an
energy-rate residual (J/s), V_E dot = E Edot (W J), an acceleration residual (m/s^2), the
rate of the unit-weight V_psi = 1/2 k_psi e_psi^2 + 1/2 e_psi'^2 (rad^2/s^3)."""


def _box_text(st_: LyapunovSettings) -> str:
    return ", ".join(f"{STATE_WORDS.get(n, n)} in [{a:.4g}, {b:.4g}] {STATE_UNITS.get(n, '')}"
                     .rstrip() for n, (a, b) in box_of(st_).as_dict().items())


def _state_text(d: dict) -> str:
    """A state with units (``psid`` written as the yaw rate psidot)."""
    return ", ".join(f"{STATE_WORDS.get(k, k).split()[-1]} = {v:.4g} {STATE_UNITS.get(k, '')}"
                     .rstrip() for k, v in d.items() if isinstance(v, (int, float)))


def _counts(results: list[ClaimResult]) -> str:
    c: dict[str, int] = {}
    for r in results:
        c[r.verdict] = c.get(r.verdict, 0) + 1
    return (f"{len(results)} records: " + ", ".join(f"{v} {k}" for k, v in sorted(c.items()))
            + ".")


def _statement_key(r: ClaimResult) -> str:
    """``lyapunov.printed.eq25`` -> ``eq25`` (the statement, whatever the law)."""
    key = r.id.removeprefix("lyapunov.")
    return key.removeprefix(f"{r.law}.") if r.law else key


def _tables(results: list[ClaimResult]) -> list[Table]:
    """The closing-note table (the claim records themselves are listed once, by the page)."""
    cx_rows = []
    for r in results:
        if r.verdict != "fails":
            continue
        n = r.numbers
        worst = n.get("counterexample") if n.get("max_vdot") is not None else None
        hpv = (r.high_precision or {}).get("value")
        cx_rows.append([r.id, r.law or "any",  # the full id links the claim record
                        "-" if n.get("max_vdot") is None else f"{n['max_vdot']:.4g}",
                        "-" if hpv is None else hpv[:20],
                        VALUE_UNITS.get(_statement_key(r), "-"),
                        "-" if n.get("violation_fraction") is None
                        else f"{n['violation_fraction']:.4g}",
                        _state_text(worst) if worst else _brief(r.witness or {})])
    return [Table("Closing note: worst counterexample of each failing claim",
                  ["claim", "law", "max value", "50-digit value", "unit of the values",
                   "violation fraction", "worst state / witness"], cx_rows,
                  note="The value is the quantity the claim bounds or equates (a rate that "
                       "should be <= 0, or a residual that should be 0) at the worst sampled "
                       "state; the 50-digit value is its re-evaluation from the exact "
                       "expression there. Violation fraction: of the Sobol samples.")]


def _trajectory_figure(config: Config, quick: bool) -> FigureData:
    traj = {law: est.trajectory(study_context(config, law, quick)) for law in LAW_NAMES}
    return FigureData(
        "lyapunov_trajectory", "lyapunov.trajectory",
        "V_E, V_psi (unit weight) and their AD derivatives (lines) with central differences of "
        "V(x(t)) (dots) along the Section 4 run, printed and corrected law",
        {"runs": [{"law": law, "t": tr.t,
                   "series": {k: {"V": tr.series[k].V, "Vdot_ad": tr.series[k].Vdot_ad,
                                  "Vdot_fd": tr.series[k].Vdot_fd, "t_fd": tr.series[k].t_fd}
                              for k in ("V_E", "Vunit")}}
                  for law, tr in traj.items() if tr is not None]})


def _sign_figures(config: Config, quick: bool) -> list[FigureData]:
    maps = [("printed", "eq27_sign", est.eq27_sign, "VE_dot", True,
             "V_E dot, law (30) (k_p = k_v = 0)"),
            ("printed", "Vunit", hst.vunit_sign, "Vunit_dot", False,
             "V_psi dot (unit weight), law (40)+(38)"),
            ("corrected", "V36", hst.v36_sign, "V36_dot", False,
             "d/dt V_psi (36), corrected law")]
    figures = []
    for law, key, check, qname, swing, label in maps:
        ctx = study_context(config, law, quick)
        sl = est.sign_slice(ctx, check(ctx), qname, swing=swing)
        if sl is None:
            continue
        i, j = sl.i, sl.j
        d = dict(sl.grid)
        d["tolerance"] = ctx.st.tolerance
        if not swing and {STATE[i], STATE[j]} == {"x", "y"}:
            d["excluded_radius"] = ctx.st.min_radius
        d.update({"title": f"{label}: sign on the slice ({STATE[i]}, {STATE[j]}) through the "
                           f"worst counterexample", "law": law,
                  "counterexample": sl.check.counterexample, "max_vdot": sl.check.max_vdot})
        figures.append(FigureData(
            f"lyapunov_sign_{law}_{key}", "lyapunov.sign_map",
            f"Sign of {label} on the 2-D slice ({STATE[i]}, {STATE[j]}) through the worst "
            f"counterexample (marked); other coordinates fixed at the counterexample", d))
    return figures


def report_section(config: Config, quick: bool = False) -> SectionResult:
    """The report's "Stability claims" section (both laws).

    Parameters
    ----------
    config : Config
    quick : bool
        Quick presets of the ``[lyapunov]`` settings.

    Returns
    -------
    SectionResult
        Every ``lyapunov.*`` claim for both laws, the counterexample table,
        the trajectory figure and the sign maps of the failing sign checks.
    """
    t0 = time.perf_counter()
    results = run_claims(config, LAW_NAMES, quick=quick)
    st_ = LyapunovSettings.from_config(config, quick)
    figures = [_trajectory_figure(config, quick), *_sign_figures(config, quick)]
    intro = [
        "Every stability statement of Sections 3 and 5 is checked for the printed control law "
        "and for the corrected law (analysis/control/laws.py), both on the derived model. "
        "Derivatives of E, V_E and V_psi are computed by automatic differentiation along the "
        "closed-loop vector field (CasADi jtimes); printed closed forms are compared with "
        "them.",
        f"Sign claims are decided on the box {_box_text(st_)} by {st_.n_samples} "
        f"scrambled Sobol samples (seed {st_.seed}) and local maximisation from the "
        f"{st_.local_starts} worst samples (L-BFGS-B / SLSQP with the CasADi gradient); "
        f"'holds' means 'holds on the sampled box' with no sample above the tolerance "
        f"{st_.tolerance:g}, never a proof. Claims about the heading exclude the disc "
        f"x^2 + y^2 < {st_.min_radius:g}^2 m^2 around the singular origin of the desired "
        f"heading psi_d = atan2(y, x). Evidence 'symbolic': an exact identity (proved); "
        f"'sampled': held at every sample (never a proof). A statement about a law has one "
        f"record per law.",
        "LaSalle sets: starts projected onto the set are integrated (DOP853) until |s| reaches "
        "the band (a terminal integrator event); equilibria are bounded least-squares roots of "
        "the vector field from Sobol seeds.",
        "Identities (the chain rule (21), the derivation of (23), the closed-form rates (25) "
        "and (27) of the corrected law, the forward acceleration of (30), the heading "
        "derivatives (32)-(35), (37) and the heading Lyapunov rate of the corrected torque) "
        "are proved exactly with sympy (trig of theta and psi as symbols, one fraction, "
        "remainder modulo s^2 + c^2 - 1; no heuristic simplify). Every counterexample state "
        "of a failing check is re-evaluated in 50 digits from the exact expression; the fail "
        "stands only if its sign survives.",
        "Closing note: " + _counts(results) + " The table below lists the worst counterexample "
        "(or witness) of every failing claim.",
    ]
    data = {"settings": {"box": box_of(st_).as_dict(), "n_samples": st_.n_samples,
                         "seed": st_.seed, "tolerance": st_.tolerance,
                         "min_radius": st_.min_radius},
            "closing_note": closing_note(results)}
    sec = SectionResult(SECTION, "Stability claims", 30, intro, results,
                        _tables(results), figures, data)
    sec.seconds = time.perf_counter() - t0
    return sec

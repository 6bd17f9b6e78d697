"""Report section ``roa``: the region of attraction of the catch and the hybrid controller.

The section, the ``roa`` command's text/JSON renderers and the text of
``simulate --law hybrid``.  Numbers come from :mod:`analysis.studies.roa`, verdicts from
:mod:`analysis.claims.roa`.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import numpy as np

from analysis.claims.roa import decide
from analysis.config import Config
from analysis.config.io import progress
from analysis.config.names import CONTROLLABLE_COORDS
from analysis.config.sections.hybrid import HybridSettings
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.roa import ROASettings
from analysis.control import laws
from analysis.control.lqr import cached_design
from analysis.numerics.sos import SCS_TOL_FACTOR
from analysis.simulation.hybrid import HybridResult
from analysis.studies.lqr import uncontrollable_direction
from analysis.studies.roa import (
    HybridRun,
    ROAAnalysis,
    SubsystemROA,
    analyse,
    ordered,
    ratios,
    resolve_levels,
    section4_runs,
)
from analysis.studies.roa.loop import CONVERGED_FRACTION
from analysis.studies.roa.slices import REFINE, WINDOW_FACTOR
from analysis.studies.roa.sos import Certificate
from reports.section import FigureData, SectionResult, Table

SECTION_KEY = "roa"
SECTION_TITLE = "Region of attraction of the catch"
SECTION_ORDER = 45


def compute(config: Config, quick: bool = False) -> tuple[ROAAnalysis, list[HybridRun]]:
    """The ROA study and the Section 4 hybrid runs (quick presets of ``quick``)."""
    rst = ROASettings.from_config(config, quick)
    hst = HybridSettings.from_config(config, quick)
    an = analyse(config, rst)
    progress("[roa] hybrid runs from the Section 4 start ...")
    runs = section4_runs(config, hst, resolve_levels(config, hst, rst))
    return an, runs


def _hybrid_json(runs: list[HybridRun]) -> dict[str, Any]:
    return {"levels": asdict(runs[0].result.levels), "runs": {r.label: r.outcome for r in runs}}


def document(config: Config, an: ROAAnalysis, runs: list[HybridRun]) -> dict[str, Any]:
    """The ``roa`` JSON document: the ROA study, the hybrid runs and the closing note."""
    data = to_json(an)
    data["hybrid"] = _hybrid_json(runs)
    data["closing_note"] = closing_note(config, data, runs)["text"]
    return data


def level_text(c: Certificate | None) -> str:
    """The certified level in words: the number, or "no certificate" and why (never 0)."""
    if c is None:
        return "not attempted"
    return f"{c.rho:.5g}" if c.certified else "no certificate"


def covers(c: Certificate) -> str:
    """Exactly what the SOS certificate ``c`` states, in words (or why there is none)."""
    name = "V_f" if c.subsystem == "forward" else "V"
    if not c.certified:
        return (f"No SOS certificate of a level of {name} ({c.subsystem}): Clarabel accepted "
                f"rho = {c.rho_numerical:.6g} within its tolerances (Gram PSD to "
                f"{c.psd_tol:g}, residual <= {c.residual_tol:g}), but {c.reason}. A numerical "
                f"solve is not a proof; the size of this set rests on sampling and simulation.")
    v = c.level.verification
    if c.subsystem == "forward":
        where = ("Every state of the planar cart-pendulum with heading at its reference and "
                 "psid = 0 (an invariant manifold of the closed loop; the sideways offset is "
                 "then constant) with cos theta >= 0 and V_f = z_f^T P_f z_f <= "
                 f"{c.rho:.6g}, z_f = (p, sin theta, v, thetad),")
    else:
        where = ("Every state of the six controllable coordinates (the yaw loop and the bob's "
                 "coupling through the yaw rate included) with cos theta >= 0 and "
                 f"V = z_c^T P z_c <= {c.rho:.6g}, z_c = (p, e_psi, sin theta, v, psid, thetad),")
    progs = ("" if len(c.programs) < 2 else
             " pdot = v cos(e_psi) is affine in cos(e_psi), bounded by 1 - e_psi^2/2 <= "
             "cos(e_psi) <= 1: one program at each end, both certified at the level.")
    return (
        f"{where} stays in that set and has Vdot <= -{c.margin:g} |z_hat|^2 / det_hat < 0 "
        f"(z_hat: the coordinates scaled to the set), so it converges to the upright "
        f"equilibrium. Exact trig: S = sin theta, U = 1 - cos theta with S^2 - 2U + U^2 = 0 "
        f"and 1 - U >= 0; dynamics multiplied by det_hat = {c.det_hat} > 0; the level stays "
        f"below {c.rho_cap:.6g}, where the set would reach |sin theta| = 1.{progs} Rigorous "
        f"check: {v.method}; the identity holds exactly at the rational level {v.rho_exact} "
        f"x {c.rho_cap:.6g} for the polynomial data with exact rational coefficients "
        f"(double-precision parameters, K and P); smallest pivot {v.min_pivot:.3g}, "
        f"smallest relative eigenvalue {v.min_eigenvalue:.3g}, projection correction "
        f"{v.correction:.2e}. SCS cross-solve ({SCS_TOL_FACTOR:g}x looser tolerances) "
        f"reported, not a veto.{_source_text(c)}")


def _source_text(c: Certificate) -> str:
    stored = [lv.stored for lv in c.levels if getattr(lv, "stored", "")]
    if not stored:
        return " Found by the level search in this run."
    return (f" Taken from the stored certificate{'s' if len(stored) > 1 else ''} "
            f"{', '.join(stored)} (package data), verified exactly against this problem on "
            f"load with no solver; the level search ran only where none matched.")


def _sub_json(r: SubsystemROA) -> dict[str, Any]:
    out: dict[str, Any] = {
        "coordinates": list(r.sub.coords), "P": r.sub.P,
        "linear_max_real": r.linear_max_real,
        "linear_certificate": r.linear_certificate.__dict__ if r.linear_certificate else None,
        "certificate_error": r.certificate_error or None,
        "rho_sampled": r.sampled.rho, "rho_simulated": r.simulated.rho,
        "sampling": r.sampled.__dict__, "simulation": r.simulated.__dict__,
        "boundary_checks": r.boundary_checks,
        "confusion": [c.__dict__ for c in r.confusion],
    }
    if r.certificate is not None:
        c = r.certificate
        out["rho_certified"] = c.rho if c.certified else None
        out["certificate"] = {
            "certified": c.certified, "rho": c.rho if c.certified else None,
            "status": "certified" if c.certified else f"no certificate: {c.reason}",
            "rho_numerical": c.rho_numerical, "rho_cap": c.rho_cap,
            "covers": covers(c), "model_error": c.model_error, "margin": c.margin,
            "sos_degree": 2 * c.degree, "multiplier_degree": 2 * c.multiplier_degree,
            "seconds": c.seconds,
            "programs": [_program_json(c, name, lev)
                         for name, lev in zip(c.programs, c.levels, strict=True)],
        }
    return out


def _ver_json(ver) -> dict[str, Any]:
    """A rigorous check's record without its block values (they live in the stored
    certificate files, :mod:`analysis.numerics.sos_store`)."""
    return {k: v for k, v in ver.__dict__.items() if k != "values"}


def _program_json(c: Certificate, name: str, lev) -> dict[str, Any]:
    ver = lev.verification
    return {
        "program": name, "certified": lev.certified,
        "rho": lev.rho * c.rho_cap if lev.certified else None,
        "rho_numerical": lev.rho_numerical * c.rho_cap,
        "rigorous_check": _ver_json(ver) if ver is not None else None,
        "rigorous_attempts": [_ver_json(a) for a in lev.attempts],
        "stored_certificate": getattr(lev, "stored", "") or None,
        "source": ("stored certificate, verified exactly on load (no solver)"
                   if getattr(lev, "stored", "") else "searched"),
        "n_monomials": lev.n_monomials, "gram_sizes": lev.gram_sizes,
        "primary": lev.primary.__dict__ if lev.primary else None,
        "cross_check": (lev.cross.__dict__ | {"role": "reported, not a veto"})
        if lev.cross else None,
        "rejected_above": lev.rho_upper * c.rho_cap,
        "bisection": [{"rho": h.rho * c.rho_cap, "accepted": h.accepted,
                       "status": h.status, "seconds": h.seconds} for h in lev.history],
        "seconds": lev.seconds}


def to_json(an: ROAAnalysis) -> dict[str, Any]:
    """The ``roa`` JSON document of the ROA study (without the hybrid runs)."""
    fw = an.forward
    return {
        "settings": an.settings.__dict__,
        "K": an.design.K, "K_coordinates": list(CONTROLLABLE_COORDS),
        "rho_certified": (fw.certificate.rho if fw.certificate and fw.certificate.certified
                          else None),
        "certificate": ("certified" if fw.certificate and fw.certificate.certified else
                        "no certificate: " + (fw.certificate.reason if fw.certificate else
                                              fw.certificate_error or "not computed")),
        "rho_sampled": fw.sampled.rho, "rho_simulated": fw.simulated.rho,
        "ordered": ordered(fw), "ratios": ratios(fw),
        "coupled_rho_certified": (an.coupled.certificate.rho if an.coupled.certificate
                                  and an.coupled.certificate.certified else None),
        "forward": _sub_json(fw) | {"ratios": ratios(fw)},
        "coupled": _sub_json(an.coupled) | {"ratios": ratios(an.coupled)},
        "heading_loop_isolated": HEADING_ISOLATED_TEXT,
        "slices": [sl.summary() for sl in an.slices],
        "robustness": {k: r.to_json() for k, r in an.robustness.items()},
        "seconds": an.seconds,
    }


def _frac(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}"


def slices_table(an: ROAAnalysis) -> Table:
    """Certified fraction on each slice: of the sampled level and of the simulated basin."""
    rows = []
    for sl in an.slices:
        sm = sl.summary()
        rows.append([sm["subsystem"], f"({sm['coords'][0]}, {sm['coords'][1]})",
                     "no certificate" if sm["rho_certified"] is None
                     else f"{sm['rho_certified']:.4g}", f"{sm['rho_sampled']:.4g}",
                     _frac(sm["level_fraction"]), _frac(sm["area_fraction_sampled"]),
                     _frac(sm["area_fraction_basin"]) + (" (basin reaches the window)"
                                                         if sm["basin_at_window_edge"] else ""),
                     f"{sm['n_certified_grid'] + sm['n_boundary'] - sm['certified_diverged']}/"
                     f"{sm['n_certified_grid'] + sm['n_boundary']}",
                     "yes" if sm["certified_in_true"] else "NO"])
    g = an.settings.slice_grid
    full = [f"{sl.subsystem} ({sl.coords[0]}, {sl.coords[1]})" for sl in an.slices
            if sl.converged.all()]
    return Table(
        "Certified set against the sampled set and the simulated basin on slices",
        ["subsystem", "slice (others 0)", "rho_certified", "rho_sampled",
         "certified / sampled level", "certified / sampled area", "certified / basin area",
         "certified states converged (grid + boundary)", "certified inside sampled"], rows,
        note=f"{g} x {g} grid per slice, every grid state simulated under the catch (batch "
             f"simulator, converged: V(T) <= {CONVERGED_FRACTION:g} V(0)), and {4 * g} starts "
             f"on the slice of the certified set's boundary; set areas on a {REFINE}x finer "
             f"grid; the sampled set is "
             f"{{V <= rho_sampled}} of the same V (where Vdot < 0 holds up to the sampled level,"
             f" not the basin); window: {WINDOW_FACTOR:g} x the half-widths of the sampled set "
             "on the slice (|theta| <= pi). Where the basin reaches the window's edge its area "
             "is the window's part only, so the basin-area fraction is an upper bound."
             + (f" Every simulated grid state converged on {', '.join(full)}: there the basin "
                "fills the window." if full else ""))


def slices_text(an: ROAAnalysis) -> str:
    """The certified fractions in words (level and slice areas)."""
    if not an.slices:
        return "Slices: no sampled level, no slices drawn."
    parts = []
    for sl in an.slices:
        sm = sl.summary()
        if sm["rho_certified"] is None:
            parts.append(f"{sm['subsystem']} ({sm['coords'][0]}, {sm['coords'][1]}): no "
                         "certificate")
            continue
        parts.append(f"{sm['subsystem']} ({sm['coords'][0]}, {sm['coords'][1]}): level "
                     f"{sm['level_fraction']:.3f}, area {_frac(sm['area_fraction_sampled'])} of "
                     f"the sampled set and {_frac(sm['area_fraction_basin'])} of the simulated "
                     f"basin" + (" (within the window)" if sm["basin_at_window_edge"] else "")
                     + (", every simulated certified state converged"
                        if sm["certified_in_basin"]
                        else f", {sm['certified_diverged']} simulated certified states did NOT "
                             "converge"))
    return "Certified fraction (certified / sampled true level of the same V; slice areas): " \
        + "; ".join(parts) + "."


def robustness_text(an: ROAAnalysis) -> str:
    """One sentence: how far the nominal certificates survive parameter error (sampled)."""
    if not an.robustness:
        return ("Parameter error: no certified level, so no nominal certificate was sampled "
                "on perturbed plants.")
    parts = []
    for name, r in an.robustness.items():
        fv = r.first_violation()
        parts.append(f"the {name} certificate (level {r.rho:.4g}) shows no violation up to "
                     f"+-{100 * r.largest_clean:g} %"
                     + ("" if fv is None else
                        f", first violation on {fv.label} at V = {fv.witness['V']:.3g}"))
    r0 = next(iter(an.robustness.values()))
    return (f"Parameter error (nominal gain, V and level; M, m, J, l scaled one at a time and "
            f"at the 16 corners of each box; {r0.n_samples} seeded samples of the certified "
            f"set per plant, half on its boundary; sampled evidence, never a proof): "
            + "; ".join(parts) + ".")


def robustness_table(an: ROAAnalysis) -> Table:
    """Per subsystem and box: violating plants and samples, the largest ``Vdot / V``."""
    rows = [[name, "nominal" if t["scaling"] == 0 else f"+-{100 * t['scaling']:g} %",
             t["n_sets"], t["one_at_a_time_violating"], t["corners_violating"],
             t["violations"], f"{t['max_vdot_over_v']:.3g}"]
            for name, r in an.robustness.items() for t in r.table()]
    return Table("Nominal certificates under parameter error (sampled)",
                 ["subsystem", "box", "plants", "one-at-a-time violating",
                  "corners violating", "violating samples", "max Vdot / V"], rows,
                 note="A violation is a sample of the nominal certified set with Vdot >= 0 "
                      "on the perturbed plant (the law's yaw compensation at the nominal "
                      "parameters). Reproduce: python -m analysis roa --json (record "
                      "roa.catch_robustness).")


HEADING_ISOLATED_TEXT = (
    "Heading loop in isolation (forward coordinates at the equilibrium, theta = 0): the "
    "derived yaw equation (J + m l^2 sin^2 theta) psidd = tau - m l^2 psid thetad sin(2 theta) "
    "- m l psid v sin(theta) reduces to J psidd = tau, and with theta = thetad = 0, v = 0 the "
    "forward block stays at rest (tau does not enter it), so the heading loop alone is linear "
    "and its region of attraction is the whole (e_psi, psid) plane. The coupling is what "
    "limits the coupled level, certified, sampled and simulated on the 6-state loop. The catch "
    "law compensates the yaw equation's inertia and Coriolis terms (psidd = -K[1] z_c / J).")


def to_text(an: ROAAnalysis) -> str:
    """The ``roa`` command's text output of the ROA study."""
    lines = []
    for r in (an.forward, an.coupled):
        lines.append(f"[{r.sub.name}] coordinates {r.sub.coords}")
        if r.certificate is not None:
            c = r.certificate
            if c.certified:
                v = c.level.verification
                lines.append(f"  rho_certified = {c.rho:.6g}  (rigorous: {v.method}; smallest "
                             f"pivot {v.min_pivot:.3g}; cap {c.rho_cap:.4g}; model error "
                             f"{c.model_error:.1e})")
            else:
                lines.append(f"  rho_certified: no certificate ({c.reason}; Clarabel "
                             f"accepted {c.rho_numerical:.6g} within tolerances, not a proof)")
        elif r.certificate_error:
            lines.append(f"  rho_certified: no certificate ({r.certificate_error})")
        lin_ok = bool(r.linear_certificate and r.linear_certificate.ok)
        lines.append(f"  linearisation at z = 0: max Re {r.linear_max_real:.4g}, "
                     f"exact Lyapunov check {'passed' if lin_ok else 'failed'}")
        lines.append(f"  rho_sampled   = {r.sampled.rho:.6g}  ({r.sampled.n_samples} samples, "
                     f"{r.sampled.n_violations} with Vdot >= 0)")
        lines.append(f"  rho_simulated = {r.simulated.rho:.6g}  (all {r.simulated.n_starts} "
                     f"boundary starts converge; first failing level {r.simulated.rho_fail:.6g})")
        for k, v in ratios(r).items():
            lines.append(f"  {k} = {v:.4f}")
        for b in r.boundary_checks:
            lines.append(f"  boundary of {b['set']} set (rho {b['rho']:.4g}): {b['converged']}/"
                         f"{b['n']} converge")
        for c in r.confusion:
            lines.append(f"  confusion [{c.label} rho {c.rho:.4g}]: inside conv "
                         f"{c.inside_converged}, inside div {c.inside_diverged}, outside conv "
                         f"{c.outside_converged}, outside div {c.outside_diverged}")
    lines.append("ordered rho_certified <= rho_sampled <= rho_simulated: "
                 f"forward {ordered(an.forward)}, coupled {ordered(an.coupled)}")
    lines.append(slices_text(an))
    lines.append(robustness_text(an))
    return "\n".join(lines)


def report_section(config: Config, quick: bool = False) -> SectionResult:
    """The report section ``roa``: the ROA of the catch and the hybrid Section 4 runs."""
    an, runs = compute(config, quick)
    claims = decide(an, runs, config)
    fw, cp_ = an.forward, an.coupled
    intro = [
        "Catch law: u = -K z_c with z_c = (p, e_psi, s(theta), v, psid, thetad), s(theta) = "
        "sin theta on cos theta >= 0 (continued monotonically beyond), K the LQR gain, and a "
        "yaw torque that compensates the yaw equation's inertia and Coriolis terms; it has "
        "the LQR's linearisation and is the law the hybrid uses. Lyapunov function "
        "V = z_c^T P z_c with P from the LQR's Riccati equation, on the nonlinear derived "
        "plant. Forward subsystem: z_f = (p, theta, v, thetad) with the heading at its "
        "reference and psid = 0 (invariant). Coupled: all of z = (p, e_psi, theta, v, psid, "
        "thetad).",
        "rho_sampled: the smallest V at which a seeded uniform sample of the ellipsoid shows "
        "Vdot >= 0, refined by bisection along the rays of the worst samples. rho_certified: "
        "a sum-of-squares certificate (cvxpy, Clarabel; tolerance checks steer the bisection), "
        "accepted only if the solution passes a rigorous check in exact rational arithmetic "
        "(rounding, exact projection onto the coefficient identity, exact LDL^T); SCS "
        "cross-solve reported, not a veto; otherwise 'no certificate'. rho_simulated: the "
        "largest level at which every seeded start on {V = rho} converges in simulation "
        "(bisection).",
        *[covers(r.certificate) for r in (fw, cp_) if r.certificate],
        HEADING_ISOLATED_TEXT,
        slices_text(an),
        robustness_text(an),
    ]
    rows = []
    for r in (fw, cp_):
        c = r.certificate
        rows.append([r.sub.name, level_text(c),
                     f"{r.sampled.rho:.5g}", f"{r.simulated.rho:.5g}",
                     ", ".join(f"{k} {v:.3f}" for k, v in ratios(r).items()),
                     "yes" if (ordered(r) if c and c.certified
                               else r.sampled.rho <= r.simulated.rho) else "NO"])
    tables = [
        Table("Levels of V: certified <= sampled <= simulated",
              ["subsystem", "rho_certified", "rho_sampled", "rho_simulated", "ratios",
               "ordered"], rows,
              note=f"{fw.sampled.n_samples} samples (seed {an.settings.seed}); "
                   f"{fw.simulated.n_starts} starts per simulated level; converged means "
                   f"V(T) <= {CONVERGED_FRACTION:g} V(0) at T = {an.settings.t_sim:g} s."),
        Table("Boundary starts (seeded) in simulation",
              ["subsystem", "set", "rho", "converged / n", "worst V(T)/V(0)"],
              [[r.sub.name, b["set"], f"{b['rho']:.4g}", f"{b['converged']}/{b['n']}",
                f"{b['worst_ratio_VT_V0']:.2e}"] for r in (fw, cp_) for b in r.boundary_checks]),
        Table("Confusion table: set membership vs simulated convergence (uniform starts)",
              ["subsystem", "set", "rho", "inside & converged", "inside & diverged",
               "outside & converged", "outside & diverged"],
              [[r.sub.name, c.label, f"{c.rho:.4g}", c.inside_converged, c.inside_diverged,
                c.outside_converged, c.outside_diverged] for r in (fw, cp_)
               for c in r.confusion]),
    ]
    for r in (fw, cp_):
        cert = r.certificate
        if cert is None:
            continue
        rows2 = []
        for name, lev in zip(cert.programs, cert.levels, strict=True):
            for chk in (lev.primary, lev.cross):
                if chk is not None:
                    rows2.append([name, chk.solver, f"{chk.rho * cert.rho_cap:.5g}", chk.status,
                                  chk.accepted, f"{min(chk.min_eigenvalues):.2e}"
                                  if chk.min_eigenvalues else "nan", f"{chk.residual:.2e}",
                                  f"{chk.seconds:.2f}"])
        lev = cert.level
        tables.append(Table(
            f"SOS certificate ({r.sub.name}): solves and checks",
            ["program", "solver", "rho", "status", "accepted", "min Gram eigenvalue",
             "residual", "seconds"], rows2,
            note=f"degree {2 * cert.degree} SOS, {lev.n_monomials} monomials, Gram sizes "
                 f"{lev.gram_sizes}; {sum(len(lv.history) for lv in cert.levels)} level-search "
                 f"solves, {cert.seconds:.1f} s in all;{_source_text(cert)} Polynomial model "
                 f"vs CasADi relative error {cert.model_error:.1e}. Rigorous checks: "
                 + "; ".join(f"{name}, rho {a.rho * cert.rho_cap:.4g}: "
                             + ("passed" if a.ok else f"failed ({a.reason})")
                             for name, lv in zip(cert.programs, cert.levels, strict=True)
                             for a in lv.attempts) + "."))
    tables += [slices_table(an), robustness_table(an)]
    figs = [FigureData("roa_slice", "roa_slice",
                       "Slice p = v = 0 of the forward subsystem in (theta, thetadot): level "
                       "sets rho_certified, rho_sampled, rho_simulated of V, the region "
                       "Vdot >= 0 (shaded) and simulated trajectories from the boundary of "
                       "the simulated level (solid) and just outside it (dashed).",
                       an.figure)]
    if an.slices:
        figs.append(FigureData(
            "roa_certified_slices", "roa_certified_slices",
            "The certified set {V <= rho_certified} (green) against the sampled set "
            "{V <= rho_sampled} of the same V (orange, dashed) and the simulated basin "
            "(blue: the catch converges from the grid state) on slices through "
            "(theta, thetadot) and (e_psi, psidot), the other coordinates 0; Vdot >= 0 "
            "hatched. " + slices_text(an),
            {"slices": [sl.figure() for sl in an.slices]}))
    data = to_json(an)
    _hybrid_part(config, runs, intro, tables, figs, data)
    return SectionResult(SECTION_KEY, SECTION_TITLE, SECTION_ORDER, intro, claims, tables,
                         figs, data)


def _hybrid_part(config: Config, runs: list[HybridRun], intro: list[str], tables: list[Table],
                 figs: list[FigureData], data: dict[str, Any]) -> None:
    """The hybrid controller from the Section 4 start (appended to the roa section)."""
    lv = runs[0].result.levels
    intro.append(
        "Hybrid controller: swing-up until the heading-free catch value V_c(x) = V(x; psi) "
        f"falls through rho_in = {lv.rho_in:.4g} (solve_ivp event, terminal, direction -1), "
        "then the LQR with psi_ref frozen at the heading of the switch, back to swing-up if "
        f"V(x; psi_ref) rises through rho_out = {lv.rho_out:.4g} (hysteresis); the "
        f"integration restarts at every switch. Levels: {lv.source}. Wheel torques from the "
        "derived inverse input map with the [wheels] geometry (the paper gives none).")
    rows = []
    for r in runs:
        o = r.outcome
        rows.append([r.label, o["status"], f"{o['t_end']:.4g}",
                     "-" if o["switch_time"] is None else f"{o['switch_time']:.5g}",
                     o["n_switches"], f"{o['final_theta_wrapped']:.3g}",
                     f"{o['final_distance_to_origin']:.3g}", f"{o['sideways_offset']:.3g}",
                     f"{o['final_heading']:.4g}", f"{o['peak_F']['abs']:.4g}",
                     f"{o['peak_tau']['abs']:.4g}", f"{o['peak_tau_l']['abs']:.4g}",
                     f"{o['peak_tau_r']['abs']:.4g}",
                     "yes" if o["ends_upright_at_origin"] else "NO"])
    w = runs[0].result.wheels
    tables.append(Table(
        "Hybrid controller from the Section 4 start",
        ["run", "status", "t_end [s]", "switch time [s]", "switches", "final theta [rad]",
         "final distance [m]", "sideways offset [m]", "final heading [rad]", "peak |F| [N]",
         "peak |tau| [N m]", "peak |tau_l| [N m]", "peak |tau_r| [N m]",
         "upright at the origin"], rows,
        note=f"DOP853 rtol = {runs[0].result.rtol:g}, atol = {runs[0].result.atol:g}; bounds "
             f"and tolerances of [simulate]; wheels d = {w['d']:g} m, R = {w['R']:g} m; "
             f"sideways offset measured from the line through the catch heading."))
    figs.append(FigureData(
        "hybrid_section4", "hybrid_runs",
        "Hybrid controller from the Section 4 start: wrapped pendulum angle, distance to the "
        "origin and the catch value V (log scale, with rho_in and rho_out) against time; "
        "vertical lines mark the switches.",
        {"runs": [{"label": r.label} | series(r.result) for r in runs]}))
    data["hybrid"] = _hybrid_json(runs)
    note = closing_note(config, data, runs)
    tables.append(Table("Closing note: the catch phase", ["item", "value"], note["rows"]))
    data["closing_note"] = note["text"]


def closing_note(config: Config, data: dict[str, Any], runs: list[HybridRun]
                 ) -> dict[str, Any]:
    """K, eigenvalues, the uncontrollable direction, the three levels and the hybrid outcome."""
    lst = LQRSettings.from_config(config)
    dsg = cached_design(config.params, lst)
    u = uncontrollable_direction(config.params, lst.heading)

    def fmt(a) -> str:
        scale = max(1e-300, float(np.max(np.abs(a))))
        return "[" + ", ".join(f"{(v if abs(v) > 1e-12 * scale else 0.0):.4g}" for v in a) + "]"

    ev = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" if abs(z.imag) > 1e-9 else f"{z.real:.4g}"
                   for z in dsg.eigenvalues)
    ratio_text = ", ".join(f"{k} = {v:.3f}" for k, v in data["ratios"].items())
    hy = "; ".join(
        f"{r.label}: {r.outcome['status']}"
        + ("" if r.outcome["switch_time"] is None
           else f", caught at {r.outcome['switch_time']:.4g} s")
        + (", upright at the origin (sideways offset "
           f"{r.outcome['sideways_offset']:.2g} m, heading {r.outcome['final_heading']:.3g} "
           f"rad, peak |tau_l|, |tau_r| = {r.outcome['peak_tau_l']['abs']:.3g}, "
           f"{r.outcome['peak_tau_r']['abs']:.3g} N m)"
           if r.outcome["ends_upright_at_origin"]
           else f" at t = {r.outcome['t_end']:.4g} s, not upright at the origin")
        for r in runs)
    cpl = data.get("coupled", {})
    rows = [
        ["K (F row) on (p, e_psi, theta, v, psid, thetad)", fmt(dsg.K[0])],
        ["K (tau row)", fmt(dsg.K[1])],
        ["closed-loop eigenvalues", ev],
        ["uncontrollable direction (x, y, psi, theta, v, psid, thetad)",
         f"{fmt(u)} = sideways (-sin psi0, cos psi0) at psi0 = {lst.heading:g} rad"],
        ["K acts on z_c = (p, e_psi, sin theta, v, psid, thetad)",
         "yaw torque compensates the yaw inertia and Coriolis terms (the certified catch law)"],
        ["rho_certified <= rho_sampled <= rho_simulated (forward)",
         (f"{data['rho_certified']:.4g}" if data["rho_certified"] is not None
          else "no certificate") + f" <= {data['rho_sampled']:.4g} <= "
         f"{data['rho_simulated']:.4g} (ordered: {data['ordered']}"
         + (f"; {ratio_text})" if ratio_text else ")")],
        ["rho_certified <= rho_sampled <= rho_simulated (coupled)",
         (f"{cpl['rho_certified']:.4g}" if cpl.get("rho_certified") is not None
          else "no certificate") + f" <= {cpl['rho_sampled']:.4g} <= "
         f"{cpl['rho_simulated']:.4g} ("
         + ", ".join(f"{k} {v:.3f}" for k, v in cpl.get("ratios", {}).items()) + ")"],
        ["certified fraction (certified / sampled level; certified / simulated-basin area "
         "on the slices)", "; ".join(
             f"{x['subsystem']} ({x['coords'][0]}, {x['coords'][1]}): "
             f"{_frac(x['level_fraction'])}, {_frac(x['area_fraction_basin'])}"
             for x in data.get("slices", [])) or "no slices"],
        ["switch levels", f"rho_in {runs[0].result.levels.rho_in:.4g}, rho_out "
         f"{runs[0].result.levels.rho_out:.4g} ({runs[0].result.levels.source})"],
        ["hybrid from the Section 4 start", hy],
    ]
    text = "Closing note (catch phase): " + "; ".join(f"{a}: {b}" for a, b in rows)
    return {"rows": rows, "text": text}


def series(r: HybridResult, n: int = 600) -> dict[str, Any]:
    """Decimated time series of a hybrid run for the report figure."""
    idx = np.unique(np.linspace(0, len(r.t) - 1, min(n, len(r.t))).astype(int))
    return {"t": r.t[idx].tolist(), "theta": laws.wrap_angle(r.x_min[idx, 3]).tolist(),
            "distance": np.hypot(r.x_min[idx, 0], r.x_min[idx, 1]).tolist(),
            "V": r.V[idx].tolist(), "mode": r.mode[idx].tolist(),
            "switches": [{"t": e.t, "kind": e.kind} for e in r.switches],
            "status": r.status, "rho_in": r.levels.rho_in, "rho_out": r.levels.rho_out}


def hybrid_text(out: dict[str, Any]) -> str:
    """Text of ``simulate --law hybrid`` from a run's :meth:`HybridResult.outcome`."""
    fs = out["final_state"]
    lines = [
        f"hybrid: {out['swing_law']} swing-up -> LQR catch when V_c <= rho_in = "
        f"{out['rho_in']:.5g} (release when V > rho_out = {out['rho_out']:.5g}; "
        f"{out['levels_source']})",
        f"status: {out['status']} at t_end = {out['t_end']:.6g} s -- {out['message']}",
        "switches: " + (", ".join(f"{e['kind']} at t = {e['t']:.6g} s (V = {e['V']:.4g})"
                                  for e in out["switches"]) or "none"),
        "final state: " + ", ".join(f"{k}={v:.5g}" for k, v in fs.items()),
        f"ends upright at the origin: {out['ends_upright_at_origin']} (upright {out['upright']},"
        f" at rest {out['at_rest']}, distance {out['final_distance_to_origin']:.4g} m)",
        f"sideways offset {out['sideways_offset']:.5g} m, heading {out['final_heading']:.5g} rad"
        + (f" (psi_ref {out['psi_ref']:.5g})" if out["psi_ref"] is not None else ""),
        f"peak |F| = {out['peak_F']['abs']:.4g} N, |tau| = {out['peak_tau']['abs']:.4g} N m, "
        f"|tau_l| = {out['peak_tau_l']['abs']:.4g} N m, |tau_r| = "
        f"{out['peak_tau_r']['abs']:.4g} N m (d = {out['wheels']['d']:g} m, R = "
        f"{out['wheels']['R']:g} m)",
    ]
    return "\n".join(lines)

"""The report's section "Floquet analysis of the 1-D limit" and the ``floquet`` text output.

:func:`report_section` runs :func:`analysis.studies.floquet.floquet_study` once,
decides the claims of :mod:`analysis.claims.floquet` from it and formats
prose, tables and figure data; :func:`render_orbits` is the text the ``floquet``
command prints.
"""

from __future__ import annotations

from typing import Any

from analysis.claims.floquet import (
    SECTION,
    decide_chung_hauser,
    decide_eq51,
    decide_homoclinic,
)
from analysis.claims.registry import ClaimResult
from analysis.config import Config
from analysis.config.sections.floquet import FloquetSettings
from analysis.control import laws
from analysis.studies.eq51 import CHECK_TOL
from analysis.studies.floquet import FloquetStudy, OrbitResult, floquet_study
from reports.section import FigureData, SectionResult, Table

TITLE = "Floquet analysis of the 1-D limit"
ORDER = 50


def section_claims(study: FloquetStudy, config: Config) -> list[ClaimResult]:
    """The section's claims decided from ``study``: eq51_reduction, chung_hauser,
    homoclinic_limit (the report's order)."""
    return [decide_eq51(study.reduction, config), decide_chung_hauser(study.orbits, config),
            decide_homoclinic(study.homoclinic, config)]


def format_multipliers(r: OrbitResult) -> str:
    """The multipliers as ``a, b+cj, ...`` (5 significant digits)."""
    out = []
    for a, b in r.multipliers:
        out.append(f"{a:.5g}" if abs(b) < 1e-12 else f"{a:.5g}{b:+.5g}j")
    return ", ".join(out)


def table_rows(results: list[OrbitResult]) -> list[list[Any]]:
    """Rows of the orbit tables (:data:`TABLE_COLUMNS`)."""
    rows = []
    for r in results:
        rows.append([f"{r.e_ref_mgl:g}", f"{r.e_ref:.6g}", r.law, r.model,
                     "-" if r.period is None else f"{r.period:.10g}",
                     format_multipliers(r) if r.multipliers else r.error or "-",
                     ", ".join(f"{v:.5g}" for v in r.moduli()),
                     f"{r.trivial_defect:.1e}", f"{r.liouville_residual:.1e}",
                     f"{r.fd_error:.1e}", r.verdict])
    return rows


TABLE_COLUMNS = ["E_ref/(m g l)", "E_ref [J]", "law", "model", "period [s]", "multipliers",
                 "|multipliers|", "|mu_trivial - 1|", "Liouville", "FD", "verdict"]


def report_section(config: Config, quick: bool = False) -> SectionResult:
    """The report's "Floquet analysis of the 1-D limit" section.

    Parameters
    ----------
    config : Config
    quick : bool
        Use the ``quick_*`` presets of ``[floquet]`` (fewer states and sweep points).

    Returns
    -------
    SectionResult
        Claims, tables, figure data and the study's JSON data.
    """
    st = FloquetSettings.from_config(config, quick)
    study = floquet_study(config, st)
    return section_result(study, config, quick)


def section_result(study: FloquetStudy, config: Config, quick: bool = False) -> SectionResult:
    """Format a computed :class:`~analysis.studies.floquet.FloquetStudy` as the section.

    ``quick`` is only recorded in the section's data.
    """
    red = study.reduction.check
    data = {"reduction_check": red, "dimensions_51": study.reduction.dimensions,
            "table": [r.to_json() for r in study.orbits.table],
            "sweep": [r.to_json() for r in study.orbits.sweep],
            "gain_maps": [m.to_json() for m in study.gain_maps],
            "k_E": {law: [r.to_json() for r in rs] for law, rs in study.k_E.items()},
            "settings": study.settings.numerics(), "quick": quick, "seconds": study.seconds}
    return SectionResult(key=SECTION, title=TITLE, order=ORDER, intro=_intro(red, study),
                         claims=section_claims(study, config), tables=_tables(study, config),
                         figures=_figures(study, config), data=data)


def _tables(study: FloquetStudy, config: Config) -> list[Table]:
    st = study.settings
    scale = study.mgl
    red = study.reduction.check
    table, sweep = study.orbits.table, study.orbits.sweep
    slopes = study.homoclinic.slopes
    tables = [
        Table("Closing note: Floquet multipliers at the paper's gains (E_ref in m g l = "
              f"{scale:.6g} J)", TABLE_COLUMNS, table_rows(table),
              note=(f"Multiple shooting from the exact orbit (cart at rest, pendulum on the "
                    f"level), CVODES rtol = {st.rtol:g}, atol = {st.atol:g}, shooting tolerance "
                    f"{st.shooting_tol:g}; FD cross-check of the segment monodromies; verdict "
                    f"margin {st.margin:g}. Gains {config.gains}.")),
        Table("Is (51) the reduction? Relative residual of (51) and of its hypotheses along the "
              "reduced closed loop", ["law", "form", "all headings", "cos psi > 0", "holds",
                                      "description"],
              [[law, e["form"], f"{e['max_rel_residual']:.3g}",
                f"{e['max_rel_residual_cos_psi_pos']:.3g}",
                "yes" if e["holds"] else ("cos psi > 0 only" if e["holds_cos_psi_pos"]
                                          else "no"), e["description"]]
               for law in laws.LAW_NAMES for e in red[law]["eq51"]],
              note=f"{red['n_states']} seeded states ({red['sampling']}), tolerance "
                   f"{CHECK_TOL:g} relative to the sum of the terms' moduli."),
        Table("E_ref sweep (paper's gains)", TABLE_COLUMNS, table_rows(sweep),
              note="Without the FD cross-check (trivial-multiplier and Liouville checks only)."),
        Table("Period vs E_ref near the homoclinic orbit", ["orbits", "fitted slope [s]",
                                                            "theory [s]", "relative error",
                                                            "points"],
              [[k, f"{v.get('slope', float('nan')):.5g}", f"{v['theory_slope']:.5g}",
                f"{v.get('relative_error', float('nan')):.2g}", v["n_points"]]
               for k, v in slopes.items()]),
    ]
    rows_kE = []
    for law, rs in study.k_E.items():
        for r in rs:
            rows_kE.append([law, f"{r.gains['k_E']:g}", f"{r.max_nontrivial_modulus:.5g}",
                            r.verdict])
    tables.append(Table(f"k_E sweep at E_ref = {st.map_e_ref_mgl:g} m g l (reduction)",
                        ["law", "k_E", "max |mu_nontrivial|", "verdict"], rows_kE))
    return tables


def _figures(study: FloquetStudy, config: Config) -> list[FigureData]:
    st = study.settings
    sweep = study.orbits.sweep
    slopes = study.homoclinic.slopes

    def series(law, model):
        rs = [r for r in sweep if r.law == law and r.model == model and r.period is not None]
        return {"e_ref_mgl": [r.e_ref_mgl for r in rs],
                "rho": [r.max_nontrivial_modulus for r in rs],
                "moduli": [r.moduli() for r in rs], "verdict": [r.verdict for r in rs]}

    per = [r for r in sweep if r.law == "corrected" and r.model == "reduction"
           and r.period is not None]
    return [
        FigureData("floquet_period", "floquet.period",
                   "Period of the E_ref orbits vs |E_ref|/(m g l) (shooting) with the "
                   "elliptic-integral periods and the ln(1/|E_ref|) asymptotes: the period "
                   "diverges at the homoclinic target E = 0.",
                   {"e_ref_mgl": [r.e_ref_mgl for r in per], "period": [r.period for r in per],
                    "elliptic": [r.elliptic_period for r in per], "slopes": slopes}),
        FigureData("floquet_multipliers", "floquet.multipliers",
                   "Largest nontrivial Floquet multiplier modulus vs |E_ref|/(m g l), swinging "
                   "(E_ref < 0) and rotating (E_ref > 0), paper's gains: printed law, corrected "
                   "law (reduction) and (51) as printed.",
                   {f"{law}/{model}": series(law, model) for law, model in study.sweep_variants}),
        FigureData("floquet_map", "floquet.map",
                   f"Stability map over (k_p, k_v) at E_ref = {st.map_e_ref_mgl:g} m g l, "
                   f"k_E = {config.gains['k_E']:g}: max nontrivial |mu| (colour) and verdict, "
                   "printed and corrected law; the cross marks the paper's gains.",
                   {"maps": [m.to_json() for m in study.gain_maps],
                    "paper": [config.gains["k_p"], config.gains["k_v"]]}),
        FigureData("floquet_orbits", "floquet.orbits",
                   "Phase portraits (theta, thetad) of the periodic orbits (cart at rest) "
                   "approaching the separatrix (homoclinic orbit, E = 0).",
                   study.orbit_curves),
    ]


def _intro(red: dict[str, Any], study: FloquetStudy) -> list[str]:
    cp, cc = red["printed"], red["corrected"]
    inv_pdd = max(cp["ray_invariance"]["max_abs_psi_ddot"],
                  cc["ray_invariance"]["max_abs_psi_ddot"])
    inv_rel = max(cp["ray_invariance"]["max_rel_diff_s_ddot"],
                  cc["ray_invariance"]["max_rel_diff_s_ddot"],
                  cp["ray_invariance"]["max_rel_diff_theta_ddot"],
                  cc["ray_invariance"]["max_rel_diff_theta_ddot"])
    return [
        "Section 5 reduces the closed loop, after the heading has converged, to the 1-D "
        "equation (51) on the ray y = k x and defers its stability to Chung & Hauser (1995) "
        "by Floquet theory. The suite builds the 4-state reduced closed loop z = (s, sd, "
        "theta, thetad), s the signed distance along the ray, (a) from (51) exactly as "
        "printed, completed only by the pendulum equation on the ray ((18) with psidot = 0; "
        "(51) has no k_E and is not given one), and (b) from its own reduction of the full "
        "closed loop: x = s cos psi, y = s sin psi, v = sd, psidot = 0 in the law's F and "
        "the derived plant, tau = 0.",
        f"Reduction check ({red['n_states']} seeded states): on the ray with s > 0 the full "
        f"closed loop has |psi_ddot| <= {inv_pdd:.1e} rad/s^2 and matches the reduced field "
        f"to {inv_rel:.1e} (relative); "
        f"for s < 0 psi_d = atan2(y, x) flips by pi and |psi_ddot| reaches "
        f"{cp['negative_s']['max_abs_psi_ddot']:.3g} rad/s^2 (the robot turns round): the 1-D "
        "system is the reduction on the half-line s > 0 only, and on the whole line with tan "
        "psi_d = y/x read modulo pi (claim floquet.eq51_reduction). (51) as printed is a "
        "different system (the table below; its verdict is lyapunov.eq51).",
        "The paper's target E = 0 is a homoclinic orbit with no finite period, so the laws "
        "are given an energy reference (E replaced by E - E_ref): E_ref < 0 gives swinging, "
        "E_ref > 0 rotating periodic orbits, with the cart at rest at s = 0 and the pendulum "
        "free on the level E_ref (checked per orbit against the elliptic-integral period). "
        "Multipliers: monodromy from the variational equations (CVODES, exact CasADi "
        "Jacobian), trivial multiplier identified by its eigenvector f(x0), Liouville's "
        "identity, FD cross-check, deflation cross-check.",
        _meaning(study),
    ]


def _meaning(study: FloquetStudy) -> str:
    """The closing paragraph of the intro, from the orbit counts of ``study``."""
    rs = study.orbits.table + study.orbits.sweep

    def n(law: str, verdict: str | None = None) -> int:
        return sum(1 for r in rs if r.law == law and r.model == "reduction"
                   and (verdict is None or r.verdict == verdict))

    return ("Meaning for the appeal to Chung & Hauser: a Floquet argument is about periodic "
            "orbits, not the homoclinic target (claim floquet.chung_hauser); with the paper's "
            f"printed law {n('printed', 'unstable')} of {n('printed')} tested periodic orbits "
            f"of the reduction are unstable and {n('printed', 'stable')} stable, with the "
            f"corrected law {n('corrected', 'stable')} of {n('corrected')} are orbitally "
            f"stable and {n('corrected', 'unstable')} unstable (paper's gains); the orbits lie "
            "at the origin, where the heading law is undefined.")


def render_orbits(orbits: list[OrbitResult], model: str, mgl: float,
                  claims: list[ClaimResult]) -> str:
    """The ``floquet`` command's text: one row per orbit, its multipliers, the claims."""
    lines = [f"Floquet multipliers of the 1-D limit ({model}), m g l = {mgl:.6g} J"]
    lines.append("  ".join(f"{c:>14s}" for c in ("e_ref [J]", "e_ref/mgl", "law", "period [s]",
                                                  "max|mu_nt|", "|mu_t - 1|", "Liouville",
                                                  "verdict")))
    for r in orbits:
        lines.append("  ".join(f"{v:>14s}" for v in (
            f"{r.e_ref:.6g}", f"{r.e_ref_mgl:.4g}", r.law,
            "-" if r.period is None else f"{r.period:.9g}", f"{r.max_nontrivial_modulus:.6g}",
            f"{r.trivial_defect:.1e}", f"{r.liouville_residual:.1e}", r.verdict)))
        lines.append(f"{'':16s}multipliers: {format_multipliers(r) if r.multipliers else r.error}")
    for c in claims:
        lines.append(f"{c.id}: {c.verdict} -- {c.summary}")
    return "\n".join(lines)

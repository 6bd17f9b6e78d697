"""Report section ``lqr``: linearisation, controllability and the catch LQR.

The section and the ``lqr`` command's text/JSON renderers; the numbers come from
:func:`analysis.studies.lqr.analyse`, the verdict from :mod:`analysis.claims.lqr`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from analysis.claims.lqr import decide
from analysis.config import Config
from analysis.config.names import CONTROLLABLE_COORDS
from analysis.control.lqr import INPUT_NAMES
from analysis.studies.lqr import LQRAnalysis, UncontrollableDirection, analyse
from models.dynamics import MINIMAL_STATE
from reports.section import FigureData, SectionResult, Table

SECTION_KEY = "lqr"
SECTION_TITLE = "Catch phase: linearisation, controllability and LQR"
SECTION_ORDER = 40


def _words(u: UncontrollableDirection) -> str:
    lat = u.lateral
    return ("sideways displacement of the robot, perpendicular to its heading: "
            f"(dx, dy) = (-sin psi0, cos psi0) = ({lat[0]:.4f}, {lat[1]:.4f}) at "
            f"psi0 = {u.heading:.4f} rad, all angles and rates unchanged; "
            "the no-slip constraint (9) forbids any velocity along it, so no "
            "input moves the linearised state that way (eigenvalue 0)")


def _direction_json(u: UncontrollableDirection) -> dict[str, Any]:
    return {"vector": u.vector, "state": list(MINIMAL_STATE),
            "lateral_alignment": u.lateral_alignment, "words": _words(u)}


def _c(z: complex) -> list[float]:
    return [float(np.real(z)), float(np.imag(z))]


def to_json(an: LQRAnalysis) -> dict[str, Any]:
    """The ``lqr`` JSON document."""
    d = an.design
    return {
        "heading": an.settings.heading,
        "state": list(MINIMAL_STATE), "inputs": list(INPUT_NAMES),
        "A": an.lin.A, "B": an.lin.B,
        "fd_error": an.lin.fd_error, "fd_step": an.lin.fd_step,
        "eigenvalues_open_loop": [_c(z) for z in an.open_loop_eigenvalues],
        "controllability_rank": an.ctrb.rank,
        "controllability_singular_values": an.ctrb.singular_values,
        "pbh": [{"eigenvalue": _c(e.eigenvalue), "multiplicity": e.multiplicity,
                 "rank": e.rank, "controllable": e.controllable} for e in an.ctrb.pbh],
        "uncontrollable_directions": [_direction_json(u) for u in an.uncontrollable_directions],
        "headings": [{"heading": h.heading, "rank": h.rank, "fd_error": h.fd_error,
                      "uncontrollable": h.uncontrollable,
                      "lateral_alignment": h.lateral_alignment,
                      "pbh": [{"eigenvalue": _c(p["eigenvalue"]), "rank": p["rank"],
                               "multiplicity": p["multiplicity"],
                               "left_null_vectors": p["left_null_vectors"]} for p in h.pbh]}
                     for h in an.headings],
        "decomposition": {"coordinates": list(CONTROLLABLE_COORDS) + ["w"], "T": an.dec.T,
                          "Ac": an.dec.Ac, "Bc": an.dec.Bc,
                          "lower_block_norm": an.dec.lower_block_norm,
                          "svd_subspace_angle": an.dec.svd_subspace_angle,
                          "controllable_rank": an.dec.controllable_rank},
        "Q": np.diag(d.Q), "R": np.diag(d.R),
        "K": an.K7, "K_controllable": d.K, "K_coordinates": list(CONTROLLABLE_COORDS),
        "P": d.P,
        "eigenvalues_closed_loop": [_c(z) for z in d.eigenvalues],
        "eigenvalues_closed_loop_full": [_c(z) for z in an.eig_closed_full],
        "riccati_residual": d.riccati_residual,
        "riccati_residual_relative": d.riccati_residual_relative,
        "scipy_care_difference": d.scipy_difference,
        "margins": [m.__dict__ for m in d.margins],
        "parameter_error": [{"case": c.label, "params": c.params, "max_real": c.max_real,
                             "stable": c.stable, "damping_min": c.damping_min,
                             "eigenvalues": [_c(z) for z in c.eigenvalues]}
                            for c in an.perturbed],
        "brockett": an.brockett.__dict__,
    }


def _tup(a) -> str:
    return "(" + ", ".join(f"{float(q):g}" for q in a) + ")"


def _fmt_c(z: complex) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-9:
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{z.imag:+.4g}j"


def to_text(an: LQRAnalysis) -> str:
    """The ``lqr`` command's text output."""
    d = an.design
    lines = [f"Linearisation at theta = 0, velocities 0, psi0 = {an.settings.heading:.4f} rad "
             f"(AD vs central FD: max |diff| = {an.lin.fd_error:.2e})",
             "open-loop eigenvalues: " + ", ".join(_fmt_c(z) for z in an.open_loop_eigenvalues),
             f"controllability rank: {an.ctrb.rank} of 7"]
    for e in an.ctrb.pbh:
        lines.append(f"  PBH at lambda = {_fmt_c(e.eigenvalue)} (mult. {e.multiplicity}): "
                     f"rank {e.rank}{'' if e.controllable else '  <- uncontrollable mode'}")
    for u in an.uncontrollable_directions:
        lines.append("uncontrollable direction: " + np.array2string(
            np.asarray(u.vector), precision=4, suppress_small=True) + " = " + _words(u))
    lines.append(f"LQR on z = {CONTROLLABLE_COORDS}: Q = diag{_tup(np.diag(d.Q))}, "
                 f"R = diag{_tup(np.diag(d.R))}")
    for i, nm in enumerate(INPUT_NAMES):
        lines.append(f"  K[{nm}] = " + np.array2string(d.K[i], precision=4, suppress_small=True))
    lines.append("closed-loop eigenvalues: " + ", ".join(_fmt_c(z) for z in d.eigenvalues))
    lines.append(f"Riccati residual {d.riccati_residual:.2e} (relative "
                 f"{d.riccati_residual_relative:.2e}); |P - P_scipy| = {d.scipy_difference:.2e}")
    for m in d.margins:
        lines.append(f"  loop broken at {m.input}: gain margin {m.gain_margin:.4g}, phase margin "
                     f"{m.phase_margin_deg:.2f} deg, min |1+L| = {m.return_difference_min:.4f}")
    lines.append(f"parameter error +-{an.settings.param_error:.0%} (nominal gain):")
    for c in an.perturbed:
        lines.append(f"  {c.label:18s} max Re = {c.max_real:+.4f}  "
                     f"{'stable' if c.stable else 'UNSTABLE'}")
    lines.append(f"Brockett: min |f(x,u) - eta*lateral| = {an.brockett.min_distance:.3e} "
                 f">= eta cos(r) = {an.brockett.bound:.3e} (eta = {an.brockett.eta})")
    return "\n".join(lines)


BROCKETT_TEXT = (
    "Why no continuous time-invariant feedback can stabilise the full state to a point "
    "(Brockett's necessary condition). If a continuous u = k(x) made an equilibrium x* "
    "asymptotically stable, the map (x, u) -> f(x, u) would have to send every "
    "neighbourhood of (x*, 0) onto a set containing a neighbourhood of 0 in R^7. Here "
    "xdot = v cos(psi), ydot = v sin(psi): a rate eta (-sin psi0, cos psi0, 0, ..., 0) -- a "
    "pure sideways velocity with every other rate zero -- needs v cos(psi - psi0) = 0 and "
    "v sin(psi - psi0) = eta, impossible while |psi - psi0| < pi/2; the distance is at "
    "least eta cos(psi - psi0). So the image misses arbitrarily small vectors and the "
    "condition fails, for every choice of gains, at every upright equilibrium. The "
    "linearisation shows the same obstruction: the sideways offset w is an "
    "uncontrollable mode at eigenvalue 0, so the LQR (a continuous time-invariant law) "
    "can only stabilise the six controllable coordinates; it leaves w where the catch "
    "finds it (the robot stops on the line through its heading, not at a point).")
PAPER_LAW_TEXT = (
    "What the paper's law does instead: it is time-invariant but not continuous at the "
    "target. The desired heading (31) tan psi_d = y/x is undefined at x = y = 0 and jumps "
    "by pi across the origin, and the heading torque (38) uses psi_d, psi_d dot (32) and "
    "psi_d ddot (33), whose denominators x^2 + y^2 vanish there. Steering the heading "
    "along the ray to the origin turns the sideways error into a forward error that the "
    "PD terms (40)-(42) remove, which is how such laws sidestep Brockett's condition; "
    "the price is a singular law at the goal (the paper restricts the PD gains to avoid "
    "psi_d dot blowing up, Section 3), and at best convergence of (x, y) with the final "
    "heading not prescribed -- a set, not a point, is attracting.")


def report_section(config: Config, quick: bool = False) -> SectionResult:
    """The report section ``lqr`` (same computation in quick and full mode: < 10 s)."""
    an = analyse(config)
    claims = decide(an, config)
    d = an.design
    intro = [
        "The derived open-loop model is linearised by automatic differentiation (CasADi) "
        "at the upright equilibrium theta = 0 with all velocities zero; the equilibrium "
        "exists at every (x, y, psi). The controllable part is written in the physical "
        "coordinates z = (p, e_psi, theta, v, psid, thetad), p = x cos psi0 + y sin psi0 "
        "being the position along the heading, and the remaining coordinate "
        "w = -x sin psi0 + y cos psi0 is the sideways offset.",
        BROCKETT_TEXT, PAPER_LAW_TEXT,
        "The catch LQR is designed on z with control.lqr. z's dynamics do not depend on "
        "psi0, so one gain serves every heading; the law is u = -K z with theta and "
        "e_psi wrapped to (-pi, pi].",
    ]
    tables = [
        Table("Controllability at several headings (PBH at every eigenvalue)",
              ["psi0 [rad]", "rank ctrb", "PBH ranks (lambda: rank)", "uncontrollable direction",
               "alignment with (-sin psi0, cos psi0)", "AD-FD error"],
              [[f"{h.heading:.4f}", h.rank,
                "; ".join(f"{_fmt_c(p['eigenvalue'])}: {p['rank']}" for p in h.pbh),
                np.array2string(np.asarray(h.uncontrollable), precision=3, suppress_small=True),
                f"{h.lateral_alignment:.12f}", f"{h.fd_error:.1e}"] for h in an.headings],
              note="state order (x, y, psi, theta, v, psid, thetad); linearised at "
                   "x = 3 cos psi0, y = -2 (any position gives the same A, B)."),
        Table("LQR gain K (u = -K z)", ["input"] + list(CONTROLLABLE_COORDS),
              [[nm] + [f"{k:.5g}" for k in d.K[i]] for i, nm in enumerate(INPUT_NAMES)],
              note=f"Q = diag{_tup(np.diag(d.Q))}, "
                   f"R = diag{_tup(np.diag(d.R))}; Riccati residual "
                   f"{d.riccati_residual:.2e}, |P - P_scipy| = {d.scipy_difference:.2e}"),
        Table("Closed-loop eigenvalues (controllable part)", ["#", "eigenvalue"],
              [[i + 1, _fmt_c(z)] for i, z in enumerate(d.eigenvalues)],
              note="the full 7-state closed loop adds the eigenvalue 0 of the sideways offset."),
        Table("Margins of the loops broken at each input (other loop closed)",
              ["input", "gain margin", "phase margin [deg]", "min |1 + L(jw)|",
               "all gain margins"],
              [[m.input, f"{m.gain_margin:.4g}", f"{m.phase_margin_deg:.2f}",
                f"{m.return_difference_min:.4f}",
                ", ".join(f"{g:.4g}" for g in m.gain_margins_all)] for m in d.margins],
              note="LQR with diagonal R guarantees |1 + L| >= 1 per loop: gain in (1/2, inf) "
                   "and phase margin >= 60 deg. A gain margin below 1 is a reduction margin "
                   "(the forward loop is open-loop unstable)."),
        Table(f"Parameter error +-{an.settings.param_error:.0%}: true plant, nominal gain",
              ["case", "M", "m", "l", "max Re(lambda)", "min damping", "stable"],
              [[c.label, f"{c.params['M']:.3g}", f"{c.params['m']:.3g}", f"{c.params['l']:.3g}",
                f"{c.max_real:+.4f}", f"{c.damping_min:.3f}", "yes" if c.stable else "NO"]
               for c in an.perturbed]),
    ]
    figs = [FigureData("eigenvalues", "lqr_eigenvalues",
                       "Closed-loop eigenvalues of the controllable part: nominal and with "
                       f"m, l, M off by +-{an.settings.param_error:.0%} (nominal gain).",
                       {"nominal": [_c(z) for z in d.eigenvalues],
                        "open_loop": [_c(z) for z in an.open_loop_eigenvalues],
                        "param_error": an.settings.param_error,
                        "perturbed": {c.label: [_c(z) for z in c.eigenvalues]
                                      for c in an.perturbed if c.label != "nominal"}})]
    data = to_json(an)
    return SectionResult(SECTION_KEY, SECTION_TITLE, SECTION_ORDER, intro, claims, tables,
                         figs, data)

"""Report section "Controller and the paper's experiment" and the texts of ``simulate``.

:func:`report_section` runs the Section 4 study (:func:`analysis.studies.simulate.run_experiment`)
once, decides its claims (:func:`analysis.claims.simulate.decide_all`) and lays out the
tables, figures and data.  :func:`render_run` and :func:`render_law_changes` are the
texts ``python -m analysis simulate`` prints.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import numpy as np

from analysis.claims.simulate import decide_all
from analysis.config import Config
from analysis.config.sections.simulate import wheels_from_config
from analysis.control import laws
from analysis.control.corrected import derive_corrected
from analysis.simulation.single import BOUND_KEYS, SimulationResult
from analysis.studies.simulate import (
    ExperimentSettings,
    RobustRun,
    assess,
    critical_gains,
    run_experiment,
)
from reports.section import FigureData, SectionResult, Table

SECTION_KEY = "simulate"
SECTION_TITLE = "Controller and the paper's experiment"
SECTION_ORDER = 20
RUN_COLUMNS = ["experiment", "law", "plant", "form", "rtol", "status", "t_end [s]",
               "min distance [m]", "final E [J]", "extreme E [J]", "final heading [rad]",
               "upright at rest", "regulated", "RHS evals"]


# ---------------------------------------------------------------- texts of the command
def render_run(summary: dict[str, Any], max_events: int = 12) -> str:
    """The text of one run (``SimulationResult.summary()``), at most ``max_events`` events."""
    fs = summary["final_state"]["minimal"]
    lines = [
        f"law {summary['law']} on the {summary['plant']} plant ({summary['form']} form), "
        f"{summary['tolerances']['method']} rtol={summary['tolerances']['rtol']:g} "
        f"atol={summary['tolerances']['atol']:g}",
        f"status: {summary['status']} at t_end = {summary['t_end']:.6g} s -- "
        f"{summary['message']}",
        "final state: " + ", ".join(f"{k}={v:.5g}" for k, v in fs.items()),
        f"min distance to origin: {summary['min_distance_to_origin']:.5g} m at t = "
        f"{summary['t_min_distance']:.5g} s",
        f"swing-up energy: final {summary['final_swing_up_energy']:.5g} J, extreme "
        f"{summary['extreme_swing_up_energy']:.5g} J at t = "
        f"{summary['t_extreme_swing_up_energy']:.5g} s",
        f"events: {len(summary['events'])}",
    ]
    for e in summary["events"][:max_events]:
        lines.append(f"  t = {e['t']:.6g} s  {e['name']}: {e['detail']}")
    if len(summary["events"]) > max_events:
        lines.append(f"  ... {len(summary['events']) - max_events} more")
    return "\n".join(lines)


def render_law_changes(changes: list[dict[str, Any]]) -> str:
    """The text of ``simulate --law-changes``: one block per change (``asdict(LawChange)``)."""
    return "\n".join(f"{c['id']:18s} [{', '.join(c['equations'])}] {c['what']}\n"
                     f"    printed:   {c['printed']}\n    corrected: {c['corrected']}\n"
                     f"    residual printed {c['residual_printed']:.3g}, corrected "
                     f"{c['residual_corrected']:.3g}, symbolic {c['residual_symbolic']}"
                     + (f"\n    claim:     {c['claim']}" if c.get("claim") else "")
                     for c in changes)


# ---------------------------------------------------------------- figure data
def _decimate(res: SimulationResult, n: int = 600) -> np.ndarray:
    return np.unique(np.linspace(0, len(res.t) - 1, min(n, len(res.t))).astype(int))


def _peak(t: np.ndarray, y: np.ndarray) -> list[float]:
    """[value, time] of the largest |y| (full resolution, for the off-scale labels)."""
    k = int(np.argmax(np.abs(y)))
    return [float(y[k]), float(t[k])]


def _series(res: SimulationResult, n: int = 600) -> dict[str, Any]:
    i = _decimate(res, n)
    p = res.params
    return {"law": res.law, "status": res.status, "t_end": res.t_end,
            "t": res.t[i].tolist(), "x_paper": res.x_paper[i].tolist(),
            "x_min": res.x_min[i].tolist(), "E": res.E[i].tolist(),
            "E_total": res.E_total[i].tolist(), "F": res.F[i].tolist(),
            "tau": res.tau[i].tolist(), "distance": res.distance[i].tolist(),
            "theta_wrapped": laws.wrap_angle(res.x_min[i, 3]).tolist(),
            "mgl": p["m"] * p["g"] * p["l"],
            "peaks": {"E": _peak(res.t, res.E), "E_total": _peak(res.t, res.E_total)}}


def _anim(res: SimulationResult, frames: int = 50) -> dict[str, Any]:
    i = _decimate(res, frames)
    trail = _decimate(res, 400)
    return {"law": res.law, "status": res.status, "t": res.t[i].tolist(),
            "x": res.x_min[i, 0].tolist(), "y": res.x_min[i, 1].tolist(),
            "psi": res.x_min[i, 2].tolist(), "theta": res.x_min[i, 3].tolist(),
            "l": res.params["l"], "trail_x": res.x_min[trail, 0].tolist(),
            "trail_y": res.x_min[trail, 1].tolist(), "trail_t": res.t[trail].tolist()}


def _runs(group: dict[str, RobustRun], anim: bool = False) -> dict[str, Any]:
    conv = _anim if anim else _series
    return {"runs": [conv(group[law].base) for law in laws.LAW_NAMES]}


def _run_row(label: str, res: SimulationResult) -> list[Any]:
    a = assess(res)
    return [label, res.law, res.plant, res.form, f"{res.rtol:g}", a.status, round(a.t_end, 4),
            round(a.min_distance, 4), round(a.energy_final, 4), round(a.energy_extreme, 4),
            round(a.final_heading, 4), a.upright_at_rest, a.regulated, res.nfev]


RESIDUAL_UNITS = {"a_d.energy_sign": "W (J/s)", "a_d.centripetal": "W (J/s)",
                  "nu_1.centripetal": "m/s^2", "tau.coupling": "rad/s^2",
                  "tau.feedforward": "rad/s^2", "V_psi.weight": "rad^2/s^3",
                  "Edot.factor_E": "W (J/s)"}
"""Unit of each change's identity residual (an energy rate, an acceleration, or the rate of
the unit-weight V_psi = 1/2 k_psi e_psi^2 + 1/2 e_psi'^2)."""




_ENERGY_SCALE = ("Energy panels: the y-range is that of the runs that stay bounded; a "
                 "run that leaves it is clipped, with its peak value and time written where "
                 "it leaves the axis (a symmetric-log axis if every run grows).")


# ---------------------------------------------------------------- the section
def report_section(config: Config, quick: bool = False) -> SectionResult:
    """The report's "Controller and the paper's experiment" section.

    Parameters
    ----------
    config : Config
    quick : bool
        Short horizon and fewer law-change states (:class:`ExperimentSettings`).

    Returns
    -------
    SectionResult
    """
    settings = ExperimentSettings.from_config(config, quick)
    ex = run_experiment(config, settings)
    sim = settings.simulation
    wheels = wheels_from_config(config)
    ch_rows = [[c.id, ", ".join(c.equations), c.kind, c.what, c.printed, c.corrected,
                f"{c.residual_printed:.3g}", f"{c.residual_corrected:.3g}",
                RESIDUAL_UNITS.get(c.id, "-"), c.residual_symbolic, c.claim]
               for c in ex.changes]
    un_rows = [[u.id, ", ".join(u.equations), u.what, u.printed, u.evidence, u.residual_symbolic]
               for u in ex.unchanged]
    law_rows = [[e.key, ", ".join(e.equations), e.title, e.text]
                for e in derive_corrected().equations]
    run_rows = []
    for name, group in (("Section 4", ex.paper), ("swing-up only", ex.swing_up_only),
                        ("critically damped k_v", ex.damped)):
        for rr in group.values():
            run_rows.append(_run_row(name, rr.base))
            for key, v in rr.variants.items():
                run_rows.append(_run_row(f"{name} ({key})", v))
    for res in ex.printed_plant.values():
        run_rows.append(_run_row("Section 4, printed plant", res))
    figs = [
        FigureData("figure2_states", "simulate.states",
                   "Reproduced Figure 2: evolution of the paper's eight states with time "
                   "(Section 4 initial state, gains and parameters; derived plant), printed and "
                   "corrected law; a run that ends early is marked with its status.",
                   _runs(ex.paper)),
        FigureData("figure3_energy", "simulate.figure3",
                   "Reproduced Figure 3: path, phase portrait, total system energy and swing-up "
                   "energy versus time (Section 4; derived plant), printed and corrected law. "
                   + _ENERGY_SCALE,
                   _runs(ex.paper)),
        FigureData("path_heading", "simulate.path_heading",
                   "Top-down path of the robot with its heading marked (arrows) along it, "
                   "Section 4 experiment; the origin is the goal and the heading singularity.",
                   _runs(ex.paper)),
        FigureData("swing_up_only", "simulate.figure3",
                   "Swing-up alone (k_p = k_v = 0, other values as in Section 4): path, phase "
                   "portrait, total and swing-up energy, printed and corrected law. "
                   + _ENERGY_SCALE,
                   _runs(ex.swing_up_only)),
        FigureData("critically_damped", "simulate.figure3",
                   "Section 4 with k_v raised to critical damping (k_v = 2 sqrt(k_p (M + m)) = "
                   f"{critical_gains(config)['k_v']:.4g} N s/m), the condition Section 3 "
                   "states: path, phase portrait, total and swing-up energy, printed and "
                   "corrected law. " + _ENERGY_SCALE,
                   _runs(ex.damped)),
        FigureData("animation", "simulate.animation",
                   "Animation (GIF) of the robot (box, heading) and the pendulum (bob, "
                   "projected on the ground; side view below), Section 4, both laws.",
                   _runs(ex.paper, anim=True)),
    ]
    status_txt = "; ".join(f"{law} law: {rr.base.status} at t = {rr.base.t_end:.4g} s"
                           for law, rr in ex.paper.items())
    intro = [
        "The controller of Section 3 is transcribed as printed (models/printed.py, "
        "LAWS_PRINTED) and corrected by derivation (analysis/control/corrected.py): a_d is solved "
        "from the derived dynamics so that, with k_p = k_v = 0, Edot = -m l k_E E thetadot^2 "
        "cos^2 theta holds exactly; F realising a_d is solved from the derived forward and "
        "pendulum equations; tau is solved from the derived yaw equation so that the heading "
        "error e_psi = psi - psi_d obeys e_psi'' = -k_psi e_psi - k_psidot e_psi'. Both laws "
        "steer to the desired heading psi_d = atan2(y, x) (the direction of the origin; not "
        "the yaw rate psidot) with the heading error wrapped to (-pi, pi].",
        "Section 4 experiment (initial state x = 20 m, y = 30 m, heading psi = pi rad, "
        "xdot = 0.5 m/s, ydot = 0 m/s, yaw rate psidot = -1.5 rad/s, theta = pi/4 rad, "
        "thetadot = 0 rad/s; gains k_E = 1 s/(kg m), k_p = 0.8 N/m, k_v = 0.16 N s/m, "
        "k_psi = 1 s^-2, k_psidot = 2 s^-1; parameters M = 1 kg, m = 0.1 kg, J = 0.01 kg m^2, "
        "l = 1 m, g = 9.81 m/s^2; DOP853 rtol = atol = "
        f"{config.simulation['rtol']:g}, horizon {config.simulation['t_final']:g} s"
        + (f", quick mode {settings.t_final:g} s" if settings.t_final is not None else "")
        + f"): {status_txt}.",
        "Every simulation verdict is recomputed at rtol, atol times "
        f"{sim.tight_factor:g} and in the paper's 8-state "
        "form; it is 'inconclusive' if the verdicts differ. A run that stops early (singular "
        "radius, a bound) is 'inconclusive' for behaviour it did not reach, unless what "
        "happened before the stop decides the claim (|E - e_ref| past "
        f"{sim.energy_escape_factor:g} x 2 m g l: energy convergence and rest upright fail; the "
        "goal reached at rest: regulation holds). The law-change claims are identities of the "
        "corrected law, proved symbolically; the printed equations are judged in the "
        "Lyapunov and audit sections. Wheel torques use the assumed "
        f"geometry d = {wheels['d']:g} m, R = {wheels['R']:g} m (the paper gives none).",
    ]
    return SectionResult(
        key=SECTION_KEY, title=SECTION_TITLE, order=SECTION_ORDER, intro=intro,
        claims=decide_all(config, ex),
        tables=[
            Table("Changes from the printed law to the corrected law",
                  ["id", "eq.", "kind", "what", "printed", "corrected",
                   "max |residual| printed", "max |residual| corrected", "residual unit",
                   "symbolic residual", "claim"],
                  ch_rows, note=f"Residuals of the identity each change is made for, at "
                                f"{settings.law_change_states} seeded random states (seed "
                                f"{laws.CHECK_SEED}), derived plant. 'claim': the record that "
                                f"carries the change -- simulate.law_change.<id> (the "
                                f"corrected law satisfies the identity, proved symbolically) "
                                f"for a change of the law, the stability claim for a restated "
                                f"analysis step; the claim's notes name where the printed "
                                f"equation itself is judged."),
            Table("Printed parts kept (confirmed by the derivation)",
                  ["id", "eq.", "what", "printed", "evidence", "symbolic residual"], un_rows),
            Table("The corrected law (derived; evaluated in this order)",
                  ["key", "eq.", "title", "expression"], law_rows),
            Table("Simulation runs", RUN_COLUMNS, run_rows,
                  note="'tight': rtol, atol times the tight factor; 'paper_form': the 8-state "
                       "model. Bounds: " + ", ".join(
                           f"{k} = {getattr(sim, k):g}" for k in BOUND_KEYS)),
        ],
        figures=figs,
        data={"runs": {f"{name}.{law}": rr.base.summary()
                       for name, group in (("section4", ex.paper),
                                           ("swing_up_only", ex.swing_up_only),
                                           ("critically_damped", ex.damped))
                       for law, rr in group.items()},
              "printed_plant": {law: r.summary() for law, r in ex.printed_plant.items()},
              "changes": [asdict(c) for c in ex.changes],
              "seconds": ex.seconds})

"""Report section "Basins and tuning", and the renderers of the ``sweep`` command's output.

The numbers come from :func:`analysis.studies.sweep.report_study` (basin maps,
two-gain maps, tuning with its robustness and damping, the check against
``solve_ivp``), the verdicts from :mod:`analysis.claims.sweep`; this module only
formats them.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from analysis.claims.sweep import decide_all, reproduce
from analysis.config import Config
from analysis.config.names import GAIN_NAMES, STATE_NAMES
from analysis.config.sections.sweep import TUNED_PARAMS
from analysis.simulation.batch import STATUS_NAMES
from analysis.studies.sweep import SweepStudy, report_study
from analysis.studies.sweep.basins import (
    CLASS_NAMES,
    BasinMap,
    Context,
    GainMap,
    SweepRun,
    classify,
)
from reports.section import FigureData, SectionResult, Table

SECTION_KEY = "sweep"
SECTION_TITLE = "Basins and tuning"
SECTION_ORDER = 60
BENCH_FILE = Path("benchmarks") / "results" / "latest.json"
"""Latest ``make bench`` results, relative to the working directory."""


# ---------------------------------------------------------------- JSON and text of a run
def map_json(m: BasinMap) -> dict[str, Any]:
    """One basin map as JSON: grid, controller, gains and its summary."""
    return {"grid": m.grid.label, "axes": [asdict(a) for a in m.grid.axes],
            "controller": m.controller, "gains": m.gains_label,
            "gain_values": dict(zip(GAIN_NAMES, np.asarray(m.gains).tolist(), strict=True)),
            "rho_in": m.rho_in, **m.summary}


def run_json(sr: SweepRun, ctx: Context) -> dict[str, Any]:
    """A sweep run as the JSON document of ``sweep --json`` (without claims and files)."""
    return {
        "config": ctx.config.source,
        "levels": asdict(ctx.levels),
        "catch": {"catch_level": ctx.catch.catch_level, "dwell": ctx.catch.dwell,
                  "origin_tol": ctx.catch.origin_tol, "rho_in": ctx.catch.rho_in,
                  "rho_out": ctx.catch.rho_out, "swing_law": ctx.swing_law},
        "horizon": ctx.settings.t_final, "method": ctx.settings.method,
        "rtol": ctx.settings.rtol, "atol": ctx.settings.atol,
        "base_state": dict(zip(STATE_NAMES, ctx.settings.resolved_base_state, strict=True)),
        "maps": [map_json(m) for m in sr.maps],
        "gain_maps": [gain_map_json(g) for g in sr.gain_maps],
        "tuned": asdict(sr.tuned) if sr.tuned else None,
        "robust_success": ({k: r["robust_success"] for k, r in sr.tuned.robust.items()}
                           if sr.tuned and sr.tuned.robust else None),
        "seconds": sr.meta.get("seconds"),
    }


def gain_map_classes(g: GainMap) -> np.ndarray:
    """Cell classes (:data:`CLASS_NAMES`) of a gain map."""
    cls = np.full(g.status.shape, 5, dtype=np.int8)
    for code, name in ((1, "caught"), (2, "diverged"), (3, "singular"), (4, "horizon")):
        cls[g.status == STATUS_NAMES.index(name)] = code
    cls[g.success] = 0
    return cls


def gain_map_json(g: GainMap) -> dict[str, Any]:
    """One two-gain map as JSON: axes, base gains, success share and per-cell success."""
    return {"controller": g.controller, "gains": g.gains_label, "names": list(g.names),
            "values0": g.values0.tolist(), "values1": g.values1.tolist(),
            "base": np.asarray(g.base).tolist(), "success_rate": g.success_rate,
            "success": g.success.tolist(), "wall_time": g.wall_time}


def _pct(x: float) -> str:
    return f"{100 * x:5.1f} %"


def run_text(sr: SweepRun, ctx: Context) -> str:
    """A sweep run as the text of the ``sweep`` command."""
    lv = ctx.levels
    lines = [f"horizon {ctx.settings.t_final:g} s, {ctx.settings.method} rtol "
             f"{ctx.settings.rtol:g}; switch level rho_in = {lv.rho_in:.4g} (rho_out "
             f"{lv.rho_out:.4g}; {lv.source}; simulated LQR level {lv.rho_sim:.4g}); catch "
             f"level {ctx.catch.catch_level:g}, dwell {ctx.catch.dwell:g} s, origin tol "
             f"{ctx.catch.origin_tol:g} m"]
    if sr.maps:
        lines.append(f"{'map':<14}{'controller':<11}{'gains':<7}{'n':>6}{'success':>9}"
                     f"{'caught':>9}{'diverged':>9}{'singular':>9}{'t_catch':>9}{'tq_med':>9}"
                     f"{'traj/s':>9}")
        for m in sr.maps:
            s = m.summary
            c = s["status_counts"]
            lines.append(f"{m.grid.label:<14}{m.controller:<11}{m.gains_label:<7}{s['n']:>6}"
                         f"{_pct(s['success_rate']):>9}{_pct(s['caught_rate']):>9}"
                         f"{c['diverged']:>9}{c['singular']:>9}"
                         f"{s['time_to_catch']['mean']:>9.2f}"
                         f"{s['peak_wheel_torque']['median']:>9.3g}"
                         f"{s['trajectories_per_second']:>9.0f}")
    for g in sr.gain_maps:
        lines.append(f"gain map {g.names[0]} x {g.names[1]} ({g.controller}, others "
                     f"{g.gains_label}; {g.success.size} pairs, base start): success "
                     f"{_pct(g.success_rate)}")
    if sr.tuned:
        t = sr.tuned
        lines.append("tuned hybrid gains: " + ", ".join(f"{k} = {v:.4g}" for k, v in
                                                         t.gains.items())
                     + f", rho_in = {t.rho_in:.4g} (objective {t.objective:.4f}, {t.nfev} "
                     f"candidates, {t.trajectories} runs, {t.wall_time:.1f} s)")
        for part in ("train", "validation"):
            d = getattr(t, part)
            lines.append(f"  {part:<10} success within torque bound: paper "
                         f"{_pct(d['paper']['success_within_torque_bound'])}, tuned "
                         f"{_pct(d['tuned']['success_within_torque_bound'])}")
        if t.robust:
            r = t.robust
            lines.append(f"  robust     (+-{100 * r['tuned']['error']:.0f} % in M, m, J, l; "
                         f"{r['tuned']['n_sets']} sets x {r['tuned']['n_starts']} starts): paper "
                         f"{_pct(r['paper']['robust_success'])}, tuned "
                         f"{_pct(r['tuned']['robust_success'])} (worst "
                         f"{r['tuned']['worst_set']}: {_pct(r['tuned']['worst'])})")
        if t.damping:
            d = t.damping
            lines.append(f"  damping ratio of the position loop (min over M_eff in [M, M+m]; "
                         f"paper requires >= 1): paper {d['paper']['zeta_min']:.3g}, tuned "
                         f"{d['tuned']['zeta_min']:.3g}")
    return "\n".join(lines)


def claims_text(claims: list) -> str:
    """One line per claim: id, verdict, summary."""
    return "\n".join(f"{c.id}: {c.verdict} -- {c.summary}" for c in claims)


# ---------------------------------------------------------------- report section
def benchmark_table() -> tuple[Table | None, dict | None]:
    """The table of the latest ``make bench`` results (``None`` if there are none)."""
    if not BENCH_FILE.exists():
        return None, None
    try:
        doc = json.loads(BENCH_FILE.read_text())
    except (OSError, json.JSONDecodeError):
        return None, None
    rows = [[r.get("name", ""), r.get("n", ""), r.get("accuracy", ""),
             r.get("traj_per_s", ""), r.get("ratio", ""), r.get("target", ""),
             r.get("note", "")] for r in doc.get("table", [])]
    mach = doc.get("machine", {})
    note = (f"From benchmarks/results/latest.json, written {doc.get('date', '?')} on "
            f"{mach.get('cpus', '?')} cores ({mach.get('cpu', '')}); `make bench` "
            f"regenerates it. Workload: {doc.get('workload', '')}")
    return Table("Benchmark (latest `make bench`)", ["case", "N", "max final-state error",
                                                     "trajectories/s", "ratio", "target",
                                                     "note"], rows, note=note), doc


def map_figure(sr: SweepRun, grid_label: str) -> FigureData | None:
    """Figure data of the basin maps of one grid (``None`` if the run has none)."""
    maps = [m for m in sr.maps if m.grid.label == grid_label]
    if not maps:
        return None
    g = maps[0].grid
    panels = []
    for m in maps:
        cls = classify(m.result).reshape(g.shape)
        tc = np.where(m.result.success, m.result.t_catch, np.nan).reshape(g.shape)
        panels.append({"title": f"{m.controller} ({m.gains_label} gains)",
                       "classes": cls.tolist(), "t_catch": tc.tolist(),
                       "success_rate": m.summary["success_rate"]})
    return FigureData(f"basin_{grid_label}", "sweep.basins",
                      f"Basins of attraction over ({g.axes[0].name}0, {g.axes[1].name}0), other "
                      "coordinates from the base state: outcome per start (success = caught "
                      "upright at the origin within the horizon).",
                      {"x": g.axes[0].values().tolist(), "y": g.axes[1].values().tolist(),
                       "xlabel": g.axes[0].name + "0", "ylabel": g.axes[1].name + "0",
                       "classes": list(CLASS_NAMES), "panels": panels})


def _intro(study: SweepStudy) -> list[str]:
    ctx, st, lv, stem = study.ctx, study.ctx.settings, study.ctx.levels, study.stem
    where = stem.relative_to(Path.cwd()) if stem.is_relative_to(Path.cwd()) else stem
    return [
        "Thousands of closed-loop runs on the compiled batch simulator "
        "(analysis/simulation/batch: CasADi-generated C for the derived plant, the laws and "
        "the LQR, with a Dormand-Prince integrator loop in C and located events). Horizon "
        f"{st.t_final:g} s, {st.method} at rtol {st.rtol:g}, atol {st.atol:g}. A start is a "
        f"success when it is caught upright at the origin within the horizon: it enters the "
        f"catch set V_c <= {ctx.catch.catch_level:g} (V = z' P z of the catch LQR with the "
        f"heading error taken as zero), stays there {ctx.catch.dwell:g} s, and ends within "
        f"{ctx.catch.origin_tol:g} m of the origin. 'singular' means the robot reached "
        f"x^2 + y^2 < {ctx.bounds.singular_radius:g}^2 m^2 under a swing-up law, where the "
        "desired heading (31) atan2(y, x) is undefined: with the heading aligned to the "
        "radial line and the PD force along it, the paper's controller drives the robot "
        "straight through the origin.",
        f"Hybrid controller (analysis/control/hybrid.py's rule): swing-up by the "
        f"{ctx.swing_law} law until V_c <= rho_in = {lv.rho_in:.4g}, then the LQR with the "
        f"heading reference frozen at the switch, back to swing-up if V > rho_out = "
        f"{lv.rho_out:.4g} (levels: {lv.source}). For comparison, the simulated LQR level "
        f"(largest rho with all {lv.roa_starts} seeded starts on V = rho caught) is "
        f"{lv.rho_sim:.4g}; the tuning searches the switch level too.",
        "Maps: the (theta0, thetadot0) and (x0, y0) planes through the base state "
        f"{dict(zip(STATE_NAMES, np.round(st.resolved_base_state, 4).tolist(), strict=True))} "
        "(the config's initial state unless [sweep] base_state is set). Two-gain maps: the "
        f"base start over (k_p, k_v) and (k_E, rho_in), {st.gain_map_n} log-spaced values "
        "per axis within the tuning bounds, the other gains the paper's (or the tuned ones). "
        f"The tuning uses {st.n_starts} seeded random starts (x, y in [-{st.start_xy:g}, "
        f"{st.start_xy:g}] m, psi, theta in [-pi, pi], v, psid, thetad in "
        f"[-{st.start_rate:g}, {st.start_rate:g}]); the tuned gains are validated on "
        f"{st.n_validate} other seeded starts, and scored (with the paper's gains beside "
        f"them) on the first {st.robust_starts} of those under +-{100 * st.robust_error:g} % "
        f"in each of M, m, J, l: the 16 corners and {st.robust_samples} seeded samples of "
        "that box (controller and catch LQR at their nominal design). The damping ratio of "
        "the position loop M_eff s'' + k_v s' + k_p s = 0 (analysis/studies/"
        "stability_heading.py damping_ratio; M_eff in [M, M + m]) is set against the "
        "paper's critical-damping requirement zeta >= 1.",
        ("Results reused from " if study.reused else "Results computed and saved to ")
        + f"{where}.npz (+ .json sidecar).",
    ]


def _tables(study: SweepStudy, repro: str) -> list[Table]:
    ctx, sr, st = study.ctx, study.run, study.ctx.settings
    rows = []
    for m in sr.maps:
        s = m.summary
        c = s["status_counts"]
        rows.append([m.grid.label, m.controller, m.gains_label, s["n"],
                     f"{100 * s['success_rate']:.1f}", f"{100 * s['caught_rate']:.1f}",
                     c["diverged"], c["singular"], c["horizon"],
                     f"{s['time_to_catch']['mean']:.2f}",
                     f"{s['peak_wheel_torque']['median']:.3g}",
                     f"{s['peak_displacement']['median']:.3g}",
                     f"{s['final_sideways_abs']['median']:.3g}",
                     f"{s['wall_time']:.2f}"])
    tables = [Table("Basin maps", ["map", "controller", "gains", "starts", "success %",
                                   "caught %", "diverged", "singular", "not caught",
                                   "mean t_catch [s]", "median peak wheel torque [N m]",
                                   "median peak displacement [m]",
                                   "median |final sideways| [m]", "wall [s]"], rows,
                    note="success: caught upright and within origin_tol of the origin; "
                         "caught %: caught anywhere (the sideways offset is "
                         "uncontrollable for the linear catch).")]
    if sr.gain_maps:
        grows = []
        for g in sr.gain_maps:
            i0, i1 = (TUNED_PARAMS.index(n) for n in g.names)
            grows.append([f"{g.names[0]} x {g.names[1]}", g.controller, g.gains_label,
                          f"{g.base[i0]:.4g}, {g.base[i1]:.4g}", g.success.size,
                          f"{100 * g.success_rate:.1f}", _success_box(g)])
        tables.append(Table(
            "Two-gain maps of the base start (the Section 4 start)",
            ["gains varied", "controller", "other gains", "centre (the base values)",
             "pairs", "success %", "successful range"], grows,
            note=f"{st.gain_map_n} x {st.gain_map_n} log-spaced values within the tuning "
                 "bounds; 'successful range' is the box spanned by the pairs under which the "
                 "base start is caught upright at the origin within the horizon."))
    if sr.tuned:
        t = sr.tuned
        trow = []
        for label, gv, rho in (("paper", dict(zip(GAIN_NAMES, ctx.gains.tolist(),
                                                  strict=True)), ctx.catch.rho_in),
                               ("tuned", t.gains, t.rho_in)):
            tr, va = t.train[label], t.validation[label]
            rob, dmp = t.robust.get(label, {}), t.damping.get(label, {})
            trow.append([label] + [f"{gv[g]:.4g}" for g in GAIN_NAMES] + [
                f"{rho:.4g}", f"{ctx.hysteresis * rho:.4g}",
                f"{100 * tr['success_within_torque_bound']:.1f}",
                f"{100 * va['success_within_torque_bound']:.1f}",
                _fmt(rob.get("robust_success"), 100, ".1f"),
                (f"{rob['worst_set']}: {100 * rob['worst']:.1f}" if rob else "-"),
                _fmt(dmp.get("zeta_min"), 1, ".3g"),
                ("yes" if dmp.get("meets_requirement") else "no") if dmp else "-",
                f"{va['time_to_catch']['mean']:.2f}",
                f"{va['peak_wheel_torque']['median']:.3g}"])
        err = 100 * st.robust_error
        tables.append(Table(
            "Tuned hybrid gains beside the paper's", ["gains"] + list(GAIN_NAMES) + [
                "rho_in", "rho_out", f"success % within {st.torque_bound:g} N m (tuning starts)",
                f"success % within {st.torque_bound:g} N m (validation starts)",
                f"robust success % (+-{err:g} % in M, m, J, l)", "worst parameter set %",
                "damping ratio zeta (min over M_eff)", "zeta >= 1 (paper)",
                "mean t_catch [s] (validation)", "median peak wheel torque [N m]"], trow,
            note=(f"Objective: maximise the share of the {t.settings.get('n_starts')} seeded "
                  f"starts caught upright at the origin with peak wheel torque <= "
                  f"{st.torque_bound:g} N m, then minimise the mean time to catch; "
                  f"{t.settings.get('optimizer')} (seed {st.tune_seed}, popsize "
                  f"{st.tune_popsize}, maxiter {st.tune_maxiter}, polish=False), "
                  f"{t.nfev} candidates, {t.trajectories} runs, {t.wall_time:.1f} s. Reproduce:"
                  f" {repro} --grid theta,xy --controller hybrid --tune")))
    return tables


def _fmt(v, scale: float, spec: str) -> str:
    return "-" if v is None else format(scale * v, spec)


def _success_box(g: GainMap) -> str:
    if not g.success.any():
        return "none"
    rows, cols = np.nonzero(g.success)
    return (f"{g.names[0]} {g.values0[cols.min()]:.3g}..{g.values0[cols.max()]:.3g}, "
            f"{g.names[1]} {g.values1[rows.min()]:.3g}..{g.values1[rows.max()]:.3g}")


def gain_map_figure(study: SweepStudy) -> FigureData | None:
    """Figure data of the two-gain maps (``None`` if the run has none)."""
    sr, ctx = study.run, study.ctx
    if not sr.gain_maps:
        return None
    M, m = float(ctx.params[0]), float(ctx.params[1])
    paper = np.append(ctx.gains, ctx.catch.rho_in)
    tuned = None if sr.tuned is None else np.append(sr.tuned.vector(), sr.tuned.rho_in)
    panels = []
    for g in sr.gain_maps:
        i0, i1 = (TUNED_PARAMS.index(n) for n in g.names)
        marks = {"paper": [float(paper[i0]), float(paper[i1])]}
        if tuned is not None:
            marks["tuned"] = [float(tuned[i0]), float(tuned[i1])]
        panels.append({"title": f"{g.controller} (others {g.gains_label})",
                       "x": g.values0.tolist(), "y": g.values1.tolist(),
                       "xlabel": g.names[0], "ylabel": g.names[1],
                       "classes": gain_map_classes(g).tolist(), "success_rate": g.success_rate,
                       "marks": marks, "critical_damping": g.names == ("k_p", "k_v")})
    return FigureData("gain_maps", "sweep.gains",
                      "Two-gain maps of the base start (the Section 4 start): outcome per gain "
                      "pair, the other gains at the paper's or the tuned values; markers at the "
                      "paper's and the tuned gains; on (k_p, k_v) the curve zeta = 1 at "
                      "M_eff = M + m (critical damping, k_v = 2 sqrt(k_p (M + m))).",
                      {"classes": list(CLASS_NAMES), "M_eff": M + m, "panels": panels})


def _agreement_table(check: dict[str, Any]) -> Table:
    return Table(
        "Batch simulator vs the reference path",
        ["method", "rtol", "starts", "max relative final-state error", "same status",
         "batch RHS evaluations / trajectory"],
        [[r["method"], f"{r['rtol']:g}", r["n"], f"{r['max_rel_error']:.2e}",
          r["same_status"], f"{r['nfev_per_traj']:.0f}"] for r in check["rows"]],
        note=f"Reference: scipy solve_ivp DOP853, rtol = atol = 1e-12, on the CasADi closed loop "
             f"(corrected law, paper gains) with the same terminal events; seeded starts "
             f"(x, y in [-10, 10] m), horizon {check['t_final']:g} s; error "
             "max |x - x_ref| / (1 + |x_ref|). tests/simulation/test_batch.py checks this and "
             "the event times against closed forms.")


def report_section(config: Config, quick: bool = False) -> SectionResult:
    """Section "Basins and tuning": maps, gain maps, tuning, benchmark table, claims."""
    t0 = time.perf_counter()
    study = report_study(config, quick)
    repro = reproduce(config, quick)
    sr = study.run
    intro = _intro(study)
    tables = _tables(study, repro)
    figures = [f for f in (map_figure(sr, "theta"), map_figure(sr, "xy")) if f]
    gm = gain_map_figure(study)
    if gm is not None:
        figures.append(gm)
    bench, bench_doc = benchmark_table()
    if bench is not None:
        tables.append(bench)
    else:
        intro.append("No benchmark results yet (benchmarks/results/latest.json is written by "
                     "`make bench`).")
    claims = decide_all(study, repro)
    tables.append(_agreement_table(study.agreement))
    data = {"run": run_json(sr, study.ctx), "reused": study.reused, "benchmark": bench_doc,
            "seconds": time.perf_counter() - t0}
    return SectionResult(SECTION_KEY, SECTION_TITLE, SECTION_ORDER, intro, claims, tables,
                         figures, data)

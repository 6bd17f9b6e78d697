"""The workloads of ``make bench``: what users run on the batch simulator.

W1 ``paper``
    Today's workload (issue 7): the corrected law with the paper's gains and
    parameters, horizon 20 s, seeded random starts, the terminal events of the
    ``[simulate]`` defaults.  With the paper's gains every start diverges or
    reaches the heading singularity within a few seconds (early stops).
W2 ``full_horizon``
    The same loop with ``k_p = k_v = 0`` (the other gains the paper's); only the
    starts that run the whole 20 s horizon are kept.
W3 ``tuned_hybrid``
    The hybrid controller of the sweep (swing-up, switch to the catch LQR, catch
    at the origin) with tuned gains and switch level: those of the newest saved
    full report sweep in ``build/sweep/report_full_*.json`` when there is one,
    else :data:`TUNED_FALLBACK` (the values of such a run); catch set, LQR,
    hysteresis, wheels and bounds from the sweep context of the paper config
    (:func:`analysis.studies.sweep.basins.context`), the sweep's integrator tolerances.

Peers integrate each start over the *same* spans as the batch run of that
start, without events: one swing-up segment ``[0, t_end]`` (W1, W2), or, for
W3, swing-up on ``[0, t_switch]`` then the LQR with ``psi_ref`` frozen at the
peer's own heading at ``t_switch`` on ``[t_switch, t_end]`` (only the starts
the batch catches after exactly one switch).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from analysis.simulation import batch

SEED = 20260707
PAPER_GAINS = np.array([1.0, 0.8, 0.16, 1.0, 2.0])
GAIN_NAMES = ("k_E", "k_p", "k_v", "k_psi", "k_psidot")
TUNED_FALLBACK = {"k_E": 8.624206943169815, "k_p": 1.520964820856739, "k_v": 3.434151224242849,
                  "k_psi": 1.2086384209663241, "k_psidot": 1.4025060366041353,
                  "rho_in": 0.9439122489796435}
"""Tuned hybrid gains and switch level (a full report sweep of the paper config)."""
SWEEP_DIR = Path("build") / "sweep"


@dataclass
class Workload:
    """One benchmark workload: starts, loop, and the spans the peers integrate."""

    key: str
    title: str
    X: np.ndarray
    params: np.ndarray
    gains: np.ndarray
    sim_kwargs: dict
    description: str
    source: str = ""
    catch: batch.CatchSpec | None = None
    T: np.ndarray | None = None           # end time of each start (from the batch run)
    t_switch: np.ndarray | None = None    # W3: switch time of each start (NaN: none)
    info: dict = field(default_factory=dict)

    @property
    def hybrid(self) -> bool:
        return self.catch is not None

    def simulate(self, X=None, *, method: str | None = None, rtol=None, atol=None,
                 workers=1, t_final=None, bounds=None, **extra) -> batch.BatchResult:
        kw = dict(self.sim_kwargs, **extra)
        if method is not None:
            kw.update(method=method, rtol=rtol, atol=atol)
        if t_final is not None:
            kw["t_final"] = t_final
        if bounds is not None:
            kw["bounds"] = bounds
        return batch.simulate_batch(self.X if X is None else X, self.params, self.gains,
                                    workers=workers, progress=False, **kw)

    def subset(self, idx) -> Workload:
        idx = np.asarray(idx)
        return dataclasses.replace(
            self, X=self.X[idx], T=None if self.T is None else self.T[idx],
            t_switch=None if self.t_switch is None else self.t_switch[idx])


def tuned_values(sweep_dir: Path = SWEEP_DIR) -> tuple[dict, str]:
    """Tuned gains + ``rho_in`` of the newest full report sweep, else the fallback."""
    best = None
    for f in sorted(Path(sweep_dir).glob("report_full_*.json")):
        try:
            d = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        t = d.get("tuned") or {}
        g = t.get("gains") or {}
        if all(k in g for k in GAIN_NAMES) and "rho_in" in t:
            if best is None or str(d.get("written", "")) > best[2]:
                best = ({**{k: float(g[k]) for k in GAIN_NAMES}, "rho_in": float(t["rho_in"])},
                        f"saved sweep {f}", str(d.get("written", "")))
    if best is None:
        return dict(TUNED_FALLBACK), "fixed documented set (benchmarks.workloads.TUNED_FALLBACK)"
    return best[0], best[1]


def build(n: int, quick: bool = False) -> list[Workload]:
    """W1, W2, W3 on ``n`` seeded starts (W2 keeps only its full-horizon starts)."""
    from analysis.config.schema import load
    from analysis.config.sections.sweep import SweepSettings
    from analysis.studies.sweep import basins

    cfg = load()
    params = np.asarray(cfg.params.as_tuple(), float)
    X = batch.seeded_starts(n, SEED)
    simk = dict(controller="corrected", t_final=20.0, method="RK45", rtol=1e-6, atol=1e-9)
    box = (f"N = {n} seeded starts (seed {SEED}; x, y in [-30, 30] m, psi, theta in [-pi, pi], "
           "rates in [-1, 1])")
    w1 = Workload("W1", "W1 paper gains (early stops)", X, params, PAPER_GAINS.copy(), simk,
                  f"corrected law, paper gains/params, horizon 20 s, {box}, [simulate] events")
    g2 = PAPER_GAINS.copy()
    g2[1] = g2[2] = 0.0
    w2 = Workload("W2", "W2 k_p = k_v = 0 (full horizon)", X, params, g2, simk, "")
    r2 = w2.simulate(method="RK45", rtol=1e-6, atol=1e-9, workers=None)
    keep = np.flatnonzero(r2.status == batch.STATUS_NAMES.index("horizon"))
    w2 = w2.subset(keep)
    w2.description = (f"corrected law, k_p = k_v = 0, other gains paper, horizon 20 s; the "
                      f"{len(keep)} of the {n} starts that run the whole horizon")
    ctx = basins.context(cfg, SweepSettings.from_config(cfg, quick))
    tv, src = tuned_values()
    cs = dataclasses.replace(ctx.catch, rho_in=tv["rho_in"], rho_out=tv["rho_in"] * ctx.hysteresis)
    st = ctx.settings
    k3 = dict(controller="hybrid", catch=cs, swing_law=ctx.swing_law, wheels=ctx.wheels,
              bounds=ctx.bounds, t_final=st.t_final, method="RK45", rtol=st.rtol, atol=st.atol)
    g3 = np.array([tv[k] for k in GAIN_NAMES])
    w3 = Workload("W3", "W3 tuned hybrid (swing-up, switch, catch)", X, params, g3, k3,
                  f"hybrid ({ctx.swing_law} swing-up -> catch LQR), tuned gains "
                  + ", ".join(f"{k} {tv[k]:.4g}" for k in (*GAIN_NAMES, "rho_in"))
                  + f", rho_out {cs.rho_out:.4g}, catch level {cs.catch_level:g}, dwell "
                  f"{cs.dwell:g} s, horizon {st.t_final:g} s, {box}", source=src, catch=cs)
    w3.info["tuned"] = tv
    return [w1, w2, w3]

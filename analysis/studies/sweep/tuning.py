"""Gain tuning of the hybrid controller on the batch simulator (``sweep --tune``).

Seeded :func:`scipy.optimize.differential_evolution` (``polish=False``,
vectorised: one batch per generation; the paper's gains in the initial
population) over ``log10`` of the five gains and ``rho_in``, within the
``[sweep] bounds_*``, stopped by :class:`Stopping` (no improvement of the best objective
for ``tune_patience`` generations) or after ``tune_maxiter`` generations.  Objective
(minimised, :func:`objective_values`):
``-(successes within the wheel-torque bound)/N + 0.5/N * mean(time to catch,
t_final if not)/t_final`` -- lexicographic: first the success rate over the
seeded starts, then the mean time to catch.  The tuned gains are validated on a
second seeded set of starts (:func:`validate_tuned`), scored under +-``robust_error`` in
each of ``M, m, J, l`` (:func:`robust_score`: the 16 corners and seeded samples of that
box, the catch LQR kept at its nominal design), and their position-loop damping ratio is
set against the paper's critical-damping requirement ``zeta >= 1`` (:func:`damping`, by
:func:`analysis.studies.lyapunov.heading.damping_ratio` for ``M_eff`` in ``[M, M + m]``).

The two-gain maps (:func:`gain_map`, :func:`gain_maps`) show where the base start (the
Section 4 start) succeeds over ``(k_p, k_v)`` and ``(k_E, rho_in)``, the other gains the
paper's or the tuned ones.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import differential_evolution

from analysis.config.io import progress
from analysis.config.names import GAIN_NAMES
from analysis.config.sections.sweep import TUNED_PARAMS
from analysis.simulation import batch
from analysis.simulation import outcome as run_outcome
from analysis.simulation.outcome import RunOutcome
from analysis.studies.lyapunov.heading import damping_ratio
from analysis.studies.sweep.basins import (
    Context,
    GainMap,
    Recheck,
    TuneResult,
    map_outcomes,
    recheck,
    seeded_starts,
    summarize,
)

ROBUST_PARAMS: tuple[str, ...] = ("M", "m", "J", "l")
"""The parameters perturbed by +-``robust_error`` (the first four of ``(M, m, J, l, g)``)."""
GAIN_MAP_PAIRS: tuple[tuple[str, str], ...] = (("k_p", "k_v"), ("k_E", "rho_in"))
"""The two-gain maps (``(k_E, rho_in)`` only for the hybrid controller)."""
CRITICAL_DAMPING = 1.0
"""The paper's requirement on the position loop's damping ratio (critically damped)."""


def objective_values(res: batch.BatchResult, n_cand: int, n: int, t_final: float,
                     torque_bound: float) -> np.ndarray:
    """Objective of ``n_cand`` candidates from one batch of ``n_cand * n`` runs.

    Parameters
    ----------
    res : BatchResult
        Candidate ``c``'s runs are rows ``c * n .. (c + 1) * n - 1``.
    n_cand, n : int
        Candidates and starts per candidate.
    t_final : float
        Horizon [s] (the time charged for a start that is not a success).
    torque_bound : float
        Peak wheel torque [N m] above which a success does not count.

    Returns
    -------
    numpy.ndarray
        ``-(share of successes within the torque bound) + 0.5/n * mean time / t_final``.
    """
    tq = np.max(res.peak_wheel_torque, axis=1)
    ok = (res.success & (tq <= torque_bound)).reshape(n_cand, n)
    tc = np.where(ok, res.t_catch.reshape(n_cand, n), t_final)
    return -ok.mean(axis=1) + 0.5 / n * tc.mean(axis=1) / t_final


def tune(ctx: Context) -> TuneResult:
    """Seeded differential evolution of ``log10(k_E..k_psidot, rho_in)`` for the hybrid."""
    st = ctx.settings
    X = seeded_starts(ctx)
    n = X.shape[0]
    ratio = ctx.hysteresis
    bounds = [(math.log10(lo), math.log10(hi)) for lo, hi in st.tune_bounds]
    cert = ctx.levels.rho_certified
    if cert is not None:  # switch in only inside the certified coupled set
        bounds[-1] = (min(bounds[-1][0], math.log10(cert)), min(bounds[-1][1], math.log10(cert)))
    x_paper = np.log10(np.append(ctx.gains, ctx.catch.rho_in))
    lo_b, hi_b = np.array(bounds).T  # clipped a hair inside: scipy's rescaling of a point
    pad = 1e-9 * (hi_b - lo_b)        # on a bound can land at 1 + 2e-16 and be refused
    x_paper = np.clip(x_paper, lo_b + pad, hi_b - pad)
    P_train = None
    if st.tune_robust:  # start k on parameter set k mod (1 + 16 + samples): robust search
        P, _ = robust_param_sets(ctx.params, st.robust_error, st.robust_samples,
                                 st.robust_seed + 1)
        P_train = P[np.arange(n) % len(P)]
    count = {"traj": 0, "nfev": 0}
    history: list[float] = []
    t0 = time.perf_counter()

    def fun(Z: np.ndarray) -> np.ndarray:
        Z = np.asarray(Z, float)
        Z = Z.reshape(-1, 1) if Z.ndim == 1 else Z
        S = Z.shape[1]
        V = 10.0 ** Z
        G = np.repeat(V[:5].T, n, axis=0)
        rho = np.repeat(V[5], n)
        prm = ctx.params if P_train is None else np.tile(P_train, (S, 1))
        res = batch.simulate_batch(np.tile(X, (S, 1)), prm, G, controller="hybrid",
                                   rho_in=rho, rho_out=ratio * rho, label="tune",
                                   **ctx.sim_kwargs())
        count["traj"] += S * n
        count["nfev"] += S
        return objective_values(res, S, n, st.t_final, st.torque_bound)

    stop = Stopping(st.tune_patience, 0.1 / n)  # a tenth of one start's success

    def callback(intermediate_result):
        history.append(float(intermediate_result.fun))
        progress(f"[sweep] tune: generation {len(history)}/{st.tune_maxiter}, best objective "
                 f"{intermediate_result.fun:.4f} ({time.perf_counter() - t0:.1f} s)")
        return stop(history)

    out = differential_evolution(fun, bounds, seed=st.tune_seed, popsize=st.tune_popsize,
                                 maxiter=st.tune_maxiter, polish=False, vectorized=True,
                                 updating="deferred", x0=x_paper, tol=0.0, atol=0.0,
                                 callback=callback, init="latinhypercube")
    best = 10.0 ** out.x
    gains = dict(zip(GAIN_NAMES, best[:5].tolist(), strict=True))
    rho = float(best[5])
    kw = {k: v for k, v in ctx.sim_kwargs().items() if k != "catch"}

    def evaluate(Xs, g, r):
        return summarize(batch.simulate_batch(Xs, ctx.params, g, controller="hybrid",
                                              catch=ctx.catch, rho_in=r, rho_out=ratio * r,
                                              label="validate", **kw), st.torque_bound)

    Xv = seeded_starts(ctx, validation=True)
    robust = {"paper": robust_score(ctx, ctx.gains, ctx.catch.rho_in, Xv),
              "tuned": robust_score(ctx, best[:5], rho, Xv)}
    damp = {"paper": damping(ctx, ctx.gains[1], ctx.gains[2]),
            "tuned": damping(ctx, gains["k_p"], gains["k_v"])}
    train = {"paper": evaluate(X, ctx.gains, ctx.catch.rho_in),
             "tuned": evaluate(X, best[:5], rho)}
    val = {"paper": evaluate(Xv, ctx.gains, ctx.catch.rho_in),
           "tuned": evaluate(Xv, best[:5], rho)}
    settings = {"optimizer": "scipy.optimize.differential_evolution", "seed": st.tune_seed,
                "popsize": st.tune_popsize, "maxiter": st.tune_maxiter, "polish": False,
                "patience": st.tune_patience, "generations": len(history),
                "stopping": stop.describe(history, st.tune_maxiter),
                "init": "latinhypercube (paper gains as x0)", "n_starts": n, "seed_starts":
                st.seed, "n_validate": Xv.shape[0], "validation_seed": st.validation_seed,
                "torque_bound": st.torque_bound,
                "bounds": dict(zip(TUNED_PARAMS, [tuple(10.0 ** np.array(b)) for b in bounds],
                                   strict=True)),
                "rho_in_cap": (f"rho_in <= the certified coupled level {cert:.6g}"
                               if cert is not None else "no certified level: rho_in not capped"),
                "variables": "log10 of k_E, k_p, k_v, k_psi, k_psidot, rho_in",
                "rho_out": f"{ratio:g} x rho_in", "swing_law": ctx.swing_law,
                "robust_search": (f"start k on parameter set k mod {len(P)} (nominal, 16 corners, "
                                  f"{st.robust_samples} samples of +-{st.robust_error:g} in M, "
                                  f"m, J, l; seed {st.robust_seed + 1})"
                                  if st.tune_robust else "nominal parameters only")}
    return TuneResult(gains, rho, float(out.fun), train, val, history, count["nfev"],
                      count["traj"], str(out.message), time.perf_counter() - t0, settings,
                      robust, damp)


@dataclass(frozen=True)
class Stopping:
    """The tuner's stopping rule: stop when the best objective has not improved (by more
    than :attr:`min_gain`; the tuner uses a tenth of one start's success, so a shorter mean
    time to catch alone does not keep the search going) for :attr:`patience` generations
    (else at ``maxiter``)."""

    patience: int
    min_gain: float = 1e-9

    def stalled(self, history: list[float]) -> int:
        """Generations since the best objective last improved."""
        best, since = float("inf"), 0
        for f in history:
            if f < best - self.min_gain:
                best, since = f, 0
            else:
                since += 1
        return since

    def __call__(self, history: list[float]) -> bool:
        return self.stalled(history) >= self.patience

    def describe(self, history: list[float], maxiter: int) -> str:
        """Why the search stopped, in words."""
        rule = (f"stop when the best objective has not improved by more than "
                f"{self.min_gain:.3g} for {self.patience} generations, else after {maxiter}")
        if self(history):
            return f"{rule}: converged after {len(history)} generations"
        return f"{rule}: reached {len(history)} generations (not converged by the rule)"


def robust_param_sets(params: np.ndarray, rel: float, n_samples: int, seed: int
                      ) -> tuple[np.ndarray, list[str]]:
    """The nominal parameters, the 16 corners of ``+-rel`` in ``M, m, J, l`` and
    ``n_samples`` seeded uniform samples of that box (rows of ``(M, m, J, l, g)``)."""
    p = np.asarray(params, float)
    rows, labels = [p.copy()], ["nominal"]
    for signs in itertools.product((-1.0, 1.0), repeat=len(ROBUST_PARAMS)):
        q = p.copy()
        q[:4] *= 1.0 + rel * np.array(signs)
        rows.append(q)
        labels.append("corner " + " ".join(f"{n}{'+' if sg > 0 else '-'}"
                                           for n, sg in zip(ROBUST_PARAMS, signs, strict=True)))
    rng = np.random.default_rng(seed)
    for k, f in enumerate(rng.uniform(-rel, rel, (n_samples, len(ROBUST_PARAMS)))):
        q = p.copy()
        q[:4] *= 1.0 + f
        rows.append(q)
        labels.append(f"sample {k}")
    return np.array(rows), labels


def robust_score(ctx: Context, gains, rho_in: float, Xv: np.ndarray) -> dict[str, Any]:
    """Success within the torque bound of a gain set, nominally and under parameter errors.

    The first ``robust_starts`` of the validation starts ``Xv`` are run on every parameter
    set of :func:`robust_param_sets` (controller and catch LQR at their nominal design).

    Returns
    -------
    dict
        ``nominal`` (rate on the nominal plant), ``robust_success`` (rate over every
        perturbed set and start), ``worst`` and ``worst_set`` (the perturbed set with the
        lowest rate), ``per_set`` rates with ``labels``, ``n_starts``, ``n_sets``,
        ``error``, ``params``.
    """
    st = ctx.settings
    X = Xv[:st.robust_starts]
    n = X.shape[0]
    P, labels = robust_param_sets(ctx.params, st.robust_error, st.robust_samples,
                                  st.robust_seed)
    res = batch.simulate_batch(np.tile(X, (len(P), 1)), np.repeat(P, n, axis=0), gains,
                               controller="hybrid", rho_in=rho_in,
                               rho_out=ctx.hysteresis * rho_in, label="robust",
                               **ctx.sim_kwargs())
    tq = np.max(res.peak_wheel_torque, axis=1)
    ok = (res.success & (tq <= st.torque_bound)).reshape(len(P), n)
    rates = ok.mean(axis=1)
    w = 1 + int(np.argmin(rates[1:]))
    return {"nominal": float(rates[0]), "robust_success": float(ok[1:].mean()),
            "worst": float(rates[w]), "worst_set": labels[w], "per_set": rates.tolist(),
            "labels": labels, "n_starts": n, "n_sets": len(P) - 1, "error": st.robust_error,
            "params": list(ROBUST_PARAMS), "seed": st.robust_seed}


def damping(ctx: Context, k_p: float, k_v: float) -> dict[str, Any]:
    """Damping ratio of the position loop ``M_eff s'' + k_v s' + k_p s = 0`` for ``M_eff``
    at ``M`` and ``M + m`` against the paper's requirement ``zeta >= 1``."""
    M, m = float(ctx.params[0]), float(ctx.params[1])
    lo, hi = damping_ratio(float(k_p), float(k_v), M), damping_ratio(float(k_p), float(k_v),
                                                                     M + m)
    z = min(lo["zeta"], hi["zeta"])
    return {"k_p": float(k_p), "k_v": float(k_v), "zeta_at_M": lo["zeta"],
            "zeta_at_M_plus_m": hi["zeta"], "zeta_min": z, "required": CRITICAL_DAMPING,
            "meets_requirement": bool(z >= CRITICAL_DAMPING),
            "k_v_required": 2 * math.sqrt(float(k_p) * (M + m))}


def gain_map(ctx: Context, controller: str, names: tuple[str, str], base,
             gains_label: str = "paper") -> GainMap:
    """The base start under ``controller`` over two of :data:`TUNED_PARAMS` (each
    ``gain_map_n`` log-spaced values within its ``bounds_*``), the others from ``base``
    (gains then ``rho_in``)."""
    st = ctx.settings
    i0, i1 = TUNED_PARAMS.index(names[0]), TUNED_PARAMS.index(names[1])
    v0 = np.geomspace(*st.tune_bounds[i0], st.gain_map_n)
    v1 = np.geomspace(*st.tune_bounds[i1], st.gain_map_n)
    A0, A1 = np.meshgrid(v0, v1)
    V = np.tile(np.asarray(base, float), (A0.size, 1))
    V[:, i0], V[:, i1] = A0.ravel(), A1.ravel()
    X = np.tile(np.asarray(st.resolved_base_state, float), (A0.size, 1))
    res = batch.simulate_batch(X, ctx.params, V[:, :5], controller=controller, rho_in=V[:, 5],
                               rho_out=ctx.hysteresis * V[:, 5],
                               label=f"gain map {names[0]}-{names[1]} {controller}",
                               **ctx.sim_kwargs())
    shape = A0.shape
    return GainMap(controller, gains_label, tuple(names), v0, v1, np.asarray(base, float),
                   res.status.reshape(shape), res.success.reshape(shape),
                   np.where(res.success, res.t_catch, np.nan).reshape(shape), res.wall_time)


def gain_maps(ctx: Context, controllers: tuple[str, ...], tuned: TuneResult | None
              ) -> list[GainMap]:
    """The :data:`GAIN_MAP_PAIRS` maps: ``(k_p, k_v)`` for every controller and
    ``(k_E, rho_in)`` for the hybrid, around the paper's gains, and both for the hybrid
    around the tuned gains when there are any."""
    paper = np.append(ctx.gains, ctx.catch.rho_in)
    out = []
    for c in controllers:
        for pair in GAIN_MAP_PAIRS:
            if c == "hybrid" or "rho_in" not in pair:
                out.append(gain_map(ctx, c, pair, paper))
    if tuned is not None and "hybrid" in controllers:
        for pair in GAIN_MAP_PAIRS:
            out.append(gain_map(ctx, "hybrid", pair, np.append(tuned.vector(), tuned.rho_in),
                                "tuned"))
    return out


@dataclass
class TunedValidation:
    """The tuned hybrid on the held-out validation starts.

    Attributes
    ----------
    starts : array (N, 7)
        The validation starts.
    result : BatchResult
    ok : array of bool
        Success with peak wheel torque within the bound.
    rate : float
        Mean of ``ok``.
    index : int or None
        First start that is not ``ok``.
    recheck : Recheck or None
        That start re-simulated with the tight integrator.
    outcomes : list of RunOutcome or None
        Every validation run's outcome (:func:`~analysis.studies.sweep.basins.map_outcomes`,
        the one table of :mod:`analysis.simulation.outcome`).
    """

    starts: np.ndarray
    result: batch.BatchResult
    ok: np.ndarray
    rate: float
    index: int | None
    recheck: Recheck | None
    outcomes: list[RunOutcome] | None = None

    def outcome_counts(self) -> dict[str, int]:
        """``{outcome: number of validation runs}`` (:func:`analysis.simulation.outcome.counts`)."""
        return run_outcome.counts(self.outcomes)


def validate_tuned(ctx: Context, t: TuneResult) -> TunedValidation:
    """Run the tuned gains on the validation starts; re-check the first failure tightly."""
    Xv = seeded_starts(ctx, validation=True)
    ratio = ctx.hysteresis
    res = batch.simulate_batch(Xv, ctx.params, t.vector(), controller="hybrid",
                               rho_in=t.rho_in, rho_out=ratio * t.rho_in,
                               label="validate", **ctx.sim_kwargs())
    ok = res.success & (np.max(res.peak_wheel_torque, axis=1) <= ctx.settings.torque_bound)
    index = None if ok.all() else int(np.flatnonzero(~ok)[0])
    rc = None if index is None else recheck(ctx, Xv[index], "hybrid", t.vector(), t.rho_in,
                                        ratio * t.rho_in)
    return TunedValidation(Xv, res, ok, float(np.mean(ok)), index, rc,
                           map_outcomes(ctx, res, Xv, "hybrid", t.vector()))

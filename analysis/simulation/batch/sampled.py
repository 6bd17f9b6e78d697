"""Sampled runs of the compiled batch simulator: time series on a grid and switch logs.

A sampled run (``simulate_batch(..., t_eval=grid)``) is the same compiled loop with the same
steps as an unsampled one (:mod:`analysis.simulation.batch.run`); in addition, each trajectory
records

* the state at every grid point inside each accepted step -- from the integrator's
  continuous extension (RK45: 4th order, DOP853: 7th order, the interpolants of
  :mod:`scipy.integrate`), the state itself at a step end and the initial state at
  ``t = 0`` -- with the mode (0 swing-up, 1 LQR) and the ``psi_ref`` of that step (a grid
  point at a switch time belongs to the step that ends there: the mode *before* the switch);
  a step truncated by an event (switch, divergence, singularity, catch confirmation) is
  sampled up to the event time only;
* a log of its switches (time, kind :data:`~analysis.simulation.batch.layout.SWITCH_KINDS`,
  state, ``psi_ref`` after the switch), at most ``max_switches + 1`` (the last one the
  switch that made the run ``chattering``).

Grid points after the end of a trajectory (an event ended it) are not reached:
:attr:`SampledOutput.n_samples` counts those reached, the others are NaN (mode ``-1``).
The only cost of sampling is the continuous extension of the steps that hold grid points
(for DOP853 three more right-hand-side evaluations each, counted in ``nfev``, as
:func:`scipy.integrate.solve_ivp` counts them); the unsampled path does not test for it
beyond one pointer per step.  A sampled batch runs in the calling thread, in one chunk
(it is meant for the few trajectories one plots).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.simulation.batch.build import run_chunk_sampled
from analysis.simulation.batch.layout import (
    NX,
    OPT_FIELDS,
    OUT_FIELDS,
    SMP_INDEX,
    SWITCH_KINDS,
    SWL_INDEX,
    BatchError,
)

MAX_EVAL = 10_000_000
"""Largest grid of a sampled run (points)."""


def check_t_eval(t_eval, t_final: float) -> np.ndarray:
    """The grid of a sampled run as a float array, validated.

    Raises
    ------
    BatchError
        Not a 1-d array of 1 to :data:`MAX_EVAL` finite times, not sorted (non-decreasing), or
        outside ``[0, t_final]``.
    """
    te = np.asarray(t_eval, dtype=float)
    if te.ndim != 1 or not 1 <= te.shape[0] <= MAX_EVAL:
        raise BatchError(f"t_eval: must be a 1-d array of 1 to {MAX_EVAL} times, got shape "
                         f"{te.shape}")
    if not np.all(np.isfinite(te)):
        raise BatchError("t_eval: all times must be finite (allowed range [0, t_final])")
    if np.any(np.diff(te) < 0):
        raise BatchError("t_eval: must be sorted (non-decreasing)")
    if te[0] < 0 or te[-1] > t_final:
        raise BatchError(f"t_eval: times must lie in [0, t_final] = [0, {t_final:g}] s, got "
                         f"[{te[0]:g}, {te[-1]:g}]")
    return np.ascontiguousarray(te)


@dataclass
class SampledOutput:
    """Time series and switch logs of a sampled batch (N trajectories, M grid points).

    Attributes
    ----------
    t_eval : array (M,)
        The grid [s].
    x : array (N, M, 7)
        Minimal state at the grid points (NaN after the end of the trajectory).
    mode : array (N, M) of int
        0 swing-up, 1 LQR; -1 after the end.
    psi_ref : array (N, M)
        ``psi_ref`` of the LQR of the step (in swing-up: the last one, or the initial
        heading / the given ``psi_ref`` before any catch); NaN after the end.
    n_samples : array (N,) of int
        Grid points reached (the first ``n_samples[i]`` are valid).
    switch_t, switch_psi_ref : array (N, S)
        Switch times [s] and ``psi_ref`` after each switch (S = ``max_switches + 1``; NaN
        past ``n_logged``).
    switch_kind : array (N, S) of int
        Index into :data:`SWITCH_KINDS` (-1 past ``n_logged``).
    switch_x : array (N, S, 7)
        State at each switch.
    n_logged : array (N,) of int
        Switches logged (``min(n_switches, S)``).
    """

    t_eval: np.ndarray
    x: np.ndarray
    mode: np.ndarray
    psi_ref: np.ndarray
    n_samples: np.ndarray
    switch_t: np.ndarray
    switch_kind: np.ndarray
    switch_x: np.ndarray
    switch_psi_ref: np.ndarray
    n_logged: np.ndarray

    @classmethod
    def from_raw(cls, t_eval: np.ndarray, samples: np.ndarray, switches: np.ndarray,
                 out: np.ndarray) -> SampledOutput:
        """The output of the raw C buffers
        (:func:`~analysis.simulation.batch.build.run_chunk_sampled`)."""
        col = {n: i for i, n in enumerate(OUT_FIELDS)}
        n_samples = out[:, col["n_samples"]].astype(int)
        n_logged = np.minimum(out[:, col["n_switches"]].astype(int), switches.shape[1])
        S, W = SMP_INDEX, SWL_INDEX
        m = samples[:, :, S["mode"]]
        k = switches[:, :, W["kind"]]
        return cls(t_eval=t_eval, x=samples[:, :, S["x"]:S["x"] + NX].copy(),
                   mode=np.where(np.isfinite(m), m, -1).astype(int),
                   psi_ref=samples[:, :, S["psi_ref"]].copy(), n_samples=n_samples,
                   switch_t=switches[:, :, W["t"]].copy(),
                   switch_kind=np.where(np.isfinite(k), k, -1).astype(int),
                   switch_x=switches[:, :, W["x"]:W["x"] + NX].copy(),
                   switch_psi_ref=switches[:, :, W["psi_ref"]].copy(), n_logged=n_logged)

    def series(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(t, x, mode, psi_ref)`` of trajectory ``i`` at the grid points it reached."""
        n = int(self.n_samples[i])
        return self.t_eval[:n], self.x[i, :n], self.mode[i, :n], self.psi_ref[i, :n]

    def switches(self, i: int) -> list[tuple[float, str, np.ndarray, float]]:
        """The switch log of trajectory ``i``: ``(t, kind, x, psi_ref)`` per switch."""
        return [(float(self.switch_t[i, j]), SWITCH_KINDS[self.switch_kind[i, j]],
                 self.switch_x[i, j].copy(), float(self.switch_psi_ref[i, j]))
                for j in range(int(self.n_logged[i]))]


def run_sampled(source: str, x0: np.ndarray, prm: np.ndarray, opt: np.ndarray,
                t_eval: np.ndarray) -> tuple[np.ndarray, np.ndarray, SampledOutput]:
    """Run a sampled batch in the calling thread: ``(out, status, SampledOutput)``.

    ``opt`` is the option vector of :func:`~analysis.simulation.batch.run.pack_inputs`;
    ``opt[n_eval]`` is set here from ``t_eval`` (validated by :func:`check_t_eval`).
    """
    o = {n: i for i, n in enumerate(OPT_FIELDS)}
    te = check_t_eval(t_eval, float(opt[o["t_final"]]))
    opt = np.array(opt, dtype=float)
    opt[o["n_eval"]] = te.shape[0]
    out, status, samples, switches = run_chunk_sampled(source, x0, prm, opt, te)
    if not math.isfinite(float(np.sum(out[:, 0]))):
        raise RuntimeError("sampled batch run: non-finite end times")
    return out, status, SampledOutput.from_raw(te, samples, switches, out)

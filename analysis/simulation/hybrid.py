"""Event-located simulation of the hybrid swing-up / LQR catch (:mod:`analysis.control.hybrid`).

One trajectory of the compiled batch simulator (:func:`analysis.simulation.batch.simulate_batch`,
``controller="hybrid"`` -- or ``"lqr"`` for ``start_mode="lqr"`` --, DOP853, sampled on
``n_out`` grid points by :mod:`analysis.simulation.batch.sampled`): mode switches are events
located on the integrator's continuous extension (the catch when ``V_c`` falls to ``rho_in``,
the release when ``V(x; psi_ref)`` rises to ``rho_out``; released inside the catch region:
caught again at once, a switch too; more than ``[hybrid] max_switches``: ``chattering``).
Terminal events also end a run: the ``[simulate]`` divergence bounds (positions, speed,
rates, ``|F|``, ``|tau|``) and the heading singularity of the swing-up law
(``x^2 + y^2 = r_s^2``), as in :mod:`analysis.simulation.single`.  The batch's catch
confirmation is off: the run covers the whole horizon.  The switch levels are given by the
caller (:func:`analysis.studies.roa.resolve_levels` derives them from the region of
attraction).  The former ``solve_ivp`` implementation is the reference of the tests
(:func:`analysis.simulation.batch.reference.reference_hybrid`).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from analysis.config import Config, check_initial_state
from analysis.config.sections.hybrid import HybridInputError, HybridSettings
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.simulate import SimulationSettings, wheels_from_config
from analysis.control import laws
from analysis.control.hybrid import CATCH, SWING, HybridLaw, Levels
from analysis.control.lqr import cached_design
from analysis.simulation.batch.layout import STATUS_NAMES as BATCH_STATUS
from analysis.simulation.batch.layout import BatchError
from analysis.simulation.batch.run import Bounds, CatchSpec, simulate_batch
from analysis.simulation.outcome import Continued, RunOutcome, classify_batch, lifted_bounds
from models import derivation
from models import dynamics as dyn
from models import symbols as s
from models.dynamics import MINIMAL_STATE

STATUSES = ("completed", "diverged", "singular", "chattering")
"""Statuses of a hybrid run."""


@lru_cache(maxsize=1)
def _wheel_torques():
    tl, tr = derivation.wheel_torques_from_inputs()
    return sp.lambdify((s.F, s.tau, s.d, s.R), [tl, tr], "numpy")


# ------------------------------------------------------------------ result
@dataclass
class SwitchEvent:
    """A mode switch: time, kind (``catch``/``release``), state (named), V, psi_ref."""

    t: float
    kind: str
    state: dict[str, float]
    V: float
    psi_ref: float


@dataclass
class HybridResult:
    """A hybrid run (compare :class:`scipy.integrate.OdeResult`).

    Attributes
    ----------
    status : {"completed", "diverged", "singular", "chattering"}
    message : str
    t : ndarray (N,)
        The ``n_out`` grid points the run reached, plus the state at each switch (before and
        after it, two samples at one time) and at a terminal event.
    x_min : ndarray (N, 7)
    mode : ndarray (N,) of int
        0 swing-up, 1 catch (LQR).
    F, tau, tau_l, tau_r : ndarray (N,)
        Inputs [N, N m] and wheel torques [N m].
    V : ndarray (N,)
        Catch value: ``V(x; psi_ref)`` in catch mode, ``V_c(x)`` in swing-up.
    switches : list of SwitchEvent
    psi_ref : float or None
        Reference heading of the last catch.
    levels : Levels
    law : str
    wheels : dict
    nfev : int
        Right-hand-side evaluations of the compiled integrator.
    seconds : float
    method : str
        The integrator (the batch simulator's DOP853).
    """

    status: str
    message: str
    t: np.ndarray
    x_min: np.ndarray
    mode: np.ndarray
    F: np.ndarray
    tau: np.ndarray
    tau_l: np.ndarray
    tau_r: np.ndarray
    V: np.ndarray
    switches: list[SwitchEvent]
    psi_ref: float | None
    levels: Levels
    law: str
    wheels: dict[str, float]
    gains: dict[str, float]
    t_final: float
    rtol: float
    atol: float
    nfev: int
    seconds: float
    tolerances: dict[str, float] = field(default_factory=dict)
    method: str = "DOP853"
    run_outcome: RunOutcome | None = None

    @property
    def switch_time(self) -> float | None:
        """Time of the first catch [s] (``None`` if never caught)."""
        return next((e.t for e in self.switches if e.kind == "catch"), None)

    def outcome(self) -> dict[str, Any]:
        """Final state, offsets, heading, peaks and the verdict 'upright at the origin'."""
        xf = self.x_min[-1]
        th = float(laws.wrap_angle(xf[3]))
        pr = self.psi_ref if self.psi_ref is not None else float(xf[2])
        side = float(-xf[0] * math.sin(pr) + xf[1] * math.cos(pr))
        along = float(xf[0] * math.cos(pr) + xf[1] * math.sin(pr))
        dist = float(math.hypot(xf[0], xf[1]))
        tol = self.tolerances
        upright = bool(abs(th) <= tol["upright_tol"] and abs(xf[6]) <= tol["rest_tol"])
        at_rest = bool(abs(xf[4]) <= tol["rest_tol"] and abs(xf[5]) <= tol["rest_tol"])
        at_origin = bool(dist <= tol["origin_tol"])
        ok = self.status == "completed" and upright and at_rest and at_origin

        def peak(a):
            i = int(np.argmax(np.abs(a)))
            return {"value": float(a[i]), "abs": float(abs(a[i])), "t": float(self.t[i])}

        return {
            "status": self.status, "message": self.message, "t_end": float(self.t[-1]),
            "switch_time": self.switch_time, "n_switches": len(self.switches),
            "switches": [asdict(e) for e in self.switches],
            "final_state": dict(zip(MINIMAL_STATE, xf.tolist(), strict=True)),
            "final_theta_wrapped": th, "final_heading": float(laws.wrap_angle(xf[2])),
            "psi_ref": self.psi_ref,
            "final_heading_error": float(laws.wrap_angle(xf[2] - pr)),
            "sideways_offset": side, "along_heading_offset": along,
            "final_distance_to_origin": dist, "final_V": float(self.V[-1]),
            "upright": upright, "at_rest": at_rest, "at_origin": at_origin,
            "ends_upright_at_origin": ok,
            "peak_F": peak(self.F), "peak_tau": peak(self.tau),
            "peak_tau_l": peak(self.tau_l), "peak_tau_r": peak(self.tau_r),
            "rho_in": self.levels.rho_in, "rho_out": self.levels.rho_out,
            "levels_source": self.levels.source, "swing_law": self.law,
            "wheels": self.wheels, "gains": self.gains, "tolerances": self.tolerances,
            "integrator": {"method": self.method, "rtol": self.rtol, "atol": self.atol},
            "t_final": self.t_final, "nfev": self.nfev, "seconds": self.seconds,
            "run": None if self.run_outcome is None else self.run_outcome.as_record(),
        }


# ------------------------------------------------------------------ simulation
METHOD = "DOP853"
"""The integrator of the hybrid runs (of the compiled batch simulator)."""


def _status(code: int, t_end: float, t_final: float, ss: SimulationSettings,
            max_switches: int) -> tuple[str, str]:
    """:data:`STATUSES` name and message of a batch status code."""
    name = BATCH_STATUS[code]
    if name == "horizon":
        return "completed", f"reached t_final = {t_final:g} s"
    if name == "diverged":
        return name, f"a state or input reached its [simulate] bound at t = {t_end:.6g} s"
    if name == "singular":
        return name, (f"distance to the origin reached the singular radius "
                      f"{ss.singular_radius:g} m at t = {t_end:.6g} s (swing-up law undefined)")
    if name == "chattering":
        return name, f"more than {max_switches} switches (last at t = {t_end:.6g} s)"
    if name in ("max_steps", "step_too_small"):
        what = "step budget exhausted" if name == "max_steps" else "step size too small"
        return "diverged", f"integrator failed at t = {t_end:.6g} s: {what}"
    raise RuntimeError(f"hybrid run: unexpected batch status {name!r} (catch confirmation off)")


def _series(t_g, X_g, M_g, R_g, log, mode0: int, pr0: float, t_end: float, x_end,
            ended: bool):
    """Samples of the run: the grid samples, the state before and after each group of
    switches at one time (not at a start catch; not after a chattering or final one) and
    the end state of a run ended by an event."""
    T, X, M, R = [], [], [], []

    def add(t, x, m, r):
        T.append(t)
        X.append(x)
        M.append(m)
        R.append(r)

    mode, pr, i = mode0, pr0, 0
    j = 0
    while j < len(log):
        ts = log[j][0]
        k = j
        while k + 1 < len(log) and log[k + 1][0] == ts:
            k += 1
        start_catch = ts == 0.0 and j == 0  # a catch of the initial state: no extra point
        while i < len(t_g) and t_g[i] <= ts:
            add(t_g[i], X_g[i], M_g[i], R_g[i])
            i += 1
        if not start_catch and (not T or T[-1] < ts):
            add(ts, log[j][2], mode, pr)
        for e in log[j:k + 1]:
            mode, pr = (CATCH if e[1] == "catch" else SWING), e[3]
        if not start_catch and (i < len(t_g) or (ended and t_end > ts)):
            add(ts, log[k][2], mode, pr)
        j = k + 1
    while i < len(t_g):
        add(t_g[i], X_g[i], M_g[i], R_g[i])
        i += 1
    if ended and (not T or T[-1] < t_end):
        add(t_end, x_end, mode, pr)
    return np.array(T), np.array(X), np.array(M, int), np.array(R, float)


def simulate_hybrid(config: Config, law: str | None = None, *, levels: Levels,
                    initial_state=None, t_final: float | None = None,
                    gains: dict[str, float] | None = None, start_mode: str | None = None,
                    psi_ref: float | None = None, rtol: float | None = None,
                    atol: float | None = None, n_out: int | None = None) -> HybridResult:
    """Simulate the hybrid controller (one trajectory of the compiled batch simulator).

    Parameters
    ----------
    config : Config
        Parameters, gains, initial state, horizon, tolerances, ``[hybrid]``,
        ``[lqr]``, ``[wheels]``, ``[simulate]`` (bounds and tolerances).
    law : {"corrected", "printed"}, optional
        Swing-up law (default ``[hybrid] law``).
    levels : Levels
        Switch levels (e.g. :func:`analysis.studies.roa.resolve_levels`).
    initial_state : array, optional
        7 (minimal) or 8 (paper) entries.
    t_final, rtol, atol : float, optional
    gains : dict, optional
    start_mode : {"swing", "lqr"}, optional
        Force the initial mode (``"lqr"``: the LQR alone from the start, with
        ``psi_ref`` -- default the initial heading -- and no release; ``"swing"``:
        swing-up even inside the catch region, caught once it has left and re-entered it).
        Default: LQR if ``V_c(x0) <= rho_in``, else swing-up.
    n_out : int, optional
        Number of output samples over the horizon (default ``[hybrid] n_out``); the
        series also holds the state at each switch and at a terminal event.

    Returns
    -------
    HybridResult
    """
    t_start = time.perf_counter()
    st = HybridSettings.from_config(config).with_law(law)
    if start_mode not in (None, "swing", "lqr"):
        raise HybridInputError(f"start_mode: must be 'swing' or 'lqr', got {start_mode!r}")
    lv = levels
    n_out = st.n_out if n_out is None else int(n_out)
    ss = SimulationSettings.from_config(config)
    wheels = wheels_from_config(config)
    t_final = float(config.simulation["t_final"] if t_final is None else t_final)
    rtol = float(config.simulation["rtol"] if rtol is None else rtol)
    atol = float(config.simulation["atol"] if atol is None else atol)
    if not (math.isfinite(t_final) and t_final > 0):
        raise HybridInputError(f"t_final: must be a finite number > 0 s, got {t_final!r}")
    if n_out < 2:
        raise HybridInputError(f"n_out: must be an integer >= 2, got {n_out!r}")
    gains = dict(config.gains if gains is None else gains)
    k = laws.gains_vector(gains)
    x0 = config.initial_state if initial_state is None else initial_state
    x0 = np.asarray(x0, float)
    if x0.shape == (8,):
        check_initial_state(x0)
        x0 = np.asarray(dyn.functions().paper_to_min(x0)).ravel()
    if x0.shape != (7,) or not np.all(np.isfinite(x0)):
        raise HybridInputError(f"initial_state: must be 7 or 8 finite entries, got {x0.shape}")
    p = dyn.params_vector(config.params)
    design = cached_design(config.params, LQRSettings.from_config(config))
    hl = HybridLaw(st.law, p, k, design)
    bounds = Bounds(ss.singular_radius, ss.position_bound, ss.speed_bound, ss.rate_bound,
                    ss.force_bound, ss.torque_bound)
    lqr_only = start_mode == "lqr"
    pr0 = float(x0[2] if psi_ref is None else psi_ref)
    try:
        cs = CatchSpec(design.K, design.P, lv.rho_in, lv.rho_out, catch_level=0.0,
                       max_switches=st.max_switches)
        res = simulate_batch(x0[None], p, k, controller="lqr" if lqr_only else "hybrid",
                             swing_law=st.law, catch=cs, psi_ref=pr0,
                             wheels=(wheels["d"], wheels["R"]), t_final=t_final,
                             method=METHOD, rtol=rtol, atol=atol, bounds=bounds,
                             start_swing=start_mode == "swing",
                             t_eval=np.linspace(0.0, t_final, n_out))
    except BatchError as exc:
        raise HybridInputError(str(exc)) from exc
    t_end = float(res.t_end[0])
    status, message = _status(int(res.status[0]), t_end, t_final, ss, st.max_switches)
    in_catch = int(res.mode_end[0]) == CATCH

    def continue_past(idx, factor, tol, window):
        # continued in the mode of the stop: the LQR about its reference, or the swing law
        ref = res.sampled.switches(0)[-1][3] if res.sampled.switches(0) else pr0
        return Continued.of(simulate_batch(res.x_final[idx], p, k,
                              controller="lqr" if in_catch else st.law, catch=cs,
                              psi_ref=ref, wheels=(wheels["d"], wheels["R"]), t_final=window,
                              method=METHOD, rtol=tol, atol=tol,
                              bounds=Bounds(**lifted_bounds(ss, factor))))

    run_outcome = classify_batch(
        [BATCH_STATUS[int(res.status[0])]], res.t_end, res.x_final, res.peak_input,
        rest_tol=ss.rest_tol, settings=ss, continue_batch=continue_past,
        identities=[{"start": dict(zip(MINIMAL_STATE, x0.tolist(), strict=True)),
                     "law": f"hybrid/{st.law}" if not lqr_only else "lqr",
                     "gains": dict(zip(laws.GAIN_NAMES, k.tolist(), strict=True)),
                     "plant": "derived", "t_final": t_final}])[0]
    log = res.sampled.switches(0)
    applied = log[:st.max_switches]
    t, X, modes, refs = _series(*res.sampled.series(0), applied,
                                CATCH if lqr_only else SWING, pr0, t_end, res.x_final[0],
                                status != "completed")
    n = len(t)
    U = np.zeros((n, 2))
    Vs = np.zeros(n)
    for i in range(n):
        U[i] = hl.inputs(X[i], modes[i], refs[i])
        Vs[i] = hl.value(X[i], refs[i] if modes[i] == CATCH else X[i, 2])
    tl, tr = _wheel_torques()(U[:, 0], U[:, 1], wheels["d"], wheels["R"])
    switches = [SwitchEvent(ts, kind, dict(zip(MINIMAL_STATE, xs.tolist(), strict=True)),
                            hl.value(xs, pr), pr) for ts, kind, xs, pr in applied]
    last_ref = next((e.psi_ref for e in reversed(switches) if e.kind == "catch"), None)
    if lqr_only:
        last_ref = pr0
    tol = {"upright_tol": ss.upright_tol, "rest_tol": ss.rest_tol, "origin_tol": ss.origin_tol}
    return HybridResult(status, message, t, X, modes, U[:, 0], U[:, 1],
                        np.broadcast_to(tl, (n,)).astype(float),
                        np.broadcast_to(tr, (n,)).astype(float), Vs, switches, last_ref, lv,
                        st.law, wheels, gains, t_final, rtol, atol, int(res.nfev[0]),
                        time.perf_counter() - t_start, tol, METHOD, run_outcome)

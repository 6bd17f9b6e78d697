"""Single closed-loop runs of the paper's controller (the ``solve_ivp``-style reference path).

:func:`simulate` integrates the closed loop of a law (:mod:`analysis.control.laws`) on
the derived plant (or the paper's printed model) with DOP853 at the stated
tolerances, in the minimal form ``(x, y, psi, theta, v, psid, thetad)`` or in
the paper's 8-state form.  The integration is driven step by step
(:class:`scipy.integrate.DOP853`), with event functions located by root
finding on the dense output, so a run always ends cleanly:

* ``singular`` -- ``x^2 + y^2`` fell below ``singular_radius^2`` (the desired
  heading (31) is undefined at the origin);
* ``diverged`` -- a state or input magnitude reached its bound, a value became
  non-finite, the integrator failed, or the evaluation budget ran out;
* ``completed`` -- the horizon was reached.

Non-terminal events: local minima of the distance to the origin
(``closest_approach``) and zero crossings of ``E - e_ref``
(``energy_crossing``).  Bounds, sampling and budget come from
:class:`analysis.config.sections.simulate.SimulationSettings`.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp
from scipy.integrate import DOP853
from scipy.optimize import brentq

from analysis.config import SIMULATION_OPTIONAL, Config, check_initial_state
from analysis.config.sections.simulate import (
    SimulationInputError,
    SimulationSettings,
    wheels_from_config,
)
from analysis.control import laws
from models import derivation
from models import symbols as s
from models.dynamics import MINIMAL_STATE, PAPER_STATE
from models.dynamics import functions as model_functions
from models.parameters import ReducedParams

STATUSES: tuple[str, ...] = ("completed", "diverged", "singular")
STOP_REASONS: tuple[str, ...] = ("horizon", "singular", "bound", "non_finite", "integrator",
                                 "budget")
"""Why a run ended: the horizon; the singular radius; a state or input bound; a non-finite
value; an integrator failure; the evaluation budget (the last three end as ``diverged``
although only ``bound`` and ``non_finite`` say the closed loop left its bounds)."""
FORMS: tuple[str, ...] = ("minimal", "paper")
METHOD = "DOP853"
BOUND_KEYS: tuple[str, ...] = ("singular_radius", "position_bound", "speed_bound",
                               "rate_bound", "force_bound", "torque_bound")
"""The :class:`SimulationSettings` fields that end a run (reported with every run)."""


# ---------------------------------------------------------------- result types
@dataclass
class SimEvent:
    """An event along a run: name, time, the minimal state (named fields), detail."""

    name: str
    t: float
    state: dict[str, float]
    detail: str = ""


@dataclass
class SimulationResult:
    """A closed-loop run (compare :class:`scipy.integrate.OdeResult`).

    Attributes
    ----------
    law, plant, form : str
    status : {"completed", "diverged", "singular"}
    stop_reason : str
        One of :data:`STOP_REASONS`.
    t_end : float
        Time at which the run ended [s].
    message : str
    t : ndarray, shape (N,)
    x_min : ndarray, shape (N, 7)
        ``(x, y, psi, theta, v, psid, thetad)``.
    x_paper : ndarray, shape (N, 8)
        ``[x, y, psi, xdot, ydot, psidot, theta, thetadot]``.
    F, tau : ndarray, shape (N,)
        Inputs [N], [N m].
    tau_l, tau_r : ndarray, shape (N,)
        Wheel torques [N m] (derived inverse input map, wheel geometry ``wheels``).
    E : ndarray
        Swing-up energy (20) [J].
    E_total : ndarray
        Total energy ``T + V`` [J].
    distance : ndarray
        Distance to the origin [m].
    psi_d, e_psi : ndarray
        Desired heading (31) and wrapped heading error [rad].
    lateral_velocity : ndarray
        ``-xdot sin psi + ydot cos psi`` [m/s] (0 in the minimal form).
    events : list of SimEvent
    rtol, atol : float
        Tolerances used.
    e_ref : float
    gains, params, wheels, settings : dict
    x0 : ndarray, shape (7,)
    t_final : float
    nfev : int
    seconds : float
    """

    law: str
    plant: str
    form: str
    status: str
    stop_reason: str
    t_end: float
    message: str
    t: np.ndarray
    x_min: np.ndarray
    x_paper: np.ndarray
    F: np.ndarray
    tau: np.ndarray
    tau_l: np.ndarray
    tau_r: np.ndarray
    E: np.ndarray
    E_total: np.ndarray
    distance: np.ndarray
    psi_d: np.ndarray
    e_psi: np.ndarray
    lateral_velocity: np.ndarray
    events: list[SimEvent]
    rtol: float
    atol: float
    e_ref: float
    gains: dict[str, float]
    params: dict[str, float]
    wheels: dict[str, float]
    settings: dict[str, Any]
    x0: np.ndarray
    t_final: float
    nfev: int
    seconds: float

    def final_state(self) -> dict[str, dict[str, float]]:
        """The last state in both forms, as named fields."""
        return {"minimal": dict(zip(MINIMAL_STATE, self.x_min[-1].tolist(), strict=True)),
                "paper": dict(zip(PAPER_STATE, self.x_paper[-1].tolist(), strict=True))}

    def min_distance(self) -> tuple[float, float]:
        """Minimum distance to the origin [m] and its time [s] (samples and approach events)."""
        i = int(np.argmin(self.distance))
        best, tb = float(self.distance[i]), float(self.t[i])
        for ev in self.events:
            if ev.name == "closest_approach":
                dist = math.hypot(ev.state["x"], ev.state["y"])
                if dist < best:
                    best, tb = dist, ev.t
        return best, tb

    def summary(self) -> dict[str, Any]:
        """The JSON document of ``python -m analysis simulate --json``."""
        dmin, tmin = self.min_distance()
        dev = self.E - self.e_ref
        i_ext = int(np.argmax(np.abs(dev)))
        return {
            "law": self.law, "plant": self.plant, "form": self.form,
            "status": self.status, "stop_reason": self.stop_reason, "t_end": self.t_end,
            "message": self.message,
            "final_state": self.final_state(),
            "min_distance_to_origin": dmin, "t_min_distance": tmin,
            "final_swing_up_energy": float(self.E[-1]),
            "extreme_swing_up_energy": float(self.E[i_ext]),
            "t_extreme_swing_up_energy": float(self.t[i_ext]),
            "swing_up_energy": {"initial": float(self.E[0]), "final": float(self.E[-1]),
                                "extreme": float(self.E[i_ext]), "min": float(self.E.min()),
                                "max": float(self.E.max()), "e_ref": self.e_ref},
            "final_heading": float(laws.wrap_angle(self.x_min[-1, 2])),
            "final_heading_error": float(self.e_psi[-1]),
            "events": [asdict(e) for e in self.events],
            "tolerances": {"method": METHOD, "rtol": self.rtol, "atol": self.atol},
            "bounds": {k: self.settings[k] for k in BOUND_KEYS},
            "t_final": self.t_final, "gains": self.gains, "params": self.params,
            "wheels": self.wheels, "nfev": self.nfev, "seconds": self.seconds,
        }


# ---------------------------------------------------------------- CasADi helpers
@lru_cache(maxsize=16)
def _monitor(law: str, form: str) -> ca.Function:
    """``(x, p, k, e_ref, bounds[6]) -> (r2, bound_metric, approach, energy)`` for events.

    ``bound_metric = max_i |q_i| / bound_i - 1`` over positions, speeds, rates
    and inputs; ``approach = x xdot + y ydot`` (half of d r^2/dt).
    """
    mf = model_functions()
    n = 7 if form == "minimal" else 8
    X = ca.SX.sym("x", n)
    P = ca.SX.sym("p", 5)
    K = ca.SX.sym("k", 5)
    EREF = ca.SX.sym("e_ref")
    B = ca.SX.sym("b", 6)
    x7 = X if form == "minimal" else mf.paper_to_min(X)
    x8 = mf.min_to_paper(X) if form == "minimal" else X
    u = laws.law_function(law)(x7, P, K, EREF)
    pos_b, spd_b, rate_b, f_b, t_b = B[1], B[2], B[3], B[4], B[5]
    terms = [ca.fabs(x7[0]) / pos_b, ca.fabs(x7[1]) / pos_b, ca.fabs(x7[4]) / spd_b,
             ca.fabs(x8[3]) / spd_b, ca.fabs(x8[4]) / spd_b, ca.fabs(x7[5]) / rate_b,
             ca.fabs(x7[6]) / rate_b, ca.fabs(u[0]) / f_b, ca.fabs(u[1]) / t_b]
    metric = terms[0]
    for tm in terms[1:]:
        metric = ca.fmax(metric, tm)
    r2 = x7[0]**2 + x7[1]**2 - B[0]**2
    approach = x8[0] * x8[3] + x8[1] * x8[4]
    energy = mf.swing_up_min(x7, P) - EREF
    return ca.Function(f"monitor_{law}_{form}", [X, P, K, EREF, B],
                       [r2, metric - 1, approach, energy],
                       ["x", "p", "k", "e_ref", "bounds"], ["r2", "bound", "approach", "energy"])


@lru_cache(maxsize=16)
def _bound_terms(law: str) -> ca.Function:
    """Named normalised magnitudes (for the divergence message)."""
    X = ca.SX.sym("x", 7)
    P = ca.SX.sym("p", 5)
    K = ca.SX.sym("k", 5)
    EREF = ca.SX.sym("e_ref")
    u = laws.law_function(law)(X, P, K, EREF)
    return ca.Function("bound_terms", [X, P, K, EREF],
                       [ca.vertcat(X[0], X[1], X[4], X[5], X[6], u[0], u[1])])


@lru_cache(maxsize=1)
def _wheel_torque_fn():
    tl, tr = derivation.wheel_torques_from_inputs()
    return sp.lambdify((s.F, s.tau, s.d, s.R), [tl, tr], "numpy")


class _Abort(Exception):
    def __init__(self, reason: str, kind: str = "non_finite"):
        super().__init__(reason)
        self.reason = reason
        self.kind = kind


# ---------------------------------------------------------------- simulation
def _as_minimal_state(x0, singular_radius: float) -> np.ndarray:
    arr = np.asarray(x0, dtype=float)
    if arr.ndim != 1 or arr.shape[0] not in (7, 8):
        raise SimulationInputError(
            f"initial_state: must have 7 (minimal {list(MINIMAL_STATE)}) or 8 (paper "
            f"{list(PAPER_STATE)}) entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise SimulationInputError("initial_state: all entries must be finite")
    if arr.shape[0] == 8:
        check_initial_state(arr)
        arr = np.asarray(model_functions().paper_to_min(arr)).ravel()
    r = math.hypot(arr[0], arr[1])
    if r <= singular_radius:
        raise SimulationInputError(
            f"initial_state: distance to the origin {r:.3g} m is within the singular radius "
            f"{singular_radius:g} m, where the desired heading (31) is undefined; allowed "
            f"sqrt(x^2 + y^2) > {singular_radius:g} m")
    return arr


def _check_tol(name: str, val) -> float:
    if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val) \
            or not 0 < val < 1:
        raise SimulationInputError(f"{name}: must be in (0, 1), got {val!r}")
    return float(val)


def simulate(config_or_params: Config | ReducedParams, law: str = "printed",
             plant: str = "derived", form: str = "minimal", t_final: float | None = None,
             rtol: float | None = None, atol: float | None = None, e_ref: float = 0.0,
             gains: dict[str, float] | None = None, initial_state=None,
             wheels: dict[str, float] | None = None,
             settings: SimulationSettings | None = None) -> SimulationResult:
    """Simulate a control law in closed loop.

    Parameters
    ----------
    config_or_params : Config or ReducedParams
        A config supplies parameters, gains, initial state, horizon, tolerances,
        ``[wheels]`` and ``[simulate]``; with bare parameters ``gains`` and
        ``initial_state`` are required.
    law : {"printed", "corrected"}
    plant : {"derived", "printed"}
    form : {"minimal", "paper"}
        Integrate the 7-state minimal model or the paper's 8-state model.
    t_final, rtol, atol : float, optional
        Override the config's ``[simulation]`` values (with bare parameters: 60 s and the
        default tolerances :data:`analysis.config.SIMULATION_OPTIONAL`).
    e_ref : float
        Swing-up energy reference [J] (the law uses ``E - e_ref``).
    gains : dict, optional
        ``k_E, k_p, k_v, k_psi, k_psidot`` (overrides the config's).
    initial_state : array, optional
        7 (minimal) or 8 (paper, must satisfy (9)) entries.
    wheels : dict, optional
        ``{"d": ..., "R": ...}`` [m] overrides.
    settings : SimulationSettings, optional
        Bounds, sampling and budget (default: from the config, or the defaults).

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationInputError, laws.UnknownLawError, laws.UnknownPlantError, laws.GainError
        On invalid input (before any integration).
    """
    t_start = time.perf_counter()
    laws.check_law(law)
    laws.check_plant(plant)
    if form not in FORMS:
        raise SimulationInputError(f"form: unknown state form {form!r}; allowed {list(FORMS)}")
    if isinstance(config_or_params, Config):
        cfg = config_or_params
        params = cfg.params
        gains = dict(cfg.gains if gains is None else gains)
        x0_in = cfg.initial_state if initial_state is None else initial_state
        t_final = cfg.simulation["t_final"] if t_final is None else t_final
        rtol = cfg.simulation["rtol"] if rtol is None else rtol
        atol = cfg.simulation["atol"] if atol is None else atol
        settings = settings or SimulationSettings.from_config(cfg)
    elif isinstance(config_or_params, ReducedParams):
        cfg = None
        params = config_or_params
        if gains is None or initial_state is None:
            raise SimulationInputError("simulate: with bare parameters, gains and "
                                       "initial_state are required")
        x0_in = initial_state
        t_final = 60.0 if t_final is None else t_final
        rtol = SIMULATION_OPTIONAL["rtol"] if rtol is None else rtol
        atol = SIMULATION_OPTIONAL["atol"] if atol is None else atol
        settings = settings or SimulationSettings.from_config(None)
    else:
        raise SimulationInputError(f"simulate: expected a Config or ReducedParams, got "
                                   f"{type(config_or_params).__name__}")
    if isinstance(t_final, bool) or not isinstance(t_final, (int, float)) \
            or not math.isfinite(t_final) or t_final <= 0:
        raise SimulationInputError(f"t_final: must be a finite number > 0 s, got {t_final!r}")
    rtol, atol = _check_tol("rtol", rtol), _check_tol("atol", atol)
    if isinstance(e_ref, bool) or not isinstance(e_ref, (int, float)) or not math.isfinite(e_ref):
        raise SimulationInputError(f"e_ref: must be a finite number [J], got {e_ref!r}")
    k = laws.gains_vector(gains)
    wh = wheels_from_config(cfg, wheels)
    x7_0 = _as_minimal_state(x0_in, settings.singular_radius)
    p = np.asarray(params.as_tuple(), dtype=float)
    mf = model_functions()
    y0 = x7_0 if form == "minimal" else np.asarray(mf.min_to_paper(x7_0)).ravel()
    f = laws.closed_loop(law, plant) if form == "minimal" else laws.closed_loop_paper(law, plant)
    bounds = np.array([settings.singular_radius, settings.position_bound, settings.speed_bound,
                       settings.rate_bound, settings.force_bound, settings.torque_bound])
    mon = _monitor(law, form)
    e_ref = float(e_ref)
    nfev = [0]
    budget = int(settings.max_rhs_evals)

    def rhs(t, y):
        nfev[0] += 1
        if nfev[0] > budget:
            raise _Abort(f"evaluation budget of {budget} right-hand-side calls exhausted",
                         "budget")
        out = np.asarray(f(y, p, k, e_ref)).ravel()
        if not np.all(np.isfinite(out)):
            raise _Abort("non-finite closed-loop derivative")
        return out

    def monitor(y):
        return np.array([float(v) for v in mon(y, p, k, e_ref, bounds)])

    t_eval = np.linspace(0.0, float(t_final), int(settings.n_out))
    ts, ys, events = [0.0], [y0.copy()], []
    status, message = "completed", f"reached t_final = {t_final:g} s"
    stop_reason = "horizon"
    i_eval = 1
    g_prev = monitor(y0)
    if not np.all(np.isfinite(g_prev)) or g_prev[1] >= 0:
        raise SimulationInputError("initial_state: a state or input magnitude is already at or "
                                   "beyond its divergence bound (see [simulate] bounds)")
    try:
        solver = DOP853(rhs, 0.0, y0, float(t_final), rtol=rtol, atol=atol)
    except _Abort as exc:
        raise SimulationInputError(f"initial_state: {exc.reason} at t = 0") from None
    t_stop_reason = None
    while True:
        try:
            msg = solver.step()
        except _Abort as exc:
            status, message = "diverged", f"{exc.reason} near t = {solver.t:.6g} s"
            t_stop_reason = "abort"
            stop_reason = exc.kind
            break
        if solver.status == "failed":
            status = "diverged"
            message = f"integrator failed at t = {solver.t:.6g} s: {msg}"
            t_stop_reason = "failed"
            stop_reason = "integrator"
            break
        t_old, t_new = solver.t_old, solver.t
        try:
            dense = solver.dense_output()  # DOP853's dense output evaluates the rhs too
        except _Abort as exc:
            status, message = "diverged", f"{exc.reason} near t = {solver.t:.6g} s"
            t_stop_reason = "abort"
            stop_reason = exc.kind
            break
        g_new = monitor(solver.y)
        if not np.all(np.isfinite(g_new)):
            status, message = "diverged", f"non-finite state or input at t = {t_new:.6g} s"
            t_stop_reason = "abort"
            stop_reason = "non_finite"
            break
        hits = []
        # (index, direction, terminal): singular (r2 falls through 0), bound (rises through 0),
        # closest approach (x xdot + y ydot rises through 0), energy crossing (either way)
        for j, direction, terminal in ((0, -1, True), (1, +1, True), (2, +1, False),
                                       (3, 0, False)):
            a, b = g_prev[j], g_new[j]
            crossed = (a > 0 >= b) if direction < 0 else (a < 0 <= b) if direction > 0 \
                else (a * b < 0 or (b == 0 and a != 0))
            if crossed:
                try:
                    tr = brentq(lambda tt, jj=j, dd=dense: monitor(dd(tt))[jj], t_old, t_new,
                                xtol=1e-12, rtol=4 * np.finfo(float).eps)
                except ValueError:
                    tr = t_new
                hits.append((tr, j, terminal))
        hits.sort()
        terminal_hit = next((h for h in hits if h[2]), None)
        t_cut = terminal_hit[0] if terminal_hit else t_new
        for tr, j, _terminal in hits:
            if tr > t_cut:
                break
            yr = dense(tr)
            x7r = yr if form == "minimal" else np.asarray(mf.paper_to_min(yr)).ravel()
            st = dict(zip(MINIMAL_STATE, x7r.tolist(), strict=True))
            if j == 2:
                events.append(SimEvent("closest_approach", tr, st,
                                       f"local minimum of the distance to the origin: "
                                       f"{math.hypot(x7r[0], x7r[1]):.6g} m"))
            elif j == 3:
                events.append(SimEvent("energy_crossing", tr, st,
                                       f"E - e_ref changes sign ({g_prev[3]:+.3g} -> "
                                       f"{g_new[3]:+.3g} J over the step)"))
            elif j == 0:
                events.append(SimEvent("singular", tr, st,
                                       f"distance to the origin {math.hypot(x7r[0], x7r[1]):.6g}"
                                       f" m reached the singular radius "
                                       f"{settings.singular_radius:g} m"))
            elif j == 1:
                events.append(SimEvent("diverged", tr, st, _bound_detail(law, x7r, p, k, e_ref,
                                                                          settings)))
        while i_eval < len(t_eval) and t_eval[i_eval] < t_cut:
            ts.append(float(t_eval[i_eval]))
            ys.append(dense(t_eval[i_eval]))
            i_eval += 1
        if terminal_hit is not None:
            ts.append(float(t_cut))
            ys.append(dense(t_cut))
            ev = events[-1]
            status = "singular" if terminal_hit[1] == 0 else "diverged"
            stop_reason = "singular" if terminal_hit[1] == 0 else "bound"
            message = f"{ev.name} at t = {ev.t:.6g} s: {ev.detail}"
            break
        if solver.status == "finished":
            if ts[-1] < t_new:
                ts.append(float(t_new))
                ys.append(solver.y.copy())
            break
        g_prev = g_new
    if t_stop_reason is not None:
        # keep the last accepted state as the end point
        if ts[-1] < solver.t and np.all(np.isfinite(solver.y)):
            ts.append(float(solver.t))
            ys.append(solver.y.copy())
        st = dict(zip(MINIMAL_STATE, (ys[-1] if form == "minimal" else np.asarray(
            mf.paper_to_min(ys[-1])).ravel()).tolist(), strict=True))
        events.append(SimEvent("diverged", ts[-1], st, message))
    return _assemble(law, plant, form, status, stop_reason, message, np.array(ts),
                     np.array(ys), events, rtol, atol, e_ref, gains, params, wh, settings, x7_0,
                     float(t_final), p, k, nfev[0], time.perf_counter() - t_start)


def _bound_detail(law, x7, p, k, e_ref, settings) -> str:
    vals = np.asarray(_bound_terms(law)(x7, p, k, e_ref)).ravel()
    names = ["x", "y", "v", "psid", "thetad", "F", "tau"]
    units = ["m", "m", "m/s", "rad/s", "rad/s", "N", "N m"]
    bnds = [settings.position_bound, settings.position_bound, settings.speed_bound,
            settings.rate_bound, settings.rate_bound, settings.force_bound, settings.torque_bound]
    ratio = np.abs(vals) / np.array(bnds)
    i = int(np.argmax(ratio))
    return (f"|{names[i]}| = {abs(vals[i]):.4g} {units[i]} reached its bound {bnds[i]:g} "
            f"{units[i]} (distance to the origin {math.hypot(x7[0], x7[1]):.4g} m)")


def _assemble(law, plant, form, status, stop_reason, message, t, Y, events, rtol, atol, e_ref,
              gains, params, wheels, settings, x0, t_final, p, k, nfev,
              seconds) -> SimulationResult:
    mf = model_functions()
    n = len(t)
    if form == "minimal":
        X7 = Y
        X8 = np.asarray(mf.min_to_paper.map(n)(X7.T)).T
        lat = np.zeros(n)
    else:
        X8 = Y
        X7 = np.asarray(mf.paper_to_min.map(n)(X8.T)).T
        lat = np.asarray(mf.lateral_velocity.map(n)(X8.T)).ravel()
    fi = laws.law_internals(law).map(n)
    outs = dict(zip(laws.INTERNALS, fi(X7.T, p, k, e_ref), strict=True))
    F = np.asarray(outs["F"]).ravel()
    tau = np.asarray(outs["tau"]).ravel()
    tl, tr = _wheel_torque_fn()(F, tau, wheels["d"], wheels["R"])
    E = np.asarray(mf.swing_up_min.map(n)(X7.T, p)).ravel()
    E_tot = np.asarray(mf.energy_min.map(n)(X7.T, p)).ravel()
    return SimulationResult(
        law=law, plant=plant, form=form, status=status, stop_reason=stop_reason,
        t_end=float(t[-1]), message=message,
        t=t, x_min=X7, x_paper=X8, F=F, tau=tau, tau_l=np.broadcast_to(tl, F.shape).copy(),
        tau_r=np.broadcast_to(tr, F.shape).copy(), E=E, E_total=E_tot,
        distance=np.hypot(X7[:, 0], X7[:, 1]), psi_d=np.asarray(outs["psi_d"]).ravel(),
        e_psi=np.asarray(outs["e_psi"]).ravel(), lateral_velocity=lat, events=events,
        rtol=rtol, atol=atol, e_ref=e_ref, gains=dict(zip(laws.GAIN_NAMES, k.tolist(),
                                                           strict=True)),
        params=params.as_dict(), wheels=wheels, settings=asdict(settings), x0=x0,
        t_final=t_final, nfev=nfev, seconds=seconds)

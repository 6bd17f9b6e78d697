"""One classification of a run's outcome, in one place (issue 23, item 1).

Every closed-loop run the suite's claims rest on -- a single run of
:mod:`analysis.simulation.single`, a hybrid run of :mod:`analysis.simulation.hybrid`, a
start of a batch map of :mod:`analysis.simulation.batch` -- ends for a reason (the single
simulator's :data:`~analysis.simulation.single.STOP_REASONS`, the batch simulator's
:data:`~analysis.simulation.batch.STATUS_NAMES`).  :data:`STOPS` maps every such reason to
one of the :data:`OUTCOMES`, each with its message template in :data:`MESSAGES` (in the
style of the ``MESSAGES`` table of SciPy's ``integrate/_ivp``):

``horizon``
    The run reached its horizon; a claim is decided from the end state.
``reached``
    The run ended early in the claim's end state: at the heading singularity (the goal,
    within the singular radius of the origin) at rest, or confirmed in the catch set.  A
    claim is decided from the end state exactly as at the horizon (the law defines no
    motion beyond the singular radius; the catch holds the state it caught).
``escaped``
    A state or input bound of ``[simulate]`` was reached (or a value became non-finite), or
    the heading singularity was reached at nonzero speed, **and** continuing past the stop
    at tight tolerance (:data:`ESCAPE_TOL`) with the bounds lifted :data:`ESCAPE_FACTOR`-fold
    (the singular radius to :data:`LIFTED_SINGULAR_RADIUS`) reached a lifted bound within
    :data:`ESCAPE_WINDOW` seconds: the growth is unmistakable, the solution escapes in
    finite time.  The numbers are recorded in :class:`Escape` (stop and confirmation times,
    the growing quantity before and after, growth factor).
``numerical``
    A stop the suite chose for numerical reasons: the step size, the evaluation or step
    budget, the switch cap of the hybrid controller, or an escape candidate whose
    continuation did not confirm growth.  Undecided, with its reason.

The rule, the same for favourable and unfavourable early stops: an early stop decides a
claim exactly when the suite can say what the motion does after it.  ``escaped`` is a decided
``fails`` of every claim about the long-time behaviour from that start (regulation, upright,
swing-up/energy convergence, heading convergence, boundedness, avoiding the singularity)
with ``counterexample`` evidence; ``reached`` and ``horizon`` decide each claim from the
end state; ``numerical`` is ``inconclusive`` with its reason.

Every record built on a run carries :meth:`RunOutcome.as_record` as ``numbers["run"]``
(one shape: ``outcome``, ``stop_reason``, ``message``, ``start``, ``law``, ``gains``,
``plant``, ``t_final``, ``t_stop``, ``escape``); records built on several runs carry a list
of them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from analysis.config.names import GAIN_NAMES, STATE_NAMES
from analysis.config.sections.simulate import SimulationSettings
from analysis.control import laws
from analysis.simulation import batch, single
from models.parameters import ReducedParams

OUTCOMES: tuple[str, ...] = ("reached", "escaped", "numerical", "horizon")
"""The outcomes of a run (see the module docstring)."""
DECIDED: tuple[str, ...] = ("reached", "escaped", "horizon")
"""Outcomes that decide the claims about the long-time behaviour from their start."""

MESSAGES: dict[str, str] = {
    "horizon": "ran to the horizon t = {t_stop:.4g} s",
    "reached": "reached the end state early at t = {t_stop:.4g} s ({detail})",
    "escaped": ("finite-time escape: stopped at t = {t_stop:.4g} s ({detail}); continued at "
                "rtol = atol = {tol:g} with the bounds lifted {factor:g}-fold, |{quantity}| "
                "grew from {before:.4g} to {after:.4g} {unit} by t = {t_confirm:.6g} s "
                "(growth factor {growth:.3g})"),
    "numerical": "stopped at t = {t_stop:.4g} s for a numerical reason ({detail}): undecided",
}
"""Message template of each outcome."""

STOPS: dict[str, str] = {
    # analysis.simulation.single.STOP_REASONS
    "horizon": "horizon",
    "singular": "singular",
    "bound": "candidate",
    "non_finite": "candidate",
    "integrator": "numerical",
    "budget": "numerical",
    # analysis.simulation.batch.STATUS_NAMES
    "caught": "reached",
    "diverged": "candidate",
    "max_steps": "numerical",
    "step_too_small": "numerical",
    "chattering": "numerical",
}
"""Stop reason (single simulator) or batch status -> ``horizon``, ``reached``, ``numerical``,
``candidate`` (an escape candidate: confirmed by continuation) or ``singular`` (``reached``
at rest, else an escape candidate)."""

ESCAPE_FACTOR = 100.0
"""The continuation lifts every ``[simulate]`` bound by this factor; reaching a lifted bound
confirms the escape (a magnitude a hundred times its bound)."""
ESCAPE_WINDOW = 1.0
"""Longest continuation past the stop [s]."""
ESCAPE_TOL = 1e-12
"""``rtol = atol`` of the continuation (DOP853)."""
LIFTED_SINGULAR_RADIUS = 1e-9
"""Singular radius of the continuation [m] (the heading singularity lifted)."""

QUANTITIES: tuple[tuple[str, str], ...] = (
    ("x", "m"), ("y", "m"), ("v", "m/s"), ("psid", "rad/s"), ("thetad", "rad/s"), ("F", "N"),
    ("tau", "N m"))
"""The magnitudes compared before and after the continuation, with units."""


@dataclass(frozen=True)
class Escape:
    """The continuation of an escape candidate past its stop.

    Attributes
    ----------
    confirmed : bool
        A lifted bound was reached within the window.
    t_stop, t_confirm : float
        Stop time and the time the continuation ended [s] (run time).
    factor, window, tol : float
        Bound factor, window [s], ``rtol = atol`` of the continuation.
    quantity, unit : str
        The magnitude that grew most relative to its bound.
    before, after, growth : float
        Its magnitude at the stop and at ``t_confirm``; ``after / before``.
    values_stop, values_confirm : dict
        Every magnitude of :data:`QUANTITIES` at the stop and at ``t_confirm``.
    continuation_stop : str
        Why the continuation ended (a stop reason or batch status).
    """

    confirmed: bool
    t_stop: float
    t_confirm: float
    factor: float
    window: float
    tol: float
    quantity: str
    unit: str
    before: float
    after: float
    growth: float
    values_stop: dict[str, float]
    values_confirm: dict[str, float]
    continuation_stop: str

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class RunOutcome:
    """The classified outcome of one run.

    Attributes
    ----------
    outcome : str
        One of :data:`OUTCOMES`.
    stop_reason : str
        The simulator's stop reason or batch status.
    t_stop : float
        End time of the run [s].
    message : str
        From :data:`MESSAGES`.
    escape : Escape or None
        The continuation of an escape candidate (confirmed or not).
    start, law, gains, plant, t_final :
        The run's identity: initial minimal state (named), law or controller, gains
        (named), plant, horizon [s].
    """

    outcome: str
    stop_reason: str
    t_stop: float
    message: str
    escape: Escape | None = None
    start: dict[str, float] = dataclasses.field(default_factory=dict)
    law: str = ""
    gains: dict[str, float] = dataclasses.field(default_factory=dict)
    plant: str = "derived"
    t_final: float = math.nan

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome: must be one of {OUTCOMES}, got {self.outcome!r}")

    @property
    def decided(self) -> bool:
        """The outcome decides the long-time claims (not a numerical stop)."""
        return self.outcome in DECIDED

    @property
    def escaped(self) -> bool:
        return self.outcome == "escaped"

    @property
    def at_end_state(self) -> bool:
        """Claims are decided from the end state (``horizon`` or ``reached``)."""
        return self.outcome in ("horizon", "reached")

    def key(self) -> tuple:
        """The run's identity (start, law, gains, plant, horizon), rounded for comparison."""
        return (tuple(round(v, 9) for v in self.start.values()), self.law,
                tuple(round(v, 9) for v in self.gains.values()), self.plant,
                round(self.t_final, 9))

    def as_record(self) -> dict[str, Any]:
        """``numbers["run"]`` of every record built on this run."""
        return {"outcome": self.outcome, "stop_reason": self.stop_reason,
                "message": self.message, "start": dict(self.start), "law": self.law,
                "gains": dict(self.gains), "plant": self.plant, "t_final": self.t_final,
                "t_stop": self.t_stop,
                "escape": None if self.escape is None else self.escape.as_dict()}


def stop_class(stop_reason: str) -> str:
    """The class of a stop reason (:data:`STOPS`).

    Raises
    ------
    ValueError
        An unknown stop reason (a new one must be added to the table).
    """
    try:
        return STOPS[stop_reason]
    except KeyError:
        raise ValueError(f"stop reason {stop_reason!r} is not in the outcome table "
                         f"{sorted(STOPS)}") from None


def magnitudes(state, inputs=None) -> dict[str, float]:
    """``|x|, |y|, |v|, |psid|, |thetad|`` of a minimal state and ``|F|, |tau|`` of the
    inputs (``nan`` when not given)."""
    x = np.asarray(state, float)
    F, tau = (math.nan, math.nan) if inputs is None else (float(inputs[0]), float(inputs[1]))
    return {"x": abs(float(x[0])), "y": abs(float(x[1])), "v": abs(float(x[4])),
            "psid": abs(float(x[5])), "thetad": abs(float(x[6])), "F": abs(F),
            "tau": abs(tau)}


def lifted_bounds(settings, factor: float = ESCAPE_FACTOR) -> dict[str, float]:
    """The ``[simulate]`` bounds of ``settings`` lifted ``factor``-fold and the singular
    radius :data:`LIFTED_SINGULAR_RADIUS` (keyword arguments of the batch ``Bounds``)."""
    g = (lambda k: settings[k]) if isinstance(settings, dict) else (
        lambda k: getattr(settings, k))
    return {"singular_radius": LIFTED_SINGULAR_RADIUS,
            **{k: g(k) * factor for k in ("position_bound", "speed_bound", "rate_bound",
                                          "force_bound", "torque_bound")}}


def _bound_of(settings) -> dict[str, float]:
    g = (lambda k: settings[k]) if isinstance(settings, dict) else (
        lambda k: getattr(settings, k))
    return {"x": g("position_bound"), "y": g("position_bound"), "v": g("speed_bound"),
            "psid": g("rate_bound"), "thetad": g("rate_bound"), "F": g("force_bound"),
            "tau": g("torque_bound")}


def escape_record(confirmed: bool, t_stop: float, t_confirm: float, before: dict[str, float],
                  after: dict[str, float], bounds: dict[str, float], continuation_stop: str,
                  factor: float = ESCAPE_FACTOR, window: float = ESCAPE_WINDOW,
                  tol: float = ESCAPE_TOL) -> Escape:
    """An :class:`Escape` from the magnitudes at the stop and after the continuation; the
    reported quantity is the one largest relative to its bound after the continuation."""
    units = dict(QUANTITIES)
    ratio = {k: after[k] / bounds[k] for k in after
             if math.isfinite(after[k]) and bounds[k] > 0 and math.isfinite(bounds[k])}
    q = max(ratio, key=ratio.get) if ratio else "v"
    b, a = before.get(q, math.nan), after.get(q, math.nan)
    growth = a / b if b > 0 else math.inf
    return Escape(bool(confirmed), float(t_stop), float(t_confirm), float(factor),
                  float(window), float(tol), q, units[q], float(b), float(a), float(growth),
                  dict(before), dict(after), continuation_stop)


def classify(stop_reason: str, t_stop: float, *, speed: float, rest_tol: float,
             detail: str = "", continue_past: Callable[[], Escape] | None = None,
             **identity: Any) -> RunOutcome:
    """Classify one run's end (the one place every run's outcome is decided).

    Parameters
    ----------
    stop_reason : str
        A key of :data:`STOPS`.
    t_stop : float
        End time of the run [s].
    speed : float
        Forward speed at the stop [m/s] (a singular stop at ``|v| <= rest_tol`` is the goal
        reached at rest).
    rest_tol : float
        ``[simulate] rest_tol`` [m/s].
    detail : str
        The simulator's own message (in the outcome's message).
    continue_past : callable, optional
        ``() -> Escape``: the continuation of an escape candidate; without it a candidate
        is ``numerical`` ("not continued").
    **identity
        ``start, law, gains, plant, t_final`` of :class:`RunOutcome`.

    Returns
    -------
    RunOutcome
    """
    cls = stop_class(stop_reason)
    if cls == "singular":
        if abs(speed) <= rest_tol:
            cls = "reached"
            detail = (detail or "at the singular radius") + \
                f"; |v| = {abs(speed):.3g} m/s <= {rest_tol:g} m/s: the goal at rest"
        else:
            cls = "candidate"
            detail = (detail or "at the singular radius") + \
                f"; the heading singularity at |v| = {abs(speed):.3g} m/s"
    escape = None
    if cls == "candidate":
        if continue_past is None:
            cls, detail = "numerical", f"{detail}; an escape candidate not continued"
        else:
            escape = continue_past()
            if escape.confirmed:
                cls = "escaped"
            else:
                cls = "numerical"
                detail = (f"{detail}; an escape candidate whose continuation did not confirm "
                          f"growth (it ended '{escape.continuation_stop}' at t = "
                          f"{escape.t_confirm:.4g} s, |{escape.quantity}| {escape.before:.4g} "
                          f"-> {escape.after:.4g} {escape.unit})")
    if cls == "escaped":
        msg = MESSAGES["escaped"].format(
            t_stop=t_stop, detail=detail, tol=escape.tol, factor=escape.factor,
            quantity=escape.quantity, before=escape.before, after=escape.after,
            unit=escape.unit, t_confirm=escape.t_confirm, growth=escape.growth)
    else:
        msg = MESSAGES[cls].format(t_stop=t_stop, detail=detail or stop_reason)
    return RunOutcome(cls, stop_reason, float(t_stop), msg, escape, **identity)


def _named(values, names) -> dict[str, float]:
    return {n: float(v) for n, v in zip(names, np.asarray(values, float).tolist(), strict=True)}


# ---------------------------------------------------------------- the single simulator
def classify_single(res, *, factor: float = ESCAPE_FACTOR, window: float = ESCAPE_WINDOW,
                    tol: float = ESCAPE_TOL, plant: str | None = None) -> RunOutcome:
    """The outcome of a :class:`~analysis.simulation.single.SimulationResult`; an escape
    candidate is continued by :func:`analysis.simulation.single.simulate` from its end state
    (minimal form, same law, plant, gains and parameters)."""
    st = res.settings
    xf = res.x_min[-1]
    identity = {"start": _named(res.x0, STATE_NAMES), "law": res.law,
                "gains": {k: float(res.gains[k]) for k in GAIN_NAMES},
                "plant": plant or res.plant, "t_final": float(res.t_final)}

    def cont() -> Escape:
        bounds = _bound_of(st)
        lifted = SimulationSettings(**{**st, "singular_radius": LIFTED_SINGULAR_RADIUS,
                                       **{k: st[k] * factor for k in (
                                           "position_bound", "speed_bound", "rate_bound",
                                           "force_bound", "torque_bound")}})
        p = ReducedParams(**res.params)
        before = magnitudes(xf, (res.F[-1], res.tau[-1]))
        try:
            c = single.simulate(p, law=res.law, plant=res.plant, t_final=window, rtol=tol,
                                atol=tol, e_ref=res.e_ref, gains=res.gains, initial_state=xf,
                                settings=lifted)
        except (single.SimulationInputError, laws.GainError, ValueError) as exc:
            return escape_record(False, res.t_end, res.t_end, before, before, bounds,
                                 f"continuation refused: {exc}", factor, window, tol)
        after = magnitudes(c.x_min[-1], (c.F[-1], c.tau[-1]))
        ok = c.stop_reason in ("bound", "non_finite")
        return escape_record(ok, res.t_end, res.t_end + c.t_end, before, after, bounds,
                             c.stop_reason, factor, window, tol)

    return classify(res.stop_reason, res.t_end, speed=float(xf[4]), rest_tol=st["rest_tol"],
                    detail=res.message, continue_past=cont, **identity)


# ---------------------------------------------------------------- the batch simulator
@dataclass
class Continued:
    """Continuations of a batch's candidates (what :func:`classify_batch` reads).

    Attributes
    ----------
    status : list of str
        Batch status names; ``diverged`` (a lifted bound reached) confirms.
    t_end : array
        Continuation time [s] (from the stop).
    x_final : array (N, 7)
    peak_input : array (N, 2)
        ``max |F|, max |tau|`` over the continuation.
    """

    status: list[str]
    t_end: np.ndarray
    x_final: np.ndarray
    peak_input: np.ndarray

    @classmethod
    def of(cls, res) -> Continued:
        """From a :class:`~analysis.simulation.batch.BatchResult`."""
        return cls(res.status_names(), np.asarray(res.t_end), np.asarray(res.x_final),
                   np.asarray(res.peak_input))

    @classmethod
    def merge(cls, parts: list[tuple[np.ndarray, Continued]], n: int) -> Continued:
        """One :class:`Continued` of ``n`` candidates from parts ``(positions, part)``."""
        status = [""] * n
        t_end, x_final, peak = np.zeros(n), np.zeros((n, 7)), np.zeros((n, 2))
        for pos, c in parts:
            for j, i in enumerate(pos):
                status[i] = c.status[j]
            t_end[pos], x_final[pos], peak[pos] = c.t_end, c.x_final, c.peak_input
        return cls(status, t_end, x_final, peak)


def classify_batch(status: list[str], t_end, x_final, peak_input, *, rest_tol: float,
                   settings,
                   continue_batch: Callable[[np.ndarray, float, float, float], Any] | None,
                   identities: list[dict[str, Any]] | None = None,
                   factor: float = ESCAPE_FACTOR, window: float = ESCAPE_WINDOW,
                   tol: float = ESCAPE_TOL) -> list[RunOutcome]:
    """The outcomes of the runs of one batch (:func:`analysis.simulation.batch.simulate_batch`).

    Parameters
    ----------
    status : list of str
        :meth:`~analysis.simulation.batch.BatchResult.status_names`.
    t_end, x_final, peak_input : arrays
        Per run: end time, final minimal state, ``(max |F|, max |tau|)``.
    rest_tol : float
    settings : SimulationSettings or dict
        The ``[simulate]`` bounds of the runs (the growth is measured against them).
    continue_batch : callable, optional
        ``(indices, factor, tol, window) -> Continued`` of the candidates ``indices``
        continued from their end states for ``window`` seconds with the bounds lifted
        ``factor``-fold (the singular radius to :data:`LIFTED_SINGULAR_RADIUS`) at
        ``rtol = atol = tol`` (one batch for all candidates; :func:`lifted_bounds`).
    identities : list of dict, optional
        ``start, law, gains, plant, t_final`` per run.
    """
    n = len(status)
    identities = identities or [{} for _ in range(n)]
    x_final = np.asarray(x_final, float)
    cand = [i for i, s in enumerate(status)
            if stop_class(s) == "candidate"
            or (stop_class(s) == "singular" and abs(x_final[i, 4]) > rest_tol)]
    escapes: dict[int, Escape] = {}
    if cand and continue_batch is not None:
        idx = np.array(cand)
        c = continue_batch(idx, factor, tol, window)
        names = c.status
        bounds = _bound_of(settings)
        for j, i in enumerate(cand):
            before = magnitudes(x_final[i])
            after = magnitudes(c.x_final[j], c.peak_input[j])
            before["F"], before["tau"] = (float(peak_input[i][0]), float(peak_input[i][1]))
            escapes[i] = escape_record(names[j] == "diverged", float(t_end[i]),
                                       float(t_end[i] + c.t_end[j]), before, after, bounds,
                                       names[j], factor, window, tol)
    out = []
    for i, s in enumerate(status):
        out.append(classify(s, float(t_end[i]), speed=float(x_final[i, 4]), rest_tol=rest_tol,
                            detail=s, continue_past=(lambda i=i: escapes[i]) if i in escapes
                            else None, **identities[i]))
    return out


def batch_outcomes(res, starts, controller: str, gains, *, params, sim_kwargs: dict[str, Any],
                   bounds, swing_law: str, t_final: float, rest_tol: float
                   ) -> list[RunOutcome]:
    """The outcome of every run of a :func:`~analysis.simulation.batch.simulate_batch` result.

    The escape candidates (``diverged``, ``singular`` at speed) are continued from their end
    states in one batch per controller, with ``sim_kwargs`` (catch, wheels, backend) at
    ``rtol = atol =`` :data:`ESCAPE_TOL` with ``bounds`` (the runs' ``Bounds``) lifted: the
    printed/corrected law itself; for the hybrid controller the swing-up law ``swing_law``
    for a run that ended in swing-up, the hybrid controller (caught again at once where
    inside the catch region, about the heading of the stop) for one that ended under the
    LQR.  ``starts``, ``controller``, ``gains`` and ``t_final`` name the runs."""
    modes = np.asarray(res.mode_end)

    def cont(idx, factor, tol, window):
        kw = {**sim_kwargs, "t_final": window, "rtol": tol, "atol": tol, "method": "DOP853",
              "bounds": batch.Bounds(**lifted_bounds(bounds, factor))}
        ctrl = np.array([controller if controller != "hybrid" else
                         ("hybrid" if modes[i] == 1 else swing_law) for i in idx])
        parts = []
        for c in dict.fromkeys(ctrl.tolist()):
            pos = np.flatnonzero(ctrl == c)
            r = batch.simulate_batch(res.x_final[idx[pos]], params, gains, controller=c, **kw)
            parts.append((pos, Continued.of(r)))
        return Continued.merge(parts, len(idx))

    label = controller if controller != "hybrid" else f"hybrid/{swing_law}"
    named = dict(zip(GAIN_NAMES, np.asarray(gains, float).tolist(), strict=True))
    ids = [{"start": _named(x, STATE_NAMES), "law": label, "gains": named, "plant": "derived",
            "t_final": float(t_final)} for x in starts]
    return classify_batch(res.status_names(), res.t_end, res.x_final, res.peak_input,
                          rest_tol=rest_tol, settings=bounds, continue_batch=cont,
                          identities=ids)


# ---------------------------------------------------------------- one run, one outcome
def counts(outcomes) -> dict[str, int]:
    """``{outcome: number of runs}`` of ``outcomes`` (:class:`RunOutcome` s) over
    :data:`OUTCOMES`."""
    out = dict.fromkeys(OUTCOMES, 0)
    for o in outcomes or []:
        out[o.outcome] += 1
    return out


def run_entries(numbers: dict[str, Any]) -> list[dict[str, Any]]:
    """The run outcomes a record's ``numbers`` carries (``numbers["run"]``: one record of
    :meth:`RunOutcome.as_record` or a list of them)."""
    run = numbers.get("run")
    items = [run] if isinstance(run, dict) else list(run or [])
    return [r for r in items if isinstance(r, dict) and "outcome" in r]


def _run_key(r: dict[str, Any], digits: int = 9) -> tuple:
    def rnd(d):
        return tuple((k, round(float(v), digits)) for k, v in sorted((d or {}).items()))
    return (rnd(r.get("start")), r.get("law"), rnd(r.get("gains")), r.get("plant"))


def _on_horizon(r: dict[str, Any], horizon: float) -> str:
    """The outcome of run record ``r`` seen over ``[0, horizon]``."""
    if r["outcome"] == "horizon" or float(r.get("t_stop", math.inf)) >= horizon - 1e-9:
        return "horizon"
    return r["outcome"]


def conflicts(records: list[tuple[str, dict[str, Any]]]) -> list[dict[str, Any]]:
    """Runs (same start, law, gains, plant) whose records report different outcomes.

    ``records`` are ``(record id, numbers)``.  Runs of one start with different horizons are
    compared on the shorter one: an outcome at or after it counts as ``horizon``.

    Returns
    -------
    list of dict
        ``{"key", "outcomes": {record id: outcome}}`` per conflicting run (empty: none).
    """
    groups: dict[tuple, list[tuple[str, dict[str, Any]]]] = {}
    for rid, numbers in records:
        for r in run_entries(numbers):
            groups.setdefault(_run_key(r), []).append((rid, r))
    out = []
    for key, entries in groups.items():
        horizon = min(float(r.get("t_final", math.inf)) for _, r in entries)

        seen = {rid: _on_horizon(r, horizon) for rid, r in entries}
        if len(set(seen.values())) > 1:
            out.append({"key": key, "outcomes": seen})
    return out


def shared_runs(records: list[tuple[str, dict[str, Any]]]) -> dict[tuple, list[str]]:
    """Run key -> the ids of the records built on that run (for coverage checks)."""
    groups: dict[tuple, list[str]] = {}
    for rid, numbers in records:
        for r in run_entries(numbers):
            groups.setdefault(_run_key(r), []).append(rid)
    return groups

"""Basins of attraction and two-gain maps on the compiled batch simulator.

Every closed-loop run is :func:`analysis.simulation.batch.simulate_batch` (derived plant,
laws of :mod:`analysis.control.laws`, catch LQR of :mod:`analysis.control.lqr`).  Per start:

* **success** -- caught upright at the origin within the horizon: the state
  enters the catch set ``{V_c <= catch_level}`` (upright, at rest, on the
  heading line close to the origin; :mod:`analysis.simulation.batch.run`), stays there for
  ``dwell`` seconds, and ends within ``origin_tol`` of the origin;
* time to catch, peak wheel torques (``models.derivation.wheel_torques_from_inputs``
  with ``d, R`` of ``[wheels]``), peak cart displacement (from the start),
  final sideways offset ``-x sin psi + y cos psi``, and the status
  (:data:`analysis.simulation.batch.STATUS_NAMES`).

Grids (``[sweep]``, :class:`analysis.config.sections.sweep.SweepSettings`): the
``(theta0, thetad0)`` map and the ``(x0, y0)`` map, the other coordinates from
the base state (default: the config's initial state, i.e. the paper's Section 4
start); any 2-D grid of minimal-state coordinates (:func:`parse_grid`); and
two-gain maps (:class:`GainMap`, computed by :mod:`analysis.studies.sweep.tuning`) of the
Section 4 start over ``(k_p, k_v)`` and ``(k_E, rho_in)``; and seeded random starts for
the tuning (the benchmark's distribution: ``x, y`` in ``[-start_xy, start_xy]``,
``psi, theta`` in ``[-pi, pi]``, rates in ``[-start_rate, start_rate]``).

Controllers: the printed law, the corrected law, and the hybrid controller of
:mod:`analysis.control.hybrid` (swing-up by ``[hybrid] law``, switch to the LQR when
the heading-free ``V_c`` falls to ``rho_in``, ``psi_ref`` frozen at the switch,
back at ``V > rho_out``), its levels from :func:`analysis.studies.roa.resolve_levels`
(``[hybrid]`` or the certified ROA of the catch).  For comparison the study also
computes ``rho_sim``, the largest level at which all seeded starts on ``{V = rho}``
(coupled loop, ``w = 0``) are caught by the LQR in simulation (:func:`simulated_level`).

The tuning is :mod:`analysis.studies.sweep.tuning`; a whole run, its assessment and the
saved results are :mod:`analysis.studies.sweep` and :mod:`analysis.studies.sweep.store`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from analysis.config import Config
from analysis.config.names import GAIN_NAMES, STATE_NAMES
from analysis.config.sections.hybrid import HybridSettings
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.roa import ROASettings
from analysis.config.sections.simulate import SimulationSettings, wheels_from_config
from analysis.config.sections.sweep import SweepConfigError, SweepSettings
from analysis.control import lqr as lqr_mod
from analysis.simulation import batch
from analysis.simulation import outcome as run_outcome
from analysis.simulation.outcome import RunOutcome
from analysis.studies.roa import resolve_levels
from analysis.studies.roa.loop import angle_of

STATE = STATE_NAMES
MAP_CONTROLLERS: tuple[str, ...] = ("printed", "corrected", "hybrid")
"""Controllers of the basin maps and gain maps."""
DECIDED_FAILURES: tuple[str, ...] = ("caught", "diverged", "singular")
"""Statuses of a run that is no success and may be decided: caught off the origin (the
sideways offset is uncontrollable for the catch, it stays), left the bounds, or reached the
heading singularity where the swing-up law (31) is undefined.  A ``diverged`` or
``singular``-at-speed run counts as decided only when :func:`map_outcomes` confirms its
escape past the stop (outcome ``escaped``); a ``singular`` run at rest has reached its end
state (outcome ``reached``)."""
UNDECIDED: tuple[str, ...] = ("horizon", "max_steps", "step_too_small", "chattering")
"""Statuses of a run that stopped before its outcome was decided (not caught within the
horizon, the step budget, a step below the minimum, chattering switches); with them, every
escape candidate (``diverged``, ``singular`` at speed) whose continuation does not confirm
growth (:func:`map_outcomes`, outcome ``numerical``)."""
GRID_NAMES: tuple[str, ...] = ("theta", "xy", "gains")
NAMED_GRIDS: dict[str, tuple[str, str]] = {"theta": ("theta", "thetad"), "xy": ("x", "y")}
CLASS_NAMES: tuple[str, ...] = ("success", "caught off origin", "diverged", "singular",
                                "not caught", "other")
"""Cell classes of a basin map (index = code)."""
MAX_GRID_POINTS = 1_000_000
TIGHT = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-10}
"""Integrator of the re-simulation of a failing start (witness re-check)."""


# ---------------------------------------------------------------- grids
@dataclass(frozen=True)
class Axis:
    """One grid axis over a minimal-state coordinate."""

    name: str
    lo: float
    hi: float
    n: int

    def values(self) -> np.ndarray:
        """The ``n`` equally spaced values from ``lo`` to ``hi``."""
        return np.linspace(self.lo, self.hi, self.n)


@dataclass(frozen=True)
class Grid:
    """A 2-D grid of initial states (``label`` names it in results)."""

    label: str
    axes: tuple[Axis, Axis]

    @property
    def shape(self) -> tuple[int, int]:
        """``(n1, n0)``: rows over axis 1, columns over axis 0."""
        return (self.axes[1].n, self.axes[0].n)

    def starts(self, base) -> np.ndarray:
        """Initial minimal states, row-major over ``(axis1, axis0)`` (shape (n1*n0, 7))."""
        a0, a1 = self.axes
        A0, A1 = np.meshgrid(a0.values(), a1.values())
        X = np.tile(np.asarray(base, float), (A0.size, 1))
        X[:, STATE.index(a0.name)] = A0.ravel()
        X[:, STATE.index(a1.name)] = A1.ravel()
        return X


def named_grid(name: str, st: SweepSettings, n: int | None = None) -> Grid:
    """The ``theta`` (theta0, thetad0) or ``xy`` (x0, y0) map of the settings."""
    n = st.grid_n if n is None else n
    a, b = NAMED_GRIDS[name]
    ra = {"theta": st.theta_range, "thetad": st.thetad_range, "x": st.x_range,
          "y": st.y_range}
    return Grid(name, (Axis(a, *ra[a], n), Axis(b, *ra[b], n)))


def parse_grid(spec: str, st: SweepSettings, n: int | None = None) -> list[Grid | str]:
    """Parse a grid specification (the ``--grid`` option).

    Parameters
    ----------
    spec : str
        Names (``theta``, ``xy``, ``gains``, ``all``, comma-separated) or a custom
        map ``AXIS=lo:hi:n,AXIS=lo:hi:n`` over minimal-state coordinates.
    st : SweepSettings
        Ranges and ``grid_n`` of the named maps.
    n : int, optional
        Points per axis of the named maps (default ``st.grid_n``).

    Returns
    -------
    list
        :class:`Grid` objects and the string ``"gains"`` (the two-gain maps).

    Raises
    ------
    SweepConfigError
        Unknown name/axis, malformed range, ``lo >= hi``, ``n < 2`` or too many points.
    """
    if n is not None and (isinstance(n, bool) or int(n) != n or n < 2):
        raise SweepConfigError(f"--n-grid: must be an integer >= 2, got {n!r}")
    spec = (spec or "all").strip()
    if "=" not in spec:
        names = [s.strip() for s in spec.split(",") if s.strip()]
        out: list[Grid | str] = []
        for nm in names:
            if nm == "all":
                out += [named_grid("theta", st, n), named_grid("xy", st, n), "gains"]
            elif nm in NAMED_GRIDS:
                out.append(named_grid(nm, st, n))
            elif nm == "gains":
                out.append("gains")
            else:
                raise SweepConfigError(f"--grid: unknown grid {nm!r}; allowed {list(GRID_NAMES)}"
                                       f", 'all', or AXIS=lo:hi:n,AXIS=lo:hi:n with AXIS in "
                                       f"{list(STATE)}")
        if not out:
            raise SweepConfigError("--grid: empty grid specification")
        return out
    parts = [p.strip() for p in spec.split(",")]
    if len(parts) != 2:
        raise SweepConfigError(f"--grid: a custom map needs exactly two axes "
                               f"AXIS=lo:hi:n,AXIS=lo:hi:n, got {spec!r}")
    axes = []
    for part in parts:
        name, _, rng = part.partition("=")
        name = name.strip()
        if name not in STATE:
            raise SweepConfigError(f"--grid: axis {name!r} is not a minimal-state coordinate "
                                   f"{list(STATE)}")
        f = rng.split(":")
        if len(f) != 3:
            raise SweepConfigError(f"--grid: axis {name}: expected lo:hi:n, got {rng!r}")
        try:
            lo, hi, cnt = float(f[0]), float(f[1]), float(f[2])
        except ValueError:
            raise SweepConfigError(f"--grid: axis {name}: lo, hi, n must be numbers, got "
                                   f"{rng!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise SweepConfigError(f"--grid: axis {name}: need finite lo < hi, got {lo}:{hi}")
        if cnt != int(cnt) or cnt < 2:
            raise SweepConfigError(f"--grid: axis {name}: n must be an integer >= 2, got {f[2]}")
        axes.append(Axis(name, lo, hi, int(cnt)))
    if axes[0].name == axes[1].name:
        raise SweepConfigError(f"--grid: the two axes must differ, got {axes[0].name!r} twice")
    if axes[0].n * axes[1].n > MAX_GRID_POINTS:
        raise SweepConfigError(f"--grid: {axes[0].n * axes[1].n} points exceed the limit "
                               f"{MAX_GRID_POINTS}")
    return [Grid(f"{axes[0].name}-{axes[1].name}", (axes[0], axes[1]))]


def parse_controllers(spec: str) -> tuple[str, ...]:
    """Parse a controller list (the ``--controller`` option): names of
    :data:`MAP_CONTROLLERS` or ``all``, comma-separated; duplicates dropped.

    Raises
    ------
    SweepConfigError
        Unknown or no controller.
    """
    names = [s.strip() for s in (spec or "all").split(",") if s.strip()]
    out: list[str] = []
    for nm in names:
        if nm == "all":
            out += list(MAP_CONTROLLERS)
        elif nm in MAP_CONTROLLERS:
            out.append(nm)
        else:
            raise SweepConfigError(f"--controller: unknown controller {nm!r}; allowed "
                                   f"{list(MAP_CONTROLLERS)} or 'all'")
    if not out:
        raise SweepConfigError("--controller: empty")
    return tuple(dict.fromkeys(out))


# ---------------------------------------------------------------- context
@dataclass(frozen=True)
class CatchLevels:
    """Switch and catch levels of the hybrid controller, with their origin."""

    rho_sim: float
    rho_in: float
    rho_out: float
    source: str
    roa_starts: int
    rho_certified: float | None = None
    """Certified level of the coupled catch (``rho_in`` and the tuner stay at or below it),
    or ``None`` (levels from the config, or no certificate)."""


@dataclass
class Context:
    """Everything a sweep needs, from the config (built once per command)."""

    config: Config
    settings: SweepSettings
    params: np.ndarray
    gains: np.ndarray
    catch: batch.CatchSpec
    levels: CatchLevels
    swing_law: str
    bounds: batch.Bounds
    wheels: tuple[float, float]
    origin_tol: float

    def sim_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of :func:`~analysis.simulation.batch.simulate_batch` shared by
        every run of the sweep (catch, law, wheels, horizon, integrator, backend)."""
        st = self.settings
        return dict(catch=self.catch, swing_law=self.swing_law, wheels=self.wheels,
                    t_final=st.t_final, method=st.method, rtol=st.rtol, atol=st.atol,
                    bounds=self.bounds, workers=st.workers or None,
                    chunk_size=st.chunk_size or None, scheduler=st.scheduler or None)

    @property
    def hysteresis(self) -> float:
        """``rho_out / rho_in`` of the catch (kept when ``rho_in`` is varied)."""
        return self.catch.rho_out / self.catch.rho_in


def boundary_starts(P: np.ndarray, rho: float, n: int, seed: int) -> np.ndarray:
    """Seeded states on ``{z_c' P z_c = rho}`` (coupled catch coordinates, sideways offset 0,
    psi_ref = 0; ``theta`` from the ``s(theta)`` coordinate by
    :func:`analysis.studies.roa.loop.angle_of`, clipped to ``+-pi`` beyond ``|s| = 2``)."""
    rng = np.random.default_rng(seed)
    U = rng.standard_normal((6, n))
    U /= np.linalg.norm(U, axis=0, keepdims=True)
    Z = math.sqrt(rho) * np.linalg.solve(np.linalg.cholesky(P).T, U)
    Z[2] = angle_of(Z[2])
    X = np.zeros((n, 7))
    X[:, 0], X[:, 2], X[:, 3], X[:, 4], X[:, 5], X[:, 6] = Z
    return X


def simulated_level(params, K, P, *, n: int, seed: int, t_final: float, wheels, bounds,
                    lo: float = 1e-2, hi: float = 1e3, rel_tol: float = 0.05,
                    workers=None, scheduler=None) -> float:
    """Largest level ``rho`` (bisection in log) at which every seeded start on ``{V = rho}``
    is caught by the LQR within ``t_final`` (catch level ``1e-3 rho``, dwell 1 s)."""

    def ok(rho: float) -> bool:
        X = boundary_starts(P, rho, n, seed)
        cs = batch.CatchSpec(K, P, rho_in=rho, rho_out=2 * rho, catch_level=1e-3 * rho,
                             dwell=1.0)
        r = batch.simulate_batch(X, params, np.zeros(5), controller="lqr", catch=cs,
                                 psi_ref=0.0, t_final=t_final, wheels=wheels, bounds=bounds,
                                 workers=workers, scheduler=scheduler, label="roa level")
        return bool(np.all(r.caught))

    if not ok(lo):
        return lo
    a, b = lo, hi
    if ok(b):
        return b
    while b / a > 1 + rel_tol:
        m = math.sqrt(a * b)
        a, b = (m, b) if ok(m) else (a, m)
    return a


@lru_cache(maxsize=8)
def _cached_level(params: tuple, K: tuple, P: tuple, n: int, seed: int, t_final: float,
                  wheels: tuple, bounds: batch.Bounds) -> float:
    return simulated_level(np.array(params), np.array(K).reshape(2, 6),
                           np.array(P).reshape(6, 6), n=n, seed=seed, t_final=t_final,
                           wheels=wheels, bounds=bounds)


def context(config: Config, st: SweepSettings) -> Context:
    """Build the sweep context: LQR catch, switch levels, bounds, wheels for settings ``st``.

    Raises
    ------
    SweepConfigError
        ``catch_level`` not below the resolved switch level ``rho_in``.
    """
    sim = SimulationSettings.from_config(config)
    bounds = batch.Bounds(sim.singular_radius, sim.position_bound, sim.speed_bound,
                          sim.rate_bound)
    wh = wheels_from_config(config)
    wheels = (float(wh["d"]), float(wh["R"]))
    dsg = lqr_mod.cached_design(config.params, LQRSettings.from_config(config))
    hst = HybridSettings.from_config(config)
    lv = resolve_levels(config, hst, ROASettings.from_config(config, st.quick))
    p = np.asarray(config.params.as_tuple(), float)
    rho_sim = _cached_level(tuple(p), tuple(dsg.K.ravel()), tuple(dsg.P.ravel()),
                            st.roa_starts, st.seed, st.roa_t_final, wheels, bounds)
    if st.catch_level >= lv.rho_in:
        raise SweepConfigError(f"sweep.catch_level: must be below the switch level rho_in = "
                               f"{lv.rho_in:.4g}, got {st.catch_level!r}")
    catch = batch.CatchSpec(dsg.K, dsg.P, rho_in=lv.rho_in, rho_out=lv.rho_out,
                            catch_level=st.catch_level, origin_tol=sim.origin_tol,
                            dwell=st.dwell, max_switches=hst.max_switches)
    gains = np.array([config.gains[g] for g in GAIN_NAMES], float)
    return Context(config, st, p, gains, catch,
                   CatchLevels(rho_sim, lv.rho_in, lv.rho_out, lv.source, st.roa_starts,
                               lv.rho_certified),
                   hst.law, bounds, wheels, sim.origin_tol)


# ---------------------------------------------------------------- summaries
def _stats(a: np.ndarray) -> dict[str, float]:
    a = np.asarray(a, float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {"n": 0, "median": math.nan, "max": math.nan, "mean": math.nan}
    return {"n": int(a.size), "median": float(np.median(a)), "max": float(np.max(a)),
            "mean": float(np.mean(a))}


def classify(res: batch.BatchResult) -> np.ndarray:
    """Cell classes (:data:`CLASS_NAMES`) of a batch result."""
    cls = np.full(res.status.shape, 5, dtype=np.int8)
    names = batch.STATUS_NAMES
    cls[res.caught & ~res.success] = 1
    cls[res.success] = 0
    cls[res.status == names.index("diverged")] = 2
    cls[res.status == names.index("singular")] = 3
    cls[res.status == names.index("horizon")] = 4
    return cls


def summarize(res: batch.BatchResult, torque_bound: float | None = None) -> dict[str, Any]:
    """Success rate, time to catch, peaks, offsets and status counts of a batch."""
    tq = np.max(res.peak_wheel_torque, axis=1)
    out = {
        "n": int(res.status.size), "success_rate": float(np.mean(res.success)),
        "caught_rate": float(np.mean(res.caught)), "status_counts": res.status_counts(),
        "time_to_catch": _stats(res.t_catch[res.success]),
        "peak_wheel_torque": _stats(tq), "peak_displacement": _stats(res.peak_displacement),
        "final_sideways_abs": _stats(np.abs(res.final_sideways)),
        "final_sideways_abs_caught": _stats(np.abs(res.final_sideways[res.caught])),
        "wall_time": res.wall_time, "workers": res.workers,
        "trajectories_per_second": res.status.size / max(res.wall_time, 1e-12),
        "rhs_evaluations": int(np.sum(res.nfev)),
    }
    if torque_bound is not None:
        out["success_within_torque_bound"] = float(np.mean(res.success & (tq <= torque_bound)))
    return out


# ---------------------------------------------------------------- basin maps
@dataclass
class BasinMap:
    """A 2-D map of initial states under one controller and gain set."""

    grid: Grid
    controller: str
    gains_label: str
    gains: np.ndarray
    rho_in: float
    starts: np.ndarray
    result: batch.BatchResult
    summary: dict[str, Any]

    @property
    def label(self) -> str:
        """``grid/controller/gains``."""
        return f"{self.grid.label}/{self.controller}/{self.gains_label}"


def basin_map(ctx: Context, grid: Grid, controller: str, gains=None, rho_in=None,
              gains_label: str = "paper") -> BasinMap:
    """Simulate every start of ``grid`` under ``controller`` (default: paper gains, levels)."""
    g = ctx.gains if gains is None else np.asarray(gains, float)
    rho = ctx.catch.rho_in if rho_in is None else float(rho_in)
    X = grid.starts(ctx.settings.resolved_base_state)
    res = batch.simulate_batch(X, ctx.params, g, controller=controller,
                               rho_in=rho, rho_out=rho * ctx.catch.rho_out / ctx.catch.rho_in,
                               label=f"{grid.label} {controller}", **ctx.sim_kwargs())
    return BasinMap(grid, controller, gains_label, g, rho, X, res,
                    summarize(res, ctx.settings.torque_bound))


def map_outcomes(ctx: Context, res: batch.BatchResult, starts: np.ndarray, controller: str,
                 gains: np.ndarray) -> list[RunOutcome]:
    """The outcome of every run of a batch of the sweep
    (:func:`analysis.simulation.outcome.batch_outcomes`, the one table)."""
    return run_outcome.batch_outcomes(
        res, starts, controller, gains, params=ctx.params, sim_kwargs=ctx.sim_kwargs(),
        bounds=ctx.bounds, swing_law=ctx.swing_law, t_final=float(ctx.settings.t_final),
        rest_tol=SimulationSettings.from_config(ctx.config).rest_tol)


@dataclass(frozen=True)
class Recheck:
    """One start re-simulated with the tight integrator :data:`TIGHT`, with its outcome."""

    status: str
    t_end: float
    success: bool
    peak_wheel_torque: float
    method: str = TIGHT["method"]
    rtol: float = TIGHT["rtol"]
    atol: float = TIGHT["atol"]
    outcome: RunOutcome | None = None

    def as_dict(self) -> dict[str, Any]:
        """The re-check as JSON-ready numbers."""
        return {"status": self.status, "t_end": self.t_end, "success": self.success,
                "peak_wheel_torque": self.peak_wheel_torque, "method": self.method,
                "rtol": self.rtol, "atol": self.atol,
                "run": None if self.outcome is None else self.outcome.as_record()}


def recheck(ctx: Context, x0: np.ndarray, controller: str, gains: np.ndarray,
            rho_in: float, rho_out: float) -> Recheck:
    """Re-simulate one start with DOP853 at rtol = atol = 1e-10 on one thread."""
    x0 = np.asarray(x0, float)[None]
    r = batch.simulate_batch(x0, ctx.params, gains,
                             controller=controller, rho_in=rho_in, rho_out=rho_out,
                             **{**ctx.sim_kwargs(), **TIGHT, "workers": 1, "scheduler": None})
    return Recheck(r.status_names()[0], float(r.t_end[0]), bool(r.success[0]),
                   float(r.peak_wheel_torque[0].max()),
                   outcome=map_outcomes(ctx, r, x0, controller, gains)[0])


@dataclass(frozen=True)
class MapCheck:
    """The witness of a map (its first decided failure in grid order, else its first start
    that is no success) and its tight re-check; the base start (the Section 4 start unless
    ``[sweep] base_state`` is set) under the same controller, tightly."""

    index: int | None
    recheck: Recheck | None
    base: Recheck | None = None
    outcomes: list[RunOutcome] | None = None
    """The outcome of every start of the map (:func:`map_outcomes`)."""

    def outcome_counts(self) -> dict[str, int]:
        """``{outcome: number of starts}`` (:func:`analysis.simulation.outcome.counts`)."""
        return run_outcome.counts(self.outcomes)


def check_map(ctx: Context, m: BasinMap) -> MapCheck:
    """Pick the witness of ``m`` and re-simulate it and the base start tightly."""
    rho_out = m.rho_in * ctx.catch.rho_out / ctx.catch.rho_in
    base = recheck(ctx, np.asarray(ctx.settings.resolved_base_state), m.controller, m.gains,
                   m.rho_in, rho_out)
    outs = map_outcomes(ctx, m.result, m.starts, m.controller, m.gains)
    decided = np.array([o.outcome in ("escaped", "reached") for o in outs], bool)
    bad = ~m.result.success
    fail = np.flatnonzero(bad & decided)
    if not fail.size:
        fail = np.flatnonzero(bad)
    if not fail.size:
        return MapCheck(None, None, base, outs)
    i = int(fail[0])
    return MapCheck(i, recheck(ctx, m.starts[i], m.controller, m.gains, m.rho_in, rho_out), base,
                    outs)


# ---------------------------------------------------------------- starts, gain maps
def seeded_starts(ctx: Context, validation: bool = False) -> np.ndarray:
    """The tuning (or, with ``validation``, the validation) starts of the settings."""
    st = ctx.settings
    return batch.seeded_starts(st.n_validate if validation else st.n_starts,
                               st.validation_seed if validation else st.seed,
                               xy=st.start_xy, rate=st.start_rate)


@dataclass
class GainMap:
    """A two-gain map of one start (the Section 4 start) under one controller.

    Attributes
    ----------
    controller : str
    gains_label : str
        Where the other gains come from (``"paper"`` or ``"tuned"``).
    names : tuple of str
        The two varied :data:`~analysis.config.sections.sweep.TUNED_PARAMS` (axis 0, axis 1).
    values0, values1 : array
        Their values along axis 0 (columns) and axis 1 (rows).
    base : array (6,)
        The gains and ``rho_in`` the map varies two of.
    status : array (n1, n0) of int
        :data:`~analysis.simulation.batch.STATUS_NAMES` index per cell.
    success : array (n1, n0) of bool
    t_catch : array (n1, n0)
    wall_time : float
    """

    controller: str
    gains_label: str
    names: tuple[str, str]
    values0: np.ndarray
    values1: np.ndarray
    base: np.ndarray
    status: np.ndarray
    success: np.ndarray
    t_catch: np.ndarray
    wall_time: float

    @property
    def label(self) -> str:
        """``name0-name1/controller/gains``."""
        return f"{self.names[0]}-{self.names[1]}/{self.controller}/{self.gains_label}"

    @property
    def success_rate(self) -> float:
        """Share of the map's gain pairs under which the start succeeds."""
        return float(np.mean(self.success))


# ---------------------------------------------------------------- tuning result, whole run
@dataclass
class TuneResult:
    """Outcome of :func:`analysis.studies.sweep.tuning.tune`.

    Attributes
    ----------
    gains : dict
        Tuned ``k_E ... k_psidot``.
    rho_in : float
        Tuned switch level.
    objective : float
        Best objective (:func:`analysis.studies.sweep.tuning.objective_values`).
    train, validation : dict
        ``{"paper": summary, "tuned": summary}`` on the tuning starts and on the
        validation starts.
    history : list of float
        Best objective after each generation.
    nfev : int
        Objective evaluations (candidate gain sets).
    trajectories : int
        Closed-loop runs spent.
    message : str
    wall_time : float
    settings : dict
    robust : dict
        ``{"paper": score, "tuned": score}`` of
        :func:`analysis.studies.sweep.tuning.robust_score` (parameter errors).
    damping : dict
        ``{"paper": ..., "tuned": ...}`` of :func:`analysis.studies.sweep.tuning.damping`.
    """

    gains: dict[str, float]
    rho_in: float
    objective: float
    train: dict[str, Any]
    validation: dict[str, Any]
    history: list[float]
    nfev: int
    trajectories: int
    message: str
    wall_time: float
    settings: dict[str, Any] = field(default_factory=dict)
    robust: dict[str, Any] = field(default_factory=dict)
    damping: dict[str, Any] = field(default_factory=dict)

    def vector(self) -> np.ndarray:
        """The tuned gains in the order of :data:`analysis.config.names.GAIN_NAMES`."""
        return np.array([self.gains[g] for g in GAIN_NAMES])


@dataclass
class SweepRun:
    """Everything one ``sweep`` command (or the report) computed."""

    maps: list[BasinMap] = field(default_factory=list)
    gain_maps: list[GainMap] = field(default_factory=list)
    tuned: TuneResult | None = None
    meta: dict[str, Any] = field(default_factory=dict)


# ---------------------------------------------------------------- agreement
def agreement_check(ctx: Context, n: int = 5, t_final: float = 4.0, seed: int = 11
                    ) -> dict[str, Any]:
    """Final states of the batch simulator vs ``solve_ivp`` DOP853 rtol 1e-12 (corrected law)."""
    X = batch.seeded_starts(n, seed, xy=10.0)
    refs = [batch.reference_run(x, ctx.params, ctx.gains, controller="corrected",
                                t_final=t_final, bounds=ctx.bounds) for x in X]
    R = np.array([r.x_final for r in refs])
    rows = []
    for method, rtol in (("RK45", 1e-6), ("DOP853", 1e-9)):
        res = batch.simulate_batch(X, ctx.params, ctx.gains, controller="corrected",
                                   t_final=t_final, method=method, rtol=rtol, atol=rtol,
                                   bounds=ctx.bounds, workers=ctx.settings.workers or None)
        err = np.abs(res.x_final - R) / (1.0 + np.abs(R))
        rows.append({"method": method, "rtol": rtol, "n": n, "max_rel_error": float(err.max()),
                     "same_status": res.status_names() == [r.status for r in refs],
                     "nfev_per_traj": float(np.mean(res.nfev))})
    return {"t_final": t_final, "rows": rows}

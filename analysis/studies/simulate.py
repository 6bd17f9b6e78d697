"""The paper's Section 4 experiment: runs, their assessment, robustness and the PD damping.

The experiment is run for both laws (:data:`analysis.control.laws.LAW_NAMES`) in three
variants -- the Section 4 values (``section4``), the swing-up alone with ``k_p = k_v = 0``
(``swing_up_only``), and ``k_v`` raised to critical damping (``critically_damped``) -- each
as a :class:`RobustRun`: at the config tolerances, at tighter tolerances and in the paper's
8-state form, so that a verdict can be marked inconclusive when the conclusion depends on
the numerics.  Both laws are also run on the paper's printed plant.  The list of changes
from the printed to the corrected law (:func:`config_law_changes`) is part of the study.

Computation only: the verdicts are decided in :mod:`analysis.claims.simulate`.  A
:class:`RobustRun` is deterministic; :func:`robust_run` caches it on disk under
:data:`CACHE_DIR` (the report, the prose claims and the registered checks run the same
experiments), keyed by its inputs, the library versions and the source of every module it
runs.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import casadi
import numpy as np
import scipy

import models
from analysis import config as config_pkg
from analysis.config import Config
from analysis.config.io import progress
from analysis.config.sections.simulate import SimulationSettings
from analysis.control import corrected, laws
from analysis.numerics.disk_cache import content_key, pickled, source_files
from analysis.simulation import outcome as run_outcome
from analysis.simulation import single
from analysis.simulation.outcome import RunOutcome
from analysis.simulation.single import SimulationResult, simulate
from analysis.studies.law_changes import (
    IdentityCheck,
    LawChange,
    LawTerms,
    UnchangedPart,
    corrected_terms,
    identity_checks,
    law_changes,
    unchanged_parts,
)

EXPERIMENTS: tuple[str, ...] = ("section4", "swing_up_only", "critically_damped")
"""The experiment variants (claim ids ``simulate.<experiment>.<law>.*``)."""

CACHE_DIR = Path("build") / "experiment"
"""On-disk cache of :func:`robust_run`, under the working directory's ``build/``."""
_SOURCES = (__file__, *source_files(single, run_outcome, laws, corrected, models, config_pkg))
"""Files of the code a run executes: the simulator, the laws, the model and the config."""


# ---------------------------------------------------------------- settings of the study
@dataclass(frozen=True)
class ExperimentSettings:
    """The study's settings, with the quick mode resolved.

    Attributes
    ----------
    simulation : SimulationSettings
        Bounds, sampling and verdict tolerances of every run.
    t_final : float or None
        Horizon of every run [s]; ``None``: the config's ``[simulation] t_final``.
    law_change_states : int
        Number of seeded random states of the law-change identities.
    """

    simulation: SimulationSettings
    t_final: float | None
    law_change_states: int

    @classmethod
    def from_config(cls, config: Config, quick: bool = False) -> ExperimentSettings:
        """Settings from ``config``; ``quick``: horizon ``min(quick_t_final, t_final)`` and
        ``quick_law_change_states`` random states (else the config horizon and
        :data:`analysis.control.laws.CHECK_STATES`)."""
        sim = SimulationSettings.from_config(config, quick)
        if quick:
            return cls(sim, min(sim.quick_t_final, config.simulation["t_final"]),
                       int(sim.quick_law_change_states))
        return cls(sim, None, laws.CHECK_STATES)


# ---------------------------------------------------------------- assessment of one run
@dataclass
class Assessment:
    """What a run shows, in the terms of the paper's claims.

    Attributes
    ----------
    status, t_end : str, float
    energy_converged : bool
        ``|E - e_ref| <= energy_tol`` from ``t_energy_converged`` to the end of a run
        decided at its end state (outcome ``horizon`` or ``reached``).
    t_energy_converged : float or None
    energy_monotone : bool
        ``|E - e_ref|`` never increases by more than ``energy_tol`` between samples
        relative to its running minimum (``V_E = 1/2 E^2`` non-increasing).
    energy_initial, energy_final, energy_extreme, t_energy_extreme : float
    energy_final_level : str
        ``"reference"`` (|E - e_ref| <= tol), ``"bottom"`` (E = -2 m g l to tol,
        the hanging rest) or ``"other"``.
    upright_at_rest : bool
        Final ``|wrap(theta)| <= upright_tol`` and ``|thetad| <= rest_tol`` (outcome
        ``horizon`` or ``reached``).
    time_near_upright : float
        Time spent with ``|wrap(theta)| <= upright_tol`` [s].
    regulated : bool
        Final distance ``<= origin_tol`` and ``|v| <= rest_tol`` (outcome ``horizon`` or
        ``reached``).
    min_distance, t_min_distance : float
    final_distance, final_heading, final_heading_error : float
    heading_converged : bool
        Final ``|e_psi| <= upright_tol`` and ``|e_psi'| <= rest_tol`` (outcome ``horizon``
        or ``reached``).
    final_theta, final_thetad, final_v : float
    stop_reason : str
        :data:`analysis.simulation.single.STOP_REASONS`.
    energy_max_deviation : float
        ``max |E - e_ref|`` over the run [J].
    energy_escape_bound : float
        ``energy_escape_factor * 2 m g l`` [J].
    energy_escaped : bool
        ``energy_max_deviation > energy_escape_bound``: the energy left its range before the
        run ended (reported; the verdicts follow the run's ``outcome``).
    psi_d_dot_final : float
        The desired heading rate (32) at the end [rad/s] (``|v| / r`` scale near the origin).
    singular_approach : bool
        The run ended at the heading singularity: at the singular radius, or at a bound
        within the radius ``|v| / rate_bound`` of the origin, inside which the desired heading
        rate (32), up to ``|v| / r``, can exceed the rate bound (its 1/r growth ended the run).
    reached_goal : bool
        The run ended at the singular radius (within ``origin_tol``) with ``|v| <= rest_tol``:
        the robot reached the goal at rest.
    outcome : RunOutcome or None
        The run's outcome (:func:`analysis.simulation.outcome.classify_single`): the one
        classification every claim on this run follows.
    """

    status: str
    t_end: float
    energy_converged: bool
    t_energy_converged: float | None
    energy_monotone: bool
    energy_initial: float
    energy_final: float
    energy_extreme: float
    t_energy_extreme: float
    energy_final_level: str
    upright_at_rest: bool
    time_near_upright: float
    regulated: bool
    min_distance: float
    t_min_distance: float
    final_distance: float
    final_heading: float
    final_heading_error: float
    heading_converged: bool
    final_theta: float
    final_thetad: float
    final_v: float
    stop_reason: str = "horizon"
    energy_max_deviation: float = 0.0
    energy_escape_bound: float = float("inf")
    energy_escaped: bool = False
    psi_d_dot_final: float = float("nan")
    singular_approach: bool = False
    reached_goal: bool = False
    outcome: RunOutcome | None = None

    def conclusion(self) -> dict[str, object]:
        """The conclusion compared across the robustness runs."""
        return {"status": self.status,
                "outcome": None if self.outcome is None else self.outcome.outcome,
                "energy_converged": self.energy_converged,
                "energy_final_level": self.energy_final_level,
                "upright_at_rest": self.upright_at_rest, "regulated": self.regulated,
                "heading_converged": self.heading_converged,
                "energy_monotone": self.energy_monotone}


def energy_monotonicity(E, e_ref: float = 0.0, tol: float = 0.01) -> tuple[bool, float]:
    """Is ``|E - e_ref|`` non-increasing along samples (``V_E = 1/2 (E - e_ref)^2``)?

    Parameters
    ----------
    E : array-like
        Swing-up energy samples [J].
    e_ref : float
        Reference level [J].
    tol : float
        Allowed rise [J].

    Returns
    -------
    monotone : bool
        ``max_rise <= tol``.
    max_rise : float
        The largest rise of ``|E - e_ref|`` above its running minimum [J].
    """
    dev = np.abs(np.asarray(E, dtype=float) - e_ref)
    rise = float(np.max(dev - np.minimum.accumulate(dev))) if dev.size else 0.0
    return rise <= tol, rise


def _psi_d_dot(x7) -> float:
    x, y, ps, v = x7[0], x7[1], x7[2], x7[4]
    r2 = x * x + y * y
    return float((x * v * math.sin(ps) - y * v * math.cos(ps)) / r2) if r2 > 0 else float("nan")


def assess(res: SimulationResult) -> Assessment:
    """Evaluate a run against the paper's claims (tolerances from ``res.settings``).

    The run's outcome is classified once (:func:`analysis.simulation.outcome.classify_single`,
    an escape candidate continued past its stop); the end-state quantities count only
    where the outcome decides from the end state (``horizon`` or ``reached``).

    Parameters
    ----------
    res : SimulationResult

    Returns
    -------
    Assessment
    """
    st = res.settings
    dev = np.abs(res.E - res.e_ref)
    tol = st["energy_tol"]
    out = run_outcome.classify_single(res)
    at_end = out.at_end_state
    outside = np.nonzero(dev > tol)[0]
    if len(outside) == 0:
        t_conv = 0.0
    elif outside[-1] < len(dev) - 1:
        t_conv = float(res.t[outside[-1] + 1])
    else:
        t_conv = None
    converged = at_end and t_conv is not None
    monotone, _ = energy_monotonicity(res.E, res.e_ref, tol)
    i_ext = int(np.argmax(dev))
    m, g, l_ = res.params["m"], res.params["g"], res.params["l"]
    e_bottom = -2 * m * g * l_
    if abs(res.E[-1] - res.e_ref) <= tol:
        level = "reference"
    elif abs(res.E[-1] - e_bottom) <= tol:
        level = "bottom"
    else:
        level = "other"
    th = laws.wrap_angle(res.x_min[:, 3])
    near = np.abs(th) <= st["upright_tol"]
    dt = np.diff(res.t)
    t_near = float(np.sum(dt * (near[1:] & near[:-1])))
    xf = res.x_min[-1]
    upright = bool(at_end and abs(th[-1]) <= st["upright_tol"]
                   and abs(xf[6]) <= st["rest_tol"])
    regulated = bool(at_end and res.distance[-1] <= st["origin_tol"]
                     and abs(xf[4]) <= st["rest_tol"])
    dmin, tmin = res.min_distance()
    pdd_f = _psi_d_dot(xf)
    epsdot = xf[5] - pdd_f
    escape_bound = float(st["energy_escape_factor"] * 2 * m * g * l_)
    max_dev = float(dev[i_ext])
    singular_approach = bool(res.status == "singular" or (
        res.stop_reason == "bound" and res.distance[-1] * st["rate_bound"] <= abs(xf[4])))
    reached_goal = bool(res.status == "singular" and res.distance[-1] <= st["origin_tol"]
                        and abs(xf[4]) <= st["rest_tol"])
    heading_ok = bool(at_end and abs(res.e_psi[-1]) <= st["upright_tol"]
                      and abs(epsdot) <= st["rest_tol"])
    return Assessment(
        status=res.status, t_end=res.t_end, energy_converged=bool(converged),
        t_energy_converged=t_conv if converged else None, energy_monotone=monotone,
        energy_initial=float(res.E[0]), energy_final=float(res.E[-1]),
        energy_extreme=float(res.E[i_ext]), t_energy_extreme=float(res.t[i_ext]),
        energy_final_level=level, upright_at_rest=upright, time_near_upright=t_near,
        regulated=regulated, min_distance=dmin, t_min_distance=tmin,
        final_distance=float(res.distance[-1]),
        final_heading=float(laws.wrap_angle(xf[2])), final_heading_error=float(res.e_psi[-1]),
        heading_converged=heading_ok, final_theta=float(th[-1]), final_thetad=float(xf[6]),
        final_v=float(xf[4]), stop_reason=res.stop_reason, energy_max_deviation=max_dev,
        energy_escape_bound=escape_bound, energy_escaped=max_dev > escape_bound,
        psi_d_dot_final=float(pdd_f), singular_approach=singular_approach,
        reached_goal=reached_goal, outcome=out)


# ---------------------------------------------------------------- robustness
@dataclass
class RobustRun:
    """One experiment run three ways: base, tighter tolerance, other state form.

    Attributes
    ----------
    name, law, plant : str
        Experiment name, law and plant.
    gains : dict[str, float]
        The gains of the runs.
    base : SimulationResult
        Config tolerances, minimal form.
    variants : dict[str, SimulationResult]
        ``"tight"`` (``rtol, atol`` times ``tight_factor``) and ``"paper_form"`` (8 states).
    assessments : dict[str, Assessment]
        ``"base"`` and one per variant.
    consistent : bool
        All three give the same :meth:`Assessment.conclusion`.
    differing : list of str
        The conclusion keys that differ between the runs.
    """

    name: str
    law: str
    plant: str
    gains: dict[str, float]
    base: SimulationResult
    variants: dict[str, SimulationResult]
    assessments: dict[str, Assessment]
    consistent: bool
    differing: list[str]


def robust_run(config: Config, name: str, law: str, plant: str = "derived",
               gains: dict[str, float] | None = None, t_final: float | None = None,
               settings: SimulationSettings | None = None, e_ref: float = 0.0) -> RobustRun:
    """Run an experiment at the config tolerances, at tighter tolerances and in the 8-state form.

    Parameters
    ----------
    config : Config
    name : str
        Experiment name (recorded).
    law, plant : str
    gains : dict, optional
        Overrides the config's gains.
    t_final : float, optional
        Overrides the config's horizon [s].
    settings : SimulationSettings, optional
        Default: from ``config``.
    e_ref : float
        Swing-up energy reference [J].

    Returns
    -------
    RobustRun
        ``consistent`` if all three runs give the same conclusion; cached on disk under
        :data:`CACHE_DIR` (do not mutate it).
    """
    settings = settings or SimulationSettings.from_config(config)
    inputs = (name, law, plant, None if gains is None else sorted(gains.items()), t_final,
              repr(settings), e_ref,
              repr(config.params), sorted(config.gains.items()), config.initial_state.tolist(),
              sorted(config.simulation.items()),
              json.dumps(config.sections, sort_keys=True, default=repr),
              np.__version__, scipy.__version__, casadi.__version__)
    key = content_key(inputs, _SOURCES)
    return pickled(CACHE_DIR / f"{name}-{law}-{key}.pkl", RobustRun,
                   lambda: _robust_run(config, name, law, plant, gains, t_final, settings, e_ref))


def _robust_run(config: Config, name: str, law: str, plant: str, gains: dict[str, float] | None,
                t_final: float | None, settings: SimulationSettings, e_ref: float) -> RobustRun:
    """:func:`robust_run` computed (the three runs and their assessments)."""
    rtol, atol = config.simulation["rtol"], config.simulation["atol"]
    tf = settings.tight_factor
    kw = dict(law=law, plant=plant, gains=gains, t_final=t_final, settings=settings,
              e_ref=e_ref)
    base = simulate(config, form="minimal", rtol=rtol, atol=atol, **kw)
    variants = {
        "tight": simulate(config, form="minimal", rtol=rtol * tf, atol=atol * tf, **kw),
        "paper_form": simulate(config, form="paper", rtol=rtol, atol=atol, **kw),
    }
    assessments = {"base": assess(base)}
    assessments.update({k: assess(v) for k, v in variants.items()})
    c0 = assessments["base"].conclusion()
    differing = sorted({key for a in assessments.values() for key, val in a.conclusion().items()
                        if c0[key] != val})
    return RobustRun(name, law, plant, dict(base.gains), base, variants, assessments,
                     not differing, differing)


# ---------------------------------------------------------------- gains of the variants
def critical_gains(config: Config) -> dict[str, float]:
    """The config's gains with ``k_v`` raised to critical damping over ``M + m sin^2 theta``.

    ``k_v = 2 sqrt(k_p (M + m))``: the smallest ``k_v`` with damping ratio >= 1 for every
    ``theta`` (the condition Section 3 states for the PD gains); a larger ``k_v`` is kept.
    """
    g = dict(config.gains)
    g["k_v"] = max(g["k_v"], 2 * math.sqrt(g["k_p"] * (config.params.M + config.params.m)))
    return g


def experiment_gains(config: Config, experiment: str) -> dict[str, float] | None:
    """The gains of an experiment variant (``None``: the config's, for ``section4``).

    Raises
    ------
    ValueError
        If ``experiment`` is not one of :data:`EXPERIMENTS`.
    """
    if experiment == "section4":
        return None
    if experiment == "swing_up_only":
        return dict(config.gains, k_p=0.0, k_v=0.0)
    if experiment == "critically_damped":
        return critical_gains(config)
    raise ValueError(f"experiment: unknown {experiment!r}; allowed {list(EXPERIMENTS)}")


def experiment_run(config: Config, experiment: str, law: str,
                   settings: ExperimentSettings) -> RobustRun:
    """One law's robust run of an experiment variant (see :data:`EXPERIMENTS`)."""
    return robust_run(config, experiment, law, gains=experiment_gains(config, experiment),
                      t_final=settings.t_final, settings=settings.simulation)


# ---------------------------------------------------------------- PD damping
@dataclass
class PDDamping:
    """Damping of the radial dynamics under the PD part of the law (40)/(51).

    The law gives ``(M + m sin^2 theta) pddot + k_v pdot + k_p p = ...``: the effective
    mass lies in ``[M, M + m]``.

    Attributes
    ----------
    k_p, k_v : float
    masses : tuple of float
        ``(M, M + m)`` [kg].
    zetas : list of float
        Damping ratio ``k_v / (2 sqrt(k_p mass))`` at each mass (``inf`` if ``k_p = 0``).
    discriminants : list of float
        ``k_v^2 - 4 k_p mass``.
    k_v_critical : list of float
        ``2 sqrt(k_p mass)``.
    zeta_unit : float
        The damping ratio with a unit coefficient on ``pddot`` (the paper's (51)).
    damped : bool
        Every ratio >= 1 (critically or over damped).
    """

    k_p: float
    k_v: float
    masses: tuple[float, float]
    zetas: list[float]
    discriminants: list[float]
    k_v_critical: list[float]
    zeta_unit: float
    damped: bool


def pd_damping(config: Config) -> PDDamping:
    """The damping ratios of the config's PD gains over the effective masses."""
    g = config.gains
    M, m = config.params.M, config.params.m
    kp, kv = g["k_p"], g["k_v"]
    masses = (M, M + m)
    zetas = [kv / (2 * math.sqrt(kp * mass)) if kp > 0 else float("inf") for mass in masses]
    return PDDamping(
        k_p=kp, k_v=kv, masses=masses, zetas=zetas,
        discriminants=[kv**2 - 4 * kp * mass for mass in masses],
        k_v_critical=[2 * math.sqrt(kp * mass) for mass in masses],
        zeta_unit=kv / (2 * math.sqrt(kp)) if kp > 0 else float("inf"),
        damped=all(z >= 1 for z in zetas))


# ---------------------------------------------------------------- law changes
def config_law_changes(config: Config, n_states: int = laws.CHECK_STATES
                       ) -> list[LawChange]:
    """The changes printed -> corrected law, checked at the config's parameters and gains.

    Parameters
    ----------
    config : Config
    n_states : int
        Number of seeded random states (seed :data:`analysis.control.laws.CHECK_SEED`).
    """
    return law_changes(config.params.as_tuple(), laws.gains_vector(config.gains), n=n_states)


IDENTITY_KEYS: tuple[str, ...] = ("energy_rate", "energy_conserved", "forward_acceleration",
                                   "yaw_compensation", "heading_error", "psi_d_ddot_chain")
"""The identities of :func:`analysis.studies.law_changes.law_identities` the claims use."""


def config_identity_checks(config: Config, n_states: int = laws.CHECK_STATES,
                           terms: LawTerms | None = None) -> dict[str, IdentityCheck]:
    """The identities of a law (default: the suite's corrected law) proved symbolically and
    evaluated at ``n_states`` seeded states with the config's parameters and gains."""
    return identity_checks(terms or corrected_terms(), IDENTITY_KEYS, config.params.as_tuple(),
                           laws.gains_vector(config.gains), n=n_states)


# ---------------------------------------------------------------- the whole experiment
@dataclass
class ExperimentResult:
    """The Section 4 study: every run, the PD damping and the law changes.

    Attributes
    ----------
    paper, swing_up_only, damped : dict[str, RobustRun]
        Per law: the ``section4``, ``swing_up_only`` and ``critically_damped`` variants.
    printed_plant : dict[str, SimulationResult]
        Per law: the Section 4 run on the paper's printed plant.
    damping : PDDamping
    changes : list of LawChange
    identities : dict[str, IdentityCheck]
        The corrected law's identities (:func:`config_identity_checks`).
    unchanged : list of UnchangedPart
    settings : ExperimentSettings
    seconds : float
    """

    paper: dict[str, RobustRun]
    swing_up_only: dict[str, RobustRun]
    damped: dict[str, RobustRun]
    printed_plant: dict[str, SimulationResult]
    damping: PDDamping
    changes: list[LawChange]
    identities: dict[str, IdentityCheck]
    unchanged: list[UnchangedPart]
    settings: ExperimentSettings
    seconds: float


def run_experiment(config: Config, settings: ExperimentSettings | None = None
                   ) -> ExperimentResult:
    """Section 4 for both laws (robust), the swing-up alone, critical damping, printed plant.

    Parameters
    ----------
    config : Config
    settings : ExperimentSettings, optional
        Default: ``ExperimentSettings.from_config(config)`` (the full run).

    Returns
    -------
    ExperimentResult
    """
    t0 = time.perf_counter()
    settings = settings or ExperimentSettings.from_config(config)
    paper, swing, damped = {}, {}, {}
    for law in laws.LAW_NAMES:
        progress(f"[simulate] Section 4 experiment, {law} law")
        paper[law] = experiment_run(config, "section4", law, settings)
        progress(f"[simulate] swing-up only (k_p = k_v = 0), {law} law")
        swing[law] = experiment_run(config, "swing_up_only", law, settings)
        progress(f"[simulate] critically damped PD gains, {law} law")
        damped[law] = experiment_run(config, "critically_damped", law, settings)
    printed_plant = {law: simulate(config, law=law, plant="printed", t_final=settings.t_final,
                                   settings=settings.simulation)
                     for law in laws.LAW_NAMES}
    return ExperimentResult(paper, swing, damped, printed_plant, pd_damping(config),
                            config_law_changes(config, settings.law_change_states),
                            config_identity_checks(config, settings.law_change_states),
                            unchanged_parts(), settings, time.perf_counter() - t0)

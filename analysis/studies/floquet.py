"""Floquet analysis of the reduced 1-D limit, eq. (51): periodic orbits, sweeps, the study.

Section 5 of the paper defers the stability of the 1-D system (51) to Chung &
Hauser (1995) "by Floquet theory".  The reduced closed loops (``reduction``, the
suite's reduction of the full loop, and ``printed51``, (51) as printed) are
built in :mod:`analysis.studies.reduced_loop`; the checks of (51) against the
reduction are in :mod:`analysis.studies.eq51`.

For each energy reference ``e_ref`` (the laws use ``E - e_ref``; ``e_ref < 0``
swinging, ``e_ref > 0`` rotating orbits) :func:`analyse_orbit` finds the periodic
orbit by multiple shooting from the exact guess (:mod:`analysis.numerics.periodic`),
checks that it is the intended one (cart at rest, energy ``e_ref``,
elliptic-integral period) and computes the Floquet multipliers with their accuracy
checks and a verdict (:mod:`analysis.numerics.monodromy`): an :class:`OrbitResult`.
The sweeps (:func:`sweep_e_ref`, :func:`sweep_gains`, :func:`sweep_k_E`) and
:func:`floquet_study` (everything the report's section shows, a
:class:`FloquetStudy`) build on it.  Verdicts on the paper's claims are decided
from these results in :mod:`analysis.claims.floquet`.

All quantities are SI; ``e_ref`` is in joules (the tables also give ``e_ref /
(m g l)``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi
import numpy as np
import scipy
import sympy

import models
from analysis import config as config_pkg
from analysis.config import Config, reproduce_command
from analysis.config.io import progress
from analysis.config.sections.floquet import FloquetInputError, FloquetSettings
from analysis.control import corrected, laws
from analysis.numerics import flow as flow_mod
from analysis.numerics import monodromy as monodromy_mod
from analysis.numerics import periodic as periodic_mod
from analysis.numerics.disk_cache import content_key, pickled, source_files
from analysis.numerics.flow import Flow, IntegrationError
from analysis.numerics.monodromy import floquet
from analysis.numerics.periodic import NoPeriodicOrbitError, find_periodic_orbit
from analysis.studies import eq51 as eq51_mod
from analysis.studies import reduced_loop as reduced_loop_mod
from analysis.studies.eq51 import ReductionStudy, reduction_study
from analysis.studies.reduced_loop import (
    STATE,
    check_e_ref,
    check_model,
    mgl,
    orbit_guess,
    q_vector,
    reduced_flow,
    segments_for,
)
from models.dynamics import functions as model_functions
from models.dynamics import params_vector

COMMAND = "floquet"
"""The command that reproduces the results (``python -m analysis floquet``)."""
VARIANTS_TABLE = (("printed", "reduction"), ("corrected", "reduction"), ("printed", "printed51"))
CACHE_DIR = Path("build") / "floquet"
"""On-disk cache of :func:`floquet_study`, under the working directory's ``build/``."""
_SOURCES = source_files(models, config_pkg, corrected, laws, flow_mod, monodromy_mod,
                        periodic_mod, eq51_mod, reduced_loop_mod) + (__file__,)
"""Files of the code the study runs (part of its cache key)."""
"""The ``(law, model)`` variants of the multiplier table and the E_ref sweep."""


# ------------------------------------------------------------------ one orbit
@dataclass
class OrbitResult:
    """One periodic orbit of a reduced model and its Floquet multipliers.

    Attributes
    ----------
    e_ref : float
        Energy reference [J].
    e_ref_mgl : float
        ``e_ref / (m g l)``.
    kind : {"swinging", "rotating"}
    law, model : str
    gains : dict
    period : float or None
        [s] (None if no orbit was found).
    elliptic_period : float
        Period of the free pendulum at ``e_ref`` [s].
    multipliers : list of [re, im]
    trivial_defect, liouville_residual, fd_error, deflation_discrepancy : float
    max_nontrivial_modulus : float
    verdict : {"stable", "unstable", "inconclusive"}
    reasons : list of str
    orbit_check : dict
        ``intended`` (bool) and the measures: ``max_abs_s`` [m],
        ``max_abs_s_dot`` [m/s], ``max_energy_defect`` [J], ``period_defect``
        [s] (vs the elliptic period), and ``found`` (what the orbit is).
    x0 : dict
        The orbit's point on the section ``theta = pi``, keyed by :data:`STATE`.
    segments : int
    shooting_residual : float
    iterations : int
    error : str or None
        The "no periodic orbit found" message, if any.
    seconds : float
    reproduce : str
    """

    e_ref: float
    e_ref_mgl: float
    kind: str
    law: str
    model: str
    gains: dict[str, float]
    period: float | None
    elliptic_period: float
    multipliers: list[list[float]] = field(default_factory=list)
    trivial_defect: float = float("nan")
    liouville_residual: float = float("nan")
    fd_error: float = float("nan")
    deflation_discrepancy: float = float("nan")
    max_nontrivial_modulus: float = float("nan")
    verdict: str = "inconclusive"
    reasons: list[str] = field(default_factory=list)
    orbit_check: dict[str, Any] = field(default_factory=dict)
    x0: dict[str, float] = field(default_factory=dict)
    segments: int = 1
    shooting_residual: float = float("nan")
    iterations: int = 0
    error: str | None = None
    seconds: float = 0.0
    reproduce: str = ""

    def moduli(self) -> list[float]:
        """``|mu|`` of each multiplier."""
        return [math.hypot(a, b) for a, b in self.multipliers]

    def to_json(self) -> dict[str, Any]:
        """The orbit as JSON (the fields the README lists plus the checks)."""
        return {
            "e_ref": self.e_ref, "period": self.period, "multipliers": self.multipliers,
            "trivial_defect": self.trivial_defect, "liouville_residual": self.liouville_residual,
            "verdict": self.verdict, "law": self.law, "gains": self.gains,
            "model": self.model, "e_ref_mgl": self.e_ref_mgl, "kind": self.kind,
            "elliptic_period": self.elliptic_period, "fd_error": self.fd_error,
            "deflation_discrepancy": self.deflation_discrepancy,
            "max_nontrivial_modulus": self.max_nontrivial_modulus,
            "multiplier_moduli": self.moduli(), "reasons": self.reasons,
            "orbit_check": self.orbit_check, "x0": self.x0, "segments": self.segments,
            "shooting_residual": self.shooting_residual, "iterations": self.iterations,
            "error": self.error, "seconds": self.seconds, "reproduce": self.reproduce}


def orbit_reproduce(config: Config, law: str, model: str, e_ref: float) -> str:
    """The command that recomputes one orbit of ``config`` (its gains) at ``e_ref`` [J]."""
    return reproduce_command(COMMAND, config, f"--law {law}", f"--model {model}",
                             f"--e-ref {e_ref!r}", "--json")


def analyse_orbit(e_ref: float, law: str, model: str, params, gains: dict[str, float],
                  settings: FloquetSettings, *, fd_check: bool = True,
                  raise_on_failure: bool = False, reproduce: str = "") -> OrbitResult:
    """Find the periodic orbit at ``e_ref`` [J] of a reduced model and its multipliers.

    The guess is :func:`orbit_guess` (cart at rest, pendulum on the level,
    elliptic period), the phase condition ``theta = pi`` (the bottom), multiple
    shooting with :func:`segments_for` segments.

    Parameters
    ----------
    e_ref : float
        Energy reference [J] (validated by :func:`check_e_ref`).
    law : {"printed", "corrected"}
    model : {"reduction", "printed51"}
    params : models.parameters.ReducedParams
    gains : dict
        The five gains (``k_E`` ... ``k_psidot``).
    settings : FloquetSettings
        Integration and shooting tolerances, FD step, margin, ray angle.
    fd_check : bool
        Cross-check the segment monodromies by finite differences.
    raise_on_failure : bool
        Raise instead of returning a result with ``error`` set.
    reproduce : str
        The command that reproduces this orbit (:func:`orbit_reproduce`), stored in the
        result; empty if no command does (e.g. gains other than the config's).

    Returns
    -------
    OrbitResult

    Raises
    ------
    FloquetInputError
        Invalid ``e_ref``, model or law.
    NoPeriodicOrbitError
        Only with ``raise_on_failure``; otherwise the result carries the message.
    """
    t0 = time.perf_counter()
    check_model(model)
    laws.check_law(law)
    e_ref = check_e_ref(e_ref, params)
    gvec = laws.gains_vector(gains)
    gains = dict(zip(laws.GAIN_NAMES, gvec.tolist(), strict=True))
    scale = mgl(params)
    z0, T_ell, shift = orbit_guess(e_ref, params)
    q = q_vector(params, gains, e_ref, settings.ray_angle)
    flow = reduced_flow(model, law, settings.rtol, settings.atol)
    m = segments_for(e_ref, params)
    res = OrbitResult(e_ref=e_ref, e_ref_mgl=e_ref / scale,
                      kind="swinging" if e_ref < 0 else "rotating", law=law, model=model,
                      gains=gains, period=None, elliptic_period=T_ell, segments=m,
                      reproduce=reproduce)
    try:
        orb = find_periodic_orbit(flow, z0, T_ell, phase_index=2, phase_value=math.pi,
                                  tol=settings.shooting_tol, shift=shift, q=q, segments=m,
                                  max_period=5.0 * T_ell)
        fl = floquet(flow, orb.x0, orb.period, q=q, points=orb.points, fd_check=fd_check,
                     fd_step=settings.fd_step, margin=settings.margin,
                     tolerances=settings.tolerances)
    except (NoPeriodicOrbitError, IntegrationError) as exc:
        if raise_on_failure:
            raise NoPeriodicOrbitError(f"{law} law, {model}, e_ref = {e_ref:.6g} J: "
                                       f"{exc}") from None
        res.error = str(exc)
        res.reasons = ["no periodic orbit found"]
        res.seconds = time.perf_counter() - t0
        return res
    res.period = orb.period
    res.x0 = dict(zip(STATE, orb.x0.tolist(), strict=True))
    res.shooting_residual, res.iterations = orb.residual, orb.iterations
    res.multipliers = [[float(v.real), float(v.imag)] for v in fl.multipliers]
    res.trivial_defect, res.liouville_residual = fl.trivial_defect, fl.liouville_residual
    res.fd_error, res.deflation_discrepancy = fl.fd_error, fl.deflation_discrepancy
    res.max_nontrivial_modulus = fl.max_nontrivial_modulus
    res.verdict, res.reasons = fl.verdict, list(fl.reasons)
    res.orbit_check = _orbit_check(flow, orb, q, params, e_ref, T_ell)
    if not res.orbit_check["intended"]:
        res.reasons.append(f"not the intended orbit: {res.orbit_check['found']}")
    res.seconds = time.perf_counter() - t0
    return res


def _orbit_check(flow: Flow, orb, q, params, e_ref: float, T_ell: float) -> dict[str, Any]:
    """Is the orbit the intended one (cart at rest, energy e_ref, elliptic period)?"""
    _, Z = flow.trajectory(orb.x0, orb.period, 401, q=q)
    a = q[-1]
    X7 = np.vstack([Z[0] * math.cos(a), Z[0] * math.sin(a), np.full(Z.shape[1], a), Z[2], Z[1],
                    np.zeros(Z.shape[1]), Z[3]])
    E = np.asarray(model_functions().swing_up_min.map(Z.shape[1])(X7, params_vector(params)))
    E = E.ravel()
    scale = mgl(params)
    out = {"max_abs_s": float(np.max(np.abs(Z[0]))), "max_abs_s_dot": float(np.max(np.abs(Z[1]))),
           "max_energy_defect": float(np.max(np.abs(E - e_ref))),
           "period_defect": float(orb.period - T_ell),
           "tolerance": {"s": 1e-6 * params.l, "s_dot": 1e-6, "energy": 1e-6 * scale,
                         "period": 1e-6 * T_ell}}
    tol = out["tolerance"]
    ok = (out["max_abs_s"] <= tol["s"] and out["max_abs_s_dot"] <= tol["s_dot"]
          and out["max_energy_defect"] <= tol["energy"] and abs(out["period_defect"])
          <= tol["period"])
    out["intended"] = bool(ok)
    out["found"] = ("cart at rest at s = 0, pendulum on the level e_ref with the elliptic "
                    "period" if ok else
                    f"an orbit with max |s| = {out['max_abs_s']:.3g} m, max |s_dot| = "
                    f"{out['max_abs_s_dot']:.3g} m/s, energy range [{E.min():.6g}, "
                    f"{E.max():.6g}] J, period {orb.period:.9g} s (elliptic {T_ell:.9g} s)")
    return out


# ------------------------------------------------------------------ sweeps
def e_ref_grid(n: int, e_min_mgl: float, e_max_mgl: float) -> np.ndarray:
    """Energy references in units of m g l: ``n`` log-spaced |values| per side."""
    if n < 1 or not 0 < e_min_mgl < e_max_mgl < 2:
        raise FloquetInputError(f"floquet: need n_e_ref >= 1 and 0 < e_min_mgl < e_max_mgl < 2, "
                                f"got {n}, {e_min_mgl}, {e_max_mgl}")
    mags = np.geomspace(e_min_mgl, e_max_mgl, n) if n > 1 else np.array([e_min_mgl])
    return np.concatenate([-mags[::-1], mags])


def period_slopes(results: list[OrbitResult], params, fit_max_mgl: float = 0.02,
                  variant: tuple[str, str] = ("corrected", "reduction")) -> dict:
    """Fit ``T = a ln(m g l/|e_ref|) + b`` on each side for ``|e_ref| <= fit_max_mgl m g l``.

    Uses the orbits of one ``(law, model)`` variant (all variants share the orbit).

    Theory (elliptic integrals, ``K(m) ~ ln(4/sqrt(1-m))``): ``a = 2 sqrt(l/g)`` for
    swinging and ``a = sqrt(l/g)`` for rotating orbits.  Each side's entry has the fit
    (``slope``, ``intercept``, ``relative_error`` against the theory) and its residuals
    (``max_abs_residual``, ``rms_residual`` [s], ``max_relative_residual``) when it has
    two distinct points.
    """
    w = math.sqrt(params.l / params.g)
    out = {}
    for kind, theory in (("swinging", 2 * w), ("rotating", w)):
        pts = sorted((abs(r.e_ref_mgl), r.period) for r in results
                     if r.kind == kind and r.period is not None and (r.law, r.model) == variant
                     and abs(r.e_ref_mgl) <= fit_max_mgl)
        entry: dict[str, Any] = {"theory_slope": theory, "n_points": len(pts),
                                 "fit_max_mgl": fit_max_mgl, "variant": list(variant)}
        if len({p_[0] for p_ in pts}) >= 2:
            x = np.log(1.0 / np.array([p_[0] for p_ in pts]))
            y = np.array([p_[1] for p_ in pts])
            a, b = np.polyfit(x, y, 1)
            res = y - (a * x + b)
            entry.update({"slope": float(a), "intercept": float(b), "dof": len(pts) - 2,
                          "relative_error": float(abs(a / theory - 1)),
                          "max_abs_residual": float(np.max(np.abs(res))),
                          "rms_residual": float(np.sqrt(np.mean(res**2))),
                          "max_relative_residual": float(np.max(np.abs(res) / y))})
        out[kind] = entry
    return out


def sweep_e_ref(config: Config, settings: FloquetSettings, values_mgl, variants, *,
                fd_check: bool = False) -> list[OrbitResult]:
    """Orbits at ``values_mgl * m g l`` for each ``(law, model)`` in ``variants``.

    Parameters
    ----------
    config : Config
        Parameters and gains.
    settings : FloquetSettings
    values_mgl : array_like
        Energy references [m g l].
    variants : sequence of (law, model)
    fd_check : bool
        Finite-difference cross-check of the monodromies.

    Returns
    -------
    list of OrbitResult
        Variant by variant, in the order of ``values_mgl``.
    """
    p = config.params
    out = []
    for law, model in variants:
        for e in values_mgl:
            e_ref = float(e) * mgl(p)
            out.append(analyse_orbit(e_ref, law, model, p, config.gains, settings,
                                     fd_check=fd_check,
                                     reproduce=orbit_reproduce(config, law, model, e_ref)))
    return out


@dataclass
class GainMap:
    """Stability over a ``(k_p, k_v)`` grid at one ``e_ref`` (reduction; other gains fixed).

    Attributes
    ----------
    law : str
    k_p, k_v : list of float
        The grid axes.
    rho : list of list of float
        ``max |mu_nontrivial|``, rows over ``k_v``, columns over ``k_p``.
    verdict : list of list of str
    e_ref : float
        [J].
    """

    law: str
    k_p: list[float]
    k_v: list[float]
    rho: list[list[float]]
    verdict: list[list[str]]
    e_ref: float

    def to_json(self) -> dict[str, Any]:
        """The map as JSON (``law, k_p, k_v, rho, verdict, e_ref``)."""
        return {"law": self.law, "k_p": self.k_p, "k_v": self.k_v, "rho": self.rho,
                "verdict": self.verdict, "e_ref": self.e_ref}


def sweep_gains(params, gains, settings: FloquetSettings, law: str, k_p_values, k_v_values,
                e_ref: float, *, fd_check: bool = False) -> GainMap:
    """Stability map over ``(k_p, k_v)`` at ``e_ref`` [J] (the other gains as given)."""
    rho = np.full((len(k_v_values), len(k_p_values)), np.nan)
    verdict = [["" for _ in k_p_values] for _ in k_v_values]
    for i, kv in enumerate(k_v_values):
        for j, kp in enumerate(k_p_values):
            g = dict(gains, k_p=float(kp), k_v=float(kv))
            r = analyse_orbit(e_ref, law, "reduction", params, g, settings, fd_check=fd_check)
            rho[i, j] = r.max_nontrivial_modulus
            verdict[i][j] = r.verdict
    return GainMap(law, [float(v) for v in k_p_values], [float(v) for v in k_v_values],
                   rho.tolist(), verdict, e_ref)


def sweep_k_E(params, gains, settings: FloquetSettings, law: str, k_E_values, e_ref: float,
              *, fd_check: bool = False) -> list[OrbitResult]:
    """Orbits at ``e_ref`` [J] over ``k_E`` (reduction; the other gains as given)."""
    return [analyse_orbit(e_ref, law, "reduction", params, dict(gains, k_E=float(kE)), settings,
                          fd_check=fd_check) for kE in k_E_values]


# ------------------------------------------------------------------ studies
def multiplier_table(config: Config, settings: FloquetSettings,
                     variants=VARIANTS_TABLE) -> list[OrbitResult]:
    """The orbits at ``settings.e_ref_mgl`` for each ``(law, model)`` variant (with FD checks)."""
    p = config.params
    out = []
    for law, model in variants:
        for e in settings.e_ref_mgl:
            progress(f"[floquet] {law}/{model} e_ref = {e:g} m g l")
            e_ref = e * mgl(p)
            out.append(analyse_orbit(e_ref, law, model, p, config.gains, settings, fd_check=True,
                                     reproduce=orbit_reproduce(config, law, model, e_ref)))
    return out


@dataclass
class OrbitStudy:
    """The orbits behind the appeal to Chung & Hauser (claim ``floquet.chung_hauser``).

    Attributes
    ----------
    table : list of OrbitResult
        :func:`multiplier_table` (with FD checks).
    sweep : list of OrbitResult
        The E_ref sweep (may be empty).
    """

    table: list[OrbitResult]
    sweep: list[OrbitResult] = field(default_factory=list)


@dataclass
class HomoclinicStudy:
    """Periods of the E_ref orbits near the homoclinic level (claim ``floquet.homoclinic_limit``).

    Attributes
    ----------
    sweep : list of OrbitResult
        :func:`sweep_e_ref` over :func:`e_ref_grid`.
    slopes : dict
        :func:`period_slopes` of ``sweep``.
    """

    sweep: list[OrbitResult]
    slopes: dict[str, Any]


def homoclinic_study(config: Config, settings: FloquetSettings,
                     variants=(("corrected", "reduction"),), *,
                     fit_max_mgl: float = 0.02) -> HomoclinicStudy:
    """The E_ref sweep (``settings.n_e_ref`` values per side) and its period slopes
    (fitted for ``|E_ref| <= fit_max_mgl m g l``, see :func:`period_slopes`)."""
    grid = e_ref_grid(settings.n_e_ref, settings.e_min_mgl, settings.e_max_mgl)
    progress(f"[floquet] E_ref sweep ({grid.size} values x {len(variants)} variants)")
    sweep = sweep_e_ref(config, settings, grid, variants)
    return HomoclinicStudy(sweep, period_slopes(sweep, config.params, fit_max_mgl))


def orbit_curves(config: Config, settings: FloquetSettings) -> dict[str, Any]:
    """Phase portraits ``(theta, thetad)`` of the corrected-law orbits and the separatrix.

    One curve per ``settings.orbit_curves_mgl`` value (the free pendulum from
    :func:`~analysis.studies.reduced_loop.orbit_guess` over its elliptic period, 301
    points); the separatrix ``thetad = sqrt(2 g/l (1 - cos theta))`` on
    ``[-pi, 3 pi]``.
    """
    p = config.params
    curves = []
    flow = reduced_flow("reduction", "corrected", settings.rtol, settings.atol)
    for e in settings.orbit_curves_mgl:
        z0, T, _ = orbit_guess(e * mgl(p), p)
        q = q_vector(p, config.gains, e * mgl(p), settings.ray_angle)
        _, Z = flow.trajectory(z0, T, 301, q=q)
        curves.append({"e_ref_mgl": float(e), "theta": Z[2].tolist(), "thetad": Z[3].tolist()})
    th = np.linspace(-math.pi, 3 * math.pi, 401)
    sep = np.sqrt(2 * p.g / p.l * (1 - np.cos(th)))
    return {"curves": curves, "separatrix": {"theta": th.tolist(), "thetad": sep.tolist()}}


@dataclass
class FloquetStudy:
    """Everything the report's Floquet section shows, computed once.

    Attributes
    ----------
    settings : FloquetSettings
        The settings used (quick presets already applied).
    mgl : float
        ``m g l`` [J].
    reduction : ReductionStudy
    orbits : OrbitStudy
        The multiplier table and the E_ref sweep over :attr:`sweep_variants`.
    homoclinic : HomoclinicStudy
        The same E_ref sweep and its period slopes.
    sweep_variants : tuple of (law, model)
    gain_maps : list of GainMap
        One per law, at ``settings.map_e_ref_mgl``.
    k_E : dict
        Law -> orbits over ``settings.k_E_values`` at ``settings.map_e_ref_mgl``.
    orbit_curves : dict
        :func:`orbit_curves`.
    seconds : float
        Wall time of the study.
    """

    settings: FloquetSettings
    mgl: float
    reduction: ReductionStudy
    orbits: OrbitStudy
    homoclinic: HomoclinicStudy
    sweep_variants: tuple[tuple[str, str], ...]
    gain_maps: list[GainMap]
    k_E: dict[str, list[OrbitResult]]
    orbit_curves: dict[str, Any]
    seconds: float = 0.0


def floquet_study(config: Config, settings: FloquetSettings) -> FloquetStudy:
    """Reduction checks, multiplier table, E_ref sweep, gain map, k_E sweep, phase portraits.

    Parameters
    ----------
    config : Config
        Parameters and gains.
    settings : FloquetSettings
        ``FloquetSettings.from_config(config, quick)``: the quick presets select fewer
        states, sweep points, k_E values, curves and no (51)-as-printed sweep.

    Returns
    -------
    FloquetStudy
        Cached on disk under :data:`CACHE_DIR`, keyed by the parameters, the gains, the
        settings, the config's reproduce line, the library versions and the source of the
        code the study runs (``seconds`` is that of the run that computed it).
    """
    key = content_key((repr(config.params), sorted(config.gains.items()), repr(settings),
                       reproduce_command(COMMAND, config), np.__version__, scipy.__version__,
                       casadi.__version__, sympy.__version__), _SOURCES)
    return pickled(CACHE_DIR / f"study-{key}.pkl", FloquetStudy,
                   lambda: compute_floquet_study(config, settings))


def compute_floquet_study(config: Config, settings: FloquetSettings) -> FloquetStudy:
    """:func:`floquet_study` computed."""
    t0 = time.perf_counter()
    p = config.params
    progress("[floquet] reduction checks")
    red = reduction_study(config, settings)
    table = multiplier_table(config, settings)
    variants = VARIANTS_TABLE if settings.sweep_printed51 else VARIANTS_TABLE[:2]
    hom = homoclinic_study(config, settings, variants)
    kp = np.geomspace(*settings.k_p_range, settings.n_gain)
    kv = np.geomspace(*settings.k_v_range, settings.n_gain)
    e_map = settings.map_e_ref_mgl * mgl(p)
    progress(f"[floquet] gain map ({settings.n_gain} x {settings.n_gain} x 2 laws)")
    maps = [sweep_gains(p, config.gains, settings, law, kp, kv, e_map) for law in laws.LAW_NAMES]
    k_E = {law: sweep_k_E(p, config.gains, settings, law, settings.k_E_values, e_map)
           for law in laws.LAW_NAMES}
    curves = orbit_curves(config, settings)
    return FloquetStudy(settings=settings, mgl=mgl(p), reduction=red,
                        orbits=OrbitStudy(table, hom.sweep), homoclinic=hom,
                        sweep_variants=tuple(variants), gain_maps=maps, k_E=k_E,
                        orbit_curves=curves, seconds=time.perf_counter() - t0)

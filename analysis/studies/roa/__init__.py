"""Region of attraction (ROA) of the LQR catch, and the switch levels of the hybrid controller.

Lyapunov function ``V = z_c^T P z_c`` from the Riccati solution of
:mod:`analysis.control.lqr` (``z_c``: ``sin theta`` in place of ``theta`` on the catch
region), on the nonlinear derived plant under the catch law
(:mod:`analysis.studies.roa.loop`): the **forward cart-pendulum**
``z_f = (p, theta, v, thetad)`` (heading at its reference, ``psid = 0``: an invariant
manifold of the closed loop on which the sideways offset stays constant) and the
**coupled** closed loop ``z = (p, e_psi, theta, v, psid, thetad)``.

Three estimates of the largest good level ``rho`` of ``V``:

1. :func:`sampling_estimate` -- seeded uniform samples of ``{V <= rho_max}``;
   ``rho`` is the smallest ``V`` at which ``Vdot >= 0`` was seen, refined by
   bisection along the rays of the worst samples (an *upper* estimate of the
   true largest level with ``Vdot < 0``);
2. :func:`analysis.studies.roa.sos.sos_certificate` (both subsystems) -- a
   sum-of-squares proof, checked in exact arithmetic, that ``Vdot < 0`` on
   ``{V <= rho, cos theta >= 0}``;
3. :func:`simulated_level` -- the largest level at which every seeded start
   on ``{V = rho}`` converges in simulation.

The certified sets are drawn against the sampled set and the simulated basin on slices
(:mod:`analysis.studies.roa.slices`), and :func:`robust_measurements` samples how far the
nominal certificates survive parameter error (:mod:`analysis.studies.roa.robust`).

:func:`resolve_levels` turns the certified (or sampled) level into the hybrid
controller's switch levels; :func:`section4_runs` runs the hybrid controller from the
paper's Section 4 start.
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi
import numpy as np

from analysis.config import Config
from analysis.config.io import progress
from analysis.config.names import CONTROLLABLE_COORDS, LAW_NAMES
from analysis.config.sections.hybrid import HybridSettings
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.roa import ROASettings
from analysis.control import linearize
from analysis.control.hybrid import Levels, configured_levels, levels_from_base
from analysis.control.lqr import LQRDesign, cached_design
from analysis.numerics.disk_cache import content_key, pickled
from analysis.numerics.exact import LyapunovCertificate, lyapunov_certificate
from analysis.simulation.hybrid import HybridResult, simulate_hybrid
from analysis.studies.roa.loop import (
    Subsystem,
    catch_coordinates,
    catch_value,
    evaluate,
    level_points,
    linear_jacobian,
    simulate_batch,
    subsystems,
    theta_coordinates,
    unit_sphere,
)
from analysis.studies.roa.robust import Robustness, robustness
from analysis.studies.roa.slices import Slice, subsystem_slices
from analysis.studies.roa.sos import (
    CACHE_DIR,
    Certificate,
    cache_key,
    catch_certificate,
    coupled_certificate,
    sos_certificate,
)
from analysis.studies.simulate import critical_gains
from models import derivation, dynamics
from models.parameters import ReducedParams


# ------------------------------------------------------------------ 1. sampling
@dataclass
class SamplingEstimate:
    """Sampling estimate of the largest level with ``Vdot < 0``.

    Attributes
    ----------
    rho : float
        Estimate (refined); ``rho_max`` if no violation was found (then ``capped``).
    rho_raw : float
        Smallest ``V`` among violating samples, before ray refinement.
    rho_max : float
        Level of the sampled ellipsoid.
    n_samples, n_violations : int
    capped : bool
    witness : dict or None
        The state (named) where ``Vdot = 0`` at level ``rho``, with ``V``, ``Vdot``.
    seconds : float
    """

    rho: float
    rho_raw: float
    rho_max: float
    n_samples: int
    n_violations: int
    capped: bool
    witness: dict[str, Any] | None
    seconds: float


def sampling_estimate(sub: Subsystem, params: ReducedParams, n_samples: int, seed: int,
                      rho_max: float, n_rays: int = 20) -> SamplingEstimate:
    """Seeded uniform samples of ``{V <= rho_max}``, then bisection along the worst rays.

    Parameters
    ----------
    sub : Subsystem
    params : ReducedParams
    n_samples : int
    seed : int
    rho_max : float
        The sampled ellipsoid (doubled up to 6 times while no violation is found).
    n_rays : int
        Number of violating samples (smallest ``V``) refined along their rays.
    """
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    dim = len(sub.idx)
    Pm = sub.embed_P()
    for _ in range(7):
        Uu = unit_sphere(rng, dim, n_samples) * rng.uniform(0, 1, n_samples) ** (1 / dim)
        Z = level_points(sub, rho_max, Uu)
        V, Vd, _ = evaluate(Z, sub.K, Pm, params)
        bad = Vd >= 0
        if np.any(bad):
            break
        rho_max *= 2
    if not np.any(bad):
        return SamplingEstimate(rho_max, rho_max, rho_max, n_samples, 0, True, None,
                                time.perf_counter() - t0)
    order = np.argsort(np.where(bad, V, np.inf))[: min(n_rays, int(bad.sum()))]
    rho_raw = float(V[order[0]])
    R = catch_coordinates(Z[:, order])  # rays t -> t z_c, t in (0, 1]; all rays at once
    nr = R.shape[1]
    ts = np.linspace(0.02, 1.0, 50)
    _, Vds, _ = evaluate(theta_coordinates(np.repeat(R, ts.size, axis=1)
                                           * np.tile(ts, nr)[None, :]), sub.K, Pm, params)
    first = np.argmax(Vds.reshape(nr, ts.size) >= 0, axis=1)  # first sign change (scan)
    hi = ts[first]
    lo = np.where(first > 0, ts[np.maximum(first - 1, 0)], 0.0)
    for _ in range(40):  # bisection, vectorised over the rays
        mid = 0.5 * (lo + hi)
        _, vdm, _ = evaluate(theta_coordinates(R * mid[None, :]), sub.K, Pm, params)
        pos = vdm >= 0
        hi = np.where(pos, mid, hi)
        lo = np.where(pos, lo, mid)
    Zc = theta_coordinates(R * hi[None, :])
    Vc = catch_value(Zc, Pm)
    j = int(np.argmin(Vc))
    best = (float(Vc[j]), Zc[:, j]) if Vc[j] < rho_raw else (rho_raw, Z[:, order[0]])
    Vw, Vdw, _ = evaluate(best[1][:, None], sub.K, Pm, params)
    witness = dict(zip(CONTROLLABLE_COORDS, best[1].tolist(), strict=True)) | {
        "V": float(Vw[0]), "Vdot": float(Vdw[0])}
    return SamplingEstimate(float(best[0]), rho_raw, rho_max, n_samples, int(bad.sum()), False,
                            witness, time.perf_counter() - t0)


@dataclass
class SimulatedLevel:
    """Largest level at which all simulated boundary starts converge (bisection)."""

    rho: float
    rho_fail: float
    n_starts: int
    levels: list[dict[str, Any]]
    witness: dict[str, Any] | None
    seconds: float


def simulated_level(sub: Subsystem, params: ReducedParams, n_starts: int, seed: int,
                    rho_lo: float, t_final: float, rel_tol: float = 2e-2,
                    max_doublings: int = 8) -> SimulatedLevel:
    """Bisection on ``rho``: do all ``n_starts`` seeded starts on ``{V = rho}`` converge?

    The same seeded unit directions are used at every level.  Starts from
    ``rho_lo`` upwards (doubling until a level fails).
    """
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    Uu = unit_sphere(rng, len(sub.idx), n_starts)
    levels = []

    def ok(rho):
        b = simulate_batch(sub, params, level_points(sub, rho, Uu), t_final)
        levels.append({"rho": rho, "converged": int(b.converged.sum()), "n": n_starts})
        return bool(b.converged.all()), b

    lo, hi, fail_batch = 0.0, None, None
    rho = rho_lo
    for _ in range(max_doublings):
        good, b = ok(rho)
        if good:
            lo = rho
            rho *= 2
        else:
            hi, fail_batch = rho, b
            break
    if hi is None:
        return SimulatedLevel(lo, float("inf"), n_starts, levels, None, time.perf_counter() - t0)
    if lo == 0.0:  # even rho_lo fails: search downwards
        while not lo and hi > 1e-6 * rho_lo:
            good, b = ok(hi / 2)
            if good:
                lo = hi / 2
            else:
                hi, fail_batch = hi / 2, b
    while lo > 0 and hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        good, b = ok(mid)
        if good:
            lo = mid
        else:
            hi, fail_batch = mid, b
    witness = None
    if fail_batch is not None:
        j = int(np.argmax(~fail_batch.converged))
        witness = dict(zip(CONTROLLABLE_COORDS, fail_batch.Z0[:, j].tolist(), strict=True)) | {
            "V0": float(fail_batch.V0[j]), "V_final": float(fail_batch.VT[j])}
    return SimulatedLevel(lo, hi, n_starts, levels, witness, time.perf_counter() - t0)


# ------------------------------------------------------------------ analysis
@dataclass
class Confusion:
    """Certificate (or estimate) membership vs simulated convergence."""

    label: str
    rho: float
    inside_converged: int
    inside_diverged: int
    outside_converged: int
    outside_diverged: int


@dataclass
class SubsystemROA:
    """All three estimates for one subsystem, and the linearisation at the equilibrium.

    ``certificate`` is ``None`` when not asked for, or when building/solving the SOS
    program raised (``certificate_error`` says why).  ``linear_max_real`` is the largest real
    part of the closed-loop Jacobian's eigenvalues at ``z = 0``; ``linear_certificate`` the
    exact Lyapunov-inequality check of that Jacobian
    (:func:`analysis.numerics.exact.lyapunov_certificate`).
    """

    sub: Subsystem
    sampled: SamplingEstimate
    simulated: SimulatedLevel
    certificate: Certificate | None
    boundary_checks: list[dict[str, Any]]
    confusion: list[Confusion]
    linear_max_real: float = float("nan")
    linear_certificate: LyapunovCertificate | None = None
    certificate_error: str = ""
    batch_note: str = ""
    run_outcomes: dict[str, int] = field(default_factory=dict)
    """The boundary and confusion starts by outcome
    (:meth:`~analysis.studies.roa.loop.SimulationBatch.outcome_counts`)."""


@dataclass
class ROAAnalysis:
    """The ROA study: settings, design, both subsystems, the slice figure's data.

    ``slices``: the certified, sampled and simulated sets on the slices of
    :data:`analysis.studies.roa.slices.SLICE_PAIRS` (forward first); ``robustness``: per
    subsystem with a certificate, :func:`robust_measurements`.
    """

    settings: ROASettings
    design: LQRDesign
    forward: SubsystemROA
    coupled: SubsystemROA
    figure: dict[str, Any]
    seconds: float
    slices: list[Slice] = field(default_factory=list)
    robustness: dict[str, Robustness] = field(default_factory=dict)


def boundary_starts(sub: Subsystem, rho: float, n: int, seed: int) -> np.ndarray:
    """``n`` seeded starts on ``{V = rho}`` of ``sub`` (6 x n)."""
    rng = np.random.default_rng(seed)
    return level_points(sub, rho, unit_sphere(rng, len(sub.idx), n))


def _boundary_summary(label, rho, Z0, V0, VT, conv):
    j = int(np.argmax(VT / V0))
    return {"set": label, "rho": rho, "n": int(Z0.shape[1]), "converged": int(conv.sum()),
            "worst_ratio_VT_V0": float((VT / V0)[j]),
            "worst_start": dict(zip(CONTROLLABLE_COORDS, Z0[:, j].tolist(), strict=True))}


def _confusion_starts(sub, rho_small, rho_big, n, seed):
    rng = np.random.default_rng(seed)
    dim = len(sub.idx)
    lv = np.exp(rng.uniform(np.log(rho_small), np.log(rho_big), n))  # log-uniform levels
    Uu = unit_sphere(rng, dim, n) * np.sqrt(lv / rho_big)[None, :]
    return level_points(sub, rho_big, Uu)


def _confusion(levels: dict[str, float], V0, conv) -> list[Confusion]:
    out = []
    for label, rho in levels.items():
        inside = V0 <= rho
        out.append(Confusion(label, rho, int(np.sum(inside & conv)), int(np.sum(inside & ~conv)),
                             int(np.sum(~inside & conv)), int(np.sum(~inside & ~conv))))
    return out


def analyse_subsystem(sub: Subsystem, params: ReducedParams, st: ROASettings,
                      certify: bool, lqr_settings: LQRSettings | None = None
                      ) -> SubsystemROA:
    """Sampling, (optionally) SOS and simulated levels of ``sub``, boundary and confusion checks.

    The certificate is the memoised :func:`catch_certificate` of ``sub`` when
    ``lqr_settings`` is given.
    """
    rho0 = sub.theta_cap(math.pi / 2)
    jac = linear_jacobian(sub, params)
    lin_max = float(np.max(np.linalg.eigvals(jac).real))
    lin_cert = lyapunov_certificate(jac)
    progress(f"[roa] {sub.name}: sampling {st.n_samples} states ...")
    samp = sampling_estimate(sub, params, st.n_samples, st.seed, rho0)
    cert, cert_err = None, ""
    if certify:
        progress(f"[roa] {sub.name}: SOS certificate (degree {2 * st.sos_degree}) ...")
        try:
            cert = (catch_certificate(params, lqr_settings, st, sub.name)
                    if lqr_settings is not None else sos_certificate(sub, params, st))
        except (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            cert_err = f"the SOS program could not be built or solved: {exc}"
    progress(f"[roa] {sub.name}: simulating boundary starts ...")
    simlev = simulated_level(sub, params, max(8, st.n_sim // 4), st.seed + 1, samp.rho,
                             st.t_sim, rel_tol=st.level_rel_tol)
    levels = {"sampled": samp.rho}
    if cert is not None and cert.certified:
        levels = {"certified": cert.rho} | levels
    if math.isfinite(simlev.rho):
        levels["simulated"] = simlev.rho
    finite = [v for v in levels.values() if math.isfinite(v) and v > 0] or [rho0 * 1e-3]
    # one stacked simulation: boundary starts of the certified and sampled sets, and
    # log-uniform starts for the confusion table
    groups = []
    if cert is not None and cert.certified and cert.rho > 0:
        groups.append(("certified", cert.rho, boundary_starts(sub, cert.rho, st.n_sim,
                                                               st.seed + 2)))
    groups.append(("sampled", samp.rho, boundary_starts(sub, samp.rho, st.n_sim, st.seed + 3)))
    Zc = _confusion_starts(sub, 0.3 * min(finite), 2.0 * max(finite), 2 * st.n_sim, st.seed + 4)
    Z0 = np.hstack([g[2] for g in groups] + [Zc])
    b = simulate_batch(sub, params, Z0, st.t_sim)
    checks, k = [], 0
    for label, rho, Zg in groups:
        sl = slice(k, k + Zg.shape[1])
        checks.append(_boundary_summary(label, rho, Zg, b.V0[sl], b.VT[sl], b.converged[sl]))
        k += Zg.shape[1]
    conf = _confusion(levels, b.V0[k:], b.converged[k:])
    return SubsystemROA(sub, samp, simlev, cert, checks, conf, lin_max, lin_cert, cert_err,
                        b.note, b.outcome_counts())


def figure_data(fw: SubsystemROA, params: ReducedParams, t_sim: float, seed: int,
                n_traj: int = 12) -> dict[str, Any]:
    """Slice ``p = v = 0`` in ``(theta, thetad)``: level-set ellipses, Vdot sign, trajectories."""
    sub = fw.sub
    P = sub.P
    i_th, i_w = sub.coords.index("theta"), sub.coords.index("thetad")
    P2 = P[np.ix_([i_th, i_w], [i_th, i_w])]
    levels = {"certified": fw.certificate.rho if fw.certificate and fw.certificate.certified
              else None, "sampled": fw.sampled.rho, "simulated": fw.simulated.rho}
    rho_sim = levels["simulated"] if math.isfinite(levels["simulated"]) else levels["sampled"]
    if not rho_sim > 0:
        rho_sim = max(fw.sampled.rho, 1e-6)
    # extents of the slice ellipse at the largest level
    ext = np.sqrt(1.3 * rho_sim * np.diag(np.linalg.inv(P2)))
    th = np.linspace(-ext[0], ext[0], 121)
    wd = np.linspace(-ext[1], ext[1], 121)
    TH, WD = np.meshgrid(th, wd)
    Z = np.zeros((6, TH.size))
    Z[2], Z[5] = TH.ravel(), WD.ravel()
    V, Vd, _ = evaluate(Z, sub.K, sub.embed_P(), params)
    # trajectories from the slice boundary of the simulated level
    ang = np.linspace(0, 2 * np.pi, n_traj, endpoint=False)
    L2 = np.linalg.cholesky(P2)
    pts = math.sqrt(rho_sim * 0.999) * np.linalg.solve(L2.T, np.vstack([np.cos(ang),
                                                                         np.sin(ang)]))
    Z0 = np.zeros((6, n_traj))
    Z0[2], Z0[5] = pts
    b = simulate_batch(sub, params, Z0, t_sim, keep=n_traj)
    # a few starts just outside the simulated level (dashed)
    Z1 = Z0 * math.sqrt(min(4.0, (fw.simulated.rho_fail if math.isfinite(
        fw.simulated.rho_fail) else 2 * rho_sim) / rho_sim) * 1.05)
    b1 = simulate_batch(sub, params, Z1[:, :4], t_sim, keep=4)
    return {"theta": th.tolist(), "thetad": wd.tolist(),
            "V": V.reshape(TH.shape).tolist(), "Vdot": Vd.reshape(TH.shape).tolist(),
            "P2": P2.tolist(), "levels": levels,
            "trajectories": [{"theta": tr[2].tolist(), "thetad": tr[5].tolist(),
                              "converged": bool(c)}
                             for tr, c in zip(b.trajectories, b.converged, strict=True)],
            "outside": [{"theta": tr[2].tolist(), "thetad": tr[5].tolist(),
                         "converged": bool(c)}
                        for tr, c in zip(b1.trajectories, b1.converged, strict=True)]}


def analyse(config: Config, settings: ROASettings) -> ROAAnalysis:
    """Forward subsystem (all three estimates) and coupled loop (sampling, simulation).

    Parameters
    ----------
    config : Config
        Parameters and ``[lqr]``.
    settings : ROASettings
        ``ROASettings.from_config(config, quick)``.

    Returns
    -------
    ROAAnalysis
    """
    t0 = time.perf_counter()
    st = settings
    lst = LQRSettings.from_config(config)
    dsg = cached_design(config.params, lst)
    subs = subsystems(dsg)
    fw = analyse_subsystem(subs["forward"], config.params, st, certify=True,
                           lqr_settings=lst)
    cp_ = analyse_subsystem(subs["coupled"], config.params, st, certify=True,
                            lqr_settings=lst)
    fig = figure_data(fw, config.params, st.t_sim, st.seed)
    progress(f"[roa] slices ({st.slice_grid} x {st.slice_grid} simulated starts each) ...")
    sl = [s for r in (fw, cp_) for s in subsystem_slices(
        r.sub, config.params, _certified_rho(r.certificate), r.sampled.rho, st.slice_grid,
        st.t_sim)]
    rob = robust_measurements(config.params, subs, {r.sub.name: r.certificate
                                                    for r in (fw, cp_)}, st)
    return ROAAnalysis(st, dsg, fw, cp_, fig, time.perf_counter() - t0, sl, rob)


def _certified_rho(cert: Certificate | None) -> float | None:
    return cert.rho if cert is not None and cert.certified and cert.rho > 0 else None


def robust_scalings(st: ROASettings) -> tuple[float, ...]:
    """The measured scalings: ``[roa] robust_scalings`` and ``robust_box``, increasing."""
    return tuple(sorted({*st.robust_scalings, st.robust_box}))


def robust_measurements(params: ReducedParams, subs: dict[str, Subsystem],
                        certs: dict[str, Certificate | None], st: ROASettings
                        ) -> dict[str, Robustness]:
    """:func:`analysis.studies.roa.robust.robustness` of every subsystem whose certificate
    certified a level (nominal ``K``, ``V`` and level; :func:`robust_scalings`;
    ``[roa] robust_samples`` samples, seed ``seed + 5``)."""
    out = {}
    for name, cert in certs.items():
        rho = _certified_rho(cert)
        if rho is None:
            continue
        progress(f"[roa] {name}: certificate under parameter error "
                 f"({st.robust_samples} samples per set) ...")
        out[name] = robustness(subs[name], params, rho, robust_scalings(st), st.robust_samples,
                               st.seed + 5)
    return out


def robustness_study(config: Config, settings: ROASettings) -> dict[str, Robustness]:
    """:func:`robust_measurements` of ``config``'s catch (the certificates of
    :func:`catch_certificate`; no simulation)."""
    lst = LQRSettings.from_config(config)
    subs = subsystems(cached_design(config.params, lst))
    certs = {}
    for name in ("forward", "coupled"):
        try:
            certs[name] = catch_certificate(config.params, lst, settings, name)
        except (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError):
            certs[name] = None
    return robust_measurements(config.params, subs, certs, settings)


def ratios(r: SubsystemROA) -> dict[str, float]:
    """``certified/sampled``, ``sampled/simulated``, ``certified/simulated`` (where defined)."""
    out = {}
    s, m = r.sampled.rho, r.simulated.rho
    cert = r.certificate is not None and r.certificate.certified
    if cert and s > 0:
        out["certified/sampled"] = r.certificate.rho / s
    if math.isfinite(m) and m > 0:
        out["sampled/simulated"] = s / m
        if cert:
            out["certified/simulated"] = r.certificate.rho / m
    return out


def ordered(r: SubsystemROA) -> bool:
    """``rho_certified <= rho_sampled <= rho_simulated`` (0 for a missing certificate)."""
    c = r.certificate.rho if r.certificate and r.certificate.certified else 0.0
    return bool(c <= r.sampled.rho <= r.simulated.rho)


# ------------------------------------------------------------------ hybrid switch levels
def resolve_levels(config: Config, hybrid: HybridSettings, roa: ROASettings) -> Levels:
    """The hybrid controller's switch levels: from ``[hybrid]``, or from the ROA of the catch.

    Without configured levels: ``rho_in = rho_fraction * rho`` with ``rho`` the coupled
    loop's rigorously certified level (so the catch switches inside a certified set),
    or, when there is no certificate, the coupled loop's sampled level (then not certified;
    the level's source says so);
    ``rho_out = hysteresis * rho_in`` unless ``[hybrid] rho_out`` is larger.

    Parameters
    ----------
    config : Config
        Parameters and ``[lqr]``.
    hybrid : HybridSettings
    roa : ROASettings
        Settings of the certificate and the sampling (quick presets resolved).

    Returns
    -------
    Levels
    """
    given = configured_levels(hybrid)
    if given is not None:
        return given
    lst = LQRSettings.from_config(config)
    try:
        cert = coupled_certificate(config.params, lst, roa)
    except (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError):
        cert = None
    if cert is not None and cert.certified and cert.rho > 0:
        return levels_from_base(hybrid, cert.rho, (
            "rigorously certified coupled level (rho_in = rho_fraction * certified level <= "
            "the certified level; rho_out above it only acts off the nominal model)"),
            cert.rho)
    return levels_from_base(hybrid, coupled_sampling(config, lst, roa).rho,
                            "sampled coupled level (no certificate)")


_SAMPLING_SOURCES = (__file__, *(inspect.getfile(o) for o in (
    subsystems, cached_design, linearize, dynamics, derivation)))
"""Files of the code :func:`coupled_sampling` runs (beyond those of :func:`cache_key`)."""


def coupled_sampling(config: Config, lqr_settings: LQRSettings,
                     roa: ROASettings) -> SamplingEstimate:
    """:func:`sampling_estimate` of the coupled loop up to ``|theta| < pi/2`` (the fallback
    level of :func:`resolve_levels`), cached on disk under :data:`CACHE_DIR` beside the
    catch level: keyed by :func:`cache_key`, the sample count and seed and the source of
    the code that computes it."""
    key = content_key((cache_key(config.params, lqr_settings, roa), roa.n_samples, roa.seed,
                       np.__version__, casadi.__version__), _SAMPLING_SOURCES)

    def compute() -> SamplingEstimate:
        sub = subsystems(cached_design(config.params, lqr_settings))["coupled"]
        return sampling_estimate(sub, config.params, roa.n_samples, roa.seed,
                                 sub.theta_cap(math.pi / 2))

    return pickled(CACHE_DIR / f"sampled-coupled-{key}.pkl", SamplingEstimate, compute)


# ------------------------------------------------------------------ Section 4 hybrid runs
@dataclass
class HybridRun:
    """One hybrid run of the report: label, gains label, result and outcome."""

    label: str
    gains_label: str
    result: HybridResult
    outcome: dict[str, Any]


def section4_runs(config: Config, hybrid: HybridSettings, levels: Levels) -> list[HybridRun]:
    """The Section 4 start under the hybrid controller.

    With the paper's gains and with ``k_v`` raised to the critically damped value
    Section 3 asks for (:func:`analysis.studies.simulate.critical_gains`), for the swing-up
    law ``hybrid.law`` and (``hybrid.both_laws``) the other one; horizon
    ``[simulation] t_final`` capped by ``hybrid.t_cap``, ``hybrid.n_out`` output samples.

    Parameters
    ----------
    config : Config
    hybrid : HybridSettings
        ``HybridSettings.from_config(config, quick)``.
    levels : Levels
        Switch levels (:func:`resolve_levels`).

    Returns
    -------
    list of HybridRun
        Paper gains first (each law), then the critically damped gains.
    """
    st = hybrid
    t_final = min(st.t_cap, config.simulation["t_final"]) if st.t_cap > 0 else None
    law_list = [st.law] + ([n for n in LAW_NAMES if n != st.law] if st.both_laws else [])
    crit = critical_gains(config)
    out = []
    for gl, g in (("paper", None), (f"critically damped k_v = {crit['k_v']:.4g}", crit)):
        for law in law_list:
            r = simulate_hybrid(config, law=law, levels=levels, gains=g, t_final=t_final,
                                n_out=st.n_out)
            out.append(HybridRun(f"{law} swing-up, {gl} gains", gl, r, r.outcome()))
    return out


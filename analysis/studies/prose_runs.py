"""Runs that the paper's prose claims need (no study had them yet).

* :func:`energy_decay` -- window rates ``d ln|E - e_ref| / dt`` of the swing-up-only run
  (``k_p = k_v = 0``), and fits of ``ln|E|`` linear in ``t`` and in ``sqrt(t)``
  (exponential-convergence claim, l.151);
* :func:`pendulum_basin` -- the closed 2-state pendulum loop of
  :func:`analysis.studies.prose.pendulum_loop` integrated from a grid of
  ``(theta0, thetadot0)`` (almost-all-initial-conditions claim, l.151, and LaSalle on D,
  l.174);
* :func:`upright_escape` -- the same loop from a small perturbation of the upright state
  (the energy law does not stabilise upright, l.33);
* :func:`heading_track` -- the Section 4 run of a law: the heading error against the
  closed form of ``e'' + k_psidot e' + k_psi e = 0`` and the share of time with the robot
  aimed away from the origin (``e_p > 0``) (l.181, l.196, l.213).

Computation only: verdicts are decided in :mod:`analysis.claims.prose.abstract`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from analysis.config import Config
from analysis.control import laws
from analysis.simulation.outcome import classify_single
from analysis.simulation.single import simulate
from analysis.studies.prose import pendulum_loop
from models import printed as pr
from models import symbols as s

DECAY_T_FINAL = 80.0
"""Horizon of the energy-decay run [s] (both modes; about 2 s of computing)."""
DECAY_WINDOW = 20.0
"""Width of the rate windows [s]."""
DECAY_TOL = (1e-11, 1e-13)
"""``(rtol, atol)`` of the energy-decay run."""
FLOOR_FACTOR = 1e3
"""A window counts while ``min |E - e_ref|`` in it exceeds ``FLOOR_FACTOR * atol * m l^2 *
max|thetadot|`` (the energy error the state tolerance allows)."""


@dataclass(frozen=True)
class EnergyDecay:
    """Window rates of ``ln|E - e_ref|`` along the swing-up-only run.

    Attributes
    ----------
    law, status : str
    e_ref, t_final, window, rtol, atol, floor : float
    energy_initial, energy_final : float
    windows : list of dict
        ``{"t0", "t1", "rate", "min_abs"}`` for every window above the floor.
    rate_ratio : float or None
        Rate of the last counted window over the first (``None`` with < 2 windows).
    fit_t, fit_sqrt_t : dict
        ``ln|E|`` fitted linear in ``t`` / in ``sqrt(t)`` over the counted windows:
        slope, intercept and RMS residual.
    run : dict or None
        The run's outcome (:meth:`analysis.simulation.outcome.RunOutcome.as_record`).
    """

    law: str
    status: str
    e_ref: float
    t_final: float
    window: float
    rtol: float
    atol: float
    floor: float
    energy_initial: float
    energy_final: float
    windows: list[dict]
    rate_ratio: float | None
    fit_t: dict
    fit_sqrt_t: dict
    run: dict | None = None


def _fit(x: np.ndarray, y: np.ndarray) -> dict:
    if len(x) < 3:
        return {"slope": float("nan"), "intercept": float("nan"), "rms": float("nan")}
    c = np.polyfit(x, y, 1)
    return {"slope": float(c[0]), "intercept": float(c[1]),
            "rms": float(np.sqrt(np.mean((np.polyval(c, x) - y) ** 2)))}


def energy_decay(config: Config, law: str = "corrected", e_ref: float = 0.0,
                 t_final: float = DECAY_T_FINAL, window: float = DECAY_WINDOW,
                 tol: tuple[float, float] = DECAY_TOL) -> EnergyDecay:
    """Run the law with ``k_p = k_v = 0`` from the config's start and fit the decay of E."""
    gains = dict(config.gains, k_p=0.0, k_v=0.0)
    rtol, atol = tol
    res = simulate(config, law=law, gains=gains, t_final=t_final, rtol=rtol, atol=atol,
                   e_ref=e_ref)
    t = np.asarray(res.t)
    dE = np.abs(np.asarray(res.E) - e_ref)
    p = config.params
    thd = np.asarray(res.x_min)[:, 6]
    floor = FLOOR_FACTOR * atol * p.m * p.l**2 * max(1.0, float(np.max(np.abs(thd))))
    windows = []
    t0 = 0.0
    while t0 + window <= min(t_final, res.t_end) + 1e-9:
        mk = (t >= t0) & (t <= t0 + window) & (dE > 0)
        if mk.sum() < 3 or float(dE[mk].min()) <= floor:
            break
        rate = float(np.polyfit(t[mk], np.log(dE[mk]), 1)[0])
        windows.append({"t0": t0, "t1": t0 + window, "rate": rate,
                        "min_abs": float(dE[mk].min())})
        t0 += window
    ratio = windows[-1]["rate"] / windows[0]["rate"] if len(windows) >= 2 else None
    t_end = windows[-1]["t1"] if windows else 0.0
    mk = (t <= t_end) & (dE > 0)
    return EnergyDecay(law, res.status, e_ref, t_final, window, rtol, atol, floor,
                       float(res.E[0]), float(res.E[-1]), windows, ratio,
                       _fit(t[mk], np.log(dE[mk])), _fit(np.sqrt(t[mk]), np.log(dE[mk])),
                       classify_single(res).as_record())


# ---------------------------------------------------------------- the 2-state pendulum loop
def _pendulum_rhs(law: str, config: Config, e_ref: float = 0.0):
    """Vectorised ``(theta, thetadot) -> (thetadot, thetaddot)`` of the closed 2-state loop.

    Raises ``ValueError`` if the pendulum loop of ``law`` is not autonomous.
    """
    loop = pendulum_loop(law)
    if not loop.autonomous:
        raise ValueError(f"{law}: thetaddot depends on {loop.depends_on}; no 2-state loop")
    p = config.params
    vals = dict(zip(s.REDUCED_PARAMS, (p.M, p.m, p.J, p.l, p.g), strict=True))
    k = laws.gains_vector(config.gains)
    vals.update(dict(zip(pr.GAIN_SYMBOLS, k.tolist(), strict=True)))
    # exactly independent of these (loop.autonomous), so any value gives the same thetaddot
    vals.update({q: 0.0 for q in (s.x, s.y, s.psi, s.v, s.psid)})
    expr = loop.thetadd.subs(vals)
    f = sp.lambdify((s.theta, s.thetad), expr, "numpy")

    def rhs(_t, z):
        n = z.size // 2
        th, thd = z[:n], z[n:]
        return np.concatenate([thd, np.broadcast_to(f(th, thd), th.shape)])

    def energy(th, thd):
        return 0.5 * p.m * p.l**2 * thd**2 - p.m * p.g * p.l * (1 - np.cos(th)) - e_ref

    return rhs, energy


@dataclass(frozen=True)
class PendulumBasin:
    """Convergence of ``E -> 0`` from a ``(theta0, thetadot0)`` grid (2-state loop).

    Attributes
    ----------
    law : str
    n_theta, n_thetad : int
    theta_range, thetad_range : tuple of float
    t_final, energy_tol, rtol, atol : float
    n, n_converged : int
    share : float
    failures : list of dict
        Starts that do not converge, with their distance to the bottom ``(pi, 0)`` in grid
        cells.
    failures_near_bottom : bool
        Every failure lies within one grid cell of ``(pi, 0)``.
    in_D : dict
        The same counts restricted to the paper's D (28) (``thetadot != 0``,
        ``theta != pi``).
    """

    law: str
    n_theta: int
    n_thetad: int
    theta_range: tuple[float, float]
    thetad_range: tuple[float, float]
    t_final: float
    energy_tol: float
    rtol: float
    atol: float
    n: int
    n_converged: int
    share: float
    failures: list[dict]
    failures_near_bottom: bool
    in_D: dict = field(default_factory=dict)


def pendulum_basin(config: Config, law: str = "corrected", n_theta: int = 24,
                   n_thetad: int = 24, thetad_max: float = 6.0, t_final: float = 60.0,
                   energy_tol: float = 1e-3, tol: tuple[float, float] = (1e-8, 1e-10)
                   ) -> PendulumBasin:
    """Integrate the 2-state loop from a grid over ``(-pi, pi] x [-thetad_max, thetad_max]``.

    The grid contains the bottom ``(pi, 0)`` when ``n_thetad`` is odd; a start converges
    if ``|E(t_final)| <= energy_tol`` [J].
    """
    rhs, energy = _pendulum_rhs(law, config)
    th = np.linspace(-np.pi, np.pi, n_theta + 1)[1:]
    thd = np.linspace(-thetad_max, thetad_max, n_thetad)
    TH, THD = np.meshgrid(th, thd, indexing="ij")
    z0 = np.concatenate([TH.ravel(), THD.ravel()])
    rtol, atol = tol
    sol = solve_ivp(rhs, (0.0, t_final), z0, rtol=rtol, atol=atol, method="DOP853")
    n = TH.size
    zf = sol.y[:, -1]
    Ef = energy(zf[:n], zf[n:])
    ok = np.abs(Ef) <= energy_tol
    dth, dthd = th[1] - th[0], thd[1] - thd[0]
    fails = []
    for i in np.flatnonzero(~ok):
        a, b = float(TH.ravel()[i]), float(THD.ravel()[i])
        cells = max(abs((abs(a) - np.pi) / dth), abs(b / dthd))
        fails.append({"theta0": a, "thetadot0": b, "E_final": float(Ef[i]),
                      "cells_from_bottom": float(cells)})
    inD = (THD.ravel() != 0) & (np.abs(np.cos(TH.ravel()) + 1) > 1e-12)
    return PendulumBasin(law, n_theta, n_thetad, (float(th[0]), float(th[-1])),
                         (-thetad_max, thetad_max), t_final, energy_tol, rtol, atol, n,
                         int(ok.sum()), float(ok.mean()), fails,
                         all(f["cells_from_bottom"] <= 1.0 + 1e-9 for f in fails),
                         {"n": int(inD.sum()), "n_converged": int((ok & inD).sum())})


@dataclass(frozen=True)
class UprightEscape:
    """The 2-state loop from ``(theta0, thetadot0)`` near upright: how far it goes."""

    law: str
    start: tuple[float, float]
    t_final: float
    max_abs_theta: float
    t_leave: float | None
    radius: float
    revolution: bool
    energy_initial: float


def upright_escape(config: Config, law: str = "corrected",
                   start: tuple[float, float] = (0.01, 0.01), radius: float = 0.5,
                   t_final: float = 20.0) -> UprightEscape:
    """Does a small perturbation of upright leave the ``radius`` neighbourhood?"""
    rhs, energy = _pendulum_rhs(law, config)
    sol = solve_ivp(rhs, (0.0, t_final), np.array(start, float), rtol=1e-10, atol=1e-12,
                    method="DOP853", dense_output=True)
    tt = np.linspace(0.0, t_final, 4001)
    th = sol.sol(tt)[0]
    out = np.flatnonzero(np.abs(th) > radius)
    return UprightEscape(law, tuple(start), t_final, float(np.max(np.abs(th))),
                         float(tt[out[0]]) if out.size else None, radius,
                         bool(np.max(np.abs(th)) >= np.pi), float(energy(*start)))


# ---------------------------------------------------------------- heading along Section 4
@dataclass(frozen=True)
class HeadingTrack:
    """The heading error along a law's Section 4 run, against the closed form.

    Attributes
    ----------
    law, status : str
    t_end : float
    e0, e0_dot : float
        Heading error and its rate at ``t = 0``.
    closed_form_max_dev : float
        ``max |e_psi(t) - e_cf(t)|`` over the run [rad], ``e_cf`` solving
        ``e'' + k_psidot e' + k_psi e = 0`` from ``(e0, e0_dot)``.
    final_error, final_distance : float
    aimed_away_share : float
        Share of samples with ``e_p = x cos psi + y sin psi > 0``.
    aimed_away_t0 : float
        ``cos(psi - atan2(y, x))`` at ``t = 0``.
    e_p0 : float
    run : dict or None
        The run's outcome (:meth:`analysis.simulation.outcome.RunOutcome.as_record`).
    """

    law: str
    status: str
    t_end: float
    e0: float
    e0_dot: float
    closed_form_max_dev: float
    final_error: float
    final_distance: float
    aimed_away_share: float
    aimed_away_t0: float
    e_p0: float
    run: dict | None = None


def heading_track(config: Config, law: str = "corrected") -> HeadingTrack:
    """One Section 4 run of ``law`` (config tolerances and horizon)."""
    res = simulate(config, law=law)
    X = np.asarray(res.x_min)
    x, y, psi, v, psid = X[:, 0], X[:, 1], X[:, 2], X[:, 4], X[:, 5]
    r2 = x**2 + y**2
    xd, yd = v * np.cos(psi), v * np.sin(psi)
    psi_d_dot = (x * yd - y * xd) / r2
    e = np.asarray(res.e_psi)
    e0, e0d = float(e[0]), float(psid[0] - psi_d_dot[0])
    k_psi, k_psidot = config.gains["k_psi"], config.gains["k_psidot"]
    A = np.array([[0.0, 1.0], [-k_psi, -k_psidot]])
    t = np.asarray(res.t)
    ecf = np.array([(expm(A * ti) @ np.array([e0, e0d]))[0] for ti in t])
    dev = float(np.max(np.abs(np.unwrap(e) - ecf)))
    e_p = x * np.cos(psi) + y * np.sin(psi)
    return HeadingTrack(law, res.status, float(res.t_end), e0, e0d, dev, float(e[-1]),
                        float(np.sqrt(r2[-1])), float(np.mean(e_p > 0)),
                        float(np.cos(psi[0] - np.arctan2(y[0], x[0]))), float(e_p[0]),
                        classify_single(res).as_record())

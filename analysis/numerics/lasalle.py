"""Generic LaSalle finder: the largest invariant subset of a set ``{s(x) = 0}``.

For a vector field ``f`` and a set ``Z = {x : s(x) = 0}`` (typically
``s = Vdot``, or the factor that the paper says vanishes), LaSalle's invariance
principle needs the largest invariant subset of ``Z``.  It is estimated here in
two ways:

1. the equilibria (``f(x) = 0``) in a box, from many seeds
   (``scipy.optimize.least_squares`` inside the box, with the CasADi
   Jacobian; the ``scipy.optimize.root`` family may leave the box), deduplicated (angles
   compared modulo ``2 pi``), and which of them lie in ``Z``;
2. trajectories started on ``Z`` (seeds projected onto ``Z`` by Gauss--Newton
   steps on ``s``): do they leave ``Z``, and how fast?  The time to leave the
   band ``|s(x)| <= band`` is located by an integrator event
   (``solve_ivp`` with a terminal event), never by fixed steps.

Non-equilibrium starts that stay in the band up to ``t_max`` are reported as
evidence of a non-trivial invariant subset.  An optional ``region`` function
``c(x)`` stops a trajectory (second terminal event) when it reaches
``c = 0`` -- e.g. a singular set of the vector field; such runs count neither
as leaving nor as staying.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy import optimize
from scipy.integrate import solve_ivp

from analysis.numerics.signcheck import Box, SignCheckError, evaluate, symbol_for


class LaSalleError(ValueError):
    """Invalid input to the LaSalle finder."""


@dataclass
class LeaveRecord:
    """One trajectory started on the set.

    Attributes
    ----------
    start : dict
        Start state (named fields).
    s0 : float
        ``s`` at the start.
    is_equilibrium : bool
        ``|f(start)|_inf <= eq_tol``.
    t_leave : float or None
        Time [s] at which ``|s|`` first reaches ``band`` (None: stayed until ``t_max``).
    t_exit_region : float or None
        Time [s] at which the run reached ``region = 0`` while still in the band.
    """

    start: dict[str, float]
    s0: float
    is_equilibrium: bool
    t_leave: float | None
    t_exit_region: float | None = None


@dataclass
class LaSalleResult:
    """Outcome of :func:`largest_invariant_subset`.

    Attributes
    ----------
    equilibria : list of dict
        Distinct equilibria found in the box (named fields), with ``residual``
        and ``in_set``.
    n_equilibria, n_equilibria_in_set : int
    n_seeds : int
        Root-finding seeds.
    n_on_set : int
        Starts successfully projected onto the set.
    n_left : int
        Non-equilibrium starts that left the band before ``t_max``.
    n_stayed : int
        Non-equilibrium starts that stayed in the band up to ``t_max``.
    n_exited_region : int
        Starts stopped by the ``region`` event while in the band (not counted).
    n_equilibria_outside_region : int
        Roots with ``region(x) <= 0`` (e.g. at a singular point), dropped from ``equilibria``.
    fraction_left : float
        ``n_left / (n_left + n_stayed)`` (nan when no non-equilibrium start).
    t_leave_median, t_leave_max : float
        Over the starts that left [s].
    stayed : list of dict
        Up to 10 non-equilibrium starts that stayed (evidence of invariance).
    largest_invariant : str
        Plain-words estimate of the largest invariant subset.
    band, t_max, eq_tol, set_tol : float
    records : list of LeaveRecord
    """

    equilibria: list[dict[str, float]]
    n_equilibria: int
    n_equilibria_in_set: int
    n_seeds: int
    n_on_set: int
    n_left: int
    n_stayed: int
    fraction_left: float
    t_leave_median: float
    t_leave_max: float
    stayed: list[dict[str, float]]
    largest_invariant: str
    band: float
    t_max: float
    eq_tol: float
    set_tol: float
    records: list[LeaveRecord] = field(default_factory=list)
    n_exited_region: int = 0
    n_equilibria_outside_region: int = 0

    @property
    def decided(self) -> bool:
        """Whether any non-equilibrium start left or stayed (else nothing was checked)."""
        return self.n_left + self.n_stayed > 0

    @property
    def only_equilibria(self) -> bool:
        """True when non-equilibrium starts were run and every one left the set (False in the
        undecided case: no start left or stayed -- nothing to conclude from)."""
        return self.decided and self.n_stayed == 0


def _distance(a: np.ndarray, b: np.ndarray, periodic_idx: Sequence[int],
              scale: np.ndarray) -> float:
    d = np.abs(a - b)
    for i in periodic_idx:
        d[i] = min(d[i] % (2 * np.pi), 2 * np.pi - d[i] % (2 * np.pi))
    return float(np.max(d / scale))


def equilibrium_classes(equilibria: list[dict[str, float]], names: Sequence[str],
                        periodic: Sequence[str] = (), digits: int = 4, max_values: int = 2
                        ) -> tuple[list[dict[str, float]], list[str]]:
    """The equilibria found, as classes: ``(classes, free)``.

    A coordinate with more than ``max_values`` distinct values (rounded to ``digits``;
    periodic ones wrapped to ``(-pi, pi]``) among ``equilibria`` is ``free``: the equilibria
    found vary along it (on a continuum, how many points the seeds land on is a matter of the
    seeds and the solver's last digits, not of the system).  A class is one combination of
    the other coordinates' values.  Unlike the count of points, the classes are the same on
    every machine as long as each is found at all."""
    def val(e, n):
        v = round(float(e[n]), digits)
        if n in periodic:
            v = (v + math.pi) % (2 * math.pi) - math.pi
            v = round(math.pi if abs(abs(v) - math.pi) < 10.0 ** -digits else v, digits)
        return 0.0 if v == 0 else v  # no -0.0
    free = [n for n in names if len({val(e, n) for e in equilibria}) > max_values]
    keys = sorted({tuple(val(e, n) for n in names if n not in free) for e in equilibria})
    fixed = [n for n in names if n not in free]
    return [dict(zip(fixed, k, strict=True)) for k in keys], free


def _into_box(x: np.ndarray, box: Box, periodic_idx: Sequence[int]) -> np.ndarray | None:
    """Shift periodic coordinates by multiples of 2 pi into the box; None if impossible."""
    x = np.array(x, dtype=float)
    for i in periodic_idx:
        lo, hi = box.lower[i], box.upper[i]
        k = math.ceil((lo - x[i]) / (2 * np.pi) - 1e-12)
        x[i] += 2 * np.pi * k
        if x[i] > hi + 1e-9:
            return None
    return x if box.contains(x, tol=1e-9) else None


def find_equilibria(field_fun: ca.Function, box: Box, *, n_seeds: int = 64, seed: int = 0,
                    eq_tol: float = 1e-9, dedup_tol: float = 1e-6,
                    periodic: Sequence[str] = ()) -> list[tuple[np.ndarray, float]]:
    """Distinct equilibria ``f(x) = 0`` in ``box`` from Sobol seeds (bounded least squares).

    Returns a list of ``(state, residual)`` with ``residual = |f(state)|_inf``.
    """
    n = box.dim
    if field_fun.size1_in(0) != n or field_fun.size1_out(0) != n:
        raise LaSalleError(f"field must map R^{n} -> R^{n} (box has {n} coordinates)")
    x = symbol_for(n, field_fun)
    fx = field_fun(x)
    free = box.free
    xf = ca.Function("fJ", [x], [fx, ca.jacobian(fx, x)])
    pidx = [box.names.index(p) for p in periodic]
    scale = np.where(free, box.upper - box.lower, 1.0)
    found: list[tuple[np.ndarray, float]] = []
    seeds = box.sample(n_seeds, seed)

    lo, hi = box.lower[free], box.upper[free]

    def fun(z):
        full = box.lower.copy()
        full[free] = z
        return np.asarray(xf(full)[0]).ravel()

    def jac(z):
        full = box.lower.copy()
        full[free] = z
        return np.asarray(xf(full)[1])[:, free]

    for x0 in seeds:
        with np.errstate(all="ignore"):
            r = optimize.least_squares(fun, x0[free], jac=jac, bounds=(lo, hi), method="trf",
                                       xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=400)
        full = box.lower.copy()
        full[free] = r.x
        res = float(np.max(np.abs(np.asarray(field_fun(full)).ravel())))
        if not (math.isfinite(res) and res <= eq_tol):
            continue
        xb = _into_box(full, box, pidx)
        if xb is None:
            continue
        if all(_distance(xb, e, pidx, scale) > dedup_tol for e, _ in found):
            found.append((xb, res))
    return found


def project_onto_set(set_fun: ca.Function, x0: np.ndarray, box: Box, *, set_tol: float = 1e-10,
                     maxiter: int = 80) -> np.ndarray | None:
    """Gauss--Newton projection of ``x0`` onto ``{s(x) = 0}`` (free coordinates only)."""
    n = box.dim
    x = symbol_for(n, set_fun)
    sx = set_fun(x)
    sg = ca.Function("sg", [x], [sx, ca.gradient(sx, x)])
    z = np.array(x0, dtype=float)
    free = box.free
    for _ in range(maxiter):
        s, g = sg(z)
        s = float(s)
        g = np.asarray(g, dtype=float).ravel() * free
        if not math.isfinite(s):
            return None
        if abs(s) <= set_tol:
            return z if box.contains(z, tol=1e-9) else None
        gg = float(g @ g)
        if gg == 0.0 or not math.isfinite(gg):
            return None
        z = z - s * g / gg
    return None


def largest_invariant_subset(field_fun: ca.Function, set_fun: ca.Function, box: Box, *,
                             n_seeds: int = 64, n_starts: int = 32, seed: int = 0,
                             eq_tol: float = 1e-9, set_tol: float = 1e-10, band: float = 1e-6,
                             t_max: float = 5.0, periodic: Sequence[str] = (),
                             rtol: float = 1e-9, atol: float = 1e-12,
                             starts: np.ndarray | None = None,
                             region: ca.Function | None = None) -> LaSalleResult:
    """Estimate the largest invariant subset of ``{s(x) = 0}`` for ``xdot = f(x)``.

    Parameters
    ----------
    field_fun : casadi.Function
        ``x -> xdot``.
    set_fun : casadi.Function
        ``x -> s`` (scalar); the set is ``{s = 0}``.
    box : Box
        Where equilibria and starts are sought.
    n_seeds : int
        Root-finding seeds for the equilibria.
    n_starts : int
        Sobol seeds projected onto the set and integrated.
    seed : int
        Seed of both Sobol sequences (the starts use ``seed + 1``).
    eq_tol : float
        ``|f|_inf`` below which a state is an equilibrium.
    set_tol : float
        ``|s|`` below which a state is on the set (projection target).
    band : float
        A trajectory has left the set when ``|s(x(t))| = band``.
    t_max : float
        Integration horizon [s].
    periodic : sequence of str
        Angle coordinates (compared modulo 2 pi).
    rtol, atol : float
        Integrator tolerances (``solve_ivp``, DOP853).
    starts : array, optional
        Explicit start states (rows), projected onto the set, in addition to the seeds.
    region : casadi.Function, optional
        ``x -> c``; a run that reaches ``c = 0`` (from ``c > 0``) is stopped and not
        counted (``n_exited_region``); starts with ``c < 0`` are skipped, and so are
        equilibria (counted in ``n_equilibria_outside_region``).

    Returns
    -------
    LaSalleResult
    """
    if band <= set_tol:
        raise LaSalleError(f"band: must exceed set_tol ({set_tol:g}), got {band:g}")
    if t_max <= 0:
        raise LaSalleError(f"t_max: must be > 0 s, got {t_max}")
    try:
        eqs = find_equilibria(field_fun, box, n_seeds=n_seeds, seed=seed, eq_tol=eq_tol,
                              periodic=periodic) if n_seeds > 0 else []
    except SignCheckError as exc:
        raise LaSalleError(str(exc)) from None
    n_eq_outside = 0
    if region is not None and eqs:
        inside = evaluate(region, np.array([e for e, _ in eqs])) > 0
        n_eq_outside = int((~inside).sum())
        eqs = [e for e, keep in zip(eqs, inside, strict=True) if keep]
    s_eq = evaluate(set_fun, np.array([e for e, _ in eqs])) if eqs else np.array([])
    equilibria = []
    for (e, res), sv in zip(eqs, np.atleast_1d(s_eq), strict=True):
        d = box.named(e)
        d["residual"] = res
        d["in_set"] = bool(abs(sv) <= max(set_tol, band))
        equilibria.append(d)

    cand = box.sample(n_starts, seed + 1) if n_starts > 0 else np.zeros((0, box.dim))
    if starts is not None:
        cand = np.vstack([cand, np.atleast_2d(np.asarray(starts, dtype=float))])
    n = box.dim
    x = symbol_for(n, field_fun, set_fun)
    f_np = ca.Function("f", [x], [field_fun(x)])
    s_np = ca.Function("s", [x], [set_fun(x)])

    def rhs(_t, z):
        return np.asarray(f_np(z)).ravel()

    def leave(_t, z):
        return float(s_np(z)) ** 2 - band ** 2

    leave.terminal = True
    leave.direction = 1.0
    events = [leave]
    if region is not None:
        c_np = ca.Function("c", [x], [region(x)])

        def exit_region(_t, z):
            return float(c_np(z))

        exit_region.terminal = True
        exit_region.direction = -1.0
        events.append(exit_region)
    records: list[LeaveRecord] = []
    for c in cand:
        z0 = project_onto_set(set_fun, c, box, set_tol=set_tol)
        if z0 is None or (region is not None and float(c_np(z0)) <= 0):
            continue
        is_eq = bool(np.max(np.abs(rhs(0.0, z0))) <= eq_tol)
        t_leave = t_exit = None
        if not is_eq:
            sol = solve_ivp(rhs, (0.0, t_max), z0, method="DOP853", rtol=rtol, atol=atol,
                            events=events)
            if sol.t_events[0].size:
                t_leave = float(sol.t_events[0][0])
            elif region is not None and sol.t_events[1].size:
                t_exit = float(sol.t_events[1][0])
            elif sol.status == -1:  # integration failure: the state left any band
                t_leave = float(sol.t[-1])
        records.append(LeaveRecord(box.named(z0), float(s_np(z0)), is_eq, t_leave, t_exit))
    moving = [r for r in records if not r.is_equilibrium]
    left = [r for r in moving if r.t_leave is not None]
    stayed = [r for r in moving if r.t_leave is None and r.t_exit_region is None]
    exited = [r for r in moving if r.t_exit_region is not None]
    tl = np.array([r.t_leave for r in left]) if left else np.array([])
    t_med = float(np.median(tl)) if tl.size else float("nan")
    t_mx = float(np.max(tl)) if tl.size else float("nan")
    n_in = sum(1 for e in equilibria if e["in_set"])
    classes, free = equilibrium_classes([e for e in equilibria if e["in_set"]], box.names,
                                        periodic)
    eq_txt = (f"the equilibria found in the set fall into {len(classes)} class(es): "
              + "; ".join(", ".join(f"{k} = {v:.4g}" for k, v in c.items()) for c in classes)
              + (f" (varying along {', '.join(free)})" if free else "")) if classes else \
        "no equilibrium lies in the set"
    if not stayed:
        desc = (f"only equilibria: all {len(left)} non-equilibrium starts on the set left the "
                f"band |s| <= {band:g} (median {t_med:.3g} s, max "
                f"{t_mx:.3g} s); {eq_txt}")
        if not left:
            desc = f"undecided: no non-equilibrium start left or stayed; {eq_txt}"
    else:
        desc = (f"more than equilibria: {len(stayed)} of {len(left) + len(stayed)} "
                f"non-equilibrium starts "
                f"stayed in the band |s| <= {band:g} for {t_max:g} s (a non-trivial invariant "
                f"subset); {eq_txt}")
    if exited:
        desc += f"; {len(exited)} runs reached the region boundary first (not counted)"
    return LaSalleResult(
        equilibria=equilibria, n_equilibria=len(equilibria), n_equilibria_in_set=n_in,
        n_seeds=n_seeds, n_on_set=len(records), n_left=len(left), n_stayed=len(stayed),
        fraction_left=(len(left) / (len(left) + len(stayed))) if (left or stayed)
        else float("nan"),
        t_leave_median=t_med, t_leave_max=t_mx,
        stayed=[r.start for r in stayed[:10]], largest_invariant=desc, band=band, t_max=t_max,
        eq_tol=eq_tol, set_tol=set_tol, records=records, n_exited_region=len(exited),
        n_equilibria_outside_region=n_eq_outside)

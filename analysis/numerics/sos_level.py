"""Reproducible SOS levels: the largest level of a fixed grid that the rigorous check passes.

:func:`analysis.numerics.sos.max_level` bisects on the solver's verdicts and verifies
the level it ends on, backing off by fixed fractions: where the primary solver happens
to fail (a ``solver_error`` of Clarabel in the interior re-solve, which changes with the
BLAS kernel) decides the reported level.  :func:`grid_level` makes the level a function
of the problem:

1. levels are the grid ``k / grid`` of the search interval (``k = 1 .. k_max``);
2. the numerical bisection runs on that grid, and a level the solver does not decide
   (anything but an accepted solve or a reported infeasibility) is solved again with the
   next entry of :data:`NUMERICAL_SETTINGS` before it counts as rejected;
3. the rigorous check (:func:`rigorous`) starts at the bisection's level and walks the
   grid up while it passes, else down until it passes; a failed check is tried again with
   each entry of :data:`RIGOROUS_SETTINGS` (Clarabel without its equilibration: the
   setting that lifts the ``solver_error`` of the coupled catch's interior re-solve) unless
   the program is infeasible there.  (SCS is left out to bound the cost; a level that
   every setting fails to solve is recorded as ``solver-failed``, never as infeasible.)
   The result is the ``k`` with the check passing at ``k`` and failing at ``k + 1`` (or
   ``k = k_max``): where the bisection ended changes the cost, not the level.

Clarabel's semidefinite steps run on the BLAS/LAPACK that SciPy loads, so its iterates
differ in their last bits between BLAS kernels; near the largest level that decides whether
it converges.  The problem data do not differ: the LQR design they come from is rounded by
:func:`analysis.control.lqr.canonical`.  So the catch study runs this search in a subprocess
pinned to one OpenBLAS kernel and one thread (:func:`analysis.numerics.blas_env.call`); called
directly, it computes with this process's kernel.

Every rigorous attempt records why it failed (``infeasible``, ``solver-failed``,
``exact-check-failed``; :data:`analysis.numerics.sos_verify.REJECTIONS`) and every
solver setting it tried.  The check itself never depends on the solver that proposed
the level: it re-solves at the level and decides in exact arithmetic.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

from analysis.numerics import sos, sos_verify


@dataclass(frozen=True)
class SolverSetting:
    """One cvxpy solver with its options, and the label the records use."""

    label: str
    solver: str
    options: tuple[tuple[str, Any], ...] = ()

    @property
    def opts(self) -> dict[str, Any]:
        return dict(self.options)


NUMERICAL_SETTINGS: tuple[SolverSetting, ...] = (
    SolverSetting("Clarabel", "CLARABEL"),
    SolverSetting("Clarabel without equilibration", "CLARABEL",
                  (("equilibrate_enable", False),)),
)
"""Solves of one bisection level, in order, until one decides it."""
RIGOROUS_SETTINGS: tuple[SolverSetting, ...] = (
    SolverSetting("Clarabel", "CLARABEL"),
    SolverSetting("Clarabel without equilibration", "CLARABEL",
                  (("equilibrate_enable", False),)),
)
"""Interior re-solves of one rigorous check, in order, until one passes (or the program
is infeasible there)."""
DECIDED = ("optimal", "optimal_inaccurate", "infeasible")
"""Statuses that decide a bisection level (with the tolerance checks for the first two)."""
DEFAULT_GRID = 256
"""Levels are multiples of ``rho_cap / DEFAULT_GRID`` unless the caller says otherwise."""


def numerical(prog: sos.CompiledLevel, rho: float, psd_tol: float, residual_tol: float,
              settings: tuple[SolverSetting, ...] = NUMERICAL_SETTINGS
              ) -> list[sos.SolveCheck]:
    """Solves of ``prog`` at ``rho``, one per setting until one is accepted or reports
    infeasibility; the last decides.  Each record's ``solver`` names the setting."""
    out = []
    for s in settings:
        chk = prog.solve(rho, s.solver, psd_tol, residual_tol, **s.opts)
        out.append(dataclasses.replace(chk, solver=s.label))
        if chk.accepted or chk.status == "infeasible":
            break
    return out


def rigorous(problem: sos.LevelProblem, rho: float,
             settings: tuple[SolverSetting, ...] = RIGOROUS_SETTINGS
             ) -> sos_verify.Verification:
    """:func:`~analysis.numerics.sos_verify.verify` at ``rho`` with each setting until one
    passes or finds the program infeasible; the last result, its ``tries`` listing every
    setting tried (label, outcome, rejection, interior status and ``t``, seconds)."""
    tries: list[dict[str, Any]] = []
    ver = None
    for s in settings:
        ver = sos_verify.verify(problem, rho, solver=s.solver, solver_opts=s.opts)
        tries.append({"setting": s.label, "ok": ver.ok, "rejection": ver.rejection,
                      "interior_status": ver.interior_status, "interior_t": ver.interior_t,
                      "reason": ver.reason, "seconds": ver.seconds})
        if ver.ok or ver.rejection == "infeasible":
            break
    assert ver is not None, "RIGOROUS_SETTINGS is empty"
    ver.tries = tries
    ver.seconds = sum(t["seconds"] for t in tries)
    if not ver.ok:
        names = ", ".join(t["setting"] for t in tries)
        ver.reason = f"{ver.rejection}: {ver.reason} (tried {names})"
    return ver


def grid_level(problem: sos.LevelProblem, rho_cap: float, grid: int = DEFAULT_GRID,
               fraction_of_cap: float = 1.0, psd_tol: float = sos.PSD_TOL,
               residual_tol: float = sos.RESIDUAL_TOL, cross_check: bool = True,
               max_down: int | None = None) -> sos.LevelCertificate:
    """Largest certified level of ``problem`` on the grid ``k rho_cap / grid``.

    Parameters
    ----------
    problem : LevelProblem
    rho_cap : float
        The search interval is ``(0, fraction_of_cap * rho_cap]`` (> 0).
    grid : int
        Grid points per ``rho_cap`` (>= 2).
    fraction_of_cap : float
        ``k_max = floor(fraction_of_cap * grid)``.
    psd_tol, residual_tol : float
        Tolerances of the bisection's solve checks (not a proof).
    cross_check : bool
        Re-solve the numerical level with SCS (reported, never a veto).
    max_down : int, optional
        At most this many grid steps below the bisection's level are checked rigorously
        (default: all, down to ``k = 1``).

    Returns
    -------
    LevelCertificate
        ``rho`` the level verified at the certified grid level (the rational
        :func:`~analysis.numerics.sos_verify.verify` checked: the grid level rounded down to
        6 significant digits; 0 if none), ``attempts`` every rigorous check in the order
        tried, ``history`` every bisection solve (retries included).
    """
    if not (rho_cap > 0 and rho_cap < float("inf")):
        raise sos.SOSError(f"rho_cap: must be finite and > 0, got {rho_cap!r}")
    if int(grid) != grid or grid < 2:
        raise sos.SOSError(f"grid: must be an integer >= 2, got {grid!r}")
    t0 = time.perf_counter()
    k_max = int(fraction_of_cap * grid)
    if k_max < 1:
        raise sos.SOSError(f"fraction_of_cap: leaves no grid level (k_max = {k_max})")
    level = lambda k: k * rho_cap / grid  # noqa: E731
    prog = sos.CompiledLevel(problem)
    hist: list[sos.SolveCheck] = []
    accepted: dict[int, sos.SolveCheck] = {}

    def ok(k: int) -> bool:
        checks = numerical(prog, level(k), psd_tol, residual_tol)
        hist.extend(checks)
        if checks[-1].accepted:
            accepted[k] = checks[-1]
        return checks[-1].accepted

    lo, hi = 0, k_max + 1  # lo accepted (0: none), hi rejected (k_max + 1: beyond the cap)
    if ok(k_max):
        lo = k_max
    while hi - lo > 1 and lo < k_max:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    best = accepted.get(lo)
    cross = None
    if best is not None and cross_check:
        cross = prog.solve(best.rho, "SCS", psd_tol * sos.SCS_TOL_FACTOR,
                           residual_tol * sos.SCS_TOL_FACTOR, **sos.SCS_OPTIONS)
    attempts: list[sos_verify.Verification] = []
    passed: int | None = None
    if lo > 0:
        checked: dict[int, bool] = {}

        def check(k: int) -> bool:
            ver = rigorous(problem, level(k))
            attempts.append(ver)
            checked[k] = ver.ok
            return ver.ok

        k = lo
        if check(k):
            passed = k
            while k < k_max and check(k + 1):
                k += 1
                passed = k
        else:
            floor = 1 if max_down is None else max(1, lo - max_down)
            while k > floor:
                k -= 1
                if check(k):
                    passed = k
                    break
    certified = passed is not None
    ver = next((a for a in reversed(attempts) if a.ok), attempts[-1] if attempts else None)
    if best is None:
        reason = "the primary solver accepted no level of the grid in (0, rho_cap]"
    elif not certified:
        kinds = sorted({a.rejection for a in attempts})
        reason = (f"the rigorous check failed at every grid level tried ({len(attempts)}; "
                  f"{', '.join(kinds)}): {attempts[-1].reason}")
    else:
        reason = ""
    return sos.LevelCertificate(
        ver.rho if certified else 0.0, certified, best.rho if best else 0.0,
        level(hi), rho_cap, lo == k_max, best, cross, ver, attempts, reason, hist,
        prog.n_monomials, prog.gram_sizes, time.perf_counter() - t0, problem.description)


def rejections(lev: sos.LevelCertificate) -> dict[str, int]:
    """How many rigorous attempts of ``lev`` failed for each reason of
    :data:`~analysis.numerics.sos_verify.REJECTIONS` (the solver settings tried at one level
    counted once, by the last)."""
    out = {k: 0 for k in sos_verify.REJECTIONS}
    for a in lev.attempts:
        if not a.ok:
            out[a.rejection or "exact-check-failed"] += 1
    return out

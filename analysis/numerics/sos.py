"""Sum-of-squares (SOS) certificates of Lyapunov sublevel sets, with cvxpy.

No SOS library is used: the Gram matrices are built here.  A polynomial is a
``dict`` mapping exponent tuples to float coefficients (:func:`from_sympy`
converts sympy expressions).

The program (:class:`LevelProblem`) certifies, for a level ``rho``, that

    ``q(x) := vdot(x) <= -margin(x)``  on
    ``{x : V(x) <= rho, g_i(x) >= 0, h_j(x) = 0}``

by the S-procedure identity

    ``-vdot - margin = sigma_0 + L (rho - V) + sum_i sigma_i g_i + sum_j mu_j h_j``

with ``sigma_0, L, sigma_i`` SOS (positive semidefinite Gram matrices) and
``mu_j`` free polynomials.  ``vdot`` may be a Lie derivative multiplied by a
positive denominator (rational dynamics); the caller states what it is.
``rho`` is a cvxpy :class:`~cvxpy.Parameter`, so the program is compiled once
and re-solved along the bisection (:func:`max_level`).

Every accepted solve is *checked* on the returned numbers, independently of
the solver's status: the smallest eigenvalue of every Gram matrix must be
``>= -psd_tol * max(1, lambda_max)`` and the coefficient-matching residual
``|A x - t|_inf <= residual_tol * max(1, |t|_inf)``.  A solve that fails a
check counts as infeasible (this steers the bisection; it is not a proof).
:func:`max_level` then verifies the level rigorously in exact arithmetic
(:mod:`analysis.numerics.sos_verify`); :attr:`LevelCertificate.certified` is that
check's outcome.  An SCS cross-solve is reported, never a veto.
"""


from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from analysis.numerics import sos_verify
from analysis.numerics.poly import (  # noqa: F401  (re-exported: the SOS data API)
    Poly,
    SOSError,
    degree,
    from_sympy,
    from_sympy_exact,
    lie_derivative,
    monomial_basis,
    poly_eval,
    poly_mul,
    quadratic,
)
from analysis.numerics.sos_program import (  # noqa: F401  (re-exported: the program's types)
    PSD_TOL,
    RESIDUAL_TOL,
    SCS_OPTIONS,
    SCS_TOL_FACTOR,
    CompiledLevel,
    LevelProblem,
    SolveCheck,
    parity_class,
)


@dataclass
class LevelCertificate:
    """Result of :func:`max_level`.

    Attributes
    ----------
    rho : float
        The largest level with a *rigorous* certificate
        (:func:`analysis.numerics.sos_verify.verify` passed there); 0 if none
        (:attr:`certified` false, :attr:`reason` says why).
    certified : bool
        The rigorous exact-arithmetic check passed at :attr:`rho`.
    rho_numerical : float
        Largest level accepted by the primary solver (Clarabel) with the tolerance checks
        passing, within the bisection tolerance; 0 if none.  Not a proof.
    rho_upper : float
        Smallest level rejected (``inf`` if the cap was accepted).
    rho_cap : float
        The upper end of the search.
    capped : bool
        The cap itself was accepted (the true certified level may be larger).
    primary, cross : SolveCheck or None
        Clarabel at ``rho_numerical``; the SCS cross-solve there (reported, not a veto;
        ``None`` when ``cross_check`` is off).
    verification : Verification or None
        The rigorous check that decided :attr:`certified` (the last one tried).
    attempts : list of Verification
        Every rigorous check tried (the numerical level, then backed-off levels).
    reason : str
        Why there is no certificate (empty if certified).
    history : list of SolveCheck
    n_monomials : int
    gram_sizes : dict
    seconds : float
    description : str
    stored : str
    """

    rho: float
    certified: bool
    rho_numerical: float
    rho_upper: float
    rho_cap: float
    capped: bool
    primary: SolveCheck | None
    cross: SolveCheck | None
    verification: Any
    attempts: list[Any]
    reason: str
    history: list[SolveCheck]
    n_monomials: int
    gram_sizes: dict[str, int]
    seconds: float
    description: str = ""
    stored: str = ""
    """The stored certificate (file name) this level was verified from on load, with no
    search (:mod:`analysis.numerics.sos_store`); empty when it was searched."""
    environment: dict[str, Any] = field(default_factory=dict)
    """The numerical environment the search ran in
    (:func:`analysis.numerics.blas_env.describe`: BLAS kernels, threads, library versions,
    whether the pin took); empty when not recorded (a stored certificate, or a search run
    in-process)."""


VERIFY_BACKOFF = (1.0, 0.95, 0.8, 0.5)
"""Fractions of the numerical level at which the rigorous check is tried, in order."""


def max_level(problem: LevelProblem, rho_cap: float, rel_tol: float = 1e-3,
              psd_tol: float = PSD_TOL, residual_tol: float = RESIDUAL_TOL,
              cross_check: bool = True, max_iter: int = 60,
              compiled: CompiledLevel | None = None,
              backoff: Sequence[float] = VERIFY_BACKOFF) -> LevelCertificate:
    """Largest certified level: bisection on ``rho`` in ``(0, rho_cap]``, then a rigorous check.

    The bisection accepts a level when Clarabel's solution passes the tolerance checks
    (:meth:`CompiledLevel.solve`); the accepted level is then verified rigorously
    (:func:`analysis.numerics.sos_verify.verify`: exact rational projection and exact
    ``L D L^T``) at ``backoff`` fractions of it until one passes.  SCS re-solves the
    numerical level as a reported cross-check; it does not veto.

    Parameters
    ----------
    problem : LevelProblem
    rho_cap : float
        Upper end of the search (> 0).
    rel_tol : float
        Stop when ``hi - lo <= rel_tol * hi``.
    psd_tol, residual_tol : float
        Tolerances of the post-solve checks (Clarabel); SCS is checked with
        tolerances :data:`SCS_TOL_FACTOR` times looser.
    cross_check : bool
        Re-solve the numerical level with SCS (reported).
    compiled : CompiledLevel, optional
        Reuse a compiled program.
    backoff : sequence of float
        Fractions of the numerical level tried by the rigorous check.

    Returns
    -------
    LevelCertificate
    """
    if not (np.isfinite(rho_cap) and rho_cap > 0):
        raise SOSError(f"rho_cap: must be finite and > 0, got {rho_cap!r}")
    if not 0 < rel_tol < 1:
        raise SOSError(f"rel_tol: must be in (0, 1), got {rel_tol!r}")
    t0 = time.perf_counter()
    prog = compiled or CompiledLevel(problem)
    hist: list[SolveCheck] = []

    def attempt(rho):
        chk = prog.solve(rho, "CLARABEL", psd_tol, residual_tol)
        hist.append(chk)
        return chk

    best: SolveCheck | None = None
    top = attempt(rho_cap)
    if top.accepted:
        best, lo, hi, capped = top, rho_cap, float("inf"), True
    else:
        capped = False
        lo, hi = 0.0, rho_cap
        for _ in range(max_iter):
            if lo > 0 and hi - lo <= rel_tol * hi:
                break
            if lo == 0 and hi < 1e-8 * rho_cap:
                break
            mid = 0.5 * (lo + hi)
            chk = attempt(mid)
            if chk.accepted:
                best, lo = chk, mid
            else:
                hi = mid
    cross = None
    if best is not None and cross_check:
        cross = prog.solve(best.rho, "SCS", psd_tol * SCS_TOL_FACTOR,
                           residual_tol * SCS_TOL_FACTOR, **SCS_OPTIONS)
    attempts = []
    if best is not None:
        for f in backoff:
            ver = sos_verify.verify(problem, best.rho * f)
            attempts.append(ver)
            if ver.ok:
                break
    ver = attempts[-1] if attempts else None
    certified = bool(ver is not None and ver.ok)
    if best is None:
        reason = "the primary solver accepted no level in (0, rho_cap]"
    elif not certified:
        reason = f"the rigorous check failed at every level tried: {ver.reason}"
    else:
        reason = ""
    return LevelCertificate(ver.rho if certified else 0.0, certified,
                            best.rho if best is not None else 0.0, hi, rho_cap, capped, best,
                            cross, ver, attempts, reason, hist, prog.n_monomials,
                            prog.gram_sizes, time.perf_counter() - t0, problem.description)

"""Exact (rational) linear-algebra checks, without a solver: ``L D L^T`` definiteness and the
Lyapunov certificate that a matrix is Hurwitz.

Shared by :mod:`analysis.numerics.sos_verify` (the SOS level verification) and by the
catch-phase claims; kept apart from it so that a check of ``A - B K`` does not import the
SDP stack (cvxpy).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from fractions import Fraction

import flint
import numpy as np
from scipy.linalg import solve_continuous_lyapunov

ROUND_BITS = 40
"""Unknowns are rounded to multiples of ``2^-ROUND_BITS`` times their block's max entry."""


def rational(x: float | Fraction) -> flint.fmpq:
    f = Fraction(x)
    return flint.fmpq(f.numerator, f.denominator)


def round_dyadic(x: float, unit: float) -> flint.fmpq:
    """``x`` rounded to a multiple of the dyadic ``unit``."""
    e = int(np.floor(np.log2(unit)))
    k = int(round(x / 2.0**e))
    return flint.fmpq(k, 1) * flint.fmpq(2) ** e if e >= 0 else flint.fmpq(k, 2 ** (-e))


def ldl_min_pivot(G: flint.fmpq_mat) -> tuple[bool, Fraction]:
    """Exact ``L D L^T`` (symmetric Gaussian elimination): all pivots > 0?

    Returns ``(positive definite, smallest pivot / largest diagonal entry)``.
    """
    n = G.nrows()
    A = [[G[i, j] for j in range(n)] for i in range(n)]
    dmax = max((A[i][i] for i in range(n)), default=flint.fmpq(1))
    if dmax <= 0:
        return False, Fraction(0)
    dm = Fraction(int(dmax.p), int(dmax.q))
    pmin = None
    for k in range(n):
        piv = A[k][k]
        if piv <= 0:
            return False, Fraction(int(piv.p), int(piv.q)) / dm
        pmin = piv if pmin is None or piv < pmin else pmin
        rk = A[k]
        for i in range(k + 1, n):
            if A[i][k] == 0:
                continue
            f = A[i][k] / piv
            ri = A[i]
            for j in range(k + 1, n):
                if rk[j] != 0:
                    ri[j] -= f * rk[j]
    return True, Fraction(int(pmin.p), int(pmin.q)) / dm


PD_BITS = 80
"""Bits kept per entry by :func:`positive_definite` when it rounds an exact matrix."""


def positive_definite(G: flint.fmpq_mat, bits: int = PD_BITS) -> tuple[bool, Fraction]:
    """Rigorous positive-definiteness test of an exact rational matrix, fast for huge
    denominators.

    Every entry is rounded to the nearest multiple of ``2^-s`` (``s`` chosen so the largest
    entry keeps ``bits`` bits), which moves each entry by at most ``2^-(s+1)`` and hence the
    spectrum by at most ``n 2^-(s+1)`` (the 2-norm is bounded by ``n`` times the largest
    entry).  The integer matrix ``N - n I`` (``N`` the rounded entries times ``2^s``) is then
    factored exactly by fraction-free (Bareiss) elimination: its pivots are its leading
    principal minors, and if all are positive, ``G >= (N - n I) 2^-s > 0`` (Sylvester).
    ``False`` means the test could not prove definiteness (the matrix is indefinite, or
    definite by less than the rounding shift ``n 2^-(s+1)`` relative to ``2^-s``).

    Returns ``(proved positive definite, smallest pivot of the shifted matrix / largest
    diagonal entry)`` (the pivot as a float-sized rational).
    """
    n = G.nrows()
    if n == 0:
        return True, Fraction(1)
    vals = [[G[i, j] for j in range(n)] for i in range(n)]
    amax = max(abs(float(v)) for row in vals for v in row)
    if amax == 0.0:
        return False, Fraction(0)
    s = bits - int(np.floor(np.log2(amax)))

    def rnd(x: flint.fmpq) -> int:
        p, q = int(x.p), int(x.q)
        num = p * (1 << s) if s >= 0 else p
        den = q if s >= 0 else q * (1 << (-s))
        return (2 * num + den) // (2 * den)   # nearest integer of x 2^s

    A = [[rnd(v) for v in row] for row in vals]
    for i in range(n):
        A[i][i] -= n
    dmax = max(A[i][i] for i in range(n))
    if dmax <= 0:
        return False, Fraction(0)
    prev, pmin = 1, None
    for k in range(n):
        piv = A[k][k]
        d = Fraction(piv, prev)   # k-th pivot of L D L^T = minor_k / minor_{k-1}
        if piv <= 0:
            return False, d / dmax
        pmin = d if pmin is None or d < pmin else pmin
        rk = A[k]
        for i in range(k + 1, n):
            ri = A[i]
            aik = ri[k]
            for j in range(k + 1, n):
                ri[j] = (ri[j] * piv - aik * rk[j]) // prev
        prev = piv
    return True, pmin / dmax


@dataclass
class LyapunovCertificate:
    """Exact check that a matrix ``A`` is Hurwitz: ``P > 0`` and ``A^T P + P A < 0``.

    ``P`` solves ``A^T P + P A = -I`` in double precision and is rounded to rationals; ``A``
    is taken as the exact rational of its doubles; both definiteness conditions are then
    decided by an exact ``L D L^T`` (python-flint).  ``ok`` proves every eigenvalue of the
    (double) matrix ``A`` has negative real part.
    """

    ok: bool
    n: int
    min_pivot_P: float | None
    min_pivot_Q: float | None
    reason: str = ""
    method: str = ("exact L D L^T of P and of -(A^T P + P A) in rational arithmetic, "
                   "P from the Lyapunov equation A^T P + P A = -I rounded to rationals")


def lyapunov_certificate(A: np.ndarray) -> LyapunovCertificate:
    """:class:`LyapunovCertificate` of ``A`` (square, finite)."""
    A = np.asarray(A, float)
    n = A.shape[0]
    if not np.all(np.isfinite(A)):
        return LyapunovCertificate(False, n, None, None, "A has non-finite entries")
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            Pf = solve_continuous_lyapunov(A.T, -np.eye(n))
    except (ValueError, np.linalg.LinAlgError) as exc:
        return LyapunovCertificate(False, n, None, None, f"Lyapunov equation: {exc}")
    if not np.all(np.isfinite(Pf)):
        return LyapunovCertificate(False, n, None, None,
                                   "the Lyapunov equation has no finite solution")
    Pf = 0.5 * (Pf + Pf.T)
    unit = 2.0 ** -ROUND_BITS * max(1e-300, float(np.max(np.abs(Pf))))
    P = flint.fmpq_mat(n, n, [round_dyadic(float(v), unit) for v in Pf.ravel()])
    for i in range(n):
        for j in range(i):
            P[i, j] = P[j, i]
    Aq = flint.fmpq_mat(n, n, [rational(float(v)) for v in A.ravel()])
    Q = -(Aq.transpose() * P + P * Aq)
    okP, pP = ldl_min_pivot(P)
    okQ, pQ = ldl_min_pivot(Q)
    reason = "" if okP and okQ else ("P is not positive definite" if not okP
                                     else "A^T P + P A is not negative definite")
    return LyapunovCertificate(bool(okP and okQ), n, float(pP), float(pQ), reason)

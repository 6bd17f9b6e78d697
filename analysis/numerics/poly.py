"""Polynomials as ``{exponents: coefficient}`` dicts: conversion, arithmetic, bases.

The data of the SOS programs of :mod:`analysis.numerics.sos` (which re-exports these).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from fractions import Fraction

import numpy as np
import sympy as sp

Poly = dict[tuple[int, ...], float]


class SOSError(ValueError):
    """Invalid SOS problem data (degrees, variables, levels)."""


def from_sympy(expr: sp.Expr, variables: Sequence[sp.Symbol]) -> Poly:
    """A sympy polynomial in ``variables`` as ``{exponents: coefficient}``.

    Raises :class:`SOSError` if ``expr`` is not polynomial in ``variables``
    with numeric coefficients.
    """
    try:
        P = sp.Poly(sp.expand(expr), *variables)
    except sp.PolynomialError as exc:
        raise SOSError(f"not a polynomial in {list(variables)}: {exc}") from None
    out: Poly = {}
    for mon, c in P.as_dict().items():
        if not c.is_number:
            raise SOSError(f"coefficient {c} of {mon} is not numeric (free symbols "
                           f"{sorted(map(str, c.free_symbols))})")
        val = float(c)
        if val != 0.0:
            out[tuple(int(e) for e in mon)] = val
    return out


def from_sympy_exact(expr: sp.Expr, variables: Sequence[sp.Symbol]
                     ) -> dict[tuple[int, ...], Fraction]:
    """Like :func:`from_sympy` with exact rational coefficients (rational input only)."""
    P = sp.Poly(sp.expand(expr), *variables)
    out = {}
    for mon, c in P.as_dict().items():
        if not c.is_Rational:
            raise SOSError(f"coefficient {c} of {mon} is not an exact rational")
        if c != 0:
            out[tuple(int(e) for e in mon)] = Fraction(int(c.p), int(c.q))
    return out


def degree(p: Poly) -> int:
    return max((sum(m) for m in p), default=0)


def poly_mul(a: Poly, b: Poly) -> Poly:
    out: Poly = {}
    for ma, ca in a.items():
        for mb, cb in b.items():
            k = tuple(x + y for x, y in zip(ma, mb, strict=True))
            out[k] = out.get(k, 0.0) + ca * cb
    return out


def poly_eval(p: Poly, X: np.ndarray) -> np.ndarray:
    """Evaluate at the columns of ``X`` (shape (n, N))."""
    X = np.atleast_2d(np.asarray(X, float))
    out = np.zeros(X.shape[1])
    for m, c in p.items():
        term = np.full(X.shape[1], c)
        for i, e in enumerate(m):
            if e:
                term = term * X[i] ** e
        out += term
    return out


def monomial_basis(n: int, max_degree: int, min_degree: int = 0) -> list[tuple[int, ...]]:
    """All exponent tuples in ``n`` variables with ``min_degree <= degree <= max_degree``."""
    out = []
    for d in range(min_degree, max_degree + 1):
        for combo in itertools.combinations_with_replacement(range(n), d):
            e = [0] * n
            for i in combo:
                e[i] += 1
            out.append(tuple(e))
    return out


def lie_derivative(V: Poly, f: Sequence[Poly]) -> Poly:
    """``sum_i dV/dx_i * f_i`` for polynomial ``V`` and vector field ``f``."""
    out: Poly = {}
    for i, fi in enumerate(f):
        dV: Poly = {}
        for m, c in V.items():
            if m[i] > 0:
                k = list(m)
                k[i] -= 1
                dV[tuple(k)] = dV.get(tuple(k), 0.0) + c * m[i]
        for k, c in poly_mul(dV, fi).items():
            out[k] = out.get(k, 0.0) + c
    return {k: c for k, c in out.items() if c != 0.0}


def quadratic(P: np.ndarray, n: int | None = None, idx: Sequence[int] | None = None) -> Poly:
    """``x[idx]^T P x[idx]`` as a polynomial in ``n`` variables."""
    P = np.asarray(P, float)
    k = P.shape[0]
    n = n if n is not None else k
    idx = list(idx) if idx is not None else list(range(k))
    out: Poly = {}
    for a in range(k):
        for b in range(k):
            e = [0] * n
            e[idx[a]] += 1
            e[idx[b]] += 1
            out[tuple(e)] = out.get(tuple(e), 0.0) + P[a, b]
    return out

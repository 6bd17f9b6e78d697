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
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sps

from analysis.numerics import sos_verify
from analysis.numerics.lazy import lazy_module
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

cp = lazy_module("cvxpy")
"""cvxpy, imported on first use (reading a cached certificate needs no solver)."""

PSD_TOL = 1e-8
RESIDUAL_TOL = 1e-7
SCS_TOL_FACTOR = 100.0
"""SCS (first order) is checked with tolerances this many times looser."""
SCS_OPTIONS = {"eps_abs": 1e-6, "eps_rel": 1e-6, "max_iters": 15000}


# ------------------------------------------------------------------ the program
@dataclass
class LevelProblem:
    """Data of the level-set certificate (see the module docstring).

    Attributes
    ----------
    variables : tuple of str
        Names of the polynomial variables (``n``).
    vdot : Poly
        The polynomial that must be negative (e.g. ``den * dV/dx . f``).
    V : Poly
        The Lyapunov function (sublevel set ``V <= rho``).
    margin : Poly
        Nonnegative polynomial required below ``-vdot`` (strictness).
    inequalities : list of Poly
        ``g_i >= 0`` known to hold on the set of interest.
    equalities : list of Poly
        ``h_j = 0`` known to hold.
    degree : int
        Half degree of ``sigma_0`` (its Gram basis has degrees 1..degree: the
        identity vanishes at the origin).
    multiplier_degree : int or None
        Half degree of ``L`` (default ``degree - 1``).
    basis0 : list of tuple or None
        Explicit Gram basis of ``sigma_0`` (default: all monomials of degree
        1..degree); a smaller basis is a restriction, never a relaxation.
    basis0_blocks : list of list of tuple or None
        Instead of :attr:`basis0`: ``sigma_0`` as a sum of SOS blocks, one Gram matrix per
        basis (named ``sigma0``, ``sigma0_1``, ...): e.g. the monomials of each parity
        class of a symmetry of the data (symmetry reduction: an invariant problem has an
        invariant certificate, whose Gram matrix is block diagonal in these classes).
    parity_groups : tuple of tuple of int
        Z2 symmetries of the data: group ``k`` flips the sign of its variables, and every
        datum (``vdot``, ``V``, ``margin``, constraints) must be invariant.  The
        multipliers ``L``, ``sigma_i`` and ``mu_j`` are then restricted to invariant ones
        (bases of the invariant class, resp. of ``h_j``'s class): a restriction, and one
        without loss for the symmetrised certificate; the identity then has only invariant
        coefficient rows.
    multiplier_caps : tuple of (tuple of int, int)
        ``(variables, d)``: the Gram bases of ``L`` and ``sigma_i`` have degree ``<= d`` in
        those variables (a restriction).
    description : str
        What the certificate covers, in words.
    exact : dict or None
        The same data with exact rational coefficients (keys ``vdot``, ``V``,
        ``inequalities``, ``equalities``; ``fractions.Fraction`` values), used by the
        rigorous check; default: the doubles above, which are exact rationals too.
    """

    variables: tuple[str, ...]
    vdot: Poly
    V: Poly
    margin: Poly
    inequalities: list[Poly] = field(default_factory=list)
    equalities: list[Poly] = field(default_factory=list)
    degree: int = 2
    multiplier_degree: int | None = None
    basis0: list[tuple[int, ...]] | None = None
    basis0_blocks: list[list[tuple[int, ...]]] | None = None
    parity_groups: tuple[tuple[int, ...], ...] = ()
    multiplier_caps: tuple[tuple[tuple[int, ...], int], ...] = ()
    description: str = ""
    exact: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        n = len(self.variables)
        for name, p in [("vdot", self.vdot), ("V", self.V), ("margin", self.margin)] + [
                (f"inequalities[{i}]", g) for i, g in enumerate(self.inequalities)] + [
                (f"equalities[{j}]", h) for j, h in enumerate(self.equalities)]:
            for m in p:
                if len(m) != n:
                    raise SOSError(f"{name}: monomial {m} has {len(m)} exponents, "
                                   f"expected {n} (one per variable)")
        if self.degree < 1:
            raise SOSError(f"degree: must be >= 1, got {self.degree}")
        top = 2 * self.degree
        if degree(self.vdot) > top or degree(self.margin) > top:
            raise SOSError(f"degree: 2*degree = {top} is below deg(vdot) = "
                           f"{degree(self.vdot)} / deg(margin) = {degree(self.margin)}")


@dataclass
class SolveCheck:
    """Outcome of one solve at one level, with the independent checks."""

    rho: float
    solver: str
    status: str
    accepted: bool
    min_eigenvalues: list[float]
    psd_ok: bool
    residual: float
    residual_ok: bool
    seconds: float
    reason: str = ""


@dataclass
class _Block:
    name: str
    var: Any
    size: int
    A: sps.csr_matrix
    gram: bool
    basis: list[tuple[int, ...]] = field(default_factory=list)
    q: Poly = field(default_factory=dict)


def _reduce_bases(specs: list[list[Any]], target: Poly, V: Poly) -> list[tuple[str, tuple]]:
    """Facial reduction: drop Gram-basis monomials whose diagonal entry is forced to zero.

    ``specs`` are ``[name, basis, q, kind]`` (kind ``"gram"``, ``"L"`` or ``"free"``),
    edited in place.  A coefficient row ``e`` with zero target whose only contributions
    are diagonal Gram entries ``G_ii`` (``2 b_i + m = e``) with coefficients of one strict
    sign (for ``L``: ``rho [2 b_i = e] - V_{e - 2 b_i}`` with ``rho > 0``) and no free
    multiplier forces those ``G_ii = 0``, hence row and column ``i`` of a PSD ``G``: the
    monomial ``b_i`` is removed (an exact restriction, never a relaxation).  Repeated until
    nothing changes.  Returns the removed ``(block, monomial)`` pairs.
    """
    removed = []
    while True:
        rows: dict[tuple[int, ...], list[Any]] = {}
        for k, (_name, basis, q, kind) in enumerate(specs):
            qs = dict(q)
            if kind == "L":
                qs = {m: -c for m, c in V.items()}
            for i, bi in enumerate(basis):
                for j, bj in enumerate(basis):
                    if kind == "free" and j > 0:
                        break
                    bb = bi if kind == "free" else tuple(a + b for a, b in zip(bi, bj,
                                                                                 strict=True))
                    terms = list(qs.items())
                    if kind == "L":
                        terms.append((tuple(0 for _ in bi), None))  # the rho * L term
                    for mq, cq in terms:
                        e = tuple(a + b for a, b in zip(bb, mq, strict=True))
                        rows.setdefault(e, []).append((k, i, j, kind, cq))
        changed = False
        for e, contrib in rows.items():
            if target.get(e, 0.0) != 0.0:
                continue
            if any(kind == "free" or i != j for _k, i, j, kind, _c in contrib):
                continue
            signs = set()
            for _k, _i, _j, _kind, c in contrib:
                signs.add(1 if c is None else (1 if c > 0 else (-1 if c < 0 else 0)))
            signs.discard(0)
            if len(signs) != 1:
                continue
            drop = {(k, i) for k, i, _j, _kind, _c in contrib}
            for k, i in sorted(drop, key=lambda t: -t[1]):
                removed.append((specs[k][0], specs[k][1][i]))
                del specs[k][1][i]
            changed = bool(drop)
            if changed:
                break
        if not changed:
            return removed


def parity_class(m: tuple[int, ...], groups: Sequence[Sequence[int]]) -> tuple[int, ...]:
    """The class of monomial ``m`` under the sign flips ``groups`` (degree in each mod 2)."""
    return tuple(sum(m[i] for i in g) % 2 for g in groups)


def _restrict(specs: list[list[Any]], problem: LevelProblem) -> None:
    """Restrict the multipliers (``specs`` edited in place) to invariant ones: each Gram
    multiplier split into one block per class of its basis (products within a class are
    invariant), the free multipliers to ``h_j``'s class; the Gram bases of ``L`` and
    ``sigma_i`` capped by :attr:`LevelProblem.multiplier_caps`.  Raises :class:`SOSError`
    if a datum is not invariant under :attr:`LevelProblem.parity_groups`."""
    groups = problem.parity_groups
    zero = tuple(0 for _ in groups)
    data = [("vdot", problem.vdot), ("V", problem.V), ("margin", problem.margin)] + [
        (f"inequalities[{i}]", g) for i, g in enumerate(problem.inequalities)]
    for name, poly in data:
        if any(parity_class(m, groups) != zero for m in poly):
            raise SOSError(f"{name}: not invariant under the sign flips {groups}")
    out = []
    for spec in specs:
        name, basis, q, kind = spec
        if name.startswith("sigma0"):
            out.append(spec)
            continue
        if kind == "free":
            classes = {parity_class(m, groups) for m in q}
            if len(classes) != 1:
                raise SOSError(f"{name}: the equality is not homogeneous under {groups}")
            want = classes.pop()
            out.append([name, [b for b in basis if parity_class(b, groups) == want], q, kind])
            continue
        keep = [b for b in basis if all(sum(b[i] for i in idx) <= d
                                        for idx, d in problem.multiplier_caps)]
        split: dict[tuple[int, ...], list[tuple[int, ...]]] = {}
        for b in keep:
            split.setdefault(parity_class(b, groups), []).append(b)
        for k, cls in enumerate(sorted(split)):  # one Gram block per class (sum of SOS)
            out.append([name if k == 0 else f"{name}.{k}", split[cls], q, kind])
    specs[:] = out


class CompiledLevel:
    """The SOS program of a :class:`LevelProblem`, compiled once, ``rho`` a parameter."""

    def __init__(self, problem: LevelProblem,
                 drop: frozenset[tuple[str, tuple[int, ...]]] = frozenset()) -> None:
        self.problem = problem
        self.drop = frozenset(drop)
        n = len(problem.variables)
        d0 = problem.degree
        top = 2 * d0
        dL = problem.multiplier_degree if problem.multiplier_degree is not None else d0 - 1
        if 2 * dL + degree(problem.V) > top:
            raise SOSError(f"multiplier_degree: 2*{dL} + deg V > {top}")
        self.index: dict[tuple[int, ...], int] = {}
        for m in monomial_basis(n, top):
            self.index[m] = len(self.index)
        self.rho = cp.Parameter(nonneg=True, name="rho")
        one = {tuple([0] * n): 1.0}
        target: Poly = {}
        for m, c in problem.vdot.items():
            target[m] = target.get(m, 0.0) - c
        for m, c in problem.margin.items():
            target[m] = target.get(m, 0.0) - c
        self.target_poly = {m: c for m, c in target.items() if c != 0.0}
        basis0 = problem.basis0 if problem.basis0 is not None else monomial_basis(n, d0, 1)
        blocks0 = problem.basis0_blocks or [basis0]
        specs: list[list[Any]] = [["sigma0" if k == 0 else f"sigma0_{k}", list(b0), one, "gram"]
                                  for k, b0 in enumerate(blocks0)]
        specs.append(["L", monomial_basis(n, dL, 0), one, "L"])
        for i, g in enumerate(problem.inequalities):
            dg = degree(g)
            di = (top - dg) // 2
            if di < 0:
                raise SOSError(f"inequalities[{i}]: degree {dg} exceeds {top}")
            specs.append([f"sigma_g{i}", monomial_basis(n, di, 0), g, "gram"])
        for j, h in enumerate(problem.equalities):
            specs.append([f"mu{j}", monomial_basis(n, top - degree(h), 0), h, "free"])
        for spec in specs:  # caller's restriction (e.g. a numerically forced kernel)
            spec[1] = [b for b in spec[1] if (spec[0], b) not in self.drop]
        if problem.parity_groups or problem.multiplier_caps:
            _restrict(specs, problem)
        self.removed = _reduce_bases(specs, self.target_poly, problem.V)
        blocks: list[_Block] = []
        self.L_ones: list[_Block] = []
        """The Gram blocks of ``L`` (one per symmetry class), each entering as ``rho L``."""
        self.L_Vs: list[_Block] = []
        negV = {m: -c for m, c in problem.V.items()}
        for name, basis, q, kind in specs:
            if kind == "L":
                lo = self._gram_block(name, basis, one)
                self.L_ones.append(lo)
                self.L_Vs.append(_Block(f"{name}*(-V)", lo.var, lo.size,
                                        self._gram_matrix(basis, negV), True, basis, negV))
            elif kind == "gram":
                blocks.append(self._gram_block(name, basis, q))
            else:
                var = cp.Variable(len(basis), name=name)
                blocks.append(_Block(name, var, len(basis), self._free_matrix(basis, q), False,
                                     basis, q))
        self.blocks = blocks
        self.t = np.zeros(len(self.index))
        for m, c in target.items():
            self.t[self.index[m]] += c
        # the identity is homogeneous in (target, multipliers): normalise the target to
        # unit max-norm for conditioning (first-order solvers especially)
        self.target_scale = float(np.max(np.abs(self.t))) or 1.0
        self.t = self.t / self.target_scale
        expr = 0
        for lo, lv in zip(self.L_ones, self.L_Vs, strict=True):
            expr = expr + self.rho * (lo.A @ self._vec(lo)) + lv.A @ self._vec(lv)
        for b in blocks:
            expr = expr + b.A @ self._vec(b)
        cons = [expr == self.t]
        self.cvx = cp.Problem(cp.Minimize(0), cons)
        self.n_monomials = len(self.index)
        self.gram_sizes = {b.name: b.size for b in blocks + self.L_ones if b.gram}

    # -- assembly helpers
    @staticmethod
    def _vec(b: _Block):
        return cp.vec(b.var, order="F") if b.gram else b.var

    def _gram_matrix(self, basis, q: Poly) -> sps.csr_matrix:
        nb = len(basis)
        rows, cols, vals = [], [], []
        for i, bi in enumerate(basis):
            for j, bj in enumerate(basis):
                for mq, cq in q.items():
                    e = tuple(a + b + c for a, b, c in zip(bi, bj, mq, strict=True))
                    rows.append(self.index[e])
                    cols.append(i + j * nb)
                    vals.append(cq)
        nv = max(nb, 1)
        return sps.csr_matrix((vals, (rows, cols)), shape=(len(self.index), nv * nv))

    def _gram_block(self, name, basis, q: Poly) -> _Block:
        nb = len(basis)
        var = cp.Variable((max(nb, 1), max(nb, 1)), PSD=True, name=name)
        return _Block(name, var, nb, self._gram_matrix(basis, q), True, list(basis), q)

    def _free_matrix(self, mons, h: Poly) -> sps.csr_matrix:
        rows, cols, vals = [], [], []
        for k, mk in enumerate(mons):
            for mh, ch in h.items():
                e = tuple(a + b for a, b in zip(mk, mh, strict=True))
                rows.append(self.index[e])
                cols.append(k)
                vals.append(ch)
        return sps.csr_matrix((vals, (rows, cols)), shape=(len(self.index), len(mons)))

    # -- solve and check
    def solve(self, rho: float, solver: str = "CLARABEL", psd_tol: float = PSD_TOL,
              residual_tol: float = RESIDUAL_TOL, **solver_opts) -> SolveCheck:
        """Solve at level ``rho`` and check the returned Gram matrices and residual."""
        if not np.isfinite(rho) or rho < 0:
            raise SOSError(f"rho: must be finite and >= 0, got {rho!r}")
        self.rho.value = float(rho)
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.cvx.solve(solver=solver, **solver_opts)
            status = str(self.cvx.status)
        except cp.error.SolverError as exc:
            status = f"solver_error: {exc}"
        secs = time.perf_counter() - t0
        if status not in ("optimal", "optimal_inaccurate"):
            return SolveCheck(rho, solver, status, False, [], False, float("inf"), False, secs,
                              "solver did not return a feasible point")
        return self._check(rho, solver, status, psd_tol, residual_tol, secs)

    def _check(self, rho, solver, status, psd_tol, residual_tol, secs) -> SolveCheck:
        r = -self.t.copy()
        mins, psd_ok = [], True
        lvs = {id(lo): lv for lo, lv in zip(self.L_ones, self.L_Vs, strict=True)}
        for b in self.blocks + self.L_ones:
            val = b.var.value
            if val is None:
                return SolveCheck(rho, solver, status, False, [], False, float("inf"), False,
                                  secs, "no values returned")
            if b.gram:
                G = 0.5 * (val + val.T)
                ev = np.linalg.eigvalsh(G)
                mins.append(float(ev[0]))
                if ev[0] < -psd_tol * max(1.0, float(ev[-1])):
                    psd_ok = False
                x = G.reshape(-1, order="F")
                r = r + (rho * b.A @ x if id(b) in lvs else b.A @ x)
                if id(b) in lvs:
                    r = r + lvs[id(b)].A @ x
            else:
                r = r + b.A @ val
        res = float(np.max(np.abs(r)))
        res_ok = res <= residual_tol * max(1.0, float(np.max(np.abs(self.t))))
        reason = "" if (psd_ok and res_ok) else (
            ("Gram matrix not PSD within tolerance; " if not psd_ok else "")
            + ("coefficient residual too large" if not res_ok else ""))
        return SolveCheck(rho, solver, status, psd_ok and res_ok, mins, psd_ok, res, res_ok,
                          secs, reason)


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

"""The SOS program of one level: :class:`LevelProblem`, compiled once (:class:`CompiledLevel`).

The types that :mod:`analysis.numerics.sos` (the bisection,
:func:`~analysis.numerics.sos.max_level`) and :mod:`analysis.numerics.sos_verify` (the
rigorous check) share: both import this module, and it imports neither (no import
cycle).  See :mod:`analysis.numerics.sos` for the program and the post-solve checks.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sps

from analysis.numerics.lazy import lazy_module
from analysis.numerics.poly import Poly, SOSError, degree, monomial_basis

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

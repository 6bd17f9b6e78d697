"""Rigorous a-posteriori verification of an SOS level certificate, in exact arithmetic.

A solver's Gram matrices satisfy the coefficient identity of :mod:`analysis.numerics.sos`
only to its tolerance, and "positive semidefinite" only to its tolerance.  This module
turns a numerical solution into a proof, or says why it cannot (Peyrl & Parrilo's
rounding-and-projection):

1. re-solve at the level with an *interior* objective (maximise ``t`` with every Gram
   matrix ``G >= t I``), dropping basis monomials on which the solver finds a forced
   kernel (a restriction of the program, never a relaxation);
2. round every unknown to a rational (``2^-bits`` relative grid);
3. project the rational point *exactly* onto the affine coefficient constraints
   ``A x = b`` (``x <- x + A^T (A A^T)^-1 (b - A x)`` over the rationals, python-flint);
   the identity then holds exactly for the polynomial data as stored (every double
   coefficient is a rational) and the level ``rho`` as the stated rational;
4. check every projected Gram matrix positive definite *exactly* by an ``L D L^T``
   factorisation in rational arithmetic (all pivots ``> 0``).

If step 4 passes, ``-vdot - margin`` is, as an exact polynomial identity, a sum of
squares plus multiples of the constraints: the certificate is rigorous for the stated
polynomial data.  The result records the rational level, the interior margin ``t``, the
smallest pivot and eigenvalue of the projected Gram matrices and the size of the
projection's correction.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from fractions import Fraction

import flint
import numpy as np
import scipy.linalg

from analysis.numerics import sos_program as _sos
from analysis.numerics.exact import ROUND_BITS
from analysis.numerics.exact import LyapunovCertificate as LyapunovCertificate
from analysis.numerics.exact import lyapunov_certificate as lyapunov_certificate
from analysis.numerics.exact import positive_definite as _positive_definite
from analysis.numerics.exact import rational as _q
from analysis.numerics.exact import round_dyadic as _round
from analysis.numerics.lazy import lazy_module

cp = lazy_module("cvxpy")
"""cvxpy, imported on first use (reading a cached certificate needs no solver)."""

INTERIOR_TOL = 1e-9
"""A Gram block whose smallest eigenvalue stays below this (relative) at the interior
optimum is kept fixed (exactly PSD by factor rounding) instead of projected."""
T_CAP = 1.0
"""Upper bound of the interior objective ``t`` (the targets are unit-normalised)."""
METHOD = ("exact rational projection onto the coefficient identity + rigorous positive "
          "definiteness (entries rounded to 80 bits, shifted by the rounding bound, "
          "fraction-free L D L^T in integers)")


@dataclass
class Verification:
    """Outcome of :func:`verify` at one level.

    Attributes
    ----------
    rho : float
        The level checked (float value of :attr:`rho_exact`).
    rho_exact : str
        The exact rational level the identity was verified at.
    ok : bool
        The exact identity holds and every Gram matrix is positive definite (exact).
    method : str
    reason : str
        Why not (empty if ``ok``).
    interior_t : float or None
        Smallest ``lambda_min`` the interior re-solve achieved (unit-normalised target).
    min_pivot : float or None
        Smallest ``D`` pivot of the exact ``L D L^T`` over all blocks, relative to the
        block's largest diagonal entry.
    min_eigenvalue : float or None
        Smallest eigenvalue (double) of the projected Gram matrices, relative.
    correction : float or None
        ``max |x_projected - x_rounded|`` relative to ``max |x|``.
    dropped : list of str
        Basis monomials removed (forced kernel) before the interior re-solve.
    n_unknowns, n_equations : int
    seconds : float
    """

    rho: float
    rho_exact: str
    ok: bool
    method: str = METHOD
    reason: str = ""
    interior_t: float | None = None
    min_pivot: float | None = None
    min_eigenvalue: float | None = None
    correction: float | None = None
    dropped: list[str] = field(default_factory=list)
    adjustable: list[str] = field(default_factory=list)
    """Gram blocks projected and checked by exact ``L D L^T``."""
    fixed: list[str] = field(default_factory=list)
    """Gram blocks kept as exact ``R R^T`` (PSD by construction)."""
    zeroed: list[str] = field(default_factory=list)
    """Monomials of fixed blocks set exactly to zero (their entries could not be compensated)."""
    n_unknowns: int = 0
    n_equations: int = 0
    seconds: float = 0.0
    interior_status: str = ""
    """Status of the interior re-solve (the last one)."""
    solver: str = "CLARABEL"
    """The solver of the interior re-solve (never the one that proposed the level)."""
    rejection: str = ""
    """Why a failed check failed, one of :data:`REJECTIONS` (empty if ``ok``)."""
    tries: list[dict] = field(default_factory=list)
    """Every solver setting tried at this level (:func:`analysis.numerics.sos_level.rigorous`)."""
    values: dict[str, list] | None = None
    """On success: every block's value as the exact check took it (doubles, before the
    target's rescaling: Gram matrices as nested lists, free multipliers as lists), which
    :func:`exact_check` with ``gram_override`` turns into the same proof again without a
    solver (:mod:`analysis.numerics.sos_store` keeps them as data)."""


REJECTIONS: tuple[str, ...] = ("infeasible", "solver-failed", "exact-check-failed")
"""Why a level's rigorous check failed: the interior program has no positive semidefinite
point (an accurate optimum ``t < -`` :data:`INFEASIBLE_T`, or the solver reports
infeasibility), the solver returned no usable point (an error, a non-optimal status, or an
inaccurate optimum with ``t < 0``), or it returned one that the exact projection and
``L D L^T`` did not turn into a proof."""
INFEASIBLE_T = 1e-7
"""An interior optimum ``t`` below ``-INFEASIBLE_T`` means no Gram point is PSD: the program
is infeasible at that level (unit-normalised target; Clarabel's accuracy is ~1e-8)."""


def rejection_kind(status: str, t_int: float | None, ok: bool) -> str:
    """The :data:`REJECTIONS` entry of a check (``""`` if it passed)."""
    if ok:
        return ""
    if status.startswith("infeasible"):
        return "infeasible"
    if t_int is None or status not in ("optimal", "optimal_inaccurate"):
        return "solver-failed"
    if t_int < -INFEASIBLE_T:  # an inaccurate optimum proves nothing: solved again
        return "infeasible" if status == "optimal" else "solver-failed"
    return "exact-check-failed"


def _gram_blocks(prog: _sos.CompiledLevel) -> list:
    return [b for b in prog.blocks + prog.L_ones if b.gram and b.size]


def _interior(prog: _sos.CompiledLevel, rho: float, names: set[str],
              solver: str = "CLARABEL", solver_opts: dict | None = None):
    """Maximise ``t`` with ``G >= t I`` for the Gram blocks ``names`` at ``rho`` (with
    ``solver`` and its options); ``(t, status)``."""
    t = cp.Variable(name="t_interior")
    cons = list(prog.cvx.constraints)
    for b in _gram_blocks(prog):
        if b.name in names:
            cons.append(b.var - t * np.eye(b.var.shape[0]) >> 0)
    pr = cp.Problem(cp.Maximize(t), cons + [t <= T_CAP])
    prog.rho.value = float(rho)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pr.solve(solver=solver, **(solver_opts or {}))
        status = str(pr.status)
    except cp.error.SolverError as exc:
        return None, f"solver_error: {exc}"
    return (float(t.value) if t.value is not None else None), status


def _exact_psd(G: np.ndarray, unit: float, keep: list[int] | None = None) -> flint.fmpq_mat:
    """An exactly PSD rational matrix near ``G``: ``R R^T`` with ``R`` the rounded
    ``U sqrt(max(w, 0))`` of the eigendecomposition (PSD by construction), supported on
    the principal submatrix ``keep`` (other rows and columns exactly zero)."""
    n = G.shape[0]
    keep = list(range(n)) if keep is None else list(keep)
    G = 0.5 * (G + G.T)[np.ix_(keep, keep)]
    w, U = np.linalg.eigh(G) if keep else (np.zeros(0), np.zeros((0, 0)))
    Rf = np.zeros((n, len(keep)))
    Rf[keep, :] = U * np.sqrt(np.maximum(w, 0.0))[None, :]
    R = flint.fmpq_mat(n, max(len(keep), 1), [_round(float(v), unit) for v in Rf.ravel()]
                       if keep else [0] * n)
    return R * R.transpose()


def _left_null(prog: _sos.CompiledLevel, cols) -> np.ndarray:
    """Orthonormal basis (double) of the left null space of the adjustable columns."""
    A = np.zeros((len(prog.index), len(cols)))
    for c, (*_, col) in enumerate(cols):
        for r, v in col.items():
            A[r, c] = float(v)
    try:
        U, sv, _ = np.linalg.svd(A, full_matrices=True)
    except np.linalg.LinAlgError:  # gesdd did not converge: the slower, sturdier gesvd
        U, sv, _ = scipy.linalg.svd(A, full_matrices=True, lapack_driver="gesvd")
    tol = max(A.shape) * np.finfo(float).eps * (sv[0] if sv.size else 1.0) * 1e3
    rank = int(np.sum(sv > tol))
    return U[:, rank:]


def _outside_null(prog, b, bcols, null: np.ndarray) -> list[int]:
    """Basis indices of fixed block ``b`` kept: an entry whose coefficient column has a
    component in the left null space of the adjustable columns cannot be compensated, so
    its monomial (the diagonal one, or both) is zeroed."""
    if not null.size:
        return list(range(b.size))
    bad = set()
    flagged = []
    for (i, j), col in bcols:
        v = np.zeros(null.shape[0])
        for r, c in col.items():
            v[r] = float(c)
        if np.abs(null.T @ v).max() > 1e-9 * max(1.0, np.abs(v).max()):
            flagged.append((i, j))
            if i == j:
                bad.add(i)
    for i, j in flagged:
        if i not in bad and j not in bad:
            bad |= {i, j}
    return [i for i in range(b.size) if i not in bad]


def _exact_data(prog: _sos.CompiledLevel) -> dict:
    """Exact rational data of the problem (its ``exact`` field, else its doubles)."""
    P = prog.problem
    ex = P.exact or {}
    return {"vdot": ex.get("vdot", P.vdot), "V": ex.get("V", P.V),
            "inequalities": ex.get("inequalities", P.inequalities),
            "equalities": ex.get("equalities", P.equalities)}


def _block_poly(prog: _sos.CompiledLevel, b) -> dict:
    """Exact multiplier polynomial of block ``b`` (``None`` key value: the ``rho`` term)."""
    ex = _exact_data(prog)
    one = tuple(0 for _ in prog.problem.variables)
    if any(b is lo for lo in prog.L_ones):
        return {one: None} | {m: -Fraction(c) for m, c in ex["V"].items()}
    if b.name == "sigma0" or b.name.startswith("sigma0_"):
        return {one: 1}
    if b.name.startswith("sigma_g"):
        return ex["inequalities"][int(b.name[len("sigma_g"):].split(".")[0])]
    return ex["equalities"][int(b.name[len("mu"):])]


def _columns(prog: _sos.CompiledLevel, b, rho_q: flint.fmpq):
    """Exact coefficient columns of block ``b``: ``[((i, j), {row: coefficient})]``
    (upper triangle for a Gram block, entries for a free one)."""
    out = []
    q = _block_poly(prog, b)
    if b.gram:
        for i in range(b.size):
            for j in range(i, b.size):
                acc: dict[int, flint.fmpq] = {}
                mult = 1 if i == j else 2
                for mq, cq in q.items():
                    e = tuple(x + y + z for x, y, z in zip(b.basis[i], b.basis[j], mq,
                                                           strict=True))
                    r = prog.index[e]
                    acc[r] = acc.get(r, flint.fmpq(0)) + (rho_q if cq is None else _q(cq)) * mult
                out.append(((i, j), {r: c for r, c in acc.items() if c != 0}))
    else:
        for k in range(b.size):
            acc = {}
            for mh, ch in q.items():
                r = prog.index[tuple(x + y for x, y in zip(b.basis[k], mh, strict=True))]
                acc[r] = acc.get(r, flint.fmpq(0)) + _q(ch)
            out.append(((k, None), {r: c for r, c in acc.items() if c != 0}))
    return out


def _target(prog: _sos.CompiledLevel) -> dict[int, flint.fmpq]:
    tq: dict[int, flint.fmpq] = {}
    for poly in (_exact_data(prog)["vdot"], prog.problem.margin):
        for m, c in poly.items():
            r = prog.index[m]
            tq[r] = tq.get(r, flint.fmpq(0)) - _q(c)
    return tq


def exact_check(prog: _sos.CompiledLevel, rho: float | Fraction,
                gram_override: dict[str, np.ndarray] | None = None,
                adjustable: set[str] | None = None) -> Verification:
    """Make the solution held by ``prog`` an exact certificate, or say why not.

    Every Gram block not in ``adjustable`` is replaced by an exactly PSD rational ``R R^T``
    (rounded factor); the adjustable Gram blocks' entries and the free multipliers are
    rounded and projected exactly onto the coefficient identity; every adjustable block is
    then checked positive definite by an exact ``L D L^T``.

    Parameters
    ----------
    prog : CompiledLevel
        Solved at ``rho`` (values for the unit-normalised target, rescaled here).
    rho : float or Fraction
        The level, taken as an exact rational.
    gram_override : dict, optional
        Replace a block's numerical value by name (tests: a perturbed Gram matrix).
    adjustable : set of str, optional
        Names of the projected Gram blocks (default: ``sigma_0`` only).
    """
    t0 = time.perf_counter()
    rho_f = Fraction(rho)
    rho_q = _q(rho_f)
    scale = prog.target_scale
    over = gram_override or {}

    def value(b):
        v = over.get(b.name)
        v = b.var.value if v is None else v
        return None if v is None else np.asarray(v, float) * scale

    def fail(reason, **kw):
        return Verification(float(rho_f), str(rho_f), False, reason=reason,
                            seconds=time.perf_counter() - t0, **kw)

    tq = _target(prog)
    adj = adjustable if adjustable is not None else {prog.blocks[0].name}
    fixed = [b for b in _gram_blocks(prog) if b.name not in adj]
    free = ([b for b in _gram_blocks(prog) if b.name in adj]
            + [b for b in prog.blocks if not b.gram])
    vals = {b.name: value(b) for b in fixed + free}
    if any(v is None for v in vals.values()):
        return fail("no values returned")
    xmax = max(1e-300, max(float(np.max(np.abs(v))) for v in vals.values() if v.size))
    unit = 2.0 ** -ROUND_BITS * xmax
    # the fixed (exactly PSD) blocks' contribution, subtracted from the target
    rhs = dict(tq)
    cols, x0 = [], []
    for b in free:
        for (i, j), col in _columns(prog, b, rho_q):
            cols.append((b, i, j, col))
            v = vals[b.name]
            x0.append(_round(float(v[i, j] if b.gram else v[i]), unit))
    # (only the fixed blocks need the adjustable columns' left null space: a full SVD of the
    # coefficient matrix, the most expensive step of the check, skipped when there are none)
    null = _left_null(prog, cols) if fixed else np.zeros((len(prog.index), 0))
    zeroed = []
    for b in fixed:
        bcols = _columns(prog, b, rho_q)
        keep = _outside_null(prog, b, bcols, null)
        zeroed += [f"{b.name}:{b.basis[i]}" for i in range(b.size) if i not in keep]
        G = _exact_psd(vals[b.name], unit, keep)
        for (i, j), col in bcols:
            gij = G[i, j]
            if gij == 0:
                continue
            for r, c in col.items():
                rhs[r] = rhs.get(r, flint.fmpq(0)) - c * gij
    rows = sorted({r for *_, col in cols for r in col})
    rset = set(rows)
    for r, c in rhs.items():
        if c != 0 and r not in rset:
            return fail("a coefficient of the identity is reached by no adjustable unknown "
                        "(sigma_0 or a free multiplier) and is not matched exactly",
                        n_unknowns=len(cols), n_equations=len(rows))
    ridx = {r: k for k, r in enumerate(rows)}
    m, N = len(rows), len(cols)
    A = flint.fmpq_mat(m, N)
    for c, (*_, col) in enumerate(cols):
        for r, v in col.items():
            A[ridx[r], c] = v
    X = flint.fmpq_mat(N, 1, x0)
    B = flint.fmpq_mat(m, 1, [rhs.get(r, flint.fmpq(0)) for r in rows])
    resid = B - A * X
    # independent rows (pivots of the row-echelon form of A^T) for the normal equations
    R, rank = A.transpose().rref()
    piv, k = [], 0
    for i in range(rank):
        while R[i, k] == 0:
            k += 1
        piv.append(k)
        k += 1
    Ae = flint.fmpq_mat(len(piv), N, [A[p, c] for p in piv for c in range(N)])
    Be = flint.fmpq_mat(len(piv), 1, [resid[p, 0] for p in piv])
    try:
        Y = (Ae * Ae.transpose()).solve(Be)
    except ZeroDivisionError:
        return fail("projection failed: singular normal equations", n_unknowns=N,
                    n_equations=m)
    Xp = X + Ae.transpose() * Y
    if A * Xp != B:
        return fail("the coefficient identity has no exact solution in the adjustable "
                    "unknowns (the dropped rows are not implied)", n_unknowns=N,
                    n_equations=m)
    corr = max((abs(float(Xp[c, 0] - X[c, 0])) for c in range(N)), default=0.0) / xmax
    ok, pmin, emin, reason = True, None, None, ""
    for b in free:
        if not b.gram:
            continue
        n0 = b.size
        G0 = flint.fmpq_mat(n0, n0)
        for c, (bb, i, j, _col) in enumerate(cols):
            if bb is b:
                G0[i, j] = G0[j, i] = Xp[c, 0]
        pos_def, piv0 = _positive_definite(G0)
        w = np.linalg.eigvalsh(np.array([[float(G0[i, j]) for j in range(n0)]
                                         for i in range(n0)]))
        e_rel = float(w[0] / max(1e-300, abs(w[-1])))
        emin = e_rel if emin is None else min(emin, e_rel)
        pmin = float(piv0) if pmin is None else min(pmin, float(piv0))
        if not pos_def and ok:
            ok = False
            reason = (f"{b.name} is not positive definite after the exact projection (a pivot "
                      f"of its exact LDL^T is {float(piv0):.3g} of the largest diagonal entry)")
    return Verification(float(rho_f), str(rho_f), ok, reason=reason, min_pivot=pmin,
                        min_eigenvalue=emin, correction=corr, n_unknowns=N, n_equations=m,
                        seconds=time.perf_counter() - t0,
                        adjustable=sorted(b.name for b in free if b.gram),
                        fixed=sorted(b.name for b in fixed), zeroed=zeroed)


def verify(problem: _sos.LevelProblem, rho: float, digits: int = 6, solver: str = "CLARABEL",
           solver_opts: dict | None = None) -> Verification:
    """Rigorous check that ``problem`` is certified at level ``rho`` (see module docstring).

    Parameters
    ----------
    problem : LevelProblem
    rho : float
        The level (rounded down to a short rational with ``digits`` significant digits,
        so the verified level is never above ``rho``).
    solver, solver_opts : str, dict
        The cvxpy solver of the interior re-solve and its options (the exact steps do not
        depend on them).

    Returns
    -------
    Verification
    """
    t0 = time.perf_counter()
    if not (np.isfinite(rho) and rho > 0):
        return Verification(float(rho), str(rho), False, reason="level is not positive")
    ex = int(np.floor(np.log10(rho))) - digits + 1
    rho_f = (Fraction(int(np.floor(rho / 10.0**ex))) * Fraction(10) ** ex if ex < 0
             else Fraction(int(np.floor(rho / 10.0**ex)) * 10**ex))
    prog = _sos.CompiledLevel(problem)
    adj = {b.name for b in _gram_blocks(prog)}
    for _ in range(len(adj)):
        t_int, status = _interior(prog, float(rho_f), adj, solver, solver_opts)
        if t_int is None or status not in ("optimal", "optimal_inaccurate") or \
                t_int > INTERIOR_TOL or (t_int < -INFEASIBLE_T and status == "optimal"):
            break  # (t < 0: no PSD point at all, fixing blocks cannot help)
        # blocks the solver cannot lift off the boundary stay fixed (exact R R^T rounding)
        low = set()
        for b in _gram_blocks(prog):
            if b.name in adj:
                w = np.linalg.eigvalsh(0.5 * (b.var.value + b.var.value.T))
                if w[0] <= INTERIOR_TOL * max(1.0, float(w[-1])):
                    low.add(b.name)
        if not low or low >= adj:
            break
        adj -= low
    dropped = sorted(f"{blk}:{mon}" for blk, mon in prog.removed)
    if t_int is None or status not in ("optimal", "optimal_inaccurate"):
        return Verification(float(rho_f), str(rho_f), False,
                            reason=f"interior re-solve returned {status}", dropped=dropped,
                            seconds=time.perf_counter() - t0, interior_status=status,
                            solver=solver, rejection=rejection_kind(status, t_int, False))
    if t_int < -INFEASIBLE_T and status == "optimal":
        return Verification(float(rho_f), str(rho_f), False, interior_t=t_int,
                            reason=f"the interior re-solve has no PSD point (t = {t_int:.3g})",
                            dropped=dropped, seconds=time.perf_counter() - t0,
                            interior_status=status, solver=solver, rejection="infeasible")
    res = exact_check(prog, rho_f, adjustable=adj)
    if res.ok:
        res.values = {b.name: np.asarray(b.var.value, float).tolist()
                      for b in prog.blocks + prog.L_ones if b.size and b.var.value is not None}
    res.interior_t = t_int
    res.dropped = dropped
    res.seconds = time.perf_counter() - t0
    res.interior_status, res.solver = status, solver
    res.rejection = rejection_kind(status, t_int, res.ok)
    if not res.ok and t_int <= INTERIOR_TOL:
        res.reason += (f"; the interior re-solve found no strictly feasible point for "
                       f"{sorted(adj)} (t = {t_int:.3g})")
    return res

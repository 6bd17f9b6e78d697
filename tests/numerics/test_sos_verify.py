"""Rigorous SOS verification (exact rational arithmetic): known answers and mutations."""

from __future__ import annotations

from fractions import Fraction

import flint
import numpy as np
import pytest
from sos_problems import cubic as _cubic
from sos_problems import planar as _planar

from analysis.numerics import sos, sos_verify
from analysis.numerics.exact import positive_definite


def test_rigorous_check_accepts_below_and_rejects_above_the_true_level():
    for prob in (_cubic(), _planar()):
        ok = sos_verify.verify(prob, 0.9)
        assert ok.ok and ok.reason == ""
        assert Fraction(ok.rho_exact) <= Fraction(9, 10) and ok.min_pivot > 0
        assert ok.correction < 1e-9 and ok.min_eigenvalue > 0
        for rho in (1.01, 1.5):  # a level above the true one
            bad = sos_verify.verify(prob, rho)
            assert not bad.ok and bad.reason


def test_rigorous_check_rejects_a_perturbed_gram_matrix():
    prob = _planar()
    prog = sos.CompiledLevel(prob)
    names = {b.name for b in sos_verify._gram_blocks(prog)}
    t, status = sos_verify._interior(prog, 0.9, names)
    assert status == "optimal" and t > 0
    rho = Fraction(9, 10)
    assert sos_verify.exact_check(prog, rho, adjustable=names).ok
    s0 = prog.blocks[0]
    n = s0.size
    # a perturbation of sigma_0 that leaves every coefficient of the identity unchanged (in
    # the null space of its coefficient map), large enough to make it indefinite: the exact
    # projection keeps it, and the exact LDL^T must reject it
    cols = sos_verify._columns(prog, s0, sos_verify._q(rho))
    A = np.zeros((len(prog.index), len(cols)))
    for c, (_ij, col) in enumerate(cols):
        for r, v in col.items():
            A[r, c] = float(v)
    _, sv, Vt = np.linalg.svd(A)
    null = Vt[int(np.sum(sv > 1e-10)):]
    assert null.shape[0] > 0
    d = null[0]
    E = np.zeros((n, n))
    for c, ((i, j), _col) in enumerate(cols):
        E[i, j] = E[j, i] = d[c]
    G = s0.var.value
    w, U = np.linalg.eigh(E)
    scale = 2 * np.linalg.eigvalsh(G)[-1] / max(abs(w[0]), abs(w[-1]))
    bad = sos_verify.exact_check(prog, rho, adjustable=names,
                                 gram_override={"sigma0": G + scale * E})
    assert not bad.ok and "not positive definite" in bad.reason and bad.min_pivot < 0


def test_max_level_certifies_by_the_rigorous_check_and_says_why_not():
    cert = sos.max_level(_planar(), rho_cap=4.0, rel_tol=1e-3, cross_check=False)
    assert cert.certified and cert.verification.ok
    assert 0.95 < cert.rho <= 1.0 and cert.rho <= cert.rho_numerical
    assert cert.reason == "" and cert.cross is None
    # a cap below any level that can be certified strictly: the margin is too large
    none = sos.max_level(_cubic(margin=5.0), rho_cap=1.0, rel_tol=1e-2, cross_check=False)
    assert not none.certified and none.rho == 0.0 and none.reason


def test_lyapunov_certificate_known_answers():
    stable = sos_verify.lyapunov_certificate(np.array([[0.0, 1.0], [-2.0, -0.1]]))
    assert stable.ok and stable.min_pivot_P > 0 and stable.min_pivot_Q > 0
    for A in (np.array([[0.0, 1.0], [-2.0, 0.1]]), np.array([[0.0, 1.0], [-2.0, 0.0]]),
              np.array([[1e-6, 0.0], [0.0, -1.0]])):
        assert not sos_verify.lyapunov_certificate(A).ok


def test_positive_definite_known_answers():
    def hilbert(n):
        return flint.fmpq_mat(n, n, [flint.fmpq(1, i + j + 1) for i in range(n)
                                     for j in range(n)])

    # Hilbert matrices are positive definite; lambda_min(H_12) ~ 1e-16 is above the
    # 80-bit rounding shift, lambda_min(H_20) ~ 1e-28 below it (not provable at 80 bits)
    assert positive_definite(hilbert(12))[0]
    assert not positive_definite(hilbert(20))[0]
    assert positive_definite(hilbert(20), bits=200)[0]
    # singular and indefinite matrices are rejected
    sing = flint.fmpq_mat(3, 3, [1, 1, 0, 1, 1, 0, 0, 0, 1])
    indef = flint.fmpq_mat(2, 2, [1, 2, 2, 1])
    assert not positive_definite(sing)[0] and not positive_definite(indef)[0]
    # huge denominators (as after an exact projection) are fine
    off = flint.fmpq(1, 3**80)
    big = flint.fmpq_mat(2, 2, [flint.fmpq(10**60 + 1, 10**60), off, off, 1])
    ok, piv = positive_definite(big)
    assert ok and 0.99 < float(piv) <= 1.0


def test_symmetry_blocks_give_the_same_rigorous_level():
    # the planar problem is invariant under (x, y) -> -(x, y): sigma_0 split into the even
    # and odd monomials is a restriction without loss
    full = _planar()
    blocks = [[m for m in sos.monomial_basis(2, 2, 1) if sum(m) % 2 == k] for k in (0, 1)]
    split = sos.LevelProblem(full.variables, full.vdot, full.V, full.margin, degree=2,
                             basis0_blocks=blocks)
    a = sos.max_level(full, 2.0, rel_tol=0.02, cross_check=False)
    b = sos.max_level(split, 2.0, rel_tol=0.02, cross_check=False)
    assert a.certified and b.certified
    assert set(b.gram_sizes) >= {"sigma0", "sigma0_1"}
    assert b.rho == pytest.approx(a.rho, rel=0.05) and 0.9 < b.rho < 1.0

"""Known answers for numerics otherwise checked only against themselves:
:func:`analysis.numerics.monodromy.fd_monodromy` (a closed-form monodromy),
:func:`analysis.numerics.signcheck.decompose` and :func:`~analysis.numerics.signcheck.sign_map`
(quantities whose terms and signs are known in closed form)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from analysis.numerics.flow import Flow
from analysis.numerics.monodromy import fd_monodromy
from analysis.numerics.signcheck import decompose, sign_map


# ------------------------------------------------------------------ fd_monodromy
def _rotation_with_growth(a: float) -> ca.Function:
    """x' = a x - y, y' = x + a y: Phi(T) = e^(a T) [[cos T, -sin T], [sin T, cos T]]."""
    x = ca.SX.sym("x", 2)
    return ca.Function("spiral", [x], [ca.vertcat(a * x[0] - x[1], x[0] + a * x[1])])


def _harmonic() -> ca.Function:
    """theta'' = -theta (harmonic): Phi(T) = [[cos T, sin T], [-sin T, cos T]]."""
    x = ca.SX.sym("x", 2)
    return ca.Function("harmonic", [x], [ca.vertcat(x[1], -x[0])])


@pytest.mark.parametrize("a,T,x0", [(0.0, 2 * math.pi, [1.0, 0.0]), (-0.3, 1.7, [0.4, -2.0]),
                                    (0.2, math.pi, [3.0, 1.0])])
def test_fd_monodromy_of_a_linear_spiral_is_the_closed_form(a, T, x0):
    flow = Flow(_rotation_with_growth(a), rtol=1e-12, atol=1e-12, name="spiral")
    got = fd_monodromy(flow, x0, T)
    c, s = math.cos(T), math.sin(T)
    exact = math.exp(a * T) * np.array([[c, -s], [s, c]])
    assert np.max(np.abs(got - exact)) < 1e-7, (got, exact)


def test_fd_monodromy_over_a_quarter_period_of_the_harmonic_oscillator():
    flow = Flow(_harmonic(), rtol=1e-12, atol=1e-12, name="harmonic")
    got = fd_monodromy(flow, [0.5, 0.5], math.pi / 2)
    assert np.max(np.abs(got - np.array([[0.0, 1.0], [-1.0, 0.0]]))) < 1e-7


# ------------------------------------------------------------------ decompose
def _terms():
    x = ca.SX.sym("x", 2)
    a = ca.Function("a", [x], [x[0] ** 2])        # >= 0
    b = ca.Function("b", [x], [-3 * x[1] ** 2])   # <= 0
    c = ca.Function("c", [x], [x[0] * x[1]])      # sign of x0 x1
    return {"x0^2": a, "-3 x1^2": b, "x0 x1": c}


def test_decompose_known_terms_and_the_ones_that_push_towards_a_violation():
    pt = np.array([2.0, 1.0])   # terms 4, -3, 2; q = 3
    vals, pos = decompose(3.0, pt, _terms(), "<=0")
    assert vals == {"x0^2": 4.0, "-3 x1^2": -3.0, "x0 x1": 2.0}
    assert pos == ["x0^2", "x0 x1"]  # positive terms push q > 0, largest first
    vals, pos = decompose(3.0, pt, _terms(), ">=0")
    assert pos == ["-3 x1^2"]
    # a quantity the terms do not explain: the remainder is named, and the values sum to q
    vals, pos = decompose(10.0, pt, _terms(), "<=0")
    assert vals["unexplained remainder"] == pytest.approx(7.0, abs=1e-12)
    assert sum(vals.values()) == pytest.approx(10.0, abs=1e-12)
    assert pos == ["unexplained remainder", "x0^2", "x0 x1"]
    assert decompose(1.0, pt, None) == ({}, [])


# ------------------------------------------------------------------ sign_map
def test_sign_map_of_a_quantity_with_a_known_sign_pattern():
    """q = x2 - x0^2 on the slice (x0, x2) through (., 5, .): positive above the parabola
    x2 = x0^2, zero on it, negative below; each node's value is c - a^2 of its axes."""
    x = ca.SX.sym("x", 3)
    q = ca.Function("q", [x], [x[2] - x[0] ** 2 + 0 * x[1]])
    m = sign_map(q, np.array([0.3, 5.0, -0.7]), ("a", "b", "c"), 0, 2, -1.0, 1.0, -1.0, 1.0, n=5)
    assert (m["x_name"], m["y_name"]) == ("a", "c")
    assert np.allclose(m["x"], [-1.0, -0.5, 0.0, 0.5, 1.0]) and np.allclose(m["y"], m["x"])
    V = np.asarray(m["values"])
    a, c = np.meshgrid(m["x"], m["y"])  # rows: c (the y axis), columns: a
    assert V.shape == (5, 5) and np.allclose(V, c - a**2)
    assert np.array_equal(np.sign(V), [[-1, -1, -1, -1, -1],
                                       [-1, -1, -1, -1, -1],
                                       [-1, -1, 0, -1, -1],
                                       [-1, 1, 1, 1, -1],
                                       [0, 1, 1, 1, 0]])
    assert m["center"] == {"a": 0.3, "b": 5.0, "c": -0.7}
    # the slice keeps the other coordinate: a quantity of x1 alone is 5 everywhere
    m1 = sign_map(ca.Function("q1", [x], [x[1]]), np.array([0.3, 5.0, -0.7]), ("a", "b", "c"),
                  0, 2, -1.0, 1.0, -2.0, 2.0, n=3)
    assert np.all(np.asarray(m1["values"]) == 5.0)

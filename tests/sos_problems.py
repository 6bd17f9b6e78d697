"""Small SOS level problems with known answers, shared by the tests of the SOS numerics.

* :func:`cubic` -- ``xdot = -x + x^3``, ``V = x^2``: ``Vdot = -2 x^2 (1 - x^2) < 0`` for
  ``0 < x^2 < 1``, true level 1;
* :func:`planar` -- ``xdot = -x + a x^3``, ``ydot = -y``, ``V = x^2 + y^2``: ``Vdot = -2 x^2
  (1 - a x^2) - 2 y^2``; the set ``{V <= rho}`` contains ``(sqrt(rho), 0)``, where ``Vdot >=
  0`` once ``rho >= 1/a``: true level ``1/a``.
"""

from __future__ import annotations

import sympy as sp

from analysis.numerics import sos


def cubic(margin: float = 1e-7) -> sos.LevelProblem:
    x = sp.symbols("x")
    f = [sos.from_sympy(-x + x**3, [x])]
    V = sos.from_sympy(x**2, [x])
    return sos.LevelProblem(("x",), sos.lie_derivative(V, f), V, {(2,): margin}, degree=2)


def planar(margin: float = 1e-7, a: float = 1, description: str = "") -> sos.LevelProblem:
    x, y = sp.symbols("x y")
    X = [x, y]
    f = [sos.from_sympy(-x + a * x**3, X), sos.from_sympy(-y, X)]
    V = sos.from_sympy(x**2 + y**2, X)
    return sos.LevelProblem(("x", "y"), sos.lie_derivative(V, f), V,
                            {(2, 0): margin, (0, 2): margin}, degree=2,
                            description=description)

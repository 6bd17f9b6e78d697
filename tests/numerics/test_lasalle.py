"""Known-answer tests of the generic LaSalle machinery (analysis.numerics.lasalle)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from analysis.numerics import lasalle, signcheck
from analysis.numerics.signcheck import Box


def pendulum(c: float) -> tuple[ca.Function, ca.Function]:
    """theta'' = -sin(theta) - c theta'; V = energy (zero at the bottom)."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(x[1], -ca.sin(x[0]) - c * x[1])])
    V = ca.Function("V", [x], [0.5 * x[1] ** 2 + 1 - ca.cos(x[0])])
    return f, V


PBOX = Box(("theta", "omega"), np.array([-np.pi, -3.0]), np.array([np.pi, 3.0]))


def test_damped_pendulum_lasalle_gives_the_equilibria():
    f, V = pendulum(0.5)
    vdot = signcheck.lie_derivative(V, f)
    r = lasalle.largest_invariant_subset(f, vdot, PBOX, n_seeds=32, n_starts=16, seed=2,
                                         band=1e-6, t_max=5.0, periodic=("theta",))
    thetas = sorted(abs(e["theta"]) for e in r.equilibria)
    assert r.n_equilibria == 2  # theta = 0 and theta = pi (= -pi), omega = 0
    assert thetas == pytest.approx([0.0, np.pi], abs=1e-8)
    assert all(abs(e["omega"]) < 1e-9 and e["in_set"] for e in r.equilibria)
    assert r.n_left > 0 and r.only_equilibria
    assert r.fraction_left == 1.0


def test_lasalle_detects_nontrivial_invariant_set():
    # Vdot = -r^2 (r^2 - 1)^2: the unit circle is invariant and is not an equilibrium
    x = ca.SX.sym("x", 2)
    r2 = x[0] ** 2 + x[1] ** 2
    f = ca.Function("f", [x], [ca.vertcat(-x[1] - x[0] * (r2 - 1), x[0] - x[1] * (r2 - 1))])
    V = ca.Function("V", [x], [0.25 * (r2 - 1) ** 2])
    vdot = signcheck.lie_derivative(V, f)
    box = Box(("x", "y"), np.array([-2.0, -2.0]), np.array([2.0, 2.0]))
    chk = signcheck.sign_check(vdot, box, n_samples=1 << 12, seed=1, tolerance=1e-12)
    assert chk.holds
    set_fun = ca.Function("s", [x], [r2 - 1])  # the circle factor of {Vdot = 0}
    r = lasalle.largest_invariant_subset(f, set_fun, box, n_seeds=16, n_starts=8, seed=4,
                                         band=1e-6, t_max=3.0)
    assert r.n_stayed > 0 and not r.only_equilibria
    assert r.n_equilibria == 1  # the origin
    # what stayed is the invariant circle: every such start lies on r = 1 (|r^2 - 1| < band)
    # and no start on the circle left it
    radii = [np.hypot(p["x"], p["y"]) for p in r.stayed]
    assert len(radii) == min(r.n_stayed, 10)
    assert max(abs(rad - 1.0) for rad in radii) < 1e-6 and r.n_left == 0


def test_undecided_run_is_not_only_equilibria():
    # every start is an equilibrium (f = 0): nothing left or stayed, so nothing is concluded
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(0 * x[0], 0 * x[1])])
    s = ca.Function("s", [x], [x[0]])
    r = lasalle.largest_invariant_subset(f, s, PBOX, n_seeds=0, n_starts=4, seed=1,
                                         band=1e-6, t_max=1.0)
    assert r.n_on_set > 0 and not r.decided and not r.only_equilibria
    assert r.largest_invariant.startswith("undecided")


def test_equilibria_on_a_continuum_are_reported_as_classes():
    """Points on a continuum (any x) at theta = 0 or pi: two classes, x free, whatever the
    number of points the seeds landed on; -pi and pi are one value."""
    from analysis.numerics.lasalle import equilibrium_classes

    pts = [{"x": 0.37 * k, "theta": (np.pi, -np.pi + 1e-9, 0.0)[k % 3], "v": 0.0}
           for k in range(9)]
    classes, free = equilibrium_classes(pts, ("x", "theta", "v"), periodic=("theta",))
    assert free == ["x"]
    assert classes == [{"theta": 0.0, "v": 0.0}, {"theta": round(np.pi, 4), "v": 0.0}]
    same, _ = equilibrium_classes(pts[:7], ("x", "theta", "v"), periodic=("theta",))
    assert same == classes  # fewer points found: the same classes
    # two values of x are two classes of their own: x is not free
    few, free_few = equilibrium_classes(pts[:2], ("x", "theta", "v"), periodic=("theta",))
    assert free_few == [] and len(few) == 2

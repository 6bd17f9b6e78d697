"""High-precision re-evaluation: known answers, and a sign that doubles get wrong."""

from __future__ import annotations

import math

import pytest
import sympy as sp

from analysis.numerics.highprec import reevaluate

x, y = sp.symbols("x y")


def test_known_value_to_50_digits():
    r = reevaluate(sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1 + x, {x: 0.5})
    assert r.value.startswith("0.5") and r.sign == 1 and r.digits == 50
    r = reevaluate(sp.exp(x), {x: 1.0})
    assert r.value.startswith("2.7182818284590452353602874713526624977572470937")


def test_cancellation_that_doubles_get_wrong():
    # (1 + x)^2 - 1 - 2x = x^2: sympy keeps the power unexpanded, so the default path
    # evaluates the cancelling form in doubles (1 + 2x + x^2 rounds to 1 + 2x) and then in
    # 50 digits (every float read as the exact binary number it is)
    expr = (1 + x) ** 2 - 1 - 2 * x
    assert expr != x**2 and expr.is_Add  # nothing folded before evaluation
    r = reevaluate(expr, {x: 1e-8})
    assert r.double == pytest.approx(-1.1102230246251565e-16, rel=1e-12)  # the wrong sign
    assert r.sign == 1 and r.value.startswith("1.00000000000000004")  # x^2 of the binary 1e-8
    assert r.violates(">=0") is False and r.violates("<=0") and r.relative_difference > 1
    # an exact zero that doubles report as positive: no violation of "<= 0" survives
    zero = (1 + x) ** 2 - 1 - 2 * x - x**2
    r0 = reevaluate(zero, {x: 1e-9})
    assert r0.double > 0 and r0.sign == 0 and r0.value == "0.0" and not r0.violates("<=0")


def test_bad_input():
    with pytest.raises(ValueError, match="point: no value"):
        reevaluate(x + y, {x: 1.0})
    with pytest.raises(ValueError, match="digits"):
        reevaluate(x, {x: 1.0}, digits=5)
    with pytest.raises(ValueError, match="sense"):
        reevaluate(x, {x: math.pi}).violates("<0")

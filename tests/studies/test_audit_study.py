"""The equation-audit study: exact normal forms, dimensions, comparisons of the derivation."""

from __future__ import annotations

import dataclasses

import pytest
import sympy as sp

from analysis.config.sections.audit import AuditSettings
from analysis.studies import audit
from analysis.studies import equation_compare as ec
from models import printed
from models import symbols as s
from models.printed import PrintedEquation


@pytest.fixture(scope="module")
def pt():
    return ec.sample_points(30, seed=5)


def _self_equation(eq: PrintedEquation) -> PrintedEquation:
    expr = ec.derived_counterpart(eq.key).expr
    return dataclasses.replace(eq, expr=expr, corrections=())


@pytest.mark.parametrize("key", [e.key for e in printed.ALL])
def test_derived_equations_compare_identical_to_themselves(key, pt):
    a = audit.audit_equation(_self_equation(printed.BY_KEY[key]), pt=pt)
    assert a.comparison.zero, key
    assert a.numeric_agreement and a.comparison.max_rel_residual < 1e-9
    assert a.effect == {}  # nothing to explain when identical
    assert a.n_samples == 30
    assert a.witness_residual is None


@pytest.mark.parametrize("key", ["2", "4", "12", "16", "19", "lambda", "input_map"])
def test_witness_residual_is_the_printed_minus_derived_difference_in_50_digits(key, pt):
    a = audit.audit_equation(printed.BY_KEY[key], pt=pt)
    w = a.witness_residual
    assert w is not None and w.value.digits == 50 and w.value.sign != 0
    assert w.value.relative_difference < 1e-10  # the double agrees with 50 digits here
    if key in ("2", "4"):  # up to a constant: the witness minus its partner state
        assert "_ref" in w.expression


def test_canonical_form_is_an_exact_zero_test():
    th = s.theta
    assert ec.is_zero(sp.sin(th) ** 2 + sp.cos(th) ** 2 - 1)
    assert ec.is_zero(sp.sin(2 * th) - 2 * sp.sin(th) * sp.cos(th))
    assert ec.is_zero(sp.cos(th) ** 4 - (1 - sp.sin(th) ** 2) ** 2)
    assert not ec.is_zero(sp.sin(th) ** 2 + sp.cos(th) ** 2)
    assert not ec.is_zero(sp.cos(th) ** 3 - sp.cos(th))


def test_dimensions():
    assert ec.dimension(s.m * s.l * s.thetad**2) == (1, 1, -2)
    assert ec.dimension(s.J * s.psidd) == (1, 2, -2)
    assert ec.dimension(sp.sin(s.l)) is None
    chk = ec.dimension_check(s.M * s.xdd + s.m * s.l**2 * s.thetad**2)
    assert not chk["consistent"]


def test_run_audit_subset_and_unknown_key():
    st = audit.run_audit(AuditSettings(n_samples=20), keys=("19", "22"))
    assert [a.equation.key for a in st.equations] == ["19", "22"]
    assert st.eq22 is not None and not st.eq22.zero
    assert st.sign_convention is None and st.reduction is None and st.energy is None
    with pytest.raises(ValueError, match="99"):
        audit.run_audit(AuditSettings(n_samples=20), keys=("99",))


def test_sign_convention_errors_cancel():
    r = audit.potential_sign_convention()
    assert r.errors_cancel and r.holds and r.potential_sign_of_13 == -1
    assert ec.is_constant(r.with_printed_sign) and not ec.is_constant(r.with_physical_sign)
    assert r.consistent_with_20 and r.minus_20 == 0 and r.high_precision is None


def test_the_bob_height_is_judged_through_the_potential_13_builds_on_it(pt):
    a = audit.audit_equation(printed.EQ4, pt=pt)
    assert a.effect["potential_sign_of_(13)"] == -1
    assert a.effect["potential_energy_unchanged"] and a.effect["changes_motion"] is False
    assert audit.paper_potential_sign(s.l * sp.cos(s.theta)) == 1  # the z-up height
    assert audit.paper_potential_sign(2 * s.l * sp.cos(s.theta)) is None


def test_eq22_difference_vanishes_at_the_paper_parameters(pt):
    r = audit.eq22_from_16_17(pt)
    assert not r.zero and r.zero_at_paper_parameters
    assert r.high_precision is not None and r.high_precision.sign != 0


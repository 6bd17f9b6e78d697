"""Section 2's statements about the model, held against the derivation.

Three computations on :data:`models.printed.SECTION2` and :mod:`models.derivation`:

* :func:`total_mass_check` -- "M is the total mass of the WMR": the derived reduced model's
  ``M`` (:func:`models.derivation.wheel_to_reduced_map`) against ``m_c + 2 m_w``;
* :func:`dimensions_check` -- the configuration space, the state vector, the 3 x 6
  constraint matrix and the reduced manifold against the derived model's coordinates and
  constraint matrix;
* :func:`lagrange_dalembert_check` -- the printed Lagrange-d'Alembert form: with the
  constraints solved as ``s' = -A(r, s) r'``, the printed equations are
  ``P (eom - Q) = 0`` with ``P = [sign * (-A)^T-part | I]``; they are the equations of
  motion exactly when ``P`` eliminates every constraint force (``P A*^T = 0``), has full
  rank, and the inputs enter only through ``r``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from models import derivation as dv
from models import printed as pr
from models import symbols as s


@dataclass(frozen=True)
class TotalMassCheck:
    """Derived ``M`` against the printed reading ``m_c + 2 m_w``.

    Attributes
    ----------
    derived, printed, difference : str
        The expressions (``difference = derived - printed``, simplified).
    equal : bool
        The difference is exactly 0.
    value : float
        The difference at ``params`` (the wheel parameters the check was evaluated at).
    params : dict
    printed_value : float
        The printed total mass at ``params``.
    """

    derived: str
    printed: str
    difference: str
    equal: bool
    value: float
    params: dict[str, float]
    printed_value: float


EXAMPLE_WHEELS: dict[str, float] = {"m_c": 0.8, "m_w": 0.1, "J_w1": 5e-4, "J_w2": 2.5e-4,
                                    "J_c": 5e-3, "d": 0.15, "R": 0.05, "l": 1.0, "m_p": 0.1,
                                    "g": 9.81}
"""A wheel-level robot (chassis plus wheels 1 kg, as the paper's M) at which the mass
difference is evaluated."""


def total_mass_check(printed: sp.Expr | None = None,
                     params: dict[str, float] | None = None) -> TotalMassCheck:
    """``M`` of the derived reduced model minus the printed total mass (``printed``: the
    printed reading, default :data:`models.printed.SECTION2`)."""
    M_expr, _ = dv.wheel_to_reduced_map()
    printed = pr.SECTION2.M_definition if printed is None else printed
    diff = sp.simplify(M_expr - printed)
    p = dict(EXAMPLE_WHEELS if params is None else params)
    syms = {q.name: q for q in s.WHEEL_PARAMS}
    at = {syms[k]: v for k, v in p.items() if k in syms}
    return TotalMassCheck(sp.sstr(M_expr), sp.sstr(printed), sp.sstr(diff), diff == 0,
                          float(diff.subs(at)), p, float(printed.subs(at)))


@dataclass(frozen=True)
class DimensionsCheck:
    """Printed dimensions against the derived model's.

    Attributes
    ----------
    items : dict
        Name -> ``{"printed": ..., "derived": ..., "agree": bool}``.
    """

    items: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def agree(self) -> bool:
        return all(v["agree"] for v in self.items.values())


def _dim(factors: tuple[str, ...]) -> int:
    return sum(pr.MANIFOLD_DIMENSIONS[f] for f in factors)


def dimensions_check(statement: pr.PrintedSection2 | None = None) -> DimensionsCheck:
    """Each printed dimension against the derivation (``statement``: default
    :data:`models.printed.SECTION2`)."""
    st = pr.SECTION2 if statement is None else statement
    full, red = dv.full_model(), dv.reduced_model()
    A = full.A
    rank = A.rank(simplify=True)
    derived_state = tuple(q.name for q in (*full.q, *full.qd))

    def item(printed, derived) -> dict[str, Any]:
        return {"printed": printed, "derived": derived, "agree": printed == derived}

    return DimensionsCheck({
        "configuration_space_dimension": item(_dim(st.configuration_space), len(full.q)),
        "state_vector": item(list(st.state_vector), list(derived_state)),
        "constraint_matrix_shape": item(list(st.constraint_matrix_shape), list(A.shape)),
        "independent_constraints": item(st.constraint_matrix_shape[0], int(rank)),
        "q_shape": item(list(st.q_shape), [len(full.q), 1]),
        "reduced_configuration_dimension": item(_dim(st.reduced_configuration_space),
                                                len(red.q)),
    })


@dataclass(frozen=True)
class LagrangeDAlembertCheck:
    """The printed Lagrange-d'Alembert form against the constrained equations of motion.

    Attributes
    ----------
    sign : int
        The printed sign of the right side.
    eliminates_constraint_forces : bool
        ``P A*^T = 0`` exactly (the printed combination of the equations is free of the
        multipliers, as the equations of motion on the constraint manifold are).
    residual : list of str
        The entries of ``P A*^T`` (simplified).
    rank : int
        Rank of ``P`` (3: as many equations as the reduced coordinates ``r``).
    forces_only_in_r : bool
        The generalised forces vanish on ``s``.
    A : list of list of str
        The printed form's ``A(r, s)`` (from the derived constraints).
    """

    sign: int
    eliminates_constraint_forces: bool
    residual: list[str]
    rank: int
    forces_only_in_r: bool
    A: list[list[str]]

    @property
    def holds(self) -> bool:
        return self.eliminates_constraint_forces and self.rank == 3 and self.forces_only_in_r


def lagrange_dalembert_check(sign: int | None = None) -> LagrangeDAlembertCheck:
    """Build the printed form from the derived constraints and test it exactly (``sign``:
    the sign of its right side, default the printed one)."""
    st = pr.SECTION2
    sign = st.lda_sign if sign is None else sign
    full = dv.full_model()
    names = [q.name for q in full.q]
    ir = [names.index(n) for n in st.lda_r]
    is_ = [names.index(n) for n in st.lda_s]
    Astar = full.A
    # the constraints A*_s s' + A*_r r' = 0 solved as s' + A r' = 0
    A = sp.simplify(Astar[:, is_].inv() * Astar[:, ir])
    P = sp.zeros(len(ir), len(names))
    for i, col in enumerate(ir):
        P[i, col] = 1
    for a, col in enumerate(is_):
        for i in range(len(ir)):
            P[i, col] = -sign * A[a, i]
    res = (P * Astar.T).applyfunc(lambda e: sp.simplify(sp.expand(e)))
    return LagrangeDAlembertCheck(
        sign=sign, eliminates_constraint_forces=res == sp.zeros(*res.shape),
        residual=[sp.sstr(e) for e in res], rank=int(P.rank()),
        forces_only_in_r=all(full.Q[j] == 0 for j in is_),
        A=[[sp.sstr(A[a, i]) for i in range(len(ir))] for a in range(len(is_))])

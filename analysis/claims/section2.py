"""Claims of Section 2's statements (``audit.M_total_mass``, ``audit.dimensions``,
``audit.lagrange_dalembert``), part of the ``audit`` section.

Each ``decide_*`` turns a check of :mod:`analysis.studies.section2` into a
:class:`~analysis.claims.registry.ClaimResult`; :mod:`analysis.claims.audit` registers them
with the audit's other claims and lists them in the audit's order.  The words of every
summary come from the reason templates :data:`REASONS`.
"""

from __future__ import annotations

from typing import Any

from analysis.claims.registry import ClaimResult, record
from analysis.config import Config, reproduce_command
from analysis.studies.section2 import (
    DimensionsCheck,
    LagrangeDAlembertCheck,
    TotalMassCheck,
    dimensions_check,
    lagrange_dalembert_check,
    total_mass_check,
)

REASONS: dict[str, str] = {
    "mass.holds": "the derived M is {derived}: the total mass of chassis and wheels",
    "mass.fails": "the derived reduced model's M is {derived}, not the total mass {printed}: it "
                  "adds {difference} (the wheels' spin inertia reflected to the base; "
                  "{value:.4g} kg for the example wheels, {percent:.3g} % of the total mass "
                  "{total:.4g} kg)",
    "dimensions.holds": "every dimension agrees ({items})",
    "dimension": "{name}: printed {printed}, derived {derived}",
    "lda.holds": "with A(r, s) = {A} from (9)-(11), the printed combination (d/dt dL/dr' - "
                 "dL/dr - f) - A^T (d/dt dL/ds' - dL/ds) annihilates every constraint force "
                 "exactly (P A*^T = 0, rank {rank}) and the torques act only on r: it is the "
                 "projected equations of motion",
    "lda.fails": "the printed form does not eliminate the constraint forces: P A*^T = "
                 "{residual} (rank {rank}, forces only in r: {forces_only_in_r})",
}
"""Reason code -> the template of a Section 2 claim's summary or of one of its parts."""


def _say(code: str, **values: Any) -> str:
    """The words of :data:`REASONS` for ``code`` with ``values``."""
    return REASONS[code].format(**values)


def _reproduce(config: Config) -> str:
    return reproduce_command("audit", config, "--json")


# ------------------------------------------------------------------ Section 2 statements
TOTAL_MASS = ("audit.M_total_mass", ("16", "17"),
              "M is the total mass of the WMR (Sec. 2): the M of (16)-(19) is m_c + 2 m_w")
DIMENSIONS = ("audit.dimensions", ("14",),
              "The configuration space is SE(2) x S^1 x S^1 x S^1 with the 12-entry state "
              "vector [x, y, psi, phi_r, phi_l, theta, and their rates]; A*(q) of (14) is a "
              "3 x 6 matrix and q a 6 x 1 vector; the reduced system's manifold is SE(2) x S^1 "
              "(Sec. 2)")
LDA = ("audit.lagrange_dalembert", ("14",),
       "The Lagrange-d'Alembert equations as printed: with q = (r, s), delta s + A delta r = 0 "
       "and the forces only on r, d/dt dL/dr' - dL/dr - f = A(r, s) (d/dt dL/ds' - dL/ds) are "
       "the equations of motion (Sec. 2)")


def decide_total_mass(r: TotalMassCheck, config: Config) -> ClaimResult:
    """``audit.M_total_mass``: the derived reduced ``M`` equals ``m_c + 2 m_w`` exactly, or
    not (the difference, exact, and its value at a wheel-level robot)."""
    cid = TOTAL_MASS[0]
    numbers = {"derived_M": r.derived, "printed_M": r.printed, "difference": r.difference,
               "difference_at_example": r.value, "example_wheel_params": r.params}
    if r.equal:
        return record(cid, verdict="holds", summary=_say("mass.holds", derived=r.derived),
                      numbers=numbers, reproduce=_reproduce(config), evidence=["symbolic"])
    numbers["severity_basis"] = {"rule": "a parameter reading: the simulated motion with the "
                                         "paper's M = 1 kg is unchanged"}
    return record(
        cid, verdict="fails",
        summary=_say("mass.fails", derived=r.derived, printed=r.printed,
                     difference=r.difference, value=r.value,
                     percent=100 * r.value / r.printed_value, total=r.printed_value),
        numbers=numbers, witness={"wheel_params": r.params, "difference_kg": r.value},
        reproduce=_reproduce(config), evidence=["symbolic", "counterexample"],
        severity="cosmetic")


def _dimension_words(items: dict[str, dict[str, Any]]) -> str:
    return "; ".join(_say("dimension", name=k, printed=v["printed"], derived=v["derived"])
                     for k, v in items.items())


def decide_dimensions(r: DimensionsCheck, config: Config) -> ClaimResult:
    """``audit.dimensions``: every printed dimension equals the derived model's."""
    cid = DIMENSIONS[0]
    bad = {k: v for k, v in r.items.items() if not v["agree"]}
    if not bad:
        shown = {k: v for k, v in r.items.items()
                 if not isinstance(v["printed"], list) or k != "state_vector"}
        return record(cid, verdict="holds",
                      summary=_say("dimensions.holds", items=_dimension_words(shown)),
                      numbers={"items": r.items}, reproduce=_reproduce(config),
                      evidence=["symbolic"])
    return record(cid, verdict="fails",
                  summary=_dimension_words(bad),
                  numbers={"items": r.items, "severity_basis": {"rule": "a dimension count"}},
                  witness={k: v for k, v in bad.items()}, reproduce=_reproduce(config),
                  evidence=["symbolic", "counterexample"], severity="cosmetic")


def decide_lagrange_dalembert(r: LagrangeDAlembertCheck, config: Config) -> ClaimResult:
    """``audit.lagrange_dalembert``: the printed form eliminates the constraint forces
    exactly, has full rank and the forces enter only through r."""
    cid = LDA[0]
    numbers = {"sign": r.sign, "P_times_A_star_T": r.residual, "rank": r.rank,
               "forces_only_in_r": r.forces_only_in_r, "A": r.A}
    if r.holds:
        return record(cid, verdict="holds",
                      summary=_say("lda.holds", A=r.A, rank=r.rank),
                      numbers=numbers, reproduce=_reproduce(config), evidence=["symbolic"])
    numbers["severity_basis"] = {"rule": "the printed form keeps constraint forces"}
    return record(cid, verdict="fails",
                  summary=_say("lda.fails", residual=r.residual, rank=r.rank,
                               forces_only_in_r=r.forces_only_in_r),
                  numbers=numbers, witness={"P_times_A_star_T": r.residual},
                  reproduce=_reproduce(config), evidence=["symbolic", "counterexample"],
                  severity="changes-the-motion")


def section2_claims(config: Config) -> list[ClaimResult]:
    """The Section 2 statements' claims."""
    return [decide_total_mass(total_mass_check(), config),
            decide_dimensions(dimensions_check(), config),
            decide_lagrange_dalembert(lagrange_dalembert_check(), config)]

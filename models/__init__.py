"""Physics of the pendulum on a nonholonomic wheeled mobile robot.

``models`` knows physics only: parameters (:mod:`models.parameters`), the
symbolic Lagrange--d'Alembert derivation (:mod:`models.derivation`), the CasADi
dynamics generated from it (:mod:`models.dynamics`) and the paper's equations
exactly as printed (:mod:`models.printed`).
"""

from models.parameters import PAPER_PARAMS, ParameterError, ReducedParams, WheelParams

__all__ = ["PAPER_PARAMS", "ParameterError", "ReducedParams", "WheelParams"]

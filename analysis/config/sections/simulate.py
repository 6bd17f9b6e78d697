"""Settings of the closed-loop simulation (``[simulate]``) and the wheel geometry (``[wheels]``).

:class:`SimulationSettings` holds the event bounds, output sampling, evaluation budget and
verdict tolerances of :func:`analysis.simulation.single.simulate` and of the Section 4
experiment (:mod:`analysis.studies.simulate`); :class:`WheelSettings` the wheel geometry
used to split ``(F, tau)`` into wheel torques (the paper gives none: assumed values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from analysis.config.errors import ConfigError
from analysis.config.sections.base import SectionSettings

if TYPE_CHECKING:
    from analysis.config.schema import Config

class SimulationInputError(ConfigError):
    """Invalid simulation input (form, horizon, tolerances, initial state, wheels, bounds)."""


def _positive(section: str, key: str, val: Any, unit: str = "") -> None:
    if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val) \
            or val <= 0:
        raise SimulationInputError(f"{section}.{key}: must be a finite number > 0{unit}, "
                                   f"got {val!r}")


@dataclass(frozen=True)
class SimulationSettings(SectionSettings):
    """Event bounds, sampling and verdict tolerances (config section ``[simulate]``).

    Attributes
    ----------
    singular_radius : float
        Radius [m] below which the desired heading is treated as undefined.
    position_bound, speed_bound, rate_bound : float
        Bounds on ``|x|, |y|`` [m], ``|v|`` (and ``|xdot|, |ydot|``) [m/s],
        ``|psid|, |thetad|`` [rad/s]; reaching one ends the run as ``diverged``.
    force_bound, torque_bound : float
        Bounds on ``|F|`` [N] and ``|tau|`` [N m].
    n_out : int
        Number of output samples over the horizon (plus the final point).
    max_rhs_evals : int
        Evaluation budget; exhausting it ends the run as ``diverged`` (never hangs).
    tight_factor : float
        The robustness run uses ``rtol, atol`` times this factor.
    energy_tol : float
        ``|E - e_ref|`` below this [J] counts as on the reference level.
    upright_tol, rest_tol : float
        ``|theta|`` [rad] and ``|thetad|, |v|`` [rad/s, m/s] for "at rest upright".
    origin_tol : float
        Distance [m] for "regulated to the origin".
    energy_escape_factor : float
        A run whose ``|E - e_ref|`` exceeds this multiple of ``2 m g l`` (the energy range
        from hanging rest to upright rest) has let the swing-up energy escape: that decides
        "E converges" (and "at rest upright") as failed even if the run stops early.
    quick_t_final : float
        Horizon [s] of the quick mode (capped by ``[simulation] t_final``).
    quick_law_change_states : int
        Number of random states of the law-change identities in the quick mode (the full
        run uses :data:`analysis.control.laws.CHECK_STATES`).

    Raises
    ------
    SimulationInputError
        (a :class:`analysis.config.ConfigError`) naming ``simulate.<key>`` and the allowed
        range.
    """

    SECTION = "simulate"

    singular_radius: float = 0.01
    position_bound: float = 1000.0
    speed_bound: float = 100.0
    rate_bound: float = 100.0
    force_bound: float = 1e4
    torque_bound: float = 1e4
    n_out: int = 1501
    max_rhs_evals: int = 1_000_000
    tight_factor: float = 0.1
    energy_tol: float = 0.01
    upright_tol: float = 0.05
    rest_tol: float = 0.05
    origin_tol: float = 0.1
    energy_escape_factor: float = 10.0
    quick_t_final: float = 10.0
    quick_law_change_states: int = 40

    def __post_init__(self) -> None:
        for f in ("singular_radius", "position_bound", "speed_bound", "rate_bound",
                  "force_bound", "torque_bound", "energy_tol", "upright_tol", "rest_tol",
                  "origin_tol", "quick_t_final", "energy_escape_factor"):
            _positive("simulate", f, getattr(self, f))
        if not 0 < self.tight_factor < 1:
            raise SimulationInputError(f"simulate.tight_factor: must be in (0, 1), got "
                                       f"{self.tight_factor!r}")
        if int(self.n_out) < 2:
            raise SimulationInputError(f"simulate.n_out: must be >= 2, got {self.n_out!r}")
        if int(self.max_rhs_evals) < 1000:
            raise SimulationInputError(f"simulate.max_rhs_evals: must be >= 1000, got "
                                       f"{self.max_rhs_evals!r}")
        if int(self.quick_law_change_states) < 1:
            raise SimulationInputError(f"simulate.quick_law_change_states: must be >= 1, got "
                                       f"{self.quick_law_change_states!r}")


@dataclass(frozen=True)
class WheelSettings(SectionSettings):
    """Wheel geometry (config section ``[wheels]``); the paper gives none.

    Attributes
    ----------
    d : float
        Half track [m] (assumed).
    R : float
        Wheel radius [m] (assumed).

    Raises
    ------
    SimulationInputError
        If a value is not a finite number > 0 (message names ``wheels.<key>``).
    """

    SECTION = "wheels"

    d: float = 0.2
    R: float = 0.05

    def __post_init__(self) -> None:
        for k in ("d", "R"):
            _positive("wheels", k, getattr(self, k), " m")


def wheels_from_config(config: Config | None,
                       wheels: dict[str, float] | None = None) -> dict[str, float]:
    """Wheel geometry ``{"d": half track, "R": wheel radius}`` [m], validated (> 0).

    Parameters
    ----------
    config : Config or None
        Supplies ``[wheels]`` (defaults of :class:`WheelSettings` without it).
    wheels : dict, optional
        Overrides of ``d`` and/or ``R``.

    Returns
    -------
    dict[str, float]

    Raises
    ------
    SimulationInputError
        On an unknown override key or a value that is not a finite number > 0.
    """
    values = WheelSettings.values(config)
    if wheels:
        unknown = sorted(set(wheels) - {"d", "R"})
        if unknown:
            raise SimulationInputError(f"wheels: unknown key(s) {unknown}; allowed ['R', 'd']")
        values.update(wheels)
    ws = WheelSettings(**values)
    return {"d": float(ws.d), "R": float(ws.R)}

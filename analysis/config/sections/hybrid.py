"""``[hybrid]``: the hybrid swing-up/catch controller (:mod:`analysis.control.hybrid`,
:mod:`analysis.simulation.hybrid`); the one place its defaults live.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

from analysis.config.errors import ConfigError
from analysis.config.names import LAW_NAMES
from analysis.config.sections.base import SectionSettings


class HybridInputError(ConfigError):
    """Invalid hybrid settings (law, levels, switch budget) or inputs."""


@dataclass(frozen=True)
class HybridSettings(SectionSettings):
    """Validated ``[hybrid]`` settings.

    Attributes
    ----------
    law : {"corrected", "printed"}
        Swing-up law (one of :data:`analysis.config.names.LAW_NAMES`).
    rho_in, rho_out : float
        Catch and release levels of ``V``; ``<= 0`` means "from the ROA of the catch".
    rho_fraction : float
        Default ``rho_in`` as a fraction of the certified (or sampled) level (in (0, 1]).
    hysteresis : float
        Default ``rho_out / rho_in`` (> 1).
    max_switches : int
        More switches than this end the run as ``chattering`` (>= 1).
    n_out, quick_n_out : int
        Output samples of a run over its horizon (full / quick mode; >= 2).
    t_cap, quick_t_cap : float
        Cap [s] on the horizon of the report's Section 4 runs, ``0`` = none (full / quick).
    both_laws, quick_both_laws : bool
        The report's Section 4 runs use both swing-up laws (else only ``law``).

    Raises
    ------
    HybridInputError
        Naming ``hybrid.<key>`` and the allowed range.
    """

    SECTION: ClassVar[str] = "hybrid"

    law: str = "corrected"
    rho_in: float = 0.0
    rho_out: float = 0.0
    rho_fraction: float = 0.5
    hysteresis: float = 2.0
    max_switches: int = 20
    n_out: int = 1501
    quick_n_out: int = 601
    t_cap: float = 0.0
    quick_t_cap: float = 20.0
    both_laws: bool = True
    quick_both_laws: bool = False

    def __post_init__(self) -> None:
        if self.law not in LAW_NAMES:
            raise HybridInputError(f"hybrid.law: unknown swing-up law {self.law!r}; allowed "
                                   f"{list(LAW_NAMES)}")
        if not 0 < self.rho_fraction <= 1:
            raise HybridInputError(f"hybrid.rho_fraction: must be in (0, 1], got "
                                   f"{self.rho_fraction!r}")
        if not self.hysteresis > 1:
            raise HybridInputError(f"hybrid.hysteresis: must be > 1 (rho_out > rho_in), got "
                                   f"{self.hysteresis!r}")
        if self.rho_in > 0 and self.rho_out > 0 and not self.rho_out > self.rho_in:
            raise HybridInputError(f"hybrid.rho_out: must be > rho_in = {self.rho_in!r} "
                                   f"(hysteresis), got {self.rho_out!r}")
        if self.rho_in < 0 or self.rho_out < 0:
            raise HybridInputError("hybrid.rho_in, hybrid.rho_out: must be >= 0 (0 = default)")
        if self.max_switches < 1:
            raise HybridInputError(f"hybrid.max_switches: must be >= 1, got "
                                   f"{self.max_switches!r}")
        for k in ("n_out", "quick_n_out"):
            if getattr(self, k) < 2:
                raise HybridInputError(f"hybrid.{k}: must be >= 2, got {getattr(self, k)!r}")
        for k in ("t_cap", "quick_t_cap"):
            if not (math.isfinite(getattr(self, k)) and getattr(self, k) >= 0):
                raise HybridInputError(f"hybrid.{k}: must be a finite number >= 0 s (0 = no "
                                       f"cap), got {getattr(self, k)!r}")

    def with_law(self, law: str | None) -> HybridSettings:
        """These settings with swing-up law ``law`` (``None``: unchanged); validated."""
        return self if law is None else dataclasses.replace(self, law=law)

"""``[lqr]``: the LQR catch design's weights and linearisation checks
(:mod:`analysis.control.lqr`, :mod:`analysis.studies.lqr`); the one place its defaults live.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from analysis.config.errors import ConfigError
from analysis.config.names import CONTROLLABLE_COORDS
from analysis.config.sections.base import SectionSettings


class LQRConfigError(ConfigError):
    """Invalid ``[lqr]`` settings (weights, heading, error fraction)."""


@dataclass(frozen=True)
class LQRSettings(SectionSettings):
    """Validated ``[lqr]`` settings.

    Attributes
    ----------
    heading : float
        Heading ``psi0`` of the reported linearisation [rad] (``lqr --heading`` overrides
        it through :func:`dataclasses.replace`).
    Q : tuple of float
        Diagonal state weights on :data:`analysis.config.names.CONTROLLABLE_COORDS`
        (6 entries, >= 0; the weights on ``p`` and ``e_psi`` > 0).
    R : tuple of float
        Diagonal input weights on ``(F, tau)`` (2 entries, > 0).
    headings : tuple of float
        Headings [rad] at which controllability is re-checked (at least one).
    param_error : float
        Relative parameter error of the robustness study (in (0, 1)).
    fd_step : float
        Finite-difference step of the linearisation check (in (0, 1e-2)).

    Raises
    ------
    LQRConfigError
        Naming ``lqr.<key>`` and the allowed range.
    """

    SECTION: ClassVar[str] = "lqr"

    heading: float = 0.0
    Q: tuple[float, ...] = (1.0, 1.0, 10.0, 1.0, 1.0, 1.0)
    R: tuple[float, ...] = (1.0, 1.0)
    headings: tuple[float, ...] = (0.0, math.pi / 6, math.pi / 2, 3 * math.pi / 4, math.pi,
                                   -math.pi / 3)
    param_error: float = 0.2
    fd_step: float = 1e-6

    def __post_init__(self) -> None:
        if not math.isfinite(self.heading):
            raise LQRConfigError(f"lqr.heading: must be a finite angle in rad, got "
                                 f"{self.heading!r}")
        if len(self.Q) != 6:
            raise LQRConfigError(f"lqr.Q: must have 6 entries (one per {CONTROLLABLE_COORDS}), "
                                 f"got {len(self.Q)}")
        if len(self.R) != 2:
            raise LQRConfigError(f"lqr.R: must have 2 entries (F, tau), got {len(self.R)}")
        for i, q in enumerate(self.Q):
            if not (math.isfinite(q) and q >= 0):
                raise LQRConfigError(f"lqr.Q[{i}]: must be finite and >= 0 (allowed range "
                                     f"[0, inf)), got {q!r}")
        if self.Q[CONTROLLABLE_COORDS.index("p")] <= 0 or self.Q[1] <= 0:
            raise LQRConfigError("lqr.Q: the weights on p (Q[0]) and e_psi (Q[1]) must be > 0 "
                                 "(otherwise the Riccati solution is not stabilising)")
        for i, r in enumerate(self.R):
            if not (math.isfinite(r) and r > 0):
                raise LQRConfigError(f"lqr.R[{i}]: must be finite and > 0 (allowed range "
                                     f"(0, inf)), got {r!r}")
        if not 0 < self.param_error < 1:
            raise LQRConfigError(f"lqr.param_error: must be in (0, 1), got {self.param_error!r}")
        if not 0 < self.fd_step < 1e-2:
            raise LQRConfigError(f"lqr.fd_step: must be in (0, 1e-2), got {self.fd_step!r}")
        if not len(self.headings):
            raise LQRConfigError("lqr.headings: must list at least one heading")

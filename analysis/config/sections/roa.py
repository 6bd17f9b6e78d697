"""Settings of the catch phase: ``[lqr]``, ``[roa]`` and ``[hybrid]``.

:class:`LQRSettings` holds the LQR weights and the linearisation checks
(:mod:`analysis.control.lqr`, :mod:`analysis.studies.lqr`), :class:`ROASettings` the
region-of-attraction estimates (:mod:`analysis.studies.roa`), :class:`HybridSettings` the
hybrid swing-up/catch controller (:mod:`analysis.control.hybrid`,
:mod:`analysis.simulation.hybrid`).  Each class is the one place its section's defaults live.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from analysis.config.errors import ConfigError
from analysis.config.names import CONTROLLABLE_COORDS, LAW_NAMES
from analysis.config.sections.base import SectionSettings

if TYPE_CHECKING:
    from analysis.config.schema import Config


class LQRConfigError(ConfigError):
    """Invalid ``[lqr]`` settings (weights, heading, error fraction)."""


class ROAConfigError(ConfigError):
    """Invalid ``[roa]`` settings."""


class HybridInputError(ConfigError):
    """Invalid hybrid settings (law, levels, switch budget) or inputs."""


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


@dataclass(frozen=True)
class ROASettings(SectionSettings):
    """Validated ``[roa]`` settings, with the quick-mode presets resolved.

    Attributes
    ----------
    n_samples, quick_samples : int
        Uniform samples of the sampling estimate (full / quick mode; >= 1000).
    seed : int
        Seed of every random draw of the ROA study.
    n_sim, quick_sim : int
        Simulated starts per check (full / quick mode; >= 4).
    t_sim : float
        Simulation horizon [s] (> 0).
    quick_t_sim : float
        Quick mode: the horizon is ``min(t_sim, quick_t_sim)``.
    sos_degree : int
        Smallest Gram-basis degree of the SOS multiplier ``sigma_0`` (3 or 4; raised to
        half the degree of the program's data when that is larger).  The other multipliers
        take ``sigma_0``'s degree - 1 (the largest the program's degree allows), so they have
        no setting of their own.
    bisection_tol : float
        Relative tolerance of the SOS level bisection (in (0, 0.5)).
    quick_bisection_tol : float
        Quick mode: the tolerance is ``max(bisection_tol, quick_bisection_tol)``.
    psd_tol, residual_tol, margin : float
        Gram PSD tolerance and coefficient-residual tolerance of the solver checks that
        steer the bisection (not a proof), and the decay margin (in (0, 1)).
    cross_check, quick_cross_check : bool
        Cross-solve the numerical SOS level with SCS (full: yes; quick: no).  Reported
        only: whether the level is certified is decided by the rigorous exact-arithmetic
        check of :mod:`analysis.numerics.sos_verify`, in both modes.
    level_rel_tol, quick_level_rel_tol : float
        Relative tolerance of the simulated-level bisection (full / quick mode; in (0, 1)).
    quick : bool
        Whether the quick presets were applied (derived, not a config key).

    Raises
    ------
    ROAConfigError
        Naming ``roa.<key>`` and the allowed range.
    """

    SECTION: ClassVar[str] = "roa"
    DERIVED: ClassVar[tuple[str, ...]] = ("quick",)

    n_samples: int = 100000
    quick_samples: int = 20000
    seed: int = 20261215
    n_sim: int = 200
    quick_sim: int = 16
    t_sim: float = 20.0
    quick_t_sim: float = 15.0
    sos_degree: int = 3
    bisection_tol: float = 1e-2
    quick_bisection_tol: float = 0.15
    psd_tol: float = 1e-8
    residual_tol: float = 1e-7
    margin: float = 1e-4
    cross_check: bool = True
    quick_cross_check: bool = False
    level_rel_tol: float = 5e-2
    quick_level_rel_tol: float = 0.3
    quick: bool = False

    def __post_init__(self) -> None:
        if self.n_samples < 1000:
            raise ROAConfigError(f"roa.n_samples: must be >= 1000, got {self.n_samples}")
        if self.n_sim < 4:
            raise ROAConfigError(f"roa.n_sim: must be >= 4, got {self.n_sim}")
        if not self.t_sim > 0:
            raise ROAConfigError(f"roa.t_sim: must be > 0 s, got {self.t_sim}")
        if self.sos_degree not in (3, 4):
            raise ROAConfigError(f"roa.sos_degree: must be 3 or 4, got {self.sos_degree}")
        if not 0 < self.bisection_tol < 0.5:
            raise ROAConfigError(f"roa.bisection_tol: must be in (0, 0.5), got "
                                 f"{self.bisection_tol}")
        for k in ("psd_tol", "residual_tol", "margin", "level_rel_tol"):
            val = getattr(self, k)
            if not 0 < val < 1:
                raise ROAConfigError(f"roa.{k}: must be in (0, 1), got {val}")

    @classmethod
    def from_config(cls, config: Config | None, quick: bool = False) -> ROASettings:
        """The ``[roa]`` settings; ``quick`` applies the quick presets.

        Quick mode: ``n_samples = quick_samples``, ``n_sim = quick_sim``,
        ``t_sim = min(t_sim, quick_t_sim)``,
        ``bisection_tol = max(bisection_tol, quick_bisection_tol)``,
        ``cross_check = quick_cross_check``, ``level_rel_tol = quick_level_rel_tol``.
        """
        kw: dict[str, Any] = cls.values(config, quick=False)
        if quick:
            kw["n_samples"] = kw["quick_samples"]
            kw["n_sim"] = kw["quick_sim"]
            kw["t_sim"] = min(kw["t_sim"], kw["quick_t_sim"])
            kw["bisection_tol"] = max(kw["bisection_tol"], kw["quick_bisection_tol"])
            kw["cross_check"] = kw["quick_cross_check"]
            kw["level_rel_tol"] = kw["quick_level_rel_tol"]
        return cls(quick=bool(quick), **kw)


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

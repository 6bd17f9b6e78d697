"""``[roa]``: the region-of-attraction estimates and the SOS certificate
(:mod:`analysis.studies.roa`); the one place its defaults live.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from analysis.config.errors import ConfigError
from analysis.config.sections.base import SectionSettings

if TYPE_CHECKING:
    from analysis.config.schema import Config


class ROAConfigError(ConfigError):
    """Invalid ``[roa]`` settings."""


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
    level_grid, quick_level_grid : int
        SOS levels are multiples of ``rho_cap / level_grid`` (full / quick mode; >= 4): the
        certified level is the largest grid level the rigorous check passes
        (:func:`analysis.numerics.sos_level.grid_level`).
    psd_tol, residual_tol, margin : float
        Gram PSD tolerance and coefficient-residual tolerance of the solver checks that
        steer the level search (not a proof), and the decay margin (in (0, 1)).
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
    level_grid: int = 256
    quick_level_grid: int = 32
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
        for k in ("level_grid", "quick_level_grid"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 4:
                raise ROAConfigError(f"roa.{k}: must be an integer >= 4, got {v!r}")
        for k in ("psd_tol", "residual_tol", "margin", "level_rel_tol"):
            val = getattr(self, k)
            if not 0 < val < 1:
                raise ROAConfigError(f"roa.{k}: must be in (0, 1), got {val}")

    @classmethod
    def from_config(cls, config: Config | None, quick: bool = False) -> ROASettings:
        """The ``[roa]`` settings; ``quick`` applies the quick presets.

        Quick mode: ``n_samples = quick_samples``, ``n_sim = quick_sim``,
        ``t_sim = min(t_sim, quick_t_sim)``,
        ``level_grid = min(level_grid, quick_level_grid)``,
        ``cross_check = quick_cross_check``, ``level_rel_tol = quick_level_rel_tol``.
        """
        kw: dict[str, Any] = cls.values(config, quick=False)
        if quick:
            kw["n_samples"] = kw["quick_samples"]
            kw["n_sim"] = kw["quick_sim"]
            kw["t_sim"] = min(kw["t_sim"], kw["quick_t_sim"])
            kw["level_grid"] = min(kw["level_grid"], kw["quick_level_grid"])
            kw["cross_check"] = kw["quick_cross_check"]
            kw["level_rel_tol"] = kw["quick_level_rel_tol"]
        return cls(quick=bool(quick), **kw)

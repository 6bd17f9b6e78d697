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
    sos_yaw_degree : int
        Largest degree in the yaw coordinates ``(e_psi, psid)`` of every Gram-basis monomial
        of the coupled loop's SOS programs (``sigma_0`` and the multipliers; an integer in
        ``1..sos_degree``).  For the default design, 1 holds the coupled level at about
        0.69, 0.6 of its true level (about 1.16); 2 certifies 1.1525, 0.99 of it
        (:func:`analysis.studies.roa.sos.level_problem`).  The forward subsystem has no
        yaw coordinates.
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
    slice_grid, quick_slice_grid : int
        Grid points per axis of each report slice through ``(theta, thetad)`` and
        ``(e_psi, psid)`` (full / quick mode; >= 5): every grid state is simulated under the
        catch (the simulated basin) and tested against the certified and sampled sets
        (:mod:`analysis.studies.roa.slices`).
    robust_scalings : list of float
        Relative parameter errors (each in (0, 0.9), increasing) at which the nominal
        certificate is sampled on the perturbed plant: ``M, m, J, l`` one at a time
        (``+-``) and the 16 corners of the box (:mod:`analysis.studies.roa.robust`).
    robust_box : float
        The box of the ``roa.catch_robustness`` check (``+-robust_box`` in ``M, m, J, l``;
        in (0, 0.9)); measured together with ``robust_scalings``.
    robust_samples, quick_robust_samples : int
        Seeded uniform samples of the certified set per perturbed parameter set (full /
        quick mode; >= 100).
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
    sos_yaw_degree: int = 2
    level_grid: int = 256
    quick_level_grid: int = 32
    psd_tol: float = 1e-8
    residual_tol: float = 1e-7
    margin: float = 1e-4
    cross_check: bool = True
    quick_cross_check: bool = False
    level_rel_tol: float = 5e-2
    quick_level_rel_tol: float = 0.3
    slice_grid: int = 61
    quick_slice_grid: int = 25
    robust_scalings: tuple[float, ...] = (0.01, 0.02, 0.05, 0.1, 0.2)
    robust_box: float = 0.1
    robust_samples: int = 3000
    quick_robust_samples: int = 500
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
        y = self.sos_yaw_degree
        if isinstance(y, bool) or not isinstance(y, int) or not 1 <= y <= self.sos_degree:
            raise ROAConfigError(f"roa.sos_yaw_degree: must be an integer in 1..sos_degree "
                                 f"({self.sos_degree}), got {y!r}")
        for k in ("level_grid", "quick_level_grid"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 4:
                raise ROAConfigError(f"roa.{k}: must be an integer >= 4, got {v!r}")
        for k in ("slice_grid", "quick_slice_grid"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 5:
                raise ROAConfigError(f"roa.{k}: must be an integer >= 5, got {v!r}")
        for k in ("robust_samples", "quick_robust_samples"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 100:
                raise ROAConfigError(f"roa.{k}: must be an integer >= 100, got {v!r}")
        sc = self.robust_scalings
        if (not sc or any(isinstance(x, bool) or not isinstance(x, (int, float))
                          or not 0 < x < 0.9 for x in sc) or list(sc) != sorted(set(sc))):
            raise ROAConfigError("roa.robust_scalings: must be a non-empty increasing list of "
                                 f"numbers in (0, 0.9), got {list(sc)!r}")
        if isinstance(self.robust_box, bool) or not 0 < self.robust_box < 0.9:
            raise ROAConfigError(f"roa.robust_box: must be in (0, 0.9), got {self.robust_box}")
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
        ``cross_check = quick_cross_check``, ``level_rel_tol = quick_level_rel_tol``,
        ``slice_grid = quick_slice_grid``, ``robust_samples = quick_robust_samples``.
        """
        kw: dict[str, Any] = cls.values(config, quick=False)
        if quick:
            kw["n_samples"] = kw["quick_samples"]
            kw["n_sim"] = kw["quick_sim"]
            kw["t_sim"] = min(kw["t_sim"], kw["quick_t_sim"])
            kw["level_grid"] = min(kw["level_grid"], kw["quick_level_grid"])
            kw["cross_check"] = kw["quick_cross_check"]
            kw["level_rel_tol"] = kw["quick_level_rel_tol"]
            kw["slice_grid"] = kw["quick_slice_grid"]
            kw["robust_samples"] = kw["quick_robust_samples"]
        kw["robust_scalings"] = tuple(float(x) for x in kw["robust_scalings"])
        return cls(quick=bool(quick), **kw)

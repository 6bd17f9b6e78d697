"""``[lyapunov]``: settings of the stability claims (:mod:`analysis.studies.lyapunov.energy`).

Sign claims are decided on a box of minimal states (SI units, rad) by Sobol sampling;
LaSalle sets from seeded starts; the steady-state claims on seeded ray states; the
consistency claim along the Section 4 run.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

from analysis.config.errors import ConfigError
from analysis.config.names import STATE_NAMES
from analysis.config.sections.base import SectionSettings

MIN_RADIUS = 1.0
"""Heading claims exclude ``x^2 + y^2 < MIN_RADIUS^2`` [m] (``psi_d`` is singular at 0)."""

BOX_KEYS: tuple[str, ...] = tuple(f"box_{n}" for n in STATE_NAMES)
"""The config keys of the box, in the order of :data:`analysis.config.names.STATE_NAMES`."""

_CAPPED = ("local_starts", "lasalle_starts", "lasalle_t_max")
"""Keys whose quick value is ``min(quick_<key>, <key>)``; other quick presets replace."""

_QUICK = {"n_samples": "quick_samples", "local_starts": "quick_local_starts",
          "lasalle_starts": "quick_lasalle_starts", "lasalle_t_max": "quick_lasalle_t_max",
          "lasalle_seeds": "quick_lasalle_seeds", "ray_states": "quick_ray_states",
          "trajectory_points": "quick_trajectory_points",
          "swing_t_final": "quick_swing_t_final", "sign_map_n": "quick_sign_map_n"}
"""Key -> the key of its quick preset."""


@dataclasses.dataclass(frozen=True)
class LyapunovSettings(SectionSettings):
    """Validated ``[lyapunov]`` settings (quick presets resolved by :meth:`from_config`).

    Attributes
    ----------
    n_samples : int
        Sobol samples per sign check (quick mode: ``quick_samples``).
    quick_samples : int
    seed : int
    tolerance : float
        Violation threshold of sign and identity checks.
    local_starts : int
        Local maximisations from the worst samples (quick: at most ``quick_local_starts``).
    quick_local_starts : int
    box_x, box_y, box_psi, box_theta, box_v, box_psid, box_thetad : tuple of float
        ``(lower, upper)`` of each minimal-state coordinate.
    lasalle_starts : int
        Starts projected onto each LaSalle set (quick: at most ``quick_lasalle_starts``).
    quick_lasalle_starts : int
    lasalle_t_max : float
        [s] integration horizon of a LaSalle start (quick: at most ``quick_lasalle_t_max``).
    quick_lasalle_t_max : float
    lasalle_band : float
        A start has left the set once ``|s|`` reaches this band.
    lasalle_seeds : int
        Sobol seeds of the equilibrium search for the set S (29); the heading set (39)
        uses half of them (quick: ``quick_lasalle_seeds``).
    quick_lasalle_seeds : int
    ray_states : int
        Seeded states on a ray for the steady-state claims (quick: ``quick_ray_states``).
    quick_ray_states : int
    trajectory_points : int
        Times along the Section 4 run where AD and finite differences are compared
        (quick: ``quick_trajectory_points``).
    quick_trajectory_points : int
    swing_t_final : float
        [s] horizon of the swing-up run of (28) (quick: ``quick_swing_t_final``).
    quick_swing_t_final : float
    quick_t_final : float
        [s] quick mode caps the Section 4 run at ``min(quick_t_final, simulation.t_final)``.
    sign_map_n : int
        Grid points per axis of the report's sign maps (quick: ``quick_sign_map_n``).
    quick_sign_map_n : int
    quick : bool
        Derived: the quick presets are in effect.
    min_radius : float
        Derived: [m], see :data:`MIN_RADIUS`.
    t_final : float or None
        Derived: [s] horizon of the Section 4 run (``None``: not resolved from a config).
    """

    SECTION: ClassVar[str] = "lyapunov"
    DERIVED: ClassVar[tuple[str, ...]] = ("quick", "min_radius", "t_final")

    n_samples: int = 131072
    quick_samples: int = 4096
    seed: int = 20261214
    tolerance: float = 1e-9
    local_starts: int = 8
    quick_local_starts: int = 2
    box_x: tuple[float, float] = (-30.0, 30.0)
    box_y: tuple[float, float] = (-30.0, 30.0)
    box_psi: tuple[float, float] = (-math.pi, math.pi)
    box_theta: tuple[float, float] = (-math.pi, math.pi)
    box_v: tuple[float, float] = (-3.0, 3.0)
    box_psid: tuple[float, float] = (-3.0, 3.0)
    box_thetad: tuple[float, float] = (-3.0, 3.0)
    lasalle_starts: int = 48
    quick_lasalle_starts: int = 12
    lasalle_t_max: float = 3.0
    quick_lasalle_t_max: float = 1.0
    lasalle_band: float = 1e-6
    lasalle_seeds: int = 24
    quick_lasalle_seeds: int = 4
    ray_states: int = 4096
    quick_ray_states: int = 512
    trajectory_points: int = 1201
    quick_trajectory_points: int = 300
    swing_t_final: float = 30.0
    quick_swing_t_final: float = 10.0
    quick_t_final: float = 10.0
    sign_map_n: int = 161
    quick_sign_map_n: int = 61
    quick: bool = False
    min_radius: float = MIN_RADIUS
    t_final: float | None = None

    def __post_init__(self) -> None:
        for key in ("n_samples", "quick_samples", "lasalle_starts", "quick_lasalle_starts",
                    "ray_states", "quick_ray_states"):
            _at_least(key, getattr(self, key), 1)
        for key in ("local_starts", "quick_local_starts", "lasalle_seeds",
                    "quick_lasalle_seeds"):
            _at_least(key, getattr(self, key), 0)
        for key in ("trajectory_points", "quick_trajectory_points"):
            _at_least(key, getattr(self, key), 3)
        for key in ("sign_map_n", "quick_sign_map_n"):
            _at_least(key, getattr(self, key), 2)
        if not 0 <= self.tolerance < 1:
            raise ConfigError(f"lyapunov.tolerance: must be in [0, 1), got {self.tolerance}")
        for key in ("lasalle_t_max", "quick_lasalle_t_max", "swing_t_final",
                    "quick_swing_t_final", "quick_t_final"):
            if not getattr(self, key) > 0:
                raise ConfigError(f"lyapunov.{key}: must be > 0 s, got {getattr(self, key)}")
        if not 0 < self.lasalle_band < 1:
            raise ConfigError(f"lyapunov.lasalle_band: must be in (0, 1), got "
                              f"{self.lasalle_band}")
        for key in BOX_KEYS:
            b = getattr(self, key)
            if len(b) != 2 or not b[0] < b[1]:
                raise ConfigError(f"lyapunov.{key}: must be [lower, upper] with lower < upper, "
                                  f"got {list(b)}")
        for key in ("box_psi", "box_theta"):
            b = getattr(self, key)
            if b[1] - b[0] > 2 * math.pi + 1e-12:
                raise ConfigError(f"lyapunov.{key}: an angle range longer than 2 pi is "
                                  f"redundant, got {list(b)}")

    @classmethod
    def from_config(cls, config: Any, quick: bool = False) -> LyapunovSettings:
        """The settings of ``config``'s ``[lyapunov]`` section, quick presets applied.

        In quick mode ``n_samples``, ``lasalle_seeds``, ``ray_states``,
        ``trajectory_points``, ``swing_t_final`` and ``sign_map_n`` take their quick preset;
        ``local_starts``, ``lasalle_starts`` and ``lasalle_t_max`` are capped at theirs.
        ``t_final`` is the config's ``simulation.t_final`` (quick: at most
        ``quick_t_final``).
        """
        vals = cls.values(config, False)
        if quick:
            for key, qkey in _QUICK.items():
                vals[key] = min(vals[qkey], vals[key]) if key in _CAPPED else vals[qkey]
        sim = getattr(config, "simulation", None)
        t_final = float(sim["t_final"]) if sim is not None else None
        if quick and t_final is not None:
            t_final = min(float(vals["quick_t_final"]), t_final)
        return cls(**vals, quick=bool(quick), min_radius=MIN_RADIUS, t_final=t_final)

    def box_bounds(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``(lower, upper)`` of the box, in the order of ``STATE_NAMES``."""
        lo = tuple(float(getattr(self, k)[0]) for k in BOX_KEYS)
        hi = tuple(float(getattr(self, k)[1]) for k in BOX_KEYS)
        return lo, hi


def _at_least(key: str, value: int, lower: int) -> None:
    if value < lower:
        raise ConfigError(f"lyapunov.{key}: must be >= {lower}, got {value}")

"""Settings of the sweeps, basins and tuning on the batch simulator (``[sweep]``).

Horizon and integrator; catch set ``V_c <= catch_level`` held for ``dwell`` s;
maps ``grid_n x grid_n`` over the ranges (other coordinates from ``base_state``,
a minimal state ``(x, y, psi, theta, v, psid, thetad)``; empty = ``[initial_state]``);
seeded starts ``x, y`` in ``[-start_xy, start_xy]`` m, ``psi, theta`` in
``[-pi, pi]``, rates in ``[-start_rate, start_rate]``; two-gain maps of the base start,
``gain_map_n`` log-spaced values per axis within the ``bounds_*``; tuning: differential
evolution in ``log10`` within ``bounds_*`` (at most ``tune_maxiter`` generations of
``tune_popsize`` x 6 candidates, stopped early when the best objective has not improved
for ``tune_patience`` generations), wheel torque bound [N m]; robustness: the
paper's and the tuned gains scored on the first ``robust_starts`` validation starts under
``+-robust_error`` (relative) in each of ``M, m, J, l`` (the 16 corners and
``robust_samples`` seeded samples of the box; with ``tune_robust`` the tuning starts
are spread over those parameter sets too); ``roa_*``: the simulated LQR level;
``workers``/``chunk_size`` 0 = automatic; ``scheduler``: Dask address (``""`` =
local threads); ``out_dir``: where the NPZ + JSON results go; ``check_*``: seeded
starts and horizon [s] of the check of the batch simulator against ``solve_ivp``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from analysis.config.errors import ConfigError
from analysis.config.io import output_dir
from analysis.config.names import GAIN_NAMES, INTEGRATION_METHODS, STATE_NAMES
from analysis.config.sections.base import SectionSettings
from models.dynamics import paper_to_minimal

if TYPE_CHECKING:
    from analysis.config.schema import Config

TUNED_PARAMS: tuple[str, ...] = GAIN_NAMES + ("rho_in",)
"""What the tuning searches (and the two-gain maps vary two of): the gains and ``rho_in``."""
SCHEDULER_SCHEMES: tuple[str, ...] = ("tcp://", "tls://", "ucx://", "inproc://")
"""Address schemes of a ``dask.distributed`` scheduler."""
_PI = math.pi


class SweepConfigError(ConfigError):
    """Invalid ``[sweep]`` settings or command-line grid/bounds (names the field)."""


def is_scheduler_address(address: Any) -> bool:
    """Whether ``address`` looks like ``SCHEME://HOST:PORT`` (a pure string check)."""
    return (isinstance(address, str) and address.startswith(SCHEDULER_SCHEMES)
            and ":" in address.split("://", 1)[1])


@dataclass(frozen=True)
class SweepSettings(SectionSettings):
    """Validated ``[sweep]`` settings (quick presets applied by :meth:`from_config`).

    Every config key of ``[sweep]`` is a field with its default (see the module
    docstring for their meaning; ranges are ``(lo, hi)``, ``bounds_*`` the
    tuning bounds of each :data:`TUNED_PARAMS` entry).  Derived, not config keys:

    Attributes
    ----------
    resolved_base_state : tuple of float
        ``base_state``, or the config's initial state as a minimal state when empty.
    quick : bool
        Whether the quick presets were applied.
    """

    SECTION: ClassVar[str] = "sweep"
    DERIVED: ClassVar[tuple[str, ...]] = ("resolved_base_state", "quick")

    t_final: float = 20.0
    method: str = "RK45"
    rtol: float = 1e-6
    atol: float = 1e-8
    catch_level: float = 0.01
    dwell: float = 1.0
    grid_n: int = 32
    quick_grid_n: int = 8
    theta_range: tuple[float, float] = (-_PI, _PI)
    thetad_range: tuple[float, float] = (-3.0, 3.0)
    x_range: tuple[float, float] = (-30.0, 30.0)
    y_range: tuple[float, float] = (-30.0, 30.0)
    base_state: tuple[float, ...] = ()
    n_starts: int = 128
    quick_n_starts: int = 16
    seed: int = 20261218
    n_validate: int = 512
    quick_n_validate: int = 32
    validation_seed: int = 20261219
    start_xy: float = 30.0
    start_rate: float = 1.0
    gain_map_n: int = 15
    quick_gain_map_n: int = 4
    torque_bound: float = 5.0
    tune_maxiter: int = 60
    quick_tune_maxiter: int = 1
    tune_popsize: int = 8
    quick_tune_popsize: int = 2
    tune_patience: int = 10
    tune_seed: int = 20261220
    tune_robust: bool = True
    robust_error: float = 0.2
    robust_samples: int = 8
    quick_robust_samples: int = 2
    robust_starts: int = 64
    quick_robust_starts: int = 8
    robust_seed: int = 20261221
    bounds_k_E: tuple[float, float] = (0.01, 30.0)
    bounds_k_p: tuple[float, float] = (0.01, 10.0)
    bounds_k_v: tuple[float, float] = (0.01, 30.0)
    bounds_k_psi: tuple[float, float] = (0.01, 30.0)
    bounds_k_psidot: tuple[float, float] = (0.01, 30.0)
    bounds_rho_in: tuple[float, float] = (0.05, 10.0)
    roa_starts: int = 64
    quick_roa_starts: int = 16
    roa_t_final: float = 20.0
    workers: int = 0
    chunk_size: int = 0
    scheduler: str = ""
    out_dir: str = "build/sweep"
    check_starts: int = 5
    quick_check_starts: int = 2
    check_t_final: float = 4.0
    quick_check_t_final: float = 2.0
    resolved_base_state: tuple[float, ...] = ()
    quick: bool = False

    @classmethod
    def from_config(cls, config: Config | None, quick: bool = False) -> SweepSettings:
        """The validated settings of ``config`` (``quick``: the ``quick_*`` presets)."""
        vals = cls.values(config, quick)
        base = tuple(float(v) for v in vals["base_state"])
        if not base and config is not None:
            base = tuple(np.asarray(paper_to_minimal(config.initial_state)).ravel().tolist())
        return cls(**vals, resolved_base_state=base, quick=quick)

    @property
    def tune_bounds(self) -> tuple[tuple[float, float], ...]:
        """``bounds_*`` in the order of :data:`TUNED_PARAMS`."""
        return tuple(getattr(self, f"bounds_{n}") for n in TUNED_PARAMS)

    @property
    def out_path(self) -> Path:
        """``out_dir`` as an absolute folder (relative to the working directory)."""
        return output_dir(self.out_dir)

    def __post_init__(self) -> None:
        if self.method not in INTEGRATION_METHODS:
            raise SweepConfigError(f"sweep.method: must be one of {list(INTEGRATION_METHODS)}, "
                                   f"got {self.method!r}")
        for k in ("rtol", "atol"):
            v = getattr(self, k)
            if not 1e-14 <= float(v) < 1:
                raise SweepConfigError(f"sweep.{k}: must be in [1e-14, 1), got {v!r}")
        if len(self.base_state) not in (0, 7):
            raise SweepConfigError(f"sweep.base_state: must be empty (use [initial_state]) or a "
                                   f"minimal state {list(STATE_NAMES)} of 7 entries, got "
                                   f"{len(self.base_state)}")
        for n in TUNED_PARAMS:
            self._range(f"bounds_{n}", positive=True)
        self._positive("catch_level")
        if self.catch_level >= self.bounds_rho_in[0]:
            raise SweepConfigError(f"sweep.catch_level: must be below the smallest switch level "
                                   f"bounds_rho_in[0] = {self.bounds_rho_in[0]!r}, got "
                                   f"{self.catch_level!r}")
        self._integer("workers", 0)
        self._integer("chunk_size", 0)
        if self.scheduler and not is_scheduler_address(self.scheduler):
            raise SweepConfigError(f"sweep.scheduler: expected a Dask scheduler address like "
                                   f"tcp://HOST:PORT (schemes {list(SCHEDULER_SCHEMES)}) or \"\" "
                                   f"(local threads), got {self.scheduler!r}")
        for k in ("grid_n", "quick_grid_n", "gain_map_n", "quick_gain_map_n"):
            self._integer(k, 2)
        for k in ("n_starts", "quick_n_starts", "n_validate", "quick_n_validate",
                  "tune_maxiter", "quick_tune_maxiter", "tune_popsize", "quick_tune_popsize",
                  "tune_patience",
                  "robust_starts", "quick_robust_starts"):
            self._integer(k, 1)
        for k in ("check_starts", "quick_check_starts"):
            self._integer(k, 1)
        for k in ("roa_starts", "quick_roa_starts"):
            self._integer(k, 4)
        if not isinstance(self.tune_robust, bool):
            raise SweepConfigError(f"sweep.tune_robust: must be true or false, got "
                                   f"{self.tune_robust!r}")
        self._integer("robust_samples", 0)
        self._integer("quick_robust_samples", 0)
        if not (isinstance(self.robust_error, (int, float)) and 0 <= self.robust_error < 1):
            raise SweepConfigError(f"sweep.robust_error: must be in [0, 1), got "
                                   f"{self.robust_error!r}")
        for k in ("seed", "validation_seed", "tune_seed", "robust_seed"):
            self._integer(k, 0)
        for k in ("t_final", "dwell", "start_xy", "start_rate", "torque_bound", "roa_t_final",
                  "check_t_final", "quick_check_t_final"):
            self._positive(k)
        for k in ("theta_range", "thetad_range", "x_range", "y_range"):
            self._range(k)

    def _integer(self, name: str, lo: int) -> None:
        v = getattr(self, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or int(v) != v or v < lo:
            raise SweepConfigError(f"sweep.{name}: must be an integer >= {lo}, got {v!r}")

    def _positive(self, name: str) -> None:
        v = getattr(self, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v)
                                                                           and v > 0):
            raise SweepConfigError(f"sweep.{name}: must be finite and > 0, got {v!r}")

    def _range(self, name: str, positive: bool = False) -> None:
        v = getattr(self, name)
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            raise SweepConfigError(f"sweep.{name}: must be a list [lo, hi], got {v!r}")
        lo, hi = float(v[0]), float(v[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise SweepConfigError(f"sweep.{name}: must be finite with lo < hi, got {list(v)!r}")
        if positive and lo <= 0:
            raise SweepConfigError(f"sweep.{name}: bounds must be > 0 (searched in log10), got "
                                   f"{list(v)!r}")

    def replace(self, **changes: Any) -> SweepSettings:
        """A copy with ``changes`` (``None`` values ignored), validated again."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

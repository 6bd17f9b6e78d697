"""How far the nominal catch certificate survives parameter error (a sampled measurement).

The catch gain ``K``, the Lyapunov function ``V`` and the certified level ``rho`` stay those
of the nominal design; the plant's ``M, m, J, l`` are scaled by ``1 +- s`` for each
``s`` of ``[roa] robust_scalings`` (and ``robust_box``): one parameter at a time (8 sets)
and at the 16 corners of the box.  The catch law keeps its nominal yaw compensation
(:func:`analysis.studies.roa.loop.evaluate_perturbed`: the law at the nominal parameters, the
plant at the perturbed ones).  On the same seeded samples of ``{V <= rho}`` (``n`` stated:
half uniform in the set, half uniform in direction on its boundary ``{V = rho}``, where a
tight certificate breaks first) ``Vdot`` of the perturbed closed loop is evaluated; a sample
with ``Vdot >= 0`` is a violation.  The largest box whose every set (and every smaller
box's) shows no violation is reported -- sampled evidence, never a proof -- with the first
violating state.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from analysis.config.names import CONTROLLABLE_COORDS
from analysis.studies.roa.loop import Subsystem, evaluate_perturbed, level_points, unit_sphere
from models import dynamics
from models.parameters import ReducedParams

ROBUST_PARAMS: tuple[str, ...] = ("M", "m", "J", "l")
"""The scaled parameters (the first four of ``(M, m, J, l, g)``)."""


@dataclass
class RobustCase:
    """One perturbed parameter set: its label, scaling, factors and what the samples show.

    ``max_vdot_over_v`` is the largest ``Vdot / V`` over the samples (negative: every sample
    decays); ``witness`` the violating sample of smallest ``V`` (``None``: no violation).
    """

    label: str
    scaling: float
    factors: dict[str, float]
    n_violations: int
    max_vdot_over_v: float
    witness: dict[str, Any] | None = None


@dataclass
class Robustness:
    """The measurement of one subsystem's certificate (see the module docstring).

    Attributes
    ----------
    subsystem : str
    rho : float
        The nominal certified level.
    n_samples, seed : int
    scalings : tuple of float
        The measured box half-widths (relative), increasing.
    cases : list of RobustCase
        The nominal set (scaling 0) first, then per scaling 8 one-at-a-time sets and 16
        corners.
    seconds : float
    """

    subsystem: str
    rho: float
    n_samples: int
    seed: int
    scalings: tuple[float, ...]
    cases: list[RobustCase] = field(default_factory=list)
    seconds: float = 0.0

    def violations(self, s: float) -> int:
        """Violating samples over every set of the scaling ``s``."""
        return sum(c.n_violations for c in self.cases if c.scaling == s)

    def clean_up_to(self, box: float) -> bool:
        """No violation at the nominal set or any scaling ``<= box``."""
        return all(c.n_violations == 0 for c in self.cases if c.scaling <= box)

    @property
    def largest_clean(self) -> float:
        """The largest measured scaling up to which no set showed a violation (0: none)."""
        out = 0.0
        for s in self.scalings:
            if not self.clean_up_to(s):
                break
            out = s
        return out

    def first_violation(self) -> RobustCase | None:
        """At the smallest scaling with a violation, the set whose witness has smallest ``V``."""
        bad = [c for c in self.cases if c.n_violations]
        if not bad:
            return None
        s = min(c.scaling for c in bad)
        return min((c for c in bad if c.scaling == s), key=lambda c: c.witness["V"])

    def table(self) -> list[dict[str, Any]]:
        """Per scaling: sets, violating sets, violating samples, the largest ``Vdot / V``."""
        rows = []
        for s in sorted({c.scaling for c in self.cases}):
            cs = [c for c in self.cases if c.scaling == s]
            one = [c for c in cs if c.label.startswith("one")]
            cor = [c for c in cs if c.label.startswith("corner")]
            rows.append({"scaling": s, "n_sets": len(cs),
                         "violating_sets": sum(1 for c in cs if c.n_violations),
                         "one_at_a_time_violating": sum(1 for c in one if c.n_violations),
                         "corners_violating": sum(1 for c in cor if c.n_violations),
                         "violations": sum(c.n_violations for c in cs),
                         "max_vdot_over_v": max(c.max_vdot_over_v for c in cs)})
        return rows

    def to_json(self) -> dict[str, Any]:
        fv = self.first_violation()
        return {"subsystem": self.subsystem, "rho": self.rho, "n_samples": self.n_samples,
                "seed": self.seed, "scalings": list(self.scalings),
                "parameters": list(ROBUST_PARAMS),
                "largest_clean_box": self.largest_clean, "table": self.table(),
                "first_violation": None if fv is None else {
                    "set": fv.label, "scaling": fv.scaling, "factors": fv.factors,
                    "state": fv.witness},
                "seconds": self.seconds}


def parameter_sets(scalings: tuple[float, ...]) -> list[tuple[str, float, np.ndarray]]:
    """``(label, scaling, factors on (M, m, J, l))``: the nominal set, then per scaling the
    one-at-a-time sets and the 16 corners."""
    out = [("nominal", 0.0, np.ones(4))]
    for s in scalings:
        for k, name in enumerate(ROBUST_PARAMS):
            for sg in (-1.0, 1.0):
                f = np.ones(4)
                f[k] += sg * s
                out.append((f"one {name}{'+' if sg > 0 else '-'}{100 * s:g}%", s, f))
        for signs in itertools.product((-1.0, 1.0), repeat=4):
            out.append(("corner " + " ".join(f"{n}{'+' if g > 0 else '-'}" for n, g in
                                             zip(ROBUST_PARAMS, signs, strict=True))
                        + f" {100 * s:g}%", s, 1.0 + s * np.array(signs)))
    return out


def robustness(sub: Subsystem, params: ReducedParams, rho: float,
               scalings: tuple[float, ...], n_samples: int, seed: int) -> Robustness:
    """Sample ``Vdot`` on ``{V <= rho}`` of the perturbed plants (see the module docstring).

    Parameters
    ----------
    sub : Subsystem
        The nominal design's subsystem (``K``, ``P``).
    params : ReducedParams
        The nominal parameters (also the law's).
    rho : float
        The nominal (certified) level.
    scalings : tuple of float
        Relative errors, increasing.
    n_samples, seed : int
        Seeded samples of ``{V <= rho}`` (the same for every set): half uniform in the set,
        half on its boundary.

    Returns
    -------
    Robustness
    """
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    dim = len(sub.idx)
    U = unit_sphere(rng, dim, n_samples)
    half = n_samples // 2  # the rest on the boundary {V = rho}, where a tight certificate
    U[:, :half] *= rng.uniform(0, 1, half) ** (1 / dim)  # breaks first
    Z = level_points(sub, rho, U)
    Pm = sub.embed_P()
    p0 = dynamics.params_vector(params)
    out = Robustness(sub.name, float(rho), n_samples, seed, tuple(scalings))
    for label, s, f in parameter_sets(tuple(scalings)):
        pp = p0.copy()
        pp[:4] *= f
        V, Vd = evaluate_perturbed(Z, sub.K, Pm, p0, pp)
        bad = Vd >= 0
        ratio = Vd / np.maximum(V, 1e-300)
        wit = None
        if bad.any():
            j = int(np.argmin(np.where(bad, V, np.inf)))
            wit = dict(zip(CONTROLLABLE_COORDS, Z[:, j].tolist(), strict=True)) | {
                "V": float(V[j]), "Vdot": float(Vd[j])}
        out.cases.append(RobustCase(label, float(s), dict(zip(ROBUST_PARAMS, f.tolist(),
                                                              strict=True)),
                                    int(bad.sum()), float(np.max(ratio)), wit))
    out.seconds = time.perf_counter() - t0
    return out

"""Slices of the catch's certified set against the sampled set and the simulated basin.

On a plane through the upright equilibrium spanned by two coordinates of ``z`` (the others
at 0) -- ``(theta, thetad)`` for the forward and the coupled subsystem, ``(e_psi, psid)``
for the coupled one (the forward subsystem has the heading at its reference) -- a grid of
``[roa] slice_grid`` x ``slice_grid`` states is

* tested against the **certified set** ``{V <= rho_certified}`` (areas on a grid refined
  :data:`REFINE` times, since the sets are thin ellipses along the basin's band);
* tested against the **sampled true set** ``{V <= rho_sampled}`` of the same ``V``: the
  sublevel set up to the level at which the seeded sampling of the whole subsystem first
  found ``Vdot >= 0`` (:func:`analysis.studies.roa.sampling_estimate`), i.e. where
  ``Vdot < 0`` holds up to the sampled level (not the basin);
* simulated under the catch law from every grid state on the batch simulator
  (:func:`analysis.studies.roa.loop.simulate_batch`, converged or not): the **simulated
  basin** on the slice, within the grid's window; and ``4 slice_grid`` starts on the
  slice of the certified set's boundary ``{V = rho_certified}`` are simulated too.

The window's half-widths are :data:`WINDOW_FACTOR` times those of the slice of
``{V <= rho_sampled}`` (``|theta| <= pi``).  Where the basin reaches the window's edge the
basin area is that of the window's part only (``basin_at_window_edge``), and the certified
area fraction is then an upper bound.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from analysis.config.names import CONTROLLABLE_COORDS
from analysis.studies.roa.loop import Subsystem, angle_of, evaluate, simulate_batch
from models.parameters import ReducedParams

WINDOW_FACTOR = 2.0
"""Half-widths of a slice's window, in units of the half-widths of ``{V <= rho_sampled}``
on the slice."""
REFINE = 4
"""The fine grid of ``V`` and ``Vdot`` (areas and contours) has ``REFINE (n - 1) + 1`` points
per axis: every ``REFINE``-th point is a simulated grid state."""
SLICE_PAIRS: dict[str, tuple[tuple[str, str], ...]] = {
    "forward": (("theta", "thetad"),),
    "coupled": (("theta", "thetad"), ("e_psi", "psid")),
}
"""The slices of each subsystem (the forward subsystem has ``e_psi = psid = 0``)."""


@dataclass
class Slice:
    """One slice: grid values, the three sets and their comparison.

    Attributes
    ----------
    subsystem : str
    coords : tuple of str
        The two free coordinates (x axis, y axis).
    x, y : numpy.ndarray
        Axes of the simulated grid.
    V, Vdot : numpy.ndarray
        ``V`` and ``Vdot`` on the fine grid (:data:`REFINE`; ``len(yf) x len(xf)``).
    converged : numpy.ndarray of bool
        Whether the catch, simulated from the grid state, converged (``len(y) x len(x)``).
    boundary_converged : numpy.ndarray of bool
        The simulated starts on the slice of ``{V = rho_certified}`` (empty without a
        certificate).
    rho_certified : float or None
        ``None`` without a certificate (then no certified set is drawn or compared).
    rho_sampled : float
    t_final : float
        The simulation horizon used [s].
    seconds : float
    note : str
        Starts the simulator could not finish (empty if none).
    """

    subsystem: str
    coords: tuple[str, str]
    x: np.ndarray
    y: np.ndarray
    V: np.ndarray
    Vdot: np.ndarray
    converged: np.ndarray
    boundary_converged: np.ndarray
    rho_certified: float | None
    rho_sampled: float
    t_final: float
    seconds: float
    note: str = ""

    @property
    def xf(self) -> np.ndarray:
        return np.linspace(self.x[0], self.x[-1], REFINE * (self.x.size - 1) + 1)

    @property
    def yf(self) -> np.ndarray:
        return np.linspace(self.y[0], self.y[-1], REFINE * (self.y.size - 1) + 1)

    @property
    def certified_mask(self) -> np.ndarray:
        """On the fine grid."""
        if self.rho_certified is None:
            return np.zeros(self.V.shape, bool)
        return self.V <= self.rho_certified

    @property
    def true_mask(self) -> np.ndarray:
        """On the fine grid."""
        return self.V <= self.rho_sampled

    @property
    def cell_area(self) -> float:
        """Of the simulated grid (the fine grid's is ``cell_area / REFINE^2``)."""
        return float((self.x[1] - self.x[0]) * (self.y[1] - self.y[0]))

    def summary(self) -> dict[str, Any]:
        """The slice's numbers: areas, fractions, the inclusion checks and a witness.

        ``level_fraction`` = certified level / sampled level of the same ``V``;
        ``area_fraction_basin`` = certified area / simulated-basin area (in the window);
        ``certified_in_true``: every fine-grid state of the certified set is in the sampled
        set; ``certified_in_basin``: every simulated state of the certified set (grid states
        inside it and the starts on its boundary) converged; ``certified_diverged`` those that
        did not (``witness``: the first); ``true_vdot_nonneg``: fine-grid states of the
        sampled set (origin excluded) where ``Vdot >= 0``.
        """
        cm, tm, bm = self.certified_mask, self.true_mask, self.converged
        a = self.cell_area
        af = a / REFINE**2
        cg = cm[::REFINE, ::REFINE]  # the simulated grid states of the certified set
        n_c, n_t, n_b = int(cm.sum()), int(tm.sum()), int(bm.sum())
        bad = cg & ~bm
        witness = None
        if bad.any():
            iy, ix = np.argwhere(bad)[0]
            witness = {self.coords[0]: float(self.x[ix]), self.coords[1]: float(self.y[iy]),
                       "V": float(self.V[REFINE * iy, REFINE * ix]), "start": "grid"}
        elif (~self.boundary_converged).any():
            witness = {"start": "boundary of the certified set on the slice",
                       "index": int(np.argmin(self.boundary_converged))}
        n_bad = int(bad.sum()) + int((~self.boundary_converged).sum())
        origin = (self.V <= 1e-12 * max(self.rho_sampled, 1e-300))
        edge = np.concatenate([bm[0], bm[-1], bm[:, 0], bm[:, -1]])
        rc = self.rho_certified
        return {
            "subsystem": self.subsystem, "coords": list(self.coords),
            "grid": [int(self.x.size), int(self.y.size)], "refine": REFINE,
            "window": {self.coords[0]: float(self.x[-1]), self.coords[1]: float(self.y[-1])},
            "rho_certified": rc, "rho_sampled": self.rho_sampled,
            "n_certified_grid": int(cg.sum()), "n_boundary": int(self.boundary_converged.size),
            "n_basin": n_b,
            "area_certified": n_c * af, "area_sampled": n_t * af, "area_basin": n_b * a,
            "level_fraction": (rc / self.rho_sampled if rc is not None and self.rho_sampled > 0
                               else None),
            "area_fraction_sampled": n_c / n_t if rc is not None and n_t else None,
            "area_fraction_basin": n_c * af / (n_b * a) if rc is not None and n_b else None,
            "basin_at_window_edge": bool(edge.any()),
            "certified_in_true": bool(not (cm & ~tm).any()),
            "certified_in_basin": n_bad == 0,
            "certified_diverged": n_bad,
            "true_vdot_nonneg": int((tm & ~origin & (self.Vdot >= 0)).sum()),
            "witness": witness, "t_final": self.t_final, "seconds": self.seconds,
            "note": self.note,
        }

    def figure(self) -> dict[str, Any]:
        """The plotter's data (grids as lists) and the summary."""
        return {"x": self.x.tolist(), "y": self.y.tolist(), "xf": self.xf.tolist(),
                "yf": self.yf.tolist(), "V": self.V.tolist(), "Vdot": self.Vdot.tolist(),
                "converged": self.converged.astype(int).tolist(), "summary": self.summary()}


def _p_block(sub: Subsystem, coords: tuple[str, str]) -> np.ndarray:
    """The 2 x 2 block of ``sub.P`` of the slice ``coords`` (``V`` on the slice)."""
    i, j = (sub.coords.index(c) for c in coords)
    return sub.P[np.ix_([i, j], [i, j])]


def window(sub: Subsystem, coords: tuple[str, str], rho: float) -> tuple[float, float]:
    """Half-widths of the window of the slice ``coords``: :data:`WINDOW_FACTOR` times those
    of ``{V <= rho}`` on the slice (``theta`` read through :func:`angle_of`, ``<= pi``)."""
    ext = WINDOW_FACTOR * np.sqrt(max(rho, 0.0) * np.diag(np.linalg.inv(_p_block(sub, coords))))
    out = []
    for c, e in zip(coords, ext, strict=True):
        out.append(float(angle_of(min(e, 2.0)) if c == "theta" else e))
    return out[0], out[1]


def slice_check(sub: Subsystem, params: ReducedParams, coords: tuple[str, str],
                rho_certified: float | None, rho_sampled: float, n_grid: int,
                t_sim: float) -> Slice:
    """The slice ``coords`` of ``sub``: ``V``, ``Vdot`` and the simulated catch on an
    ``n_grid`` x ``n_grid`` grid of the window (:func:`window` of ``rho_sampled``).

    Parameters
    ----------
    sub : Subsystem
    params : ReducedParams
    coords : tuple of str
        Two coordinates of ``sub`` (the others are 0).
    rho_certified : float or None
        The certified level (``None``: no certificate).
    rho_sampled : float
        The sampled level of the same ``V`` (also sets the window).
    n_grid : int
        Grid points per axis (``[roa] slice_grid``).
    t_sim : float
        Simulation horizon [s] (lengthened to the settling time by ``simulate_batch``).

    Returns
    -------
    Slice
    """
    t0 = time.perf_counter()
    hx, hy = window(sub, coords, rho_sampled)
    x = np.linspace(-hx, hx, n_grid)
    y = np.linspace(-hy, hy, n_grid)
    nf = REFINE * (n_grid - 1) + 1
    ia, ib = CONTROLLABLE_COORDS.index(coords[0]), CONTROLLABLE_COORDS.index(coords[1])
    Xf, Yf = np.meshgrid(np.linspace(-hx, hx, nf), np.linspace(-hy, hy, nf))
    Zf = np.zeros((6, Xf.size))
    Zf[ia], Zf[ib] = Xf.ravel(), Yf.ravel()
    V, Vd, _ = evaluate(Zf, sub.K, sub.embed_P(), params)
    Z = Zf.reshape(6, nf, nf)[:, ::REFINE, ::REFINE].reshape(6, -1)
    nb = 0
    if rho_certified is not None:  # starts on the slice of {V = rho_certified}
        L2 = np.linalg.cholesky(_p_block(sub, coords))
        nb = 4 * n_grid
        ang = np.linspace(0, 2 * np.pi, nb, endpoint=False)
        pts = math.sqrt(rho_certified) * np.linalg.solve(L2.T, np.vstack([np.cos(ang),
                                                                          np.sin(ang)]))
        Zb = np.zeros((6, nb))
        Zb[ia], Zb[ib] = pts
        it = CONTROLLABLE_COORDS.index("theta")
        Zb[it] = angle_of(Zb[it])
        Z = np.hstack([Z, Zb])
    b = simulate_batch(sub, params, Z, t_sim)
    ng = n_grid * n_grid
    return Slice(sub.name, coords, x, y, V.reshape(nf, nf), Vd.reshape(nf, nf),
                 b.converged[:ng].reshape(n_grid, n_grid), b.converged[ng:ng + nb],
                 rho_certified, float(rho_sampled), b.t_final, time.perf_counter() - t0,
                 b.note)


def subsystem_slices(sub: Subsystem, params: ReducedParams, rho_certified: float | None,
                     rho_sampled: float, n_grid: int, t_sim: float) -> list[Slice]:
    """Every slice of :data:`SLICE_PAIRS` of ``sub``."""
    if not (math.isfinite(rho_sampled) and rho_sampled > 0):
        return []
    return [slice_check(sub, params, pair, rho_certified, rho_sampled, n_grid, t_sim)
            for pair in SLICE_PAIRS[sub.name]]

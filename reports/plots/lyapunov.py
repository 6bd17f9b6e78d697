"""Plotters of the "Stability claims" section (drawing only; the data come from analysis)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap

from reports.plots import plotter

_LABELS = {"V_E": ("V_E = E^2/2 [J^2]", "V_E dot [J^2/s]"),
           "Vunit": ("V_psi = k_psi e^2/2 + e'^2/2", "V_psi dot")}


@plotter("lyapunov.trajectory")
def trajectory(data: dict, path: Path) -> Path:
    """V and Vdot (AD lines, finite-difference dots) along the Section 4 run, per law."""
    keys = ("V_E", "Vunit")
    fig, axes = plt.subplots(len(keys), 2, figsize=(11, 6.5), squeeze=False)
    colours = {"printed": "tab:red", "corrected": "tab:blue"}
    for run in data["runs"]:
        t = np.asarray(run["t"], dtype=float)
        c = colours.get(run["law"], None)
        for row, key in enumerate(keys):
            ser = run["series"][key]
            axes[row, 0].plot(t, np.asarray(ser["V"], dtype=float), color=c, label=run["law"])
            axes[row, 1].plot(np.asarray(ser["t_fd"], dtype=float),
                              np.asarray(ser["Vdot_ad"], dtype=float), color=c,
                              label=f"{run['law']} (AD)")
            tf = np.asarray(ser["t_fd"], dtype=float)
            step = max(1, tf.size // 60)
            axes[row, 1].plot(tf[::step], np.asarray(ser["Vdot_fd"], dtype=float)[::step], "o",
                              ms=3, mfc="none", color=c, label=f"{run['law']} (FD)")
    for row, key in enumerate(keys):
        for col in range(2):
            ax = axes[row, col]
            ax.set_yscale("symlog", linthresh=1e-2)
            ax.grid(True, alpha=0.3)
            ax.set_xlabel("t [s]")
            ax.set_ylabel(_LABELS[key][col])
            ax.legend(fontsize=7)
    fig.suptitle("Lyapunov functions along the Section 4 run (runs stop at escape or at the "
                 "origin)", fontsize=10)
    fig.tight_layout()
    out = path.with_suffix(".png")
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


@plotter("lyapunov.sign_map")
def sign_map(data: dict, path: Path) -> Path:
    """Sign of Vdot on a 2-D slice, with the worst counterexample marked."""
    x = np.asarray(data["x"], dtype=float)
    y = np.asarray(data["y"], dtype=float)
    V = np.asarray(data["values"], dtype=float)
    tol = float(data.get("tolerance", 1e-9))
    S = np.where(~np.isfinite(V), np.nan, np.where(V > tol, 1.0, np.where(V < -tol, -1.0, 0.0)))
    cmap = ListedColormap(["#4c72b0", "#dddddd", "#c44e52"])
    norm = BoundaryNorm([-1.5, -0.5, 0.5, 1.5], cmap.N)
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    m = ax.pcolormesh(x, y, S, cmap=cmap, norm=norm, shading="auto")
    cb = fig.colorbar(m, ax=ax, ticks=[-1, 0, 1])
    cb.ax.set_yticklabels(["< 0", "~ 0", "> 0"])
    cx = data["counterexample"][data["x_name"]]
    cy = data["counterexample"][data["y_name"]]
    ax.plot([cx], [cy], marker="*", ms=14, color="k", mfc="yellow",
            label=f"worst counterexample (Vdot = {data['max_vdot']:.3g})")
    if data.get("excluded_radius"):
        ax.add_patch(plt.Circle((0.0, 0.0), float(data["excluded_radius"]), fill=False,
                                ls="--", color="k", label="excluded disc (psi_d singular)"))
    ax.set_xlabel(data["x_name"])
    ax.set_ylabel(data["y_name"])
    ax.set_title(data.get("title", ""), fontsize=8)
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    out = path.with_suffix(".png")
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out

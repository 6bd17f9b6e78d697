"""Plotters of the region-of-attraction section (rendering only)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from reports.plots import plotter

_STYLE = {"certified": ("tab:green", "-"), "sampled": ("tab:orange", "--"),
          "simulated": ("tab:purple", ":")}


@plotter("roa_slice")
def roa_slice(data: dict, path: Path) -> Path:
    th = np.asarray(data["theta"])
    wd = np.asarray(data["thetad"])
    TH, WD = np.meshgrid(th, wd)
    V = np.asarray(data["V"])
    Vd = np.asarray(data["Vdot"])
    fig, ax = plt.subplots(figsize=(7, 5.5))
    ax.contourf(TH, WD, (Vd >= 0).astype(float), levels=[0.5, 1.5], colors=["0.85"])
    ax.plot([], [], "s", color="0.85", label="Vdot >= 0 on the slice")
    for name, rho in data["levels"].items():
        if not (np.isfinite(rho) and rho > 0):
            continue
        col, ls = _STYLE.get(name, ("k", "-"))
        ax.contour(TH, WD, V, levels=[rho], colors=[col], linestyles=[ls], linewidths=2)
        ax.plot([], [], color=col, ls=ls, lw=2, label=f"V = rho_{name} = {rho:.4g}")
    for tr in data.get("trajectories", []):
        ax.plot(tr["theta"], tr["thetad"], color="tab:blue" if tr["converged"] else "tab:red",
                lw=0.8)
    for tr in data.get("outside", []):
        ax.plot(tr["theta"], tr["thetad"], color="tab:blue" if tr["converged"] else "tab:red",
                lw=0.8, ls="--")
    ax.plot([], [], color="tab:blue", lw=0.8, label="simulated: converges")
    ax.plot([], [], color="tab:red", lw=0.8, label="simulated: does not converge")
    ax.set(xlim=(th[0], th[-1]), ylim=(wd[0], wd[-1]), xlabel="theta [rad]",
           ylabel="thetadot [rad/s]",
           title="forward subsystem, slice p = v = 0 (trajectories projected)")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    out = path.with_suffix(".png")
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out

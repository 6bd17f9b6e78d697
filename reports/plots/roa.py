"""Plotters of the region-of-attraction section (rendering only)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from reports.plots import plotter
from reports.plots import save as _save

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
        if rho is None or not (np.isfinite(rho) and rho > 0):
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
    return _save(fig, path)


@plotter("roa_certified_slices")
def roa_certified_slices(data: dict, path: Path) -> Path:
    slices = data["slices"]
    fig, axes = plt.subplots(1, len(slices), figsize=(5.2 * len(slices), 4.8), squeeze=False)
    for ax, sl in zip(axes[0], slices, strict=True):
        x, y = np.asarray(sl["x"]), np.asarray(sl["y"])
        X, Y = np.meshgrid(x, y)
        XF, YF = np.meshgrid(np.asarray(sl["xf"]), np.asarray(sl["yf"]))
        V, Vd = np.asarray(sl["V"]), np.asarray(sl["Vdot"])
        conv = np.asarray(sl["converged"], float)
        sm = sl["summary"]
        ax.contourf(X, Y, conv, levels=[0.5, 1.5], colors=["#cfe2f3"])
        ax.plot([], [], "s", color="#cfe2f3", label="simulated basin (converges)")
        grows = (Vd >= 0) & (V > 1e-12 * max(V.max(), 1e-300))  # the origin left out
        if grows.any():
            ax.contourf(XF, YF, grows.astype(float), levels=[0.5, 1.5], colors="none",
                        hatches=["..."])
            ax.plot([], [], "s", color="w", mec="0.4", label="Vdot >= 0")
        for name, rho in (("certified", sm["rho_certified"]), ("sampled", sm["rho_sampled"])):
            if rho is None or not (np.isfinite(rho) and rho > 0):
                continue
            col, ls = _STYLE[name]
            if V.min() <= rho <= V.max():
                ax.contour(XF, YF, V, levels=[rho], colors=[col], linestyles=[ls],
                           linewidths=2)
            ax.plot([], [], color=col, ls=ls, lw=2, label=f"V = rho_{name} = {rho:.4g}")
        cx, cy = sm["coords"]
        frac = ("no certificate" if sm["rho_certified"] is None else
                f"level {sm['level_fraction']:.3f}, area / basin "
                f"{sm['area_fraction_basin']:.3f}")
        ax.set(xlim=(x[0], x[-1]), ylim=(y[0], y[-1]), xlabel=f"{cx}", ylabel=f"{cy}",
               title=f"{sm['subsystem']}: ({cx}, {cy})\ncertified fraction: {frac}")
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(True, alpha=0.3)
    return _save(fig, path)


@plotter("hybrid_runs")
def hybrid_runs(data: dict, path: Path) -> Path:
    runs = data["runs"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for k, run in enumerate(runs):
        t = np.asarray(run["t"])
        col = f"C{k}"
        axes[0].plot(t, run["theta"], color=col, lw=1, label=f"{run['label']} ({run['status']})")
        axes[1].semilogy(t, np.maximum(np.asarray(run["distance"]), 1e-12), color=col, lw=1)
        axes[2].semilogy(t, np.maximum(np.asarray(run["V"]), 1e-16), color=col, lw=1)
        for sw in run["switches"]:
            for ax in axes:
                ax.axvline(sw["t"], color=col, lw=0.8, ls="--" if sw["kind"] == "catch" else ":")
    if runs:
        axes[2].axhline(runs[0]["rho_in"], color="k", lw=0.8, ls="--", label="rho_in")
        axes[2].axhline(runs[0]["rho_out"], color="k", lw=0.8, ls=":", label="rho_out")
    axes[0].set(ylabel="theta (wrapped) [rad]", title="hybrid swing-up / LQR catch")
    axes[1].set(ylabel="distance to origin [m]")
    axes[2].set(ylabel="catch value V", xlabel="t [s]")
    axes[0].legend(fontsize=7)
    axes[2].legend(fontsize=7)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return _save(fig, path)

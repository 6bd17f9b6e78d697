"""Plotters of the Floquet section (figure data of :func:`reports.sections.floquet.report_section`).

Each takes the figure's data dict and a path, writes a PNG and returns its path.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from reports.plots import plotter
from reports.plots import save as _save

_STYLE = {"printed/reduction": ("tab:red", "o", "printed law (reduction)"),
          "corrected/reduction": ("tab:blue", "s", "corrected law (reduction)"),
          "printed/printed51": ("tab:orange", "^", "(51) as printed")}




@plotter("floquet.period")
def period(data: dict, path: Path) -> Path:
    """Shooting and elliptic periods vs ``|E_ref|`` with the fitted ``ln(1/|E_ref|)`` lines."""
    e = np.asarray(data["e_ref_mgl"], float)
    T = np.asarray(data["period"], float)
    Te = np.asarray(data["elliptic"], float)
    fig, ax = plt.subplots(figsize=(7, 4))
    for sign, name, c in ((-1, "swinging", "tab:blue"), (1, "rotating", "tab:green")):
        sel = np.sign(e) == sign
        order = np.argsort(np.abs(e[sel]))
        x = np.abs(e[sel])[order]
        ax.semilogx(x, T[sel][order], "o", color=c, label=f"{name}: shooting")
        ax.semilogx(x, Te[sel][order], "-", color=c, alpha=0.5, label=f"{name}: elliptic")
        sl = data["slopes"].get(name, {})
        if "slope" in sl and x.size:
            xx = np.geomspace(x.min(), x.max(), 50)
            ax.semilogx(xx, sl["theory_slope"] * np.log(1 / xx) + sl["intercept"], ":", color=c,
                        label=f"{name}: {sl['theory_slope']:.3f} ln(1/|e|) + b")
    ax.set(xlabel="|E_ref| / (m g l)", ylabel="period [s]",
           title="period diverges at the homoclinic level E = 0")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path)


@plotter("floquet.multipliers")
def multipliers(data: dict, path: Path) -> Path:
    """Largest nontrivial ``|mu|`` vs ``|E_ref|``, swinging and rotating, per variant."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for key, ser in data.items():
        color, marker, label = _STYLE.get(key, ("k", "x", key))
        e = np.asarray(ser["e_ref_mgl"], float)
        rho = np.asarray(ser["rho"], float)
        for ax, sign in zip(axes, (-1, 1), strict=True):
            sel = np.sign(e) == sign
            order = np.argsort(np.abs(e[sel]))
            ax.loglog(np.abs(e[sel])[order], rho[sel][order], marker=marker, color=color,
                      label=label)
    for ax, title in zip(axes, ("swinging (E_ref < 0)", "rotating (E_ref > 0)"), strict=True):
        ax.axhline(1.0, color="k", lw=0.8, ls="--")
        ax.set(xlabel="|E_ref| / (m g l)", title=title)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("max nontrivial |mu|")
    axes[0].legend(fontsize=8)
    return _save(fig, path)


@plotter("floquet.map")
def stability_map(data: dict, path: Path) -> Path:
    """``max |mu_nontrivial|`` over the ``(k_p, k_v)`` grid, one panel per law."""
    maps = data["maps"]
    fig, axes = plt.subplots(1, len(maps), figsize=(5.2 * len(maps), 4.2))
    axes = np.atleast_1d(axes)
    vals = np.concatenate([np.asarray(m["rho"], float).ravel() for m in maps])
    vals = vals[np.isfinite(vals) & (vals > 0)]
    # log colour scale centred on |mu| = 1 (white): blue stable, red unstable
    top = float(max(vals.max(), 1.0 / vals.min(), 1.01)) if vals.size else 10.0
    norm = LogNorm(vmin=1.0 / top, vmax=top)
    for ax, m in zip(axes, maps, strict=True):
        kp, kv = np.asarray(m["k_p"]), np.asarray(m["k_v"])
        rho = np.asarray(m["rho"], float)
        ix, iy = np.arange(kp.size), np.arange(kv.size)  # cells on the (log-spaced) grid
        pc = ax.pcolormesh(ix, iy, rho, shading="nearest", norm=norm, cmap="coolwarm")
        if rho.shape[0] > 1 and rho.shape[1] > 1:
            ax.contour(ix, iy, rho, levels=[1.0], colors="k", linewidths=1.2)
        for i, row in enumerate(m["verdict"]):
            for j, v in enumerate(row):
                ax.text(j, i, f"{rho[i, j]:.3g}\n{v}", ha="center", va="center", fontsize=6)
        px = np.interp(np.log(data["paper"][0]), np.log(kp), ix)
        py = np.interp(np.log(data["paper"][1]), np.log(kv), iy)
        ax.plot(px, py, "kx", ms=10, mew=2)
        ax.set_xticks(ix, [f"{v:.3g}" for v in kp], fontsize=7)
        ax.set_yticks(iy, [f"{v:.3g}" for v in kv], fontsize=7)
        ax.set(xlabel="k_p [N/m] (log grid)", ylabel="k_v [N s/m] (log grid)",
               title=f"{m['law']} law")
        fig.colorbar(pc, ax=ax, label="max nontrivial |mu|")
    return _save(fig, path)


@plotter("floquet.orbits")
def orbits(data: dict, path: Path) -> Path:
    """Phase portraits ``(theta, thetad)`` of the orbits and the separatrix."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    sep = data["separatrix"]
    th = np.asarray(sep["theta"])
    ax.plot(th, sep["thetad"], "k--", lw=1, label="separatrix E = 0")
    ax.plot(th, -np.asarray(sep["thetad"]), "k--", lw=1)
    cmap = plt.get_cmap("viridis")
    n = max(len(data["curves"]), 1)
    for i, c in enumerate(data["curves"]):
        ax.plot(c["theta"], c["thetad"], color=cmap(i / n),
                label=f"E_ref = {c['e_ref_mgl']:g} m g l")
    ax.set(xlabel="theta [rad] (0 = upright)", ylabel="thetad [rad/s]",
           title="periodic orbits (cart at rest) near the homoclinic orbit")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    return _save(fig, path)

"""Plotters of the "Controller and the paper's experiment" section (drawing only)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.ticker import FixedLocator
from PIL import Image

from reports.plots import plotter
from reports.plots import save as _save

COLORS = {"printed": "tab:red", "corrected": "tab:blue"}
PAPER_LABELS = ("x [m]", "y [m]", r"heading $\psi$ [rad]", r"$\dot x$ [m/s]", r"$\dot y$ [m/s]",
                r"yaw rate $\dot\psi$ [rad/s]", r"$\theta$ [rad]", r"$\dot\theta$ [rad/s]")


def _label(run: dict) -> str:
    return f"{run['law']} law ({run['status']} at t = {run['t_end']:.3g} s)"


def _break_wraps(a: np.ndarray) -> np.ndarray:
    """Insert NaN where a wrapped angle jumps by more than pi (no spurious lines)."""
    a = np.asarray(a, dtype=float).copy()
    jumps = np.nonzero(np.abs(np.diff(a)) > np.pi)[0]
    return np.insert(a, jumps + 1, np.nan)




@plotter("simulate.states")
def states(data: dict, path: Path) -> Path:
    """Figure 2: the eight paper states of each run (``data["runs"]``) versus time."""
    fig, axes = plt.subplots(4, 2, figsize=(10, 9), sharex=True)
    for run in data["runs"]:
        t = np.asarray(run["t"])
        X = np.asarray(run["x_paper"])
        for i, ax in enumerate(axes.flat):
            ax.plot(t, X[:, i], color=COLORS.get(run["law"]), lw=1.1,
                    label=_label(run) if i == 0 else None)
            if run["status"] != "completed":
                ax.plot(t[-1], X[-1, i], "x", color=COLORS.get(run["law"]))
    for i, ax in enumerate(axes.flat):
        ax.set_ylabel(PAPER_LABELS[i])
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.legend(loc="upper center", ncol=2, fontsize=8)
    fig.subplots_adjust(top=0.93, wspace=0.3)
    out = path.with_suffix(".png")
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


OFF_SCALE_FACTOR = 10.0
"""A run whose peak |value| exceeds this many times the smallest run's peak is off scale."""
SYMLOG_RANGE = 100.0
"""Symmetric-log axis when the peak exceeds this many times the typical |value|."""
LINTHRESH_MGL = {"E": 0.01, "E_total": 1.0}
"""Linear range of a symmetric-log energy axis, in units of m g l: the swing-up energy E
is resolved near its target 0; the total energy T + V (the robot's kinetic energy is of
the order of m g l) from m g l up."""


def _peak(t: np.ndarray, y: np.ndarray, given=None) -> tuple[float, float]:
    """(value, time) of the largest |y|: ``given`` (full-resolution) if supplied."""
    if given is not None:
        return float(given[0]), float(given[1])
    i = int(np.nanargmax(np.abs(y)))
    return float(y[i]), float(t[i])


def _symlog_ticks(curves, floor: float) -> list[float]:
    """0 and the decades beyond the linear range ``floor`` that the data reach."""
    ys = np.concatenate([y for _, _, y, _ in curves])
    first = int(np.ceil(np.log10(floor)))
    ticks = [0.0]
    for sign, top in ((1.0, np.nanmax(ys)), (-1.0, -np.nanmin(ys))):
        if top > floor:
            ticks += [sign * 10.0 ** k for k in range(first, int(np.ceil(np.log10(top))) + 1)]
    return sorted(ticks)


def _emptiest_corner(curves, ylim: tuple[float, float]) -> tuple[float, float]:
    """The axes-fraction corner (for a label) with the fewest data points near it."""
    t_all = np.concatenate([t for _, t, _, _ in curves])
    y_all = np.concatenate([y for _, _, y, _ in curves])
    t0, t1 = float(np.nanmin(t_all)), float(np.nanmax(t_all))
    fx = (t_all - t0) / max(t1 - t0, 1e-12)
    fy = (y_all - ylim[0]) / max(ylim[1] - ylim[0], 1e-12)
    corners = [(0.03, 0.95), (0.97, 0.95), (0.03, 0.05), (0.97, 0.05)]

    def crowd(c):
        near = (np.abs(fx - c[0]) < 0.5) & (np.abs(fy - c[1]) < 0.3)
        return int(np.count_nonzero(near))

    return min(corners, key=crowd)


def _energy_panel(ax, runs: list[dict], key: str, symbol: str, title: str) -> None:
    """One energy panel scaled to what it shows.

    The y-limits come from the runs that stay bounded; a run whose peak |value| is more
    than :data:`OFF_SCALE_FACTOR` times larger is clipped and annotated where it leaves the
    axis (with its peak value and time).  If no run stays bounded and the peaks dwarf the
    typical values, the axis is symmetric-log (linear within +-:data:`LINTHRESH_MGL` m g l).
    """
    curves = []
    for run in runs:
        t, y = np.asarray(run["t"], float), np.asarray(run[key], float)
        curves.append((run, t, y, _peak(t, y, run.get("peaks", {}).get(key))))
        ax.plot(t, y, color=COLORS.get(run["law"]), lw=1.1)
    peaks = np.array([abs(pk[0]) for *_, pk in curves])
    mgl = float(runs[0].get("mgl", 1.0)) if runs else 1.0
    floor = LINTHRESH_MGL.get(key, 0.01) * mgl
    smallest = float(peaks.min()) if peaks.size else 0.0
    inside = peaks <= OFF_SCALE_FACTOR * max(smallest, floor)
    ylabel = f"{symbol} [J]"
    if inside.any() and not inside.all():
        lo = min(float(np.nanmin(y)) for (_, _, y, _), ok in zip(curves, inside, strict=True)
                 if ok)
        hi = max(float(np.nanmax(y)) for (_, _, y, _), ok in zip(curves, inside, strict=True)
                 if ok)
        lo, hi = min(lo, 0.0), max(hi, 0.0)
        pad = 0.12 * max(hi - lo, floor)
        lo, hi = lo - pad, hi + pad
        ax.set_ylim(lo, hi)
        corner = _emptiest_corner(curves, (lo, hi))
        n_off = 0
        for (run, t, y, (pv, pt)), ok in zip(curves, inside, strict=True):
            if ok:
                continue
            out = np.nonzero((y > hi) | (y < lo))[0]
            k = int(out[0]) if out.size else len(t) - 1
            edge = hi if y[k] > hi else lo
            c = COLORS.get(run["law"])
            ax.plot(t[k], edge, marker="^" if edge == hi else "v", color=c, ms=7,
                    clip_on=False)
            fx, fy = corner
            ax.annotate(f"{run['law']}: leaves the axis at t = {t[k]:.3g} s;\n"
                        f"{symbol} = {pv:.4g} J at t = {pt:.3g} s",
                        xy=(t[k], edge), xycoords="data",
                        xytext=(fx, fy - 0.14 * n_off if fy > 0.5 else fy + 0.14 * n_off),
                        textcoords="axes fraction", fontsize=7, color=c,
                        ha="left" if fx < 0.5 else "right", va="top" if fy > 0.5 else "bottom",
                        arrowprops={"arrowstyle": "->", "color": c, "lw": 0.8},
                        bbox={"boxstyle": "round", "fc": "white", "ec": c, "alpha": 0.85})
            n_off += 1
        ylabel += " (clipped)"
    else:
        typical = max(float(np.nanmedian(np.concatenate([np.abs(y) for _, _, y, _ in curves]))),
                      floor)
        if peaks.max(initial=0.0) > SYMLOG_RANGE * typical:
            ax.set_yscale("symlog", linthresh=floor)
            ax.yaxis.set_major_locator(FixedLocator(_symlog_ticks(curves, floor)))
            ylabel += f" (symlog, linear within ±{floor:.2g} J)"
    ax.set(xlabel="t [s]", ylabel=ylabel, title=title)


@plotter("simulate.figure3")
def figure3(data: dict, path: Path) -> Path:
    """Figure 3: path, phase portrait, total and swing-up energy of each run.

    The energy panels are scaled by :func:`_energy_panel` (a diverging run does not
    flatten the others)."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    runs = data["runs"]
    for run in runs:
        c = COLORS.get(run["law"])
        X = np.asarray(run["x_min"])
        axes[0, 0].plot(X[:, 0], X[:, 1], color=c, lw=1.1, label=_label(run))
        axes[0, 0].plot(X[0, 0], X[0, 1], "o", color=c, ms=4)
        axes[0, 0].plot(X[-1, 0], X[-1, 1], "x", color=c)
        th = np.asarray(run["theta_wrapped"])
        thd = X[:, 6]
        jumps = np.nonzero(np.abs(np.diff(th)) > np.pi)[0]
        axes[0, 1].plot(_break_wraps(th), np.insert(thd, jumps + 1, np.nan), color=c, lw=0.9)
    axes[0, 0].plot(0, 0, "k*", ms=9, label="origin (goal)")
    axes[0, 0].set(xlabel="x [m]", ylabel="y [m]", title="path")
    axes[0, 0].axis("equal")
    axes[0, 0].legend(fontsize=7)
    axes[0, 1].set(xlabel=r"$\theta$ (wrapped) [rad]", ylabel=r"$\dot\theta$ [rad/s]",
                   title=r"phase portrait ($\theta$ = 0 upright)")
    _energy_panel(axes[1, 0], runs, "E_total", "T + V", "total system energy")
    axes[1, 1].axhline(0.0, color="k", lw=0.6, ls="--")
    _energy_panel(axes[1, 1], runs, "E", "E", "swing-up energy (20)")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    return _save(fig, path)


@plotter("simulate.path_heading")
def path_heading(data: dict, path: Path) -> Path:
    """Top-down path of each run with heading arrows evenly spaced in arc length."""
    runs = data["runs"]
    fig, axes = plt.subplots(1, len(runs), figsize=(5.5 * len(runs), 5), squeeze=False)
    for ax, run in zip(axes[0], runs, strict=True):
        c = COLORS.get(run["law"])
        X = np.asarray(run["x_min"])
        ax.plot(X[:, 0], X[:, 1], color=c, lw=1.0)
        # heading marks evenly spaced in arc length (the robot is slow at first)
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(X[:, 0]), np.diff(X[:, 1])))])
        marks = np.linspace(0.0, arc[-1], 20) if arc[-1] > 0 else np.zeros(1)
        idx = np.unique(np.searchsorted(arc, marks).clip(0, len(X) - 1))
        span = max(np.ptp(X[:, 0]), np.ptp(X[:, 1]), 1.0)
        L = span / 14.0
        ax.quiver(X[idx, 0], X[idx, 1], L * np.cos(X[idx, 2]), L * np.sin(X[idx, 2]), color=c,
                  angles="xy", scale_units="xy", scale=1.0, width=0.005)
        ax.plot(X[0, 0], X[0, 1], "go", ms=5, label="start")
        ax.plot(X[-1, 0], X[-1, 1], "kx", label=f"end: {run['status']}")
        ax.plot(0, 0, "k*", ms=9, label="origin")
        ax.set(xlabel="x [m]", ylabel="y [m]", title=f"{run['law']} law: path and heading")
        ax.axis("equal")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    return _save(fig, path)


@plotter("simulate.animation")
def animation(data: dict, path: Path) -> Path:
    """GIF of robot and pendulum for each run (``data["preview"]``: also the last frame)."""
    runs = data["runs"]
    n_frames = min(40, max(len(r["t"]) for r in runs))
    fig, axes = plt.subplots(2, len(runs), figsize=(3.2 * len(runs), 5.2), squeeze=False,
                             gridspec_kw={"height_ratios": [2, 1]})
    artists = []
    for j, run in enumerate(runs):
        c = COLORS.get(run["law"])
        top, side = axes[0, j], axes[1, j]
        tx, ty = np.asarray(run["trail_x"]), np.asarray(run["trail_y"])
        pad = 2.0
        top.set_xlim(min(tx.min(), 0) - pad, max(tx.max(), 0) + pad)
        top.set_ylim(min(ty.min(), 0) - pad, max(ty.max(), 0) + pad)
        top.set_aspect("equal")
        top.plot(tx, ty, color=c, lw=0.4, alpha=0.3)
        top.plot(0, 0, "k*", ms=7)
        top.set_title(f"{run['law']} ({run['status']})", fontsize=8)
        top.tick_params(labelsize=6)
        top.locator_params(nbins=4)
        trail, = top.plot([], [], color=c, lw=1.0)
        body, = top.plot([], [], color="k", lw=2.0)
        rod, = top.plot([], [], color=c, lw=1.0)
        bob, = top.plot([], [], "o", color=c, ms=4)
        side.set_xlim(-1.3 * run["l"], 1.3 * run["l"])
        side.set_ylim(-1.2 * run["l"], 1.2 * run["l"])
        side.set_aspect("equal")
        side.axhline(0, color="k", lw=0.5)
        side.set_title("pendulum, heading plane", fontsize=7)
        side.set_xticks([])
        side.set_yticks([])
        srod, = side.plot([], [], color=c, lw=1.5)
        sbob, = side.plot([], [], "o", color=c, ms=6)
        txt = side.text(0.02, 0.05, "", transform=side.transAxes, fontsize=7)
        artists.append((run, trail, body, rod, bob, srod, sbob, txt))

    def frame(i):
        out = []
        for run, trail, body, rod, bob, srod, sbob, txt in artists:
            k = min(i * len(run["t"]) // n_frames, len(run["t"]) - 1)
            x, y, ps, th, ll = run["x"][k], run["y"][k], run["psi"][k], run["theta"][k], run["l"]
            tt = np.asarray(run["trail_t"])
            m = tt <= run["t"][k]
            trail.set_data(np.asarray(run["trail_x"])[m], np.asarray(run["trail_y"])[m])
            hx, hy = np.cos(ps), np.sin(ps)
            body.set_data([x - 0.8 * hx, x + 0.8 * hx], [y - 0.8 * hy, y + 0.8 * hy])
            bx, by = x + ll * np.sin(th) * hx, y + ll * np.sin(th) * hy
            rod.set_data([x, bx], [y, by])
            bob.set_data([bx], [by])
            srod.set_data([0, ll * np.sin(th)], [0, ll * np.cos(th)])
            sbob.set_data([ll * np.sin(th)], [ll * np.cos(th)])
            txt.set_text(f"t = {run['t'][k]:.2f} s")
            out += [trail, body, rod, bob, srod, sbob, txt]
        return out

    fig.tight_layout()
    out = path.with_suffix(".gif")
    # blitting: the axes, trails of the whole run and labels are drawn once; each frame
    # redraws only the moving artists over that background (what PillowWriter would do with
    # a full redraw per frame)
    moving = [a for _, *arts in artists for a in arts]
    for a in moving:
        a.set_animated(True)
    fig.set_dpi(50)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    for i in range(n_frames):
        canvas.restore_region(background)
        for a in frame(i):
            fig.draw_artist(a)
        frames.append(Image.frombuffer("RGBA", canvas.get_width_height(),
                                       bytes(canvas.buffer_rgba()), "raw", "RGBA", 0, 1))
    frames[0].save(out, save_all=True, append_images=frames[1:], duration=1000 // 8, loop=0)
    if data.get("preview"):
        for a in moving:
            a.set_animated(False)
        fig.savefig(path.with_name(path.name + "_last.png"), dpi=50)
    plt.close(fig)
    return out

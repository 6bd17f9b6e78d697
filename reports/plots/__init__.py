"""Figure plotters, keyed by :attr:`reports.section.FigureData.kind`.

Each module in this package registers its plotters with :func:`plotter`;
:func:`draw` saves one figure as PNG (or GIF for animations).
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

PLOTTERS: dict[str, Callable] = {}


def plotter(kind: str):
    """Register ``fn(data: dict, path: Path) -> Path`` as the plotter of ``kind``."""

    def deco(fn):
        PLOTTERS[kind] = fn
        return fn

    return deco


def save(fig, path: Path, dpi: int = 90) -> Path:
    """Lay out Matplotlib figure ``fig``, write it to ``path`` as PNG and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    out = path.with_suffix(".png")
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def _load_all() -> None:
    for info in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{info.name}")


def draw(fig, outdir: Path) -> Path:
    """Draw :class:`~reports.section.FigureData` ``fig`` into ``outdir``; return the file."""
    if not PLOTTERS:
        _load_all()
    if fig.kind not in PLOTTERS:
        raise KeyError(f"no plotter registered for figure kind {fig.kind!r}")
    outdir.mkdir(parents=True, exist_ok=True)
    return PLOTTERS[fig.kind](fig.data, outdir / fig.name)

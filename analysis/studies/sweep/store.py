"""Saved sweep runs: NPZ (arrays) + JSON sidecar (summaries, grids, meta), keyed by content.

A run's key (:func:`run_key`) hashes everything its numbers depend on: the
config values it reads, the sweep settings, the switch levels, the catch LQR,
the generated C source and the source of the Python modules that compute it.
The report reuses a saved run whose key matches (:func:`load_matching`).
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import math
from dataclasses import asdict
from pathlib import Path
from types import ModuleType

import numpy as np

from analysis.config.io import to_jsonable
from analysis.simulation import batch
from analysis.studies.sweep.basins import (
    Axis,
    BasinMap,
    Context,
    GainMap,
    Grid,
    SweepRun,
    TuneResult,
)

KEY_VERSION = 4
RES_FIELDS: tuple[str, ...] = (
    "status", "t_end", "x_final", "t_catch", "t_switch", "n_switches", "peak_wheel_torque",
    "peak_input", "peak_displacement", "peak_radius", "final_sideways", "final_radius", "V_end",
    "nfev", "n_steps", "n_rejected", "mode_end")
"""The :class:`~analysis.simulation.batch.BatchResult` arrays saved per map."""
GAIN_MAP_ARRAYS: tuple[str, ...] = ("values0", "values1", "base", "status", "success", "t_catch")
"""The :class:`~analysis.studies.sweep.basins.GainMap` arrays saved per gain map."""
_NOT_KEYED = ("workers", "chunk_size", "scheduler", "out_dir")
"""Settings that do not change the numbers (backend and output folder)."""


def run_key(ctx: Context, extra: str, modules: tuple[ModuleType, ...]) -> str:
    """Hash of everything the results depend on (config values, settings, code).

    Parameters
    ----------
    ctx : Context
    extra : str
        What was run (e.g. the command's grid and controller options).
    modules : tuple of module
        The Python modules whose source the numbers depend on.

    Returns
    -------
    str
        16 hex digits.
    """
    cfg = ctx.config
    doc = {"params": list(ctx.params), "gains": list(ctx.gains),
           "base": list(ctx.settings.resolved_base_state),
           "sections": {k: cfg.sections.get(k) for k in ("sweep", "hybrid", "lqr", "simulate",
                                                          "wheels")},
           "settings": {k: v for k, v in asdict(ctx.settings).items() if k not in _NOT_KEYED},
           "levels": asdict(ctx.levels), "K": ctx.catch.K.tolist(), "P": ctx.catch.P.tolist(),
           "catch": [ctx.catch.catch_level, ctx.catch.dwell, ctx.catch.origin_tol,
                     ctx.catch.max_switches, ctx.swing_law, list(ctx.wheels), asdict(ctx.bounds)],
           "code": batch.source_hash(batch.generate_source()),
           "modules": hashlib.sha256(b"".join(Path(m.__file__).read_bytes()
                                              for m in modules)).hexdigest(),
           "extra": extra, "version": KEY_VERSION}
    return hashlib.sha256(json.dumps(to_jsonable(doc), sort_keys=True).encode()).hexdigest()[:16]


def save_run(sr: SweepRun, stem: Path, key: str, ctx: Context) -> dict[str, str]:
    """Write ``stem.npz`` (arrays) and ``stem.json`` (sidecar: summaries, grids, meta).

    Returns
    -------
    dict
        ``{"npz": path, "json": path}``.
    """
    stem.parent.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    maps = []
    for i, m in enumerate(sr.maps):
        arrays[f"map{i}.starts"] = m.starts
        arrays[f"map{i}.gains"] = m.gains
        for f in RES_FIELDS:
            arrays[f"map{i}.{f}"] = np.asarray(getattr(m.result, f))
        maps.append({"grid": {"label": m.grid.label, "axes": [asdict(a) for a in m.grid.axes]},
                     "controller": m.controller, "gains_label": m.gains_label,
                     "rho_in": m.rho_in, "summary": m.summary,
                     "wall_time": m.result.wall_time, "workers": m.result.workers,
                     "method": m.result.method, "origin_tol": m.result.origin_tol})
    for i, gm in enumerate(sr.gain_maps):
        for f in GAIN_MAP_ARRAYS:
            arrays[f"gainmap{i}.{f}"] = np.asarray(getattr(gm, f))
    side = {"key": key, "written": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
            "config": ctx.config.source, "maps": maps,
            "gain_maps": [{"controller": g.controller, "gains_label": g.gains_label,
                           "names": list(g.names), "wall_time": g.wall_time}
                          for g in sr.gain_maps],
            "tuned": asdict(sr.tuned) if sr.tuned else None, "meta": sr.meta,
            "levels": asdict(ctx.levels)}
    np.savez_compressed(stem.with_suffix(".npz"), **arrays)
    stem.with_suffix(".json").write_text(json.dumps(to_jsonable(side), indent=1))
    return {"npz": str(stem.with_suffix(".npz")), "json": str(stem.with_suffix(".json"))}


def _denan(obj):
    if isinstance(obj, dict):
        return {k: _denan(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_denan(v) for v in obj]
    return math.nan if isinstance(obj, str) and obj in ("nan", "inf", "-inf") else obj


def load_run(stem: Path) -> tuple[SweepRun, str]:
    """Read a run written by :func:`save_run`; returns ``(run, key)``."""
    side = _denan(json.loads(stem.with_suffix(".json").read_text()))
    with np.load(stem.with_suffix(".npz")) as z:
        arrays = {k: z[k] for k in z.files}
    sr = SweepRun(meta=side.get("meta", {}))
    for i, m in enumerate(side["maps"]):
        axes = tuple(Axis(**a) for a in m["grid"]["axes"])
        fields_ = {f: arrays[f"map{i}.{f}"] for f in RES_FIELDS}
        res = batch.BatchResult(**fields_, wall_time=m["wall_time"], workers=m["workers"],
                                controller=m["controller"], method=m["method"],
                                origin_tol=m["origin_tol"])
        sr.maps.append(BasinMap(Grid(m["grid"]["label"], axes), m["controller"],
                                m["gains_label"], arrays[f"map{i}.gains"], m["rho_in"],
                                arrays[f"map{i}.starts"], res, m["summary"]))
    for i, g in enumerate(side["gain_maps"]):
        a = {f: arrays[f"gainmap{i}.{f}"] for f in GAIN_MAP_ARRAYS}
        sr.gain_maps.append(GainMap(g["controller"], g["gains_label"], tuple(g["names"]),
                                    wall_time=g["wall_time"], **a))
    if side.get("tuned"):
        sr.tuned = TuneResult(**side["tuned"])
    return sr, side["key"]


def load_matching(stem: Path, key: str) -> SweepRun | None:
    """The run saved at ``stem`` if both files exist, are readable and carry ``key``."""
    if not (stem.with_suffix(".npz").exists() and stem.with_suffix(".json").exists()):
        return None
    try:
        sr, k = load_run(stem)
    except (OSError, KeyError, ValueError, TypeError):
        return None
    return sr if k == key else None


def remove_stale(folder: Path, prefix: str, keep: Path) -> None:
    """Delete the runs ``folder/prefix*`` (older code or config) other than ``keep``."""
    for old in folder.glob(f"{prefix}*"):
        if old.stem != keep.name and old.suffix in (".npz", ".json"):
            old.unlink(missing_ok=True)

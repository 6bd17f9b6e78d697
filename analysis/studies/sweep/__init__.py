"""The sweep study: a whole run (maps, gain maps, tuning), its assessment, saved results.

:func:`run` computes the requested basin maps and two-gain maps (and, with
tuning, the tuned gains and their maps); :func:`assess` adds what the claims
decide from: the first failing start of each ``theta`` map with the paper's
gains re-simulated tightly, and the tuned gains on held-out starts.
:func:`report_study` is the report's run (``theta`` and ``xy`` maps, gain
maps and tuning for the printed, corrected and hybrid controllers), reused
from ``[sweep] out_dir`` when a saved run has the same content key, and cached
per process; :func:`command_study` is the ``sweep`` command's run.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from analysis.config import Config
from analysis.config.io import progress
from analysis.config.sections.sweep import SweepSettings
from analysis.simulation.batch import backends, build, codegen, layout
from analysis.simulation.batch import run as batch_run
from analysis.studies.lyapunov import heading as stability_heading
from analysis.studies.sweep import basins, tuning
from analysis.studies.sweep import store as sweep_store
from analysis.studies.sweep.basins import (
    MAP_CONTROLLERS,
    Context,
    Grid,
    MapCheck,
    SweepRun,
    agreement_check,
    basin_map,
    check_map,
    context,
    named_grid,
)
from analysis.studies.sweep.tuning import TunedValidation, gain_maps, tune, validate_tuned

BASIN_GRID = "theta"
"""The map the basin claims are decided on (paper gains)."""


def _modules() -> tuple:
    return (layout, codegen, build, backends, batch_run, basins, tuning, stability_heading,
            sys.modules[__name__])


def run(ctx: Context, grids: list, controllers: tuple[str, ...], do_tune: bool = False
        ) -> SweepRun:
    """Compute the requested maps and gain maps (and the tuning, with tuned-gain maps).

    Parameters
    ----------
    ctx : Context
    grids : list
        :class:`~analysis.studies.sweep.basins.Grid` objects and ``"gains"`` (the two-gain maps).
    controllers : tuple of str
        From :data:`~analysis.studies.sweep.basins.MAP_CONTROLLERS`.
    do_tune : bool
        Tune the hybrid first and add a map of the tuned gains to every grid.

    Returns
    -------
    SweepRun
    """
    out = SweepRun()
    t0 = time.perf_counter()
    if do_tune:
        progress("[sweep] tuning the hybrid controller ...")
        out.tuned = tune(ctx)
    for g in grids:
        if g == "gains":
            progress(f"[sweep] two-gain maps of the base start: {', '.join(controllers)} ...")
            out.gain_maps += gain_maps(ctx, controllers, out.tuned)
            continue
        for c in controllers:
            progress(f"[sweep] map {g.label}: {c} ({g.axes[0].n * g.axes[1].n} starts) ...")
            out.maps.append(basin_map(ctx, g, c))
        if out.tuned is not None:
            progress(f"[sweep] map {g.label}: hybrid with tuned gains ...")
            out.maps.append(basin_map(ctx, g, "hybrid", out.tuned.vector(), out.tuned.rho_in,
                                      "tuned"))
    out.meta = {"seconds": time.perf_counter() - t0, "levels": asdict(ctx.levels)}
    return out


@dataclass
class SweepStudy:
    """A sweep run with what the claims decide from.

    Attributes
    ----------
    ctx : Context
    run : SweepRun
    map_checks : dict
        Controller -> :class:`~analysis.studies.sweep.basins.MapCheck` of its
        :data:`BASIN_GRID` map with the paper's gains (the maps the basin claims judge).
    tuned_check : TunedValidation or None
        The tuned gains on the validation starts (when the run tuned).
    agreement : dict or None
        :func:`~analysis.studies.sweep.basins.agreement_check` (report only).
    reused : bool
        The run was loaded from a saved run with the same key.
    stem : pathlib.Path or None
        Where the run is saved (``.npz`` + ``.json``).
    files : dict
        ``{"npz": path, "json": path}`` written by this call (empty when reused).
    """

    ctx: Context
    run: SweepRun
    map_checks: dict[str, MapCheck]
    tuned_check: TunedValidation | None
    agreement: dict[str, Any] | None = None
    reused: bool = False
    stem: Path | None = None
    files: dict[str, str] = field(default_factory=dict)

    def basin_maps(self) -> dict[str, basins.BasinMap]:
        """Controller -> its :data:`BASIN_GRID` map with the paper's gains."""
        return basin_maps(self.run)


def basin_maps(sr: SweepRun) -> dict[str, basins.BasinMap]:
    """Controller -> its :data:`BASIN_GRID` map with the paper's gains, in run order."""
    return {m.controller: m for m in sr.maps
            if m.grid.label == BASIN_GRID and m.gains_label == "paper"}


def assess(ctx: Context, sr: SweepRun) -> tuple[dict[str, MapCheck], TunedValidation | None]:
    """Tight re-checks of the basin maps' first failures and the tuned gains' validation."""
    checks = {c: check_map(ctx, m) for c, m in basin_maps(sr).items()}
    return checks, (validate_tuned(ctx, sr.tuned) if sr.tuned else None)


def command_study(ctx: Context, grids: list[Grid | str], controllers: tuple[str, ...],
                  do_tune: bool, extra: str) -> SweepStudy:
    """The ``sweep`` command's run: compute, save under ``out_dir/sweep_<key>``, assess."""
    sr = run(ctx, grids, controllers, do_tune=do_tune)
    key = sweep_store.run_key(ctx, extra, _modules())
    stem = ctx.settings.out_path / f"sweep_{key}"
    files = sweep_store.save_run(sr, stem, key, ctx)
    checks, tuned = assess(ctx, sr)
    return SweepStudy(ctx, sr, checks, tuned, None, False, stem, files)


_REPORT_STUDIES: dict[str, SweepStudy] = {}


def report_study(config: Config, quick: bool = False) -> SweepStudy:
    """The report's sweep: maps ``theta`` and ``xy``, gain maps, tuning (all controllers).

    Reuses a saved run with the same content key (``out_dir/report_<mode>_<key>``),
    else computes and saves it (removing the stale runs of that mode); the study
    is cached per process by the key, so the report section and the claims'
    checks compute it once (a later call returns it marked ``reused``).
    """
    st = SweepSettings.from_config(config, quick)
    ctx = context(config, st)
    key = sweep_store.run_key(ctx, "report", _modules())
    if key in _REPORT_STUDIES:  # computed (or loaded) earlier in this process
        return dataclasses.replace(_REPORT_STUDIES[key], reused=True, files={})
    mode = "quick" if st.quick else "full"
    stem = st.out_path / f"report_{mode}_{key}"
    sr = sweep_store.load_matching(stem, key)
    reused = sr is not None
    files: dict[str, str] = {}
    if sr is None:
        grids = [named_grid("theta", st), named_grid("xy", st), "gains"]
        sr = run(ctx, grids, MAP_CONTROLLERS, do_tune=True)
        sweep_store.remove_stale(st.out_path, f"report_{mode}_", stem)
        files = sweep_store.save_run(sr, stem, key, ctx)
    checks, tuned = assess(ctx, sr)
    agreement = agreement_check(ctx, n=st.check_starts, t_final=st.check_t_final)
    study = SweepStudy(ctx, sr, checks, tuned, agreement, reused, stem, files)
    _REPORT_STUDIES[key] = study
    return study

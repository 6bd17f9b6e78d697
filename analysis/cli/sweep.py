"""``python -m analysis sweep``: sweeps, basins of attraction and tuning on the batch simulator.

``python -m analysis sweep [--config F] [--grid theta|xy|gains|all|AXIS=lo:hi:n,AXIS=lo:hi:n]
[--controller printed|corrected|hybrid|all] [--tune] [--n-grid N] [--workers N]
[--scheduler tcp://HOST:PORT] [--out DIR] [--quick] [--json]``

Computes the requested maps and two-gain maps (:func:`analysis.studies.sweep.command_study`),
saves them as NPZ + JSON under ``--out`` (default ``[sweep] out_dir``) and prints
them; ``--json`` also carries the sweep claims decided from this run
(:mod:`analysis.claims.sweep`: the basin claims of the ``theta`` maps with the
paper's gains, the tuned-hybrid claim with ``--tune``).
"""

from __future__ import annotations

import argparse
import time

from analysis.claims import severity
from analysis.claims.sweep import decide_all, reproduce
from analysis.cli.output import CommandOutput
from analysis.config import Config, reproduce_command
from analysis.config.sections.sweep import SweepConfigError, SweepSettings, is_scheduler_address
from analysis.studies.sweep import command_study
from analysis.studies.sweep.basins import context, parse_controllers, parse_grid
from reports.sections.sweep import claims_text, run_json, run_text


def cli_arguments(p: argparse.ArgumentParser) -> None:
    """Options of the ``sweep`` command."""
    p.add_argument("--grid", default="all",
                   help="theta, xy, gains, all (comma-separated), or a custom map "
                        "AXIS=lo:hi:n,AXIS=lo:hi:n over (x, y, psi, theta, v, psid, thetad)")
    p.add_argument("--controller", default="all",
                   help="printed, corrected, hybrid or all (comma-separated)")
    p.add_argument("--tune", action="store_true",
                   help="tune the hybrid gains and switch level (seeded differential evolution)"
                        " and add basin maps of the tuned gains")
    p.add_argument("--n-grid", type=int, default=None, metavar="N",
                   help="points per axis of the named maps (default [sweep] grid_n)")
    p.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the batches on this dask.distributed scheduler")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="where to save NPZ + JSON (default [sweep] out_dir)")
    p.add_argument("--quick", action="store_true", help="small grids and budgets")


def cli_run(args, config: Config) -> CommandOutput:
    """Run the sweep of ``args`` and return its JSON document (with ``claims``) and text.

    Raises
    ------
    SweepConfigError
        Invalid ``--workers``, ``--scheduler``, ``--grid``, ``--n-grid`` or ``--controller``.
    """
    if args.workers is not None and args.workers < 1:
        raise SweepConfigError(f"--workers: must be >= 1, got {args.workers}")
    if args.scheduler and not is_scheduler_address(args.scheduler):
        raise SweepConfigError(f"--scheduler: expected an address like tcp://HOST:PORT, got "
                               f"{args.scheduler!r}")
    st = SweepSettings.from_config(config, args.quick).replace(
        workers=args.workers, scheduler=args.scheduler, out_dir=args.out)
    grids = parse_grid(args.grid, st, args.n_grid)
    controllers = parse_controllers(args.controller)
    t0 = time.perf_counter()
    ctx = context(config, st)
    study = command_study(ctx, grids, controllers, args.tune,
                          f"cli {args.grid} {args.controller} {args.tune} {args.n_grid}")
    claims = decide_all(study, reproduce(config, args.quick))
    doc = run_json(study.run, ctx)
    doc["saved"] = study.files
    doc["wall_time"] = time.perf_counter() - t0
    doc["reproduce"] = reproduce_command(
        "sweep", config, f"--grid {args.grid}", f"--controller {args.controller}",
        "--tune" if args.tune else "", "--quick" if args.quick else "", "--json")
    severity.settle(claims, config, args.quick)
    doc["claims"] = [c.to_json() for c in claims]
    text = run_text(study.run, ctx)
    if claims:
        text += "\n" + claims_text(claims)
    text += f"\nsaved {study.files['npz']} (+ .json); {doc['wall_time']:.1f} s"
    return CommandOutput(doc, text)

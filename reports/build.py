"""Build the report folder: every section, rendered (``python -m analysis report``).

Sections come from the modules of :mod:`reports.sections` listed in :data:`SECTIONS`;
each exposes ``report_section(config, quick) -> SectionResult``.  A section that raises
does not take the report down: it is shown as a failed section with its error, every
other section is written, and :func:`build` reports the failure (the command exits 1).
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import importlib
import importlib.metadata
import json
import multiprocessing
import os
import platform
import shutil
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from analysis.claims import severity
from analysis.claims.registry import REGISTRY, Session, settle
from analysis.config import Config
from analysis.config.io import progress, to_jsonable
from reports import compare as compare_mod
from reports import fingerprint as fingerprint_mod
from reports import page as page_mod
from reports import plots
from reports import summary as summary_mod
from reports.section import SectionResult

SECTIONS: tuple[str, ...] = ("audit", "simulate", "lyapunov", "lqr", "roa", "floquet", "sweep",
                             "prose")
"""Section keys, each the name of a module of :mod:`reports.sections`, in computing order."""

DEPENDENCIES = ("numpy", "scipy", "casadi", "control", "cvxpy", "clarabel", "scs", "sympy",
                "matplotlib")
TITLE = "Audit of 'Nonlinear control of a swinging pendulum on a wheeled mobile robot'"


def versions() -> dict[str, str]:
    """Python, platform and dependency versions (for the report's reproducibility record)."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in DEPENDENCIES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def check_sections(only: list[str] | None) -> list[str]:
    """The section keys to compute; raises ``ValueError`` naming an unknown key."""
    if not only:
        return list(SECTIONS)
    unknown = [k for k in only if k not in SECTIONS]
    if unknown:
        raise ValueError(f"--only: unknown section(s) {unknown}; allowed {list(SECTIONS)}")
    return [k for k in SECTIONS if k in only]


def compute_section(key: str, config: Config, quick: bool,
                    session: Session | None = None) -> SectionResult:
    """One section; an exception becomes a failed section carrying the error.

    ``session`` (the prose section only) carries the claim results computed before."""
    progress(f"[report] computing section {key} ...")
    t0 = time.perf_counter()
    try:
        mod = importlib.import_module(f"reports.sections.{key}")
        sec = (mod.report_section(config, quick=quick) if session is None
               else mod.report_section(config, quick=quick, session=session))
    except Exception as exc:  # one broken section must not hide the others
        sec = SectionResult(key=key, title=f"{key} (failed)", order=SECTIONS.index(key) * 10,
                            error=f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=8)}")
        progress(f"[report] section {key} FAILED: {type(exc).__name__}: {exc}")
    sec.seconds = time.perf_counter() - t0
    progress(f"[report] section {key} done in {sec.seconds:.1f} s")
    return sec


PROSE_KEY = "prose"
"""The section that restates other sections' claims: computed last, reusing their results."""


def _longest_first(keys: list[str]) -> list[str]:
    return sorted(keys, key=lambda k: EXPECTED_SECONDS.get(k, 10.0), reverse=True)


EXPECTED_SECONDS: dict[str, float] = {"roa": 16, "lyapunov": 15, "sweep": 13, "floquet": 10,
                                      "simulate": 5, "audit": 3, "lqr": 1}
"""Rough section times (full mode, 2 cores, the disk caches of ``build/`` warm): the order in
which workers take sections."""


def make_pool(jobs: int | None, n_tasks: int) -> ProcessPoolExecutor | None:
    """Worker processes for ``n_tasks`` tasks (None: compute in this process).

    ``jobs`` defaults to the number of cores; 1 (or a single task) means no workers.
    Workers are spawned, not forked, so no native library state is shared.
    """
    jobs = (os.cpu_count() or 1) if jobs is None else jobs
    if jobs < 1:
        raise ValueError(f"--jobs: must be >= 1, got {jobs}")
    if jobs == 1 or n_tasks < 2:
        return None
    return ProcessPoolExecutor(max_workers=min(jobs, n_tasks),
                               mp_context=multiprocessing.get_context("spawn"))


def collect(config: Config, quick: bool, only: list[str] | None = None,
            pool: ProcessPoolExecutor | None = None,
            on_done: Callable[[SectionResult], None] | None = None) -> list[SectionResult]:
    """Compute the sections (all, or ``only`` these keys), sorted by their report order.

    With a ``pool`` (:func:`make_pool`) the sections other than :data:`PROSE_KEY` run in its
    worker processes, longest first; the prose section then runs here, reusing their claim
    results (a :class:`~analysis.claims.registry.Session` passed to it).  A section whose
    worker fails for a reason of its own is recomputed here, so the result never depends on
    the number of workers.  ``on_done`` is called with each section as soon as it is
    computed (the report starts drawing its figures then).
    """
    keys = check_sections(only)
    topic = [k for k in keys if k != PROSE_KEY]
    done: dict[str, SectionResult] = {}
    if pool is not None:
        futures = {pool.submit(compute_section, k, config, quick): k
                   for k in _longest_first(topic)}
        for fut in as_completed(futures):
            k = futures[fut]
            try:
                done[k] = fut.result()
            except Exception as exc:  # e.g. a result that does not pickle: do it here
                progress(f"[report] section {k}: worker failed ({type(exc).__name__}: "
                         f"{exc}); computing it in the main process")
                continue
            if on_done is not None:
                on_done(done[k])
    for k in topic:
        if k not in done:
            done[k] = compute_section(k, config, quick)
            if on_done is not None:
                on_done(done[k])
    _settle(done.values())
    if PROSE_KEY in keys:
        session = Session(config, quick)
        session.share(c for s in done.values() for c in s.claims)
        done[PROSE_KEY] = compute_section(PROSE_KEY, config, quick, session)
        _settle([done[PROSE_KEY]])
        if on_done is not None:
            on_done(done[PROSE_KEY])
    out = sorted(done.values(), key=lambda s: s.order)
    # the defects' severities, by the rule of a lone section command: the records their
    # effects are read from are computed when ``only`` left them out
    severity.settle([c for s in out for c in s.claims], config, quick)
    return out


def _settle(sections) -> None:
    """Every record with its registered kind and the correction rule applied
    (:func:`~analysis.claims.registry.settle`), before the prose claims rest on them."""
    for sec in sections:
        for c in sec.claims:
            reg = REGISTRY.get(c.id)
            settle(c, reg.kind if reg is not None else None)


class FigureDrawer:
    """Draws sections' figures as soon as they are computed, in the pool's workers.

    Figures go to a staging folder first (the report folder is replaced only when all is
    computed); :meth:`collect` moves them into the report's ``figures/``.
    """

    def __init__(self, pool: ProcessPoolExecutor | None) -> None:
        self.pool = pool
        self.staging = Path(tempfile.mkdtemp(prefix="wmr-report-figures-"))
        self.futures: dict[str, Future] = {}
        self.tasks: dict[str, Any] = {}

    def submit(self, section: SectionResult) -> None:
        for f in section.figures:
            # file names carry the section key, so two sections never overwrite each other
            key = f"{section.key}/{f.name}"
            self.tasks[key] = dataclasses.replace(f, name=f"{section.key}_{f.name}")
            if self.pool is not None:
                self.futures[key] = self.pool.submit(draw_figure, self.tasks[key], self.staging)

    def collect(self, figdir: Path) -> tuple[dict[str, Path], list[str]]:
        """Wait for every figure and move it into ``figdir``; ``(files, failures)``."""
        files: dict[str, Path] = {}
        failures: list[str] = []
        for key, fig in self.tasks.items():
            try:
                drawn = (self.futures[key].result() if key in self.futures
                         else draw_figure(fig, self.staging))
                files[key] = Path(shutil.move(str(drawn), str(figdir / drawn.name)))
            except Exception as exc:  # a broken plot must not hide the results
                failures.append(f"{key}: {type(exc).__name__}: {exc}\n"
                                f"{traceback.format_exc(limit=2)}")
        shutil.rmtree(self.staging, ignore_errors=True)
        return files, failures


def draw_figure(fig, figdir: Path) -> Path:
    """Draw one figure into ``figdir`` (a worker task)."""
    return plots.draw(fig, figdir)


def write_report(sections: list[SectionResult], config: Config, outdir: Path, quick: bool,
                 seconds: float, command: str, comparison: dict[str, Any] | None = None,
                 drawer: FigureDrawer | None = None) -> dict[str, Any]:
    """Render figures, ``index.html`` and ``results.json`` into ``outdir`` (with
    ``comparison``, from :func:`reports.compare.compare`, also ``compare.html`` and
    ``compare.json``); return the JSON.  ``drawer`` holds figures already being drawn
    (by default they are drawn here)."""
    if outdir.exists():
        shutil.rmtree(outdir)
    figdir = outdir / "figures"
    figdir.mkdir(parents=True)
    t_fig = time.perf_counter()
    if drawer is None:
        drawer = FigureDrawer(None)
        for s in sections:
            drawer.submit(s)
    files, failures = drawer.collect(figdir)
    progress(f"[report] {len(files)} figures ready {time.perf_counter() - t_fig:.1f} s after "
             f"the last section")
    meta = {
        "title": TITLE,
        "generated": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "config": config.source, "quick": quick, "seconds": seconds, "command": command,
        "versions": versions(),
    }
    if comparison is not None:
        meta["compare"] = "compare.html"
    (outdir / "index.html").write_text(page_mod.render_page(sections, files, meta))
    results = {
        "meta": meta,
        "config": config.raw,
        "timings": {s.key: s.seconds for s in sections},
        "summary": summary_mod.to_json(sections),
        "claims": [c.to_json() for s in sections for c in s.claims],
        "sections": [s.to_json() for s in sections],
        "figures": sorted(str(p.relative_to(outdir)) for p in files.values()),
        "figure_failures": failures,
        "section_failures": {s.key: s.error for s in sections if s.error},
    }
    results["fingerprint"] = fingerprint_mod.fingerprint(results["claims"])
    if comparison is not None:
        compare_mod.write(outdir, comparison)
        (outdir / "compare.json").write_text(json.dumps(to_jsonable(comparison), indent=1))
        results["comparison"] = {k: comparison[k] for k in ("labels", "counts",
                                                            "config_differences",
                                                            "differences", "fingerprints")}
    (outdir / "results.json").write_text(json.dumps(to_jsonable(results), indent=1))
    return results


@dataclass
class ReportRun:
    """What :func:`build` wrote: the folder, the results document, the verdict counts and
    the computed sections (in report order)."""

    outdir: Path
    results: dict[str, Any]
    counts: dict[str, int]
    sections: list[SectionResult]

    @property
    def ok(self) -> bool:
        return not (self.results["figure_failures"] or self.results["section_failures"])


def build(config: Config, outdir: Path, *, quick: bool = False, only: list[str] | None = None,
          command: str = "python -m analysis report",
          compare: Config | str | compare_mod.OtherResults | None = None,
          jobs: int | None = None) -> ReportRun:
    """Compute the sections and write the report folder; with ``compare`` (a second
    design, or ``"tuned"`` for this config with the sweep's tuned gains), its sections too
    (same ``quick`` and ``only``) and the comparison; with a ``results.json`` from elsewhere
    (:func:`reports.compare.load_results`) the comparison with its records."""
    t0 = time.perf_counter()
    keys = check_sections(only)
    pool = make_pool(jobs, len(keys))
    drawer = FigureDrawer(pool)
    try:
        sections = collect(config, quick, keys, pool, on_done=drawer.submit)
        comparison = None
        if compare == compare_mod.TUNED:
            compare = compare_mod.tuned_config(config, sections)
        if isinstance(compare, Config):
            progress("[report] computing the sections of the compared design ...")
            other = collect(compare, quick, keys, pool)
            labels = (compare_mod.label(config, "this design"),
                      compare_mod.label(compare, "other"))
            if labels[0] == labels[1]:
                labels = (f"A: {labels[0]}", f"B: {labels[1]}")
            comparison = compare_mod.compare(sections, other, config, compare, labels)
        elif isinstance(compare, compare_mod.OtherResults):
            comparison = compare_mod.compare(sections, compare.sections(), config,
                                             compare.config(), ("this run", compare.label))
        res = write_report(sections, config, outdir, quick, time.perf_counter() - t0, command,
                           comparison, drawer)
    finally:
        if pool is not None:
            pool.shutdown()
    counts: dict[str, int] = {}
    for c in res["claims"]:
        counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    return ReportRun(outdir, res, counts, sections)

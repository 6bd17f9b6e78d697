"""``python -m analysis report [--out DIR] [--quick] [--only SECTION ...] [--compare OTHER.toml]``.

The whole report.

Writes ``index.html`` (self-contained), ``results.json`` and ``figures/`` into ``--out``
(default ``reports/latest`` under the working directory).  Exit status 1 when a section
or a figure failed (the rest of the report is still written).  With ``--compare
OTHER.toml`` the same sections are computed for the other design too, and ``compare.html``
and ``compare.json`` (both designs' verdicts and key numbers, the differences listed) are
written into the same folder; the JSON output then carries ``compare``.  ``--compare
OTHER/results.json`` compares with a report computed elsewhere (its records as they are).
``results.json`` carries ``fingerprint`` (:mod:`reports.fingerprint`): a digest of the
verdicts and key numbers, printed on the last line, equal on two machines that agree.
"""

from __future__ import annotations

import argparse

from analysis.cli.output import CommandOutput
from analysis.config import Config, load, reproduce_command
from analysis.config.io import output_dir
from reports import build as build_mod
from reports import compare as compare_mod

DEFAULT_OUT = "reports/latest"


def cli_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default=DEFAULT_OUT,
                   help=f"output folder (default: {DEFAULT_OUT} under the working directory)")
    p.add_argument("--quick", action="store_true",
                   help="small sample counts and horizons (used by the tests)")
    p.add_argument("--only", nargs="*", default=None, metavar="SECTION",
                   help=f"compute only these sections, of {list(build_mod.SECTIONS)}")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="worker processes for the sections (default: the number of cores; "
                        "1 computes them one after another in this process)")
    p.add_argument("--compare", default=None, metavar="OTHER.toml",
                   help="a second design (config file, or 'tuned' for this config with the "
                        "gains tuned by the sweep section) to put side by side with this "
                        "one, or a results.json written elsewhere (its records as they are): "
                        "writes compare.html and compare.json into --out")


def cli_run(args, config: Config) -> CommandOutput:
    outdir = output_dir(args.out)
    only = build_mod.check_sections(args.only)
    other = None
    if args.compare == "tuned":
        if args.only and "sweep" not in args.only:
            raise ValueError("--compare tuned needs the sweep section (add 'sweep' to --only)")
        other = "tuned"
    elif args.compare and args.compare.endswith(".json"):
        other = compare_mod.load_results(args.compare)
    elif args.compare:
        other = load(args.compare)
    cmd = reproduce_command("report", config, "--quick" if args.quick else "",
                            f"--only {' '.join(args.only)}" if args.only else "",
                            f"--compare {args.compare}" if args.compare else "")
    run = build_mod.build(config, outdir, quick=args.quick, only=only if args.only else None,
                          command=cmd, compare=other, jobs=args.jobs)
    res = run.results
    text = (f"report written to {outdir / 'index.html'}\n"
            f"{len(res['claims'])} claims: "
            + ", ".join(f"{k} {v}" for k, v in sorted(run.counts.items()))
            + (f"\nfigure failures: {len(res['figure_failures'])}" if res["figure_failures"]
               else "")
            + (f"\nfailed sections: {sorted(res['section_failures'])}"
               if res["section_failures"] else ""))
    summary = {"index": str(outdir / "index.html"), "results": str(outdir / "results.json"),
               "verdicts": run.counts, "timings": res["timings"],
               "figure_failures": res["figure_failures"],
               "section_failures": res["section_failures"], "claims": res["claims"],
               "fingerprint": res["fingerprint"]}
    if "comparison" in res:
        cmp = res["comparison"]
        k = cmp["counts"]
        summary["compare"] = {"html": str(outdir / "compare.html"),
                              "json": str(outdir / "compare.json"), **cmp}
        text += (f"\ncomparison {cmp['labels'][0]} vs {cmp['labels'][1]} written to "
                 f"{outdir / 'compare.html'}: {k['statements']} statements, "
                 f"{k['verdict_changes']} change verdict, {k['number_changes_only']} change "
                 "only numbers")
        for d in cmp["differences"]:
            if d["verdict_a"] != d["verdict_b"]:
                law = f" [{d['law']}]" if d["law"] else ""
                text += f"\n  {d['id']}{law}: {d['verdict_a']} -> {d['verdict_b']}"
    fp = res["fingerprint"]
    text += (f"\nfingerprint {fp['digest']} (verdicts and key numbers: "
             + ", ".join(f"{k} {v}" for k, v in fp["key_numbers"].items()
                         if v is not None and not isinstance(v, dict)) + ")")
    return CommandOutput(summary, text, exit_code=0 if run.ok else 1)

"""``python -m analysis lyapunov``: check the Lyapunov/LaSalle stability claims.

``--json`` prints ``{"claims": [...]}``: one record per statement -- law-independent
claims ``lyapunov.<key>`` once, law-dependent ones ``lyapunov.<law>.<key>`` per selected
law (:meth:`ClaimResult.to_json` fields, with ``evidence``, ``severity``, ``correction`` and
``high_precision``, plus ``max_vdot``, ``violation_fraction`` and ``counterexample`` at the
top level of each record).
"""

from __future__ import annotations

import argparse

from analysis.claims import severity
from analysis.claims.lyapunov import claim_json, resolve_ids, run_claims
from analysis.cli.output import CommandOutput
from analysis.config import Config
from analysis.config.names import LAW_NAMES
from reports.sections.lyapunov import render_text


def cli_arguments(p: argparse.ArgumentParser) -> None:
    """Options: ``--law``, ``--claim`` (repeatable), ``--quick``."""
    p.add_argument("--law", choices=LAW_NAMES, default=None,
                   help="law-dependent claims only for this control law (default: both)")
    p.add_argument("--claim", action="append", default=None, metavar="ID",
                   help="check only this claim (repeatable; e.g. lyapunov.corrected.eq27, or "
                        "eq27 for every law)")
    p.add_argument("--quick", action="store_true",
                   help="2^12 samples, short runs (as the tests and report --quick)")


def cli_run(args: argparse.Namespace, config: Config) -> CommandOutput:
    """Run the selected claims; JSON ``{"claims": [...]}`` and the text with a closing note."""
    laws = (args.law,) if args.law else LAW_NAMES
    only = resolve_ids(args.claim)
    res = severity.settle(run_claims(config, laws, quick=args.quick, only=only), config,
                          args.quick)
    return CommandOutput({"claims": [claim_json(r) for r in res]}, render_text(res))

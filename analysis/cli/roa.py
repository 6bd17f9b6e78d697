"""``python -m analysis roa [--config F] [--json] [--quick]``.

Region of attraction of the LQR catch (:mod:`analysis.studies.roa`) and the hybrid runs
from the Section 4 start; the JSON carries the claim records of the report's ``roa``
section under ``"claims"``.
"""

from __future__ import annotations

import argparse

from analysis.claims import severity
from analysis.claims.roa import CHECK_ERRORS, decide, undecided
from analysis.cli.output import CommandOutput
from analysis.config import Config
from reports.sections.roa import compute, document, to_text


def cli_arguments(p: argparse.ArgumentParser) -> None:
    """Options of the ``roa`` command."""
    p.add_argument("--quick", action="store_true", help="small sample counts (seconds)")


def cli_run(args: argparse.Namespace, config: Config) -> CommandOutput:
    """Run the ROA study and the hybrid runs; JSON document plus ``claims``, or the text."""
    quick = bool(getattr(args, "quick", False))
    try:
        an, runs = compute(config, quick=quick)
    except CHECK_ERRORS as exc:  # a method failed: the claims say so, no traceback
        claims = undecided(config, exc)
        doc = {"error": f"{type(exc).__name__}: {exc}", "rho_certified": None,
               "certificate": f"no certificate: the study could not run ({exc})",
               "claims": [c.to_json() for c in severity.settle(claims, config, quick)]}
        return CommandOutput(doc, "\n".join(f"claim {c.id}: {c.verdict} -- {c.summary}"
                                             for c in claims))
    claims = decide(an, runs, config)
    severity.settle(claims, config, quick)
    doc = document(config, an, runs) | {"claims": [c.to_json() for c in claims]}
    text = (to_text(an) + "\n" + doc["closing_note"] + "\n"
            + "\n".join(f"claim {c.id}: {c.verdict} -- {c.summary}" for c in claims))
    return CommandOutput(doc, text)

"""``python -m analysis lqr [--config F] [--json] [--heading RAD]``.

Linearisation at the upright equilibrium, controllability and the catch LQR
(:mod:`analysis.studies.lqr`); the JSON carries the claim records of the report's
``lqr`` section under ``"claims"``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

from analysis.claims import severity
from analysis.claims.lqr import decide
from analysis.cli.output import CommandOutput
from analysis.config import Config
from analysis.config.io import progress
from analysis.config.sections.lqr import LQRConfigError, LQRSettings
from analysis.studies.lqr import analyse
from reports.sections.lqr import to_json, to_text


def cli_arguments(p: argparse.ArgumentParser) -> None:
    """Options of the ``lqr`` command."""
    p.add_argument("--heading", type=float, default=None, metavar="RAD",
                   help="heading psi0 of the linearisation (default: [lqr] heading)")


def cli_run(args: argparse.Namespace, config: Config) -> CommandOutput:
    """Run the LQR study; JSON document plus ``claims``, or the text summary."""
    h = getattr(args, "heading", None)
    if h is not None and not math.isfinite(h):
        raise LQRConfigError(f"--heading: must be a finite angle in rad, got {h!r}")
    st = LQRSettings.from_config(config)
    if h is not None:
        st = dataclasses.replace(st, heading=float(h))
    progress("[lqr] linearising and designing the LQR ...")
    an = analyse(config, st)
    claims = decide(an, config)
    severity.settle(claims, config)
    doc = to_json(an) | {"claims": [c.to_json() for c in claims]}
    text = to_text(an) + "\n" + "\n".join(f"claim {c.id}: {c.verdict}" for c in claims)
    return CommandOutput(doc, text)

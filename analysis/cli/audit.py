"""``python -m analysis audit``: the printed model equations against the derivation."""

from __future__ import annotations

import argparse

from analysis.claims import severity
from analysis.claims.audit import audit_claims
from analysis.cli.output import CommandOutput
from analysis.config import Config, reproduce_command
from analysis.config.sections.audit import AuditSettings
from analysis.studies.audit import EQUATION_KEYS, run_audit
from reports.sections.audit import audit_text


def cli_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``audit``: ``--equation KEY`` (repeatable)."""
    p.add_argument("--equation", action="append", default=None, metavar="KEY",
                   help="audit only this printed equation (repeatable; e.g. 16, lambda, "
                        "input_map)")


def cli_run(args: argparse.Namespace, config: Config) -> CommandOutput:
    """Run the audit (all equations and the model self-checks, or the ``--equation`` ones).

    Returns
    -------
    CommandOutput
        JSON: ``claims`` (the claim records), ``n_samples``, ``seed``, ``tolerance``,
        ``seconds``; text: one line per claim.

    Raises
    ------
    ValueError
        For an unknown ``--equation`` key.
    """
    keys = None if args.equation is None else tuple(args.equation)
    unknown = sorted(set(keys or ()) - set(EQUATION_KEYS))
    if unknown:
        raise ValueError(f"--equation: unknown equation(s) {unknown}; allowed "
                         f"{list(EQUATION_KEYS)}")
    settings = AuditSettings.from_config(config)
    study = run_audit(settings, keys=keys)
    claims = audit_claims(study, config)
    severity.settle(claims, config)
    doc = {"claims": [c.to_json() for c in claims], "n_samples": settings.n_samples,
           "seed": settings.seed, "tolerance": settings.tolerance, "seconds": study.seconds}
    text = audit_text(claims, study.seconds, reproduce_command("audit", config, "--json"))
    return CommandOutput(doc, text)

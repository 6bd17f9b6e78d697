"""``python -m analysis simulate``: one closed-loop run, or the list of law changes.

``python -m analysis simulate [--config F] --law printed|corrected|hybrid [--plant printed]
[--form paper] [--t-final T] [--e-ref E] [--law-changes] [--json]``

* a run (:func:`analysis.simulation.single.simulate`): the JSON document is
  :meth:`SimulationResult.summary` plus ``"assessment"``
  (:func:`analysis.studies.simulate.assess`), ``"run"`` (the run's outcome,
  :mod:`analysis.simulation.outcome`) and ``"claims"``: from the paper's start and horizon
  (derived plant, minimal form, ``e_ref = 0``) the ``simulate.section4.<law>.*`` records,
  decided on the same robustness runs as the report (the same verdicts); for other settings
  empty (a single run of arbitrary settings decides no registered claim);
* ``--law-changes``: the changes printed -> corrected law, the parts kept, the corrected law,
  and ``"claims"``: the ``simulate.law_change.*`` claims (identities of the corrected law,
  proved symbolically);
* ``--law hybrid``: the swing-up + LQR catch run (:mod:`analysis.cli.simulate_hybrid`).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict

from analysis.claims import severity
from analysis.claims.simulate import decide_experiment, decide_law_changes
from analysis.cli import simulate_hybrid
from analysis.cli.output import CommandOutput
from analysis.config import Config
from analysis.config.io import progress
from analysis.control import laws
from analysis.control.corrected import derive_corrected
from analysis.simulation.single import FORMS, simulate
from analysis.studies.law_changes import unchanged_parts
from analysis.studies.simulate import (
    ExperimentSettings,
    assess,
    config_identity_checks,
    config_law_changes,
    experiment_run,
)
from reports.sections.simulate import render_law_changes, render_run


def cli_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``simulate``."""
    p.add_argument("--law", default="printed",
                   help=f"control law, one of {list(laws.LAW_NAMES)} or 'hybrid' (swing-up + "
                        f"LQR catch)")
    p.add_argument("--swing-law", default=None, metavar="LAW",
                   help="swing-up law of --law hybrid (default: [hybrid] law, 'corrected')")
    p.add_argument("--plant", default="derived",
                   help=f"plant, one of {list(laws.PLANT_NAMES)} (default: derived)")
    p.add_argument("--form", default="minimal", help=f"state form, one of {list(FORMS)}")
    p.add_argument("--t-final", type=float, default=None, metavar="T",
                   help="horizon [s] (default: [simulation] t_final)")
    p.add_argument("--e-ref", type=float, default=0.0, metavar="E",
                   help="swing-up energy reference [J] (default 0, the paper)")
    p.add_argument("--law-changes", action="store_true",
                   help="print the list of changes printed -> corrected law instead")


def _law_changes(config: Config) -> CommandOutput:
    n = laws.CHECK_STATES
    changes = config_law_changes(config, n)
    doc = {"changes": [asdict(c) for c in changes],
           "unchanged": [asdict(u) for u in unchanged_parts()],
           "corrected_law": [{"key": e.key, "equations": list(e.equations), "title": e.title,
                              "defines": str(e.defines), "expression": e.text}
                             for e in derive_corrected().equations],
           "n_states": n, "seed": laws.CHECK_SEED,
           "claims": [c.to_json() for c in severity.settle(decide_law_changes(
               config, changes, config_identity_checks(config, n), n), config)]}
    return CommandOutput(doc, render_law_changes(doc["changes"]))


def cli_run(args: argparse.Namespace, config: Config) -> CommandOutput:
    """Run the command: a simulation, ``--law-changes``, or ``--law hybrid``."""
    if args.law_changes:
        return _law_changes(config)
    if args.law == "hybrid":
        return simulate_hybrid.cli_run(args, config)
    laws.check_law(args.law)
    laws.check_plant(args.plant)
    progress(f"[simulate] {args.law} law, {args.plant} plant, {args.form} form")
    section4 = (args.plant == "derived" and args.form == "minimal" and args.e_ref == 0.0
                and args.t_final in (None, config.simulation["t_final"]))
    claims = []
    if section4:
        # the paper's start and horizon: the report's robust run (its base run is this run)
        rr = experiment_run(config, "section4", args.law, ExperimentSettings.from_config(config))
        res, a = rr.base, rr.assessments["base"]
        claims = [c.to_json() for c in severity.settle(
            decide_experiment(config, rr, "section4"), config)]
    else:
        res = simulate(config, law=args.law, plant=args.plant, form=args.form,
                       t_final=args.t_final, e_ref=args.e_ref)
        a = assess(res)
    summary = res.summary()
    doc = {**summary, "assessment": asdict(a), "run": a.outcome.as_record(), "claims": claims}
    return CommandOutput(doc, render_run(summary))

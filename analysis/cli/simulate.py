"""``python -m analysis simulate``: one closed-loop run, or the list of law changes.

``python -m analysis simulate [--config F] --law printed|corrected|hybrid [--plant printed]
[--form paper] [--t-final T] [--e-ref E] [--law-changes] [--json]``

* a run (:func:`analysis.simulation.single.simulate`): the JSON document is
  :meth:`SimulationResult.summary` plus ``"assessment"``
  (:func:`analysis.studies.simulate.assess`) and ``"claims"`` (empty: a single run of
  arbitrary settings decides no claim; the Section 4 claims need the robustness runs of
  the report, ``python -m analysis report --only simulate``);
* ``--law-changes``: the changes printed -> corrected law, the parts kept, the corrected law,
  and ``"claims"``: the ``simulate.law_change.*`` claims (identities of the corrected law,
  proved symbolically);
* ``--law hybrid``: the swing-up + LQR catch run (:mod:`analysis.cli.simulate_hybrid`).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict

from analysis.claims.simulate import decide_law_changes
from analysis.cli import simulate_hybrid
from analysis.cli.output import CommandOutput
from analysis.config import Config
from analysis.config.io import progress
from analysis.control import laws
from analysis.control.corrected import derive_corrected
from analysis.simulation.single import FORMS, simulate
from analysis.studies.law_changes import unchanged_parts
from analysis.studies.simulate import assess, config_identity_checks, config_law_changes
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
           "claims": [c.to_json() for c in decide_law_changes(
               config, changes, config_identity_checks(config, n), n)]}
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
    res = simulate(config, law=args.law, plant=args.plant, form=args.form,
                   t_final=args.t_final, e_ref=args.e_ref)
    summary = res.summary()
    doc = {**summary, "assessment": asdict(assess(res)), "claims": []}
    return CommandOutput(doc, render_run(summary))

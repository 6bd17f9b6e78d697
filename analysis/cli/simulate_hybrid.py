"""``python -m analysis simulate --law hybrid [--swing-law LAW] [--t-final T] [--json]``.

The hybrid swing-up / LQR catch from the config's initial state
(:func:`analysis.simulation.hybrid.simulate_hybrid`), switch levels from ``[hybrid]`` or
the region of attraction (:func:`analysis.studies.roa.resolve_levels`).
:mod:`analysis.cli.simulate` dispatches here for ``--law hybrid``.  The JSON document is
:meth:`HybridResult.outcome` plus ``"claims"`` (empty, as for any single ``simulate`` run:
the hybrid claims ``roa.hybrid.*`` need the Section 4 runs of both laws and gains,
``python -m analysis roa``).
"""

from __future__ import annotations

import argparse

from analysis.cli.output import CommandOutput
from analysis.config import Config
from analysis.config.io import progress
from analysis.config.sections.hybrid import HybridSettings
from analysis.config.sections.roa import ROASettings
from analysis.simulation.hybrid import simulate_hybrid
from analysis.studies.roa import resolve_levels
from reports.sections.roa import hybrid_text


def cli_run(args: argparse.Namespace, config: Config) -> CommandOutput:
    """Run the hybrid controller; JSON: :meth:`HybridResult.outcome` and ``claims``, or text.

    Uses ``args.swing_law`` (default ``[hybrid] law``) and ``args.t_final`` (default
    ``[simulation] t_final``) of the ``simulate`` command.
    """
    st = HybridSettings.from_config(config).with_law(getattr(args, "swing_law", None))
    progress(f"[simulate] hybrid: {st.law} swing-up + LQR catch")
    levels = resolve_levels(config, st, ROASettings.from_config(config))
    res = simulate_hybrid(config, law=st.law, levels=levels,
                          t_final=getattr(args, "t_final", None))
    out = res.outcome()
    return CommandOutput(out | {"claims": []}, hybrid_text(out))

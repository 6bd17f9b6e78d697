"""``python -m analysis floquet``: Floquet multipliers of the periodic orbits of the 1-D limit (51).

JSON document (an object): ``orbits`` (one :meth:`OrbitResult.to_json` per orbit),
``mgl`` [J], ``settings`` (the numerical settings), and ``claims``: a list of
:meth:`ClaimResult.to_json` records decided from what the command computed:

* ``floquet.chung_hauser`` decided from the orbits of this run (always), judged on the
  ``--law`` given (default the paper's printed law; ``numbers.judged_law``);
* ``floquet.eq51_reduction`` with ``--check-reduction`` (then also
  ``reduction_check`` and, as before, the same record under ``claim``);
* with ``--report-claims`` instead the three claims exactly as the report shows them
  (``floquet.eq51_reduction``, ``floquet.chung_hauser``, ``floquet.homoclinic_limit``,
  from the report's full study, same numbers).
"""

from __future__ import annotations

import argparse
from typing import Any

from analysis.claims import severity
from analysis.claims.floquet import decide_chung_hauser, decide_eq51
from analysis.claims.registry import ClaimResult
from analysis.cli.output import CommandOutput
from analysis.config import Config
from analysis.config.io import progress
from analysis.config.sections.floquet import FloquetSettings
from analysis.control import laws
from analysis.studies.eq51 import reduction_study
from analysis.studies.floquet import OrbitStudy, analyse_orbit, floquet_study, orbit_reproduce
from analysis.studies.reduced_loop import MODELS, check_e_ref, mgl
from reports.sections.floquet import render_orbits, section_claims


def cli_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``floquet``."""
    p.add_argument("--law", choices=laws.LAW_NAMES, default=None,
                   help="control law (default: both)")
    p.add_argument("--e-ref", type=float, default=None, metavar="X",
                   help="energy reference E_ref in joules (default: the config's "
                        "floquet.e_ref_mgl values times m g l)")
    p.add_argument("--model", choices=MODELS, default="reduction",
                   help="reduced model: the suite's reduction (default) or (51) as printed")
    p.add_argument("--no-fd", action="store_true",
                   help="skip the finite-difference cross-check of the monodromy")
    p.add_argument("--check-reduction", action="store_true",
                   help="also check (51) and the reduction at seeded random states")
    p.add_argument("--report-claims", action="store_true",
                   help="also run the report's Floquet study and carry its three claims "
                        "(as in the report) under 'claims'")


def cli_run(args, config: Config) -> CommandOutput:
    """Analyse the requested orbits; JSON and text as described in the module docstring."""
    st = FloquetSettings.from_config(config)
    p = config.params
    law_list = list(laws.LAW_NAMES) if args.law is None else [args.law]
    if args.e_ref is not None:
        e_list = [check_e_ref(args.e_ref, p)]
    else:
        e_list = [e * mgl(p) for e in st.e_ref_mgl]
    orbits = []
    for law in law_list:
        for e in e_list:
            progress(f"[floquet] {law} law, {args.model}, e_ref = {e:.6g} J")
            orbits.append(analyse_orbit(e, law, args.model, p, config.gains, st,
                                        fd_check=not args.no_fd,
                                        raise_on_failure=args.e_ref is not None,
                                        reproduce=orbit_reproduce(config, law, args.model, e)))
    doc: dict[str, Any] = {"orbits": [r.to_json() for r in orbits], "mgl": mgl(p),
                           "settings": st.numerics()}
    study = floquet_study(config, st) if args.report_claims else None
    claims: list[ClaimResult] = []
    if args.check_reduction:
        red = study.reduction if study is not None else reduction_study(config, st)
        c = decide_eq51(red, config)
        doc["reduction_check"] = red.check
        doc["claim"] = c.to_json()
        claims.append(c)
    if study is not None:
        claims = section_claims(study, config)
    else:
        claims.append(decide_chung_hauser(OrbitStudy(orbits), config,
                                          law=args.law or "printed"))
    severity.settle(claims, config)
    doc["claims"] = [c.to_json() for c in claims]
    text = render_orbits(orbits, args.model, mgl(p), claims)
    failed = any(r.period is None for r in orbits)
    return CommandOutput(doc, text, 1 if failed else 0)

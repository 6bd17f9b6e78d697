"""``make certify``: search the catch certificates afresh and write them as package data.

``python -m analysis.studies.roa.certify [--config FILE.toml] [--mode full|quick|both]
[--subsystem forward|coupled|both] [--out DIR]`` runs the level search of
:func:`analysis.studies.roa.sos.sos_certificate` with the stored certificates ignored (progress
on stderr) and writes one JSON document per SOS program
(:func:`analysis.numerics.sos_store.record`) into ``--out`` (default: the package's
:data:`~analysis.studies.roa.sos.CERTIFICATE_DIR`, which ships with the package).  Every later
run whose program has the same fingerprint verifies the stored document exactly instead of
searching.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from analysis.config import Config, load
from analysis.config.io import progress
from analysis.config.sections.roa import ROASettings
from analysis.control.lqr import cached_design
from analysis.numerics import sos_store
from analysis.studies.roa import sos as roa_sos
from analysis.studies.roa.loop import Subsystem, subsystems


def write_certificates(sub: Subsystem, config: Config, st: ROASettings,
                       cert: roa_sos.Certificate, folder: Path) -> list[Path]:
    """The certified programs of ``cert`` (searched for ``sub`` under ``config``, ``st``)
    written into ``folder``; ``ValueError`` if a program is not certified."""
    out = []
    for (end, prob, _pm, _e), lev in zip(roa_sos.programs(sub, config.params, st), cert.levels,
                                         strict=True):
        doc = sos_store.record(prob, lev, roa_sos.search_settings(st),
                               roa_sos.about(sub, config.params, st, end))
        tag = "quick" if st.quick else "full"
        k = roa_sos.COS_E_ENDS.index(end)
        out.append(sos_store.write(folder, f"{sub.name}-{tag}-{k}", doc))
    return out


def certify(config: Config, quick: bool, names: list[str], folder: Path) -> list[Path]:
    """Search (no stored certificate used) and write the certificates of ``names``."""
    st = ROASettings.from_config(config, quick)
    subs = subsystems(cached_design(config.params, config.settings("lqr", quick)))
    paths = []
    for name in names:
        t0 = time.perf_counter()
        progress(f"[certify] {name} ({'quick' if quick else 'full'} mode): searching ...")
        cert = roa_sos.sos_certificate(subs[name], config.params, st, stored=False)
        if not cert.certified:
            raise SystemExit(f"error: {name}: no certificate: {cert.reason}")
        written = write_certificates(subs[name], config, st, cert, folder)
        progress(f"[certify] {name}: level {cert.rho:.6g} in {time.perf_counter() - t0:.0f} s "
                 f"-> {', '.join(p.name for p in written)}")
        paths += written
    return paths


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis.studies.roa.certify",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default=None)
    p.add_argument("--mode", choices=("full", "quick", "both"), default="both")
    p.add_argument("--subsystem", choices=("forward", "coupled", "both"), default="both")
    p.add_argument("--out", default=str(roa_sos.CERTIFICATE_DIR))
    args = p.parse_args(argv)
    config = load(args.config)
    names = ["forward", "coupled"] if args.subsystem == "both" else [args.subsystem]
    modes = [False, True] if args.mode == "both" else [args.mode == "quick"]
    for quick in modes:
        for path in certify(config, quick, names, Path(args.out)):
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())

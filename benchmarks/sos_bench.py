"""SOS certificate sizes and solve times of the catch (issue: region of attraction).

:func:`sos_rows` solves the forward and coupled certificates of the paper's catch afresh
(no cache: the times are measured here, full-mode settings) and reports, per program, the
Gram block sizes, the number of coefficient rows, the bisection solves and their time, the
rigorous check's time and margins, and the certified level.
"""

from __future__ import annotations

import time

from analysis.config import load
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.roa import ROASettings
from analysis.control.lqr import cached_design
from analysis.studies.roa.loop import subsystems
from analysis.studies.roa.sos import sos_certificate


def sos_rows(quick: bool = False) -> list[dict]:
    """One row per SOS program of the paper's catch (``quick``: the quick ROA presets)."""
    cfg = load()
    st = ROASettings.from_config(cfg, quick)
    subs = subsystems(cached_design(cfg.params, LQRSettings.from_config(cfg)))
    rows = []
    for name in ("forward", "coupled"):
        t0 = time.perf_counter()
        cert = sos_certificate(subs[name], cfg.params, st, stored=False)  # solved afresh
        wall = time.perf_counter() - t0
        for prog, lev in zip(cert.programs, cert.levels, strict=True):
            ver = lev.verification
            rows.append({
                "subsystem": name, "program": prog, "certified": lev.certified,
                "rho_certified": lev.rho * cert.rho_cap if lev.certified else None,
                "rho_numerical": lev.rho_numerical * cert.rho_cap,
                "gram_sizes": lev.gram_sizes, "coefficient_rows": lev.n_monomials,
                "bisection_solves": len(lev.history),
                "solve_seconds": sum(h.seconds for h in lev.history),
                "verify_seconds": sum(a.seconds for a in lev.attempts),
                "verify_attempts": len(lev.attempts),
                "min_pivot": None if ver is None else ver.min_pivot,
                "interior_t": None if ver is None else ver.interior_t,
                "seconds": lev.seconds, "subsystem_wall_s": wall})
    return rows


def sos_text(rows: list[dict]) -> str:
    """The rows as a text table."""
    head = (f"{'subsystem':<9} {'program':<28} {'rho_cert':>9} {'rows':>5} {'gram sizes':<44} "
            f"{'solves':>6} {'solve s':>8} {'verify s':>8} {'min pivot':>10}")
    out = [head]
    for r in rows:
        rc = f"{r['rho_certified']:.4g}" if r["rho_certified"] is not None else "none"
        sizes = ",".join(str(v) for v in r["gram_sizes"].values())
        piv = f"{r['min_pivot']:.2e}" if r["min_pivot"] is not None else "-"
        out.append(f"{r['subsystem']:<9} {r['program']:<28} {rc:>9} {r['coefficient_rows']:>5} "
                   f"{sizes:<44} {r['bisection_solves']:>6} {r['solve_seconds']:>8.2f} "
                   f"{r['verify_seconds']:>8.2f} {piv:>10}")
    return "\n".join(out)

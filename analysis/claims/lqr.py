"""Claims of the catch phase decided from the LQR study (:mod:`analysis.studies.lqr`).

``lqr.linear_catch``: "a linear controller takes over and stabilises the system".  For a
fully controllable plant it holds if the design's closed loop is certified Hurwitz; for
the paper's robot (the sideways offset is an uncontrollable mode at every upright
equilibrium) it holds only after restricting it to the six controllable coordinates; an
unstable closed loop makes it fail.
"""

from __future__ import annotations

import numpy as np

from analysis.claims.registry import ClaimResult, record, register
from analysis.config import Config, reproduce_command
from analysis.numerics.exact import lyapunov_certificate
from analysis.studies.lqr import LQRAnalysis, analyse
from models.dynamics import MINIMAL_STATE

LINEAR_CATCH_ID = "lqr.linear_catch"
ALIGNMENT_TOL = 1e-9
"""The uncontrollable direction counts as sideways if ``|u . lateral| > 1 - ALIGNMENT_TOL``."""
UNSTABLE_TOL = 1e-9
"""A closed-loop eigenvalue with real part above this is unstable."""
LYAPUNOV_FIELDS = ("ok", "method", "min_pivot_P", "min_pivot_Q", "reason")
"""The fields of a :class:`~analysis.numerics.exact.LyapunovCertificate` in a record."""
REASONS: dict[str, str] = {
    "summary": "Linearised at the upright equilibrium the plant has controllability rank "
               "{rank} of {n} (every heading checked: {ranks}){sideways}; {why}.{restricted}",
    "sideways": "; the uncontrollable direction is the sideways offset (alignment "
                "{alignment:.12f})",
    "restricted": " The claim holds only after restricting it to those coordinates: no linear "
                  "(or continuous time-invariant) law regulates the robot to the origin point.",
    "scope": "the full state",
    "scope.restricted": "the {rank} controllable coordinates (the sideways offset is "
                        "uncontrollable)",
    "unstable": "the closed loop of {scope} under the design's gain has an eigenvalue "
                "{eigenvalue:.4g} with positive real part",
    "hurwitz": "the closed loop of {scope} is certified Hurwitz (exact LDL^T of P and "
               "-(A^T P + P A); max Re of the eigenvalues {max_re:.4f})",
    "not_sideways": "rank {rank} of {n} and the uncontrollable direction is not the sideways "
                    "offset (alignment {alignment:.6f}): the restriction that would make the "
                    "claim true is not identified",
    "lyapunov": "the exact Lyapunov check did not pass ({reason}); max Re {max_re:.4g}",
}
"""Reason code -> the template of ``summary`` or of one of its parts (the verdict's reason
``why``, the optional ``sideways`` and ``restricted``), filled from one set of values."""
NOTES = ("The Brockett gap is computed by bounded least squares on |f(x,u) - target| over a "
         "box of half-width 0.5 around the equilibrium (inputs 5).",
         "The controllability rank is numerical (SVD of the scaled controllability matrix); "
         "the stability of the linear closed loop is certified in exact rational arithmetic "
         "for the double-precision AD linearisation and gain.")
"""The notes of every ``lqr.linear_catch`` record."""


def decide_linear_catch(an: LQRAnalysis, config: Config) -> ClaimResult:
    """Verdict of ``lqr.linear_catch`` from the LQR study ``an`` of ``config``: ``fails`` if
    the closed loop is unstable; if fully controllable (rank ``n`` at the reported heading and
    at every heading checked) ``holds`` when ``A - B K7`` is certified Hurwitz (exact Lyapunov
    inequality); with every uncontrollable direction the sideways offset,
    ``holds-after-correction`` (restricted claim) when ``Ac - Bc K`` of the controllable
    coordinates is; else ``inconclusive`` with the reason."""
    n = int(an.lin.A.shape[0])
    unc = an.uncontrollable_directions[0] if an.uncontrollable_directions else None
    full = an.ctrb.rank == n and all(h.rank == n for h in an.headings)
    align_ok = bool(an.uncontrollable_directions) and all(
        u.lateral_alignment > 1 - ALIGNMENT_TOL for u in an.uncontrollable_directions) and all(
        h.lateral_alignment > 1 - ALIGNMENT_TOL for h in an.headings if h.rank < n)
    Acl = (an.lin.A - an.lin.B @ an.K7) if full else (an.dec.Ac - an.dec.Bc @ an.design.K)
    ev = np.linalg.eigvals(Acl)
    max_re = float(np.max(ev.real))
    lyap = lyapunov_certificate(Acl)
    unstable = max_re > UNSTABLE_TOL
    k_bad = int(np.argmax(ev.real))
    bad = [float(ev[k_bad].real), float(ev[k_bad].imag)]
    v = {"rank": an.ctrb.rank, "n": n, "ranks": sorted({h.rank for h in an.headings}),
         "eigenvalue": ev[k_bad], "max_re": max_re, "reason": lyap.reason,
         "alignment": unc.lateral_alignment if unc else 0}
    v["scope"] = REASONS["scope" if full else "scope.restricted"].format(**v)
    numbers = {"controllability_rank": an.ctrb.rank, "n": n, "fully_controllable": full,
               "fd_error": an.lin.fd_error, "riccati_residual": an.design.riccati_residual,
               "max_real_closed_loop": max_re, "closed_loop_dimension": int(Acl.shape[0]),
               "lyapunov_certificate": {k: getattr(lyap, k) for k in LYAPUNOV_FIELDS},
               "headings_checked": [h.heading for h in an.headings],
               "heading_ranks": [h.rank for h in an.headings]}
    severity = correction = None
    evidence = ["certificate"] if lyap.ok else ["sampled"]
    if unstable:
        verdict = "fails"
        code, severity, evidence = "unstable", "changes-the-motion", ["counterexample"]
        numbers["severity_basis"] = {"max_real_closed_loop": max_re, "unstable_eigenvalue": bad,
                                     "effect": "the linear catch diverges from the upright "
                                               "equilibrium along this mode"}
    elif lyap.ok and full:
        verdict = "holds"
        code = "hurwitz"
    elif lyap.ok and align_ok:
        verdict = "holds-after-correction"
        code = "hurwitz"
        correction = {"kind": "restricted claim", "record": "roa.catch_region",
                      "text": "restricted to the six controllable coordinates z = (p, e_psi, "
                              "theta, v, psid, thetad); the sideways offset is an "
                              "uncontrollable mode (rank 6 of 7) and stays constant"}
    elif not (full or align_ok):
        verdict = "inconclusive"
        code = "not_sideways"
    else:
        verdict = "inconclusive"
        code = "lyapunov"
    summary = REASONS["summary"].format(
        **v, why=REASONS[code].format(**v),
        sideways="" if full else REASONS["sideways"].format(**v),
        restricted=REASONS["restricted"] if verdict == "holds-after-correction" else "")
    no_certificate = ["No certificate: the verdict rests on the computed eigenvalues only."]
    return record(
        LINEAR_CATCH_ID, verdict=verdict, summary=summary, numbers=numbers,
        witness={"state": dict(zip(MINIMAL_STATE, an.lin.x0.tolist(), strict=True)),
                 "uncontrollable_direction": unc.vector if unc else None,
                 "brockett_min_distance": an.brockett.min_distance,
                 "brockett_minimiser": an.brockett.minimiser}
        | ({"unstable_eigenvalue": bad} if unstable else {}),
        notes=[*NOTES, *(no_certificate if evidence == ["sampled"] else [])],
        reproduce=reproduce_command("lqr", config, "--json"), law="lqr",
        evidence=evidence, severity=severity, correction=correction)


def decide(an: LQRAnalysis, config: Config) -> list[ClaimResult]:
    """Every claim of the ``lqr`` topic from one study result (report and CLI use this)."""
    return [decide_linear_catch(an, config)]


register(LINEAR_CATCH_ID, ("16", "17", "18", "19"), "Once the states come close to the desired "
         "(upright, at the origin) states, a linear controller takes over and stabilises the "
         "system (Introduction).", "lqr")(
    lambda s: decide_linear_catch(analyse(s.config), s.config))  # quick mode: the same study

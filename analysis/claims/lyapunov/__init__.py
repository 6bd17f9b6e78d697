"""The paper's stability claims (Sections 3 and 5): every ``lyapunov.*`` claim is registered here.

A statement that does not depend on the control law (an identity of the model, a set, the
gains) is one claim ``lyapunov.<key>``; one about the closed loop is judged once per law,
``lyapunov.printed.<key>`` and ``lyapunov.corrected.<key>`` (its statement names the law).
:func:`check` decides the cached study result (:mod:`analysis.studies.lyapunov.energy`,
:mod:`analysis.studies.lyapunov.heading`) with the claim's ``decide_*`` function
(:mod:`analysis.claims.lyapunov.energy`, :mod:`analysis.claims.lyapunov.heading`); the report
section and the CLI both call :func:`run_claims`.  Identities are proved exactly; a sign claim
that is no identity "holds on the sampled box" -- never as a proof.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from analysis.claims.lyapunov import energy as ecl
from analysis.claims.lyapunov import heading as hcl
from analysis.claims.registry import ClaimResult, claims, register
from analysis.config import Config, ConfigError
from analysis.config.io import progress
from analysis.config.names import LAW_NAMES
from analysis.studies.lyapunov import energy as est
from analysis.studies.lyapunov import heading as hst
from analysis.studies.lyapunov import symbolic as sym

SECTION = ecl.SECTION


def check(key: str, config: Config, law: str = "printed", *, quick: bool = False) -> ClaimResult:
    """The record of claim ``key`` (``"eq27"``) under ``law`` (a law-independent claim's study
    runs under the printed law), decided by its row of :data:`CLAIMS`."""
    ctx = ecl.study_context(config, law if key in ecl.LAW_DEPENDENT else "printed", quick)
    return DECIDE[key](ctx)


CLAIMS: tuple[tuple[str, tuple[str, ...], Callable[[Any], ClaimResult], str], ...] = (
    ("eq21", ("21",), lambda c: ecl.decide_eq21(c, est.study_eq21(c), sym.eq21()),
     "The swing-up energy rate is Edot = (m l^2 thetaddot - m g l sin theta) thetadot (21)."),
    ("eq22", ("18", "21", "22", "23"), lambda c: ecl.decide_eq22(
        c, est.study_eq22(c), sym.eq22_derivation(), est.study_eq23(c).residual),
     "Derivation step: substituting (18) and (22) into (21) gives (23) (the printed algebra "
     "from (21) to (23); (22) as a model equation is audit.eq22)."),
    ("eq23", ("18", "23"), lambda c: ecl.decide_eq23(c, est.study_eq23(c), sym.eq23()),
     "Substituting (18) gives Edot = m l [a_l - l psidot^2 sin theta] cos theta thetadot "
     "(23), a_l the forward acceleration."),
    ("eq25", ("24", "25", "30"), lambda c: ecl.decide_eq25(c, est.study_eq25(c), sym.eq25(c.law)),
     "With F of (30) (a_l = (24), k_p = k_v = 0), Edot = -m l k_E thetadot^2 cos^2 theta (25)."),
    ("eq30", ("22", "24", "30"), lambda c: ecl.decide_eq30(c, est.study_eq30(c), sym.eq30(c.law)),
     "The force F of (30), F = (M + m sin^2 theta) a_d + nu_1, makes the forward acceleration "
     "a_l equal to a_d (24)."),
    ("eq26", ("26",), lambda c: ecl.decide_eq26(c, est.study_eq26(c)),
     "V_E = 1/2 E^2 (26) is a positive definite function."),
    ("eq27", ("26", "27", "30", "40"),
     lambda c: ecl.decide_eq27(c, est.study_eq27(c), sym.eq27(c.law)),
     "V_E dot = E Edot = -m l k_E E^2 thetadot^2 cos^2 theta <= 0 (27) under F of (30)."),
    ("eq28", ("28",), lambda c: ecl.decide_eq28(c, est.study_eq28(  # with both laws' runs
        c, (ecl.study_context(c.config, "corrected", c.st.quick),))),
     "D = {thetadot != 0 and theta != (2n+1) pi} (28) is the set of feasible initial "
     "conditions; the paper's Section 4 initial condition is used with this law."),
    ("eq29", ("28", "29"), lambda c: ecl.decide_eq29(c, est.study_eq29(c)),
     "S = {V_E dot = 0} = {thetadot = 0 or theta = (2p+1) pi/2} (29), S subset of D."),
    ("eq29_lasalle", ("26", "27", "29"),
     lambda c: ecl.decide_eq29_lasalle(c, est.study_eq29_lasalle(c), sym.eq27(c.law)),
     "There are no trajectories in S that also lie in D apart from E = 0, so by LaSalle "
     "E -> 0 for all initial conditions in D."),
    ("eq32_33", ("31", "32", "33"),
     lambda c: hcl.decide_eq32_33(c, hst.study_eq32_33(c), sym.eq32_33()),
     "psi_d dot (32) and psi_d ddot (33) are the derivatives of psi_d with tan psi_d = y/x "
     "(31)."),
    ("eq34_35", ("31", "34", "35"),
     lambda c: hcl.decide_eq34_35(c, hst.study_eq34_35(c), sym.eq35()),
     "e_psi = psi - psi_d (34) and e_psidot = psidot - psi_d dot (35) are a heading error and "
     "its rate; psi_d (31) points away from the origin."),
    ("eq36_37", ("36", "37"),
     lambda c: hcl.decide_eq36_37(c, hst.study_eq36_37(c), sym.eq37(float(c.k[4]))),
     "V_psi dot (37) is the derivative of V_psi (36)."),
    ("eq38", ("36", "37", "38"),
     lambda c: hcl.decide_eq38(c, hst.study_eq38(c), sym.eq38_unit(c.law)),
     "With tau of (38), V_psi dot is negative semidefinite (V_psi of (36), derivative (37))."),
    ("eq39", ("37", "38", "39"),
     lambda c: hcl.decide_eq39(c, hst.study_eq39(c), sym.eq38_unit(c.law)),
     "S^1 = {V_psi dot = 0} = {psidot = psi_d dot} (39); no trajectory stays in S^1 apart "
     "from psi = psi_d, so psi -> psi_d by LaSalle."),
    ("pd_damping", ("40", "41", "42"), lambda c: hcl.decide_pd_damping(c, hst.study_pd_damping(c)),
     "The PD gains k_v, k_p of (40) make the position dynamics critically or over damped (the "
     "paper's gains k_p = 0.8, k_v = 0.16)."),
    ("eq43_46", ("43", "44", "45", "46"), lambda c: hcl.decide_eq43_46(c, hst.study_eq43_46(c)),
     "(43)-(46): the constraint gives tan psi = ydot/xdot; after psi -> psi_d, y/x = ydot/xdot, "
     "xdot y - ydot x = 0, and psi_d dot, psi_d ddot -> 0 (psi tends to a constant)."),
    ("eq51", ("40", "47", "48", "49", "50", "51"),
     lambda c: hcl.decide_eq51(c, hst.study_eq51(c)),
     "(51) as printed follows from (40) on the ray: on y = k x the printed law (40) reduces to "
     "(xddot + k_v xdot + k_p x) sqrt(k^2+1) = -E thetadot cos theta / (M + m sin^2 theta)."),
    ("trajectory", ("26", "36", "37"), lambda c: hcl.decide_trajectory(c, est.trajectory(c)),
     "Consistency (suite): along the Section 4 trajectory the AD derivatives of V_E and V_psi "
     "agree with finite differences of V(x(t))."),
)
"""Rows in report order: key, equations, decide function (of the study context), statement."""
DECIDE: dict[str, Callable[[Any], ClaimResult]] = {k: d for k, _, d, _ in CLAIMS}

LAW_OF: dict[str, str | None] = {}
"""Claim id -> the law it is judged under (None: a law-independent statement)."""

for _key, _eqs, _, _stmt in CLAIMS:
    for _law in LAW_NAMES if _key in ecl.LAW_DEPENDENT else (None,):
        _id = ecl.claim_id(_key, _law)
        register(_id, _eqs, f"{_stmt} ({_law} law)" if _law else _stmt, SECTION,
                 kind="suite-check" if _key == "trajectory" else "paper-claim")(
            lambda s, k=_key, law=_law or "printed": check(k, s.config, law, quick=s.quick))
        LAW_OF[_id] = _law


# --------------------------------------------------------------------------- running
def claim_ids() -> list[str]:
    """The registered ``lyapunov.*`` claim ids, in registration (report) order."""
    return [c.id for c in claims(SECTION)]


def resolve_ids(only: list[str] | None) -> list[str] | None:
    """Full claim ids of ``only`` (``None`` for all): ``eq27`` and ``lyapunov.eq27`` name the
    claim under every law, ``printed.eq27`` one law's; an unknown id raises
    :class:`~analysis.config.ConfigError` naming ``--claim``."""
    if not only:
        return None
    known = claim_ids()
    hits = [(c, [i for i in known if i.endswith("." + c.removeprefix("lyapunov."))])
            for c in only]
    bad = [c for c, h in hits if not h]
    if bad:
        raise ConfigError(f"--claim: unknown claim(s) {bad}; allowed {sorted(known)} (or a key "
                          f"such as eq27 for every law)")
    return list(dict.fromkeys(i for _, h in hits for i in h))


def run_claims(config: Config, laws: tuple[str, ...], quick: bool = False,
               only: list[str] | None = None) -> list[ClaimResult]:
    """Check every registered stability claim (or ``only`` those of :func:`resolve_ids`), the
    law-dependent ones under each of ``laws``, in registration order (quick ``[lyapunov]``
    presets if ``quick``; progress lines to stderr)."""
    ids = resolve_ids(only)
    out = []
    for c in claims(SECTION):
        if (ids is not None and c.id not in ids) or LAW_OF[c.id] not in (None, *laws):
            continue
        t0 = time.perf_counter()
        out.append(c.check(config, quick=quick))
        progress(f"[lyapunov] {c.id:34s} {out[-1].verdict:22s} "
                 f"{time.perf_counter() - t0:5.1f} s")
    return out


def claim_json(r: ClaimResult) -> dict[str, Any]:
    """A claim result as JSON, with ``max_vdot``, ``violation_fraction`` and
    ``counterexample`` also at the top level (``None`` where the claim has none)."""
    d = r.to_json()
    for key in ("max_vdot", "violation_fraction", "counterexample"):
        d[key] = d["numbers"].get(key)
    return d

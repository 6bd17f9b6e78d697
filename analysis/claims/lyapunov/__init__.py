"""The paper's stability claims (Sections 3 and 5): every ``lyapunov.*`` claim is registered here.

One record per statement: a statement that does not depend on the control law (an
identity of the model, a set, the gains) is one claim ``lyapunov.<key>``; a statement
about the closed loop is judged once per law, ``lyapunov.printed.<key>`` and
``lyapunov.corrected.<key>`` (its statement names the law).  Each check,
``check(config, *, quick=False)``, resolves the ``[lyapunov]`` settings once
(:class:`~analysis.config.sections.lyapunov.LyapunovSettings`), takes the cached
study result (:mod:`analysis.studies.lyapunov.energy`, :mod:`analysis.studies.lyapunov.heading`)
and decides the verdict with the claim's ``decide_*`` function
(:mod:`analysis.claims.lyapunov.energy`, :mod:`analysis.claims.lyapunov.heading`).
The report section and the CLI call :func:`run_claims`, so both see the same results.
Identities are proved exactly (:mod:`analysis.studies.lyapunov.symbolic`); a sign
claim that is no identity "holds on the sampled box" -- never as a proof.
"""

from __future__ import annotations

import time
from functools import partial
from typing import Any

from analysis.claims.lyapunov import energy as en
from analysis.claims.lyapunov import heading as hd
from analysis.claims.registry import ClaimResult, claims, register
from analysis.config import Config, ConfigError
from analysis.config.io import progress
from analysis.config.names import LAW_NAMES
from analysis.studies.lyapunov import energy as st
from analysis.studies.lyapunov import heading as sh
from analysis.studies.lyapunov import symbolic as sy

SECTION = en.SECTION

STMT_21 = "The swing-up energy rate is Edot = (m l^2 thetaddot - m g l sin theta) thetadot (21)."
STMT_22 = ("Derivation step: substituting (18) and (22) into (21) gives (23) (the printed "
           "algebra from (21) to (23); (22) as a model equation is audit.eq22).")
STMT_23 = ("Substituting (18) gives Edot = m l [a_l - l psidot^2 sin theta] cos theta thetadot "
           "(23), a_l the forward acceleration.")
STMT_25 = ("With F of (30) (a_l = (24), k_p = k_v = 0), Edot = -m l k_E thetadot^2 cos^2 "
           "theta (25).")
STMT_26 = "V_E = 1/2 E^2 (26) is a positive definite function."
STMT_27 = ("V_E dot = E Edot = -m l k_E E^2 thetadot^2 cos^2 theta <= 0 (27) under F of (30).")
STMT_30 = ("The force F of (30), F = (M + m sin^2 theta) a_d + nu_1, makes the forward "
           "acceleration a_l equal to a_d (24).")
STMT_28 = ("D = {thetadot != 0 and theta != (2n+1) pi} (28) is the set of feasible initial "
           "conditions; the paper's Section 4 initial condition is used with this law.")
STMT_29 = ("S = {V_E dot = 0} = {thetadot = 0 or theta = (2p+1) pi/2} (29), S subset of D.")
STMT_29L = ("There are no trajectories in S that also lie in D apart from E = 0, so by LaSalle "
            "E -> 0 for all initial conditions in D.")
STMT_32 = ("psi_d dot (32) and psi_d ddot (33) are the derivatives of psi_d with "
           "tan psi_d = y/x (31).")
STMT_35 = ("e_psi = psi - psi_d (34) and e_psidot = psidot - psi_d dot (35) are a heading "
           "error and its rate; psi_d (31) points away from the origin.")
STMT_37 = ("V_psi dot (37) is the derivative of V_psi (36).")
STMT_38 = ("With tau of (38), V_psi dot is negative semidefinite (V_psi of (36), derivative (37)).")
STMT_39 = ("S^1 = {V_psi dot = 0} = {psidot = psi_d dot} (39); no trajectory stays in S^1 "
           "apart from psi = psi_d, so psi -> psi_d by LaSalle.")
STMT_PD = ("The PD gains k_v, k_p of (40) make the position dynamics critically or over "
           "damped (the paper's gains k_p = 0.8, k_v = 0.16).")
STMT_43 = ("(43)-(46): the constraint gives tan psi = ydot/xdot; after psi -> psi_d, "
           "y/x = ydot/xdot, xdot y - ydot x = 0, and psi_d dot, psi_d ddot -> 0 (psi tends to "
           "a constant).")
STMT_51 = ("(51) as printed follows from (40) on the ray: on y = k x the printed law (40) "
           "reduces to (xddot + k_v xdot + k_p x) sqrt(k^2+1) = -E thetadot cos theta / "
           "(M + m sin^2 theta).")
STMT_TRAJ = ("Consistency (suite): along the Section 4 trajectory the AD derivatives of V_E "
             "and V_psi agree with finite differences of V(x(t)).")


def _ctx(config: Config, law: str, quick: bool):
    return en.study_context(config, law, quick)


def check_eq21(config: Config, *, quick: bool = False) -> ClaimResult:
    """(21): the exact chain rule and the AD residual (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return en.decide_eq21(ctx, st.study_eq21(ctx), sy.eq21())


def check_eq22(config: Config, *, quick: bool = False) -> ClaimResult:
    """The derivation step (21) -> (23) from (18) and (22) (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return en.decide_eq22(ctx, st.study_eq22(ctx), sy.eq22_derivation(),
                          st.study_eq23(ctx).residual)


def check_eq23(config: Config, *, quick: bool = False) -> ClaimResult:
    """(23) along the derived model (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return en.decide_eq23(ctx, st.study_eq23(ctx), sy.eq23())


def check_eq25(config: Config, law: str = "printed", *, quick: bool = False) -> ClaimResult:
    """(25) under F of (30) of ``law``."""
    ctx = _ctx(config, law, quick)
    return en.decide_eq25(ctx, st.study_eq25(ctx), sy.eq25(law))


def check_eq30(config: Config, law: str = "printed", *, quick: bool = False) -> ClaimResult:
    """(30) of ``law`` realises a_d."""
    ctx = _ctx(config, law, quick)
    return en.decide_eq30(ctx, st.study_eq30(ctx), sy.eq30(law))


def check_eq26(config: Config, *, quick: bool = False) -> ClaimResult:
    """(26): zeros of V_E off the upright (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return en.decide_eq26(ctx, st.study_eq26(ctx))


def check_eq27(config: Config, law: str = "printed", *, quick: bool = False) -> ClaimResult:
    """(27) under F of (30) of ``law``."""
    ctx = _ctx(config, law, quick)
    return en.decide_eq27(ctx, st.study_eq27(ctx), sy.eq27(law))


def check_eq28(config: Config, *, quick: bool = False) -> ClaimResult:
    """(28): the initial condition in D, with both laws' swing-up runs (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return en.decide_eq28(ctx, st.study_eq28(ctx, (_ctx(config, "corrected", quick),)))


def check_eq29(config: Config, *, quick: bool = False) -> ClaimResult:
    """(29): S, D and the zero set of (27) at exact points (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return en.decide_eq29(ctx, st.study_eq29(ctx))


def check_eq29_lasalle(config: Config, law: str = "printed", *,
                       quick: bool = False) -> ClaimResult:
    """LaSalle on {V_E dot = 0} for ``law``."""
    ctx = _ctx(config, law, quick)
    return en.decide_eq29_lasalle(ctx, st.study_eq29_lasalle(ctx), sy.eq27(law))


def check_eq32_33(config: Config, *, quick: bool = False) -> ClaimResult:
    """(32)-(33): the derivatives of atan2(y, x) (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return hd.decide_eq32_33(ctx, sh.study_eq32_33(ctx), sy.eq32_33())


def check_eq34_35(config: Config, *, quick: bool = False) -> ClaimResult:
    """(34)-(35): the heading-error rate, the reading of (31) (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return hd.decide_eq34_35(ctx, sh.study_eq34_35(ctx), sy.eq35())


def check_eq36_37(config: Config, *, quick: bool = False) -> ClaimResult:
    """(37) is the derivative of (36), at the configured k_psidot (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return hd.decide_eq36_37(ctx, sh.study_eq36_37(ctx), sy.eq37(float(ctx.k[4])))


def check_eq38(config: Config, law: str = "printed", *, quick: bool = False) -> ClaimResult:
    """(38): the sign of V_psi dot under the torque of ``law``."""
    ctx = _ctx(config, law, quick)
    return hd.decide_eq38(ctx, sh.study_eq38(ctx), sy.eq38_unit(law))


def check_eq39(config: Config, law: str = "printed", *, quick: bool = False) -> ClaimResult:
    """(39): LaSalle on S^1 for ``law``."""
    ctx = _ctx(config, law, quick)
    return hd.decide_eq39(ctx, sh.study_eq39(ctx), sy.eq38_unit(law))


def check_pd_damping(config: Config, *, quick: bool = False) -> ClaimResult:
    """The PD gains' damping (law-independent)."""
    ctx = _ctx(config, "printed", quick)
    return hd.decide_pd_damping(ctx, sh.study_pd_damping(ctx))


def check_eq43_46(config: Config, law: str = "printed", *, quick: bool = False) -> ClaimResult:
    """(43)-(46) on the ray for ``law``."""
    ctx = _ctx(config, law, quick)
    return hd.decide_eq43_46(ctx, sh.study_eq43_46(ctx))


def check_eq51(config: Config, *, quick: bool = False) -> ClaimResult:
    """(51) as printed from the printed law (40) on the ray."""
    ctx = _ctx(config, "printed", quick)
    return hd.decide_eq51(ctx, sh.study_eq51(ctx))


def check_trajectory(config: Config, law: str = "printed", *,
                     quick: bool = False) -> ClaimResult:
    """AD vs finite differences along the Section 4 run of ``law``."""
    ctx = _ctx(config, law, quick)
    return hd.decide_trajectory(ctx, st.trajectory(ctx))


CLAIMS: tuple[tuple[str, tuple[str, ...], str, Any], ...] = (
    ("eq21", ("21",), STMT_21, check_eq21),
    ("eq22", ("18", "21", "22", "23"), STMT_22, check_eq22),
    ("eq23", ("18", "23"), STMT_23, check_eq23),
    ("eq25", ("24", "25", "30"), STMT_25, check_eq25),
    ("eq30", ("22", "24", "30"), STMT_30, check_eq30),
    ("eq26", ("26",), STMT_26, check_eq26),
    ("eq27", ("26", "27", "30", "40"), STMT_27, check_eq27),
    ("eq28", ("28",), STMT_28, check_eq28),
    ("eq29", ("28", "29"), STMT_29, check_eq29),
    ("eq29_lasalle", ("26", "27", "29"), STMT_29L, check_eq29_lasalle),
    ("eq32_33", ("31", "32", "33"), STMT_32, check_eq32_33),
    ("eq34_35", ("31", "34", "35"), STMT_35, check_eq34_35),
    ("eq36_37", ("36", "37"), STMT_37, check_eq36_37),
    ("eq38", ("36", "37", "38"), STMT_38, check_eq38),
    ("eq39", ("37", "38", "39"), STMT_39, check_eq39),
    ("pd_damping", ("40", "41", "42"), STMT_PD, check_pd_damping),
    ("eq43_46", ("43", "44", "45", "46"), STMT_43, check_eq43_46),
    ("eq51", ("40", "47", "48", "49", "50", "51"), STMT_51, check_eq51),
    ("trajectory", ("26", "36", "37"), STMT_TRAJ, check_trajectory),
)
"""Key, equations, statement and check of every stability claim (report order)."""

LAW_OF: dict[str, str | None] = {}
"""Claim id -> the law it is judged under (None: a law-independent statement)."""
KEY_OF: dict[str, str] = {}
"""Claim id -> its key (``"eq27"``)."""

for _key, _eqs, _stmt, _check in CLAIMS:
    if _key in en.LAW_DEPENDENT:
        for _law in LAW_NAMES:
            _id = en.claim_id(_key, _law)
            register(_id, _eqs, f"{_stmt} ({_law} law)", SECTION)(partial(_check, law=_law))
            LAW_OF[_id], KEY_OF[_id] = _law, _key
    else:
        _id = en.claim_id(_key, None)
        register(_id, _eqs, _stmt, SECTION)(_check)
        LAW_OF[_id], KEY_OF[_id] = None, _key


# --------------------------------------------------------------------------- running
def claim_ids() -> list[str]:
    """The registered ``lyapunov.*`` claim ids, in registration (report) order."""
    return [c.id for c in claims(SECTION)]


def resolve_ids(only: list[str] | None) -> list[str] | None:
    """Full claim ids of ``only``; ``None`` for all.

    ``eq27`` and ``lyapunov.eq27`` name the claim under every law, ``printed.eq27`` and
    ``lyapunov.printed.eq27`` one law's.  Raises :class:`~analysis.config.ConfigError` naming
    ``--claim`` for an unknown id.
    """
    if not only:
        return None
    known = claim_ids()
    out: list[str] = []
    bad = []
    for c in only:
        name = c.removeprefix("lyapunov.")
        hits = [i for i in known if i == f"lyapunov.{name}" or KEY_OF[i] == name]
        if not hits:
            bad.append(c)
        out.extend(h for h in hits if h not in out)
    if bad:
        raise ConfigError(f"--claim: unknown claim(s) {bad}; allowed {sorted(known)} (or a key "
                          f"such as eq27 for every law)")
    return out


def run_claims(config: Config, laws: tuple[str, ...], quick: bool = False,
               only: list[str] | None = None) -> list[ClaimResult]:
    """Check every registered stability claim (or ``only`` those ids).

    Parameters
    ----------
    config : Config
    laws : tuple of str
        Control laws of the law-dependent claims (law-independent claims run once).
    quick : bool
        Quick presets of the ``[lyapunov]`` settings.
    only : list of str, optional
        Claim ids or keys (see :func:`resolve_ids`).

    Returns
    -------
    list of ClaimResult
        In registration order; progress lines go to stderr.
    """
    ids = resolve_ids(only)
    out = []
    for c in claims(SECTION):
        if ids is not None and c.id not in ids:
            continue
        if LAW_OF[c.id] is not None and LAW_OF[c.id] not in laws:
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

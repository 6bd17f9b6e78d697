"""Two outcomes for every prose claim, through its production ``decide_*`` function.

Claims with their own computation are driven by a mutated equation, law, gain or
parameter set (the study recomputed); claims that restate other claims are driven by the
records they rest on, with the verdicts those claims can take.
"""

from __future__ import annotations

import math

import pytest
import sympy as sp
from config_factory import make_config

from analysis import config as config_mod
from analysis.claims.prose import abstract as P
from analysis.claims.prose import energy as S3
from analysis.claims.prose import experiment as S5
from analysis.claims.prose import heading as S3B
from analysis.claims.registry import ClaimResult
from analysis.studies import prose as st
from analysis.studies import prose_runs as runs
from models import printed as pr
from models import symbols as s

COVERED: set[str] = {
    "prose.abstract_swing_up_and_regulate", "prose.abstract_nonholonomic_planar_base",
    "prose.abstract_time_invariant_law", "prose.abstract_static_law_regulates",
    "prose.abstract_effectiveness_demonstrated", "prose.intro_energy_shaping_almost_all_ic",
    "prose.intro_linear_catch", "prose.intro_E0_is_homoclinic",
    "prose.intro_energy_square_lyapunov", "prose.intro_homoclinic_orbit_not_stabilising",
    "prose.intro_closer_to_cart_pole_chung_hauser", "prose.s3_goal_at_origin_wlog",
    "prose.s3_E_zero_at_upright_rest", "prose.s3_E0_level_reaches_upright_in_finite_time",
    "prose.s3_al_is_forward_acceleration", "prose.s3_F_can_realise_al_for_any_kE",
    "prose.s3_energy_converges_exponentially", "prose.s3_energy_converges_almost_all_ic",
    "prose.s3_VE_proves_energy_convergence", "prose.s3_feasible_set_D_matches_exceptions",
    "prose.s3_lasalle_energy_all_D", "prose.s3_pd_terms_regulate_to_origin",
    "prose.s3_F_alone_cannot_regulate", "prose.s3_heading_aims_away_from_origin",
    "prose.s3_heading_converges_asymptotically", "prose.s3_Vpsi_for_positive_gains",
    "prose.s3_critical_damping_prevents_singularity",
    "prose.s3_pd_gains_used_satisfy_condition", "prose.s3_error_terms_radial",
    "prose.s4_initial_state_admissible", "prose.s4_fig2_state_evolution",
    "prose.s4_fig3_path_phase_energy", "prose.s5_pd_terms_break_energy_lyapunov",
    "prose.s5_heading_tends_to_constant", "prose.s5_reduction_to_1d_cart_pole",
    "prose.s5_stability_by_floquet_chung_hauser", "prose.s5_task_achieved_by_the_argument",
}

PAPER = config_mod.load()


def dep(cid: str, verdict: str, law: str | None = None, **numbers) -> ClaimResult:
    """A record of a claim a prose claim rests on, with the given verdict."""
    sev = "changes-a-conclusion" if verdict == "fails" else None
    corr = {"kind": "law change", "text": "x"} if verdict == "holds-after-correction" else None
    return ClaimResult(id=cid, equations=[], statement="", verdict=verdict, summary="s",
                       numbers=numbers, law=law, evidence=["sampled"], severity=sev,
                       correction=corr)


def _two(a: ClaimResult, b: ClaimResult) -> None:
    assert a.id == b.id and a.verdict != b.verdict, (a.verdict, b.verdict)
    for r in (a, b):
        assert r.problems() == [], (r.id, r.verdict, r.problems())


# ---------------------------------------------------------------- own computations
def test_goal_wlog_mutated_plant():
    red = st.derivation.reduced_model()
    _two(S3.decide_goal_wlog(st.translation_equivariance()),
         S3.decide_goal_wlog(st.translation_equivariance(
             red.mass_nu, red.rhs_nu + sp.Matrix([s.x, 0, 0]))))


def test_E_zero_mutated_energy():
    _two(S3.decide_E_zero_upright(pr.LAW20.expr),
         S3.decide_E_zero_upright(pr.LAW20.expr - s.m * s.g * s.l))


def test_finite_time_mutated_energy():
    hom = dep("floquet.homoclinic_limit", "holds")
    a = S3.decide_finite_time(st.separatrix_time(PAPER.params), hom, False)
    b = S3.decide_finite_time(st.separatrix_time(
        PAPER.params, energy=s.thetad**2 / 2 - sp.sqrt(1 - sp.cos(s.theta))), hom, False)
    _two(a, b)
    assert a.verdict == "fails" and a.numbers["limit_at_upright"] == "-oo"


def test_al_mutated_definition():
    _two(S3.decide_al(st.forward_acceleration_identity()),
         S3.decide_al(st.forward_acceleration_identity(
             s.xdd * sp.sin(s.psi) + s.ydd * sp.cos(s.psi))))


def test_F_alone_mutated_constraint():
    catch = dep("lqr.linear_catch", "holds-after-correction")
    _two(S3B.decide_F_alone(st.lateral_offset_rate(), catch),
         S3B.decide_F_alone(st.lateral_offset_rate(s.xd), catch))


def test_radial_error_terms_two_outcomes():
    ray = dep("floquet.eq51_reduction", "holds")
    good = st.radial_error_terms()
    bad = st.SymbolicCheck("radial", {"e_p - r": "x"}, {"e_p - r": False})
    _two(S3B.decide_radial(good, ray), S3B.decide_radial(bad, ray))


def test_vpsi_mutated_gain():
    rests = (dep("lyapunov.eq36_37", "holds-after-correction"),)
    a = S3B.decide_vpsi(st.heading_lyapunov_rate(PAPER.gains), st.heading_lyapunov_rate(
        PAPER.gains, "1"), rests)
    g1 = dict(PAPER.gains, k_psidot=1.0)
    b = S3B.decide_vpsi(st.heading_lyapunov_rate(g1), st.heading_lyapunov_rate(g1, "1"), rests)
    _two(a, b)
    assert a.verdict == "holds-after-correction" and a.high_precision["sign_survives"]
    assert b.verdict == "holds"


def test_critical_crossing_mutated_start():
    d, s4 = dep("simulate.critically_damped.corrected.task", "holds"), dep("x.s4", "fails")
    a = S3B.decide_critical(st.critical_crossing(0.8, 1.1), d, s4)
    b = S3B.decide_critical(st.critical_crossing(0.8, 1.1, ((1.0, 0.0),)), d, s4)
    _two(a, b)
    assert a.verdict == "fails" and a.high_precision["sign_survives"]


def test_time_invariance_mutated_law():
    a = P.decide_time_invariant(st.law_time_invariance("printed"))
    rec = pr.LAW38.__class__("t", (), "", s.tau, s.psi * st.T_SYM, "")
    b = P.decide_time_invariant(st.law_time_invariance("printed", (rec,)))
    _two(a, b)


def test_static_law_two_outcomes():
    ti = st.law_time_invariance("printed")
    gap = P.brockett_gap(PAPER.params, n_starts=2)
    wp = dep("simulate.section4.corrected.avoids_singularity", "fails")
    cont = st.TimeInvariance("printed", [], True, {"along +x": 0.0, "along +y": 0.0}, True)
    _two(P.decide_static_regulates(ti, gap, wp),
         P.decide_static_regulates(cont, type(gap)(gap.eta, gap.radius, 0.0, 0.0, {}, 1), wp))


def test_initial_state_mutated_state():
    x8 = PAPER.initial_state_dict()
    _two(S5.decide_initial_state(x8, PAPER.params),
         S5.decide_initial_state(dict(x8, ydot=0.3), PAPER.params))


@pytest.mark.slow
def test_not_stabilising_mutated_equilibrium():
    g = dict(PAPER.gains, k_p=0.0, k_v=0.0)
    esc = runs.upright_escape(PAPER)
    a = P.decide_not_stabilising(st.equilibrium_spectrum("corrected", PAPER.params, g,
                                                         "upright"), esc)
    # the printed law's bottom is attracting: the same check says "stable"
    b = P.decide_not_stabilising(st.equilibrium_spectrum("printed", PAPER.params, g,
                                                         "bottom"), esc)
    _two(a, b)
    assert esc.revolution


def test_homoclinic_two_outcomes():
    sep = st.separatrix_time(PAPER.params)
    _two(P.decide_homoclinic(sep, True, dep("floquet.homoclinic_limit", "holds")),
         P.decide_homoclinic(sep, True, dep("floquet.homoclinic_limit", "fails")))


def test_almost_all_mutated_gain():
    g = dict(PAPER.gains, k_p=0.0, k_v=0.0)
    a = S3.decide_almost_all(st.equilibrium_spectrum("printed", PAPER.params, g),
                             st.equilibrium_spectrum("corrected", PAPER.params, g),
                             runs.pendulum_basin(PAPER, n_theta=8, n_thetad=9))
    cfg = make_config(gains={"k_E": 0.0})
    g0 = dict(cfg.gains, k_p=0.0, k_v=0.0)
    b = S3.decide_almost_all(st.equilibrium_spectrum("printed", cfg.params, g0),
                             st.equilibrium_spectrum("corrected", cfg.params, g0),
                             runs.pendulum_basin(cfg, n_theta=8, n_thetad=9, t_final=10.0))
    _two(a, b)
    assert a.verdict == "holds-after-correction"


def test_D_and_lasalle_mutated_gain():
    basin = runs.pendulum_basin(PAPER, n_theta=8, n_thetad=9)
    cfg = make_config(gains={"k_E": 0.0})
    basin0 = runs.pendulum_basin(cfg, n_theta=7, n_thetad=9, t_final=10.0)  # no (0, 0) start
    eq28 = dep("lyapunov.eq28", "fails")
    _two(S3.decide_D(eq28, basin, False), S3.decide_D(dep("lyapunov.eq28", "holds"), basin0,
                                                      True))
    p, c = dep("lyapunov.printed.eq29_lasalle", "fails"), dep("lyapunov.corrected.eq29_lasalle",
                                                              "holds-after-correction")
    _two(S3.decide_lasalle_D(p, c, basin), S3.decide_lasalle_D(p, c, basin0))


@pytest.mark.slow
def test_exponential_mutated_reference():
    pr_run = dep("simulate.swing_up_only.printed.energy", "fails")
    a = S3.decide_exponential(pr_run, runs.energy_decay(PAPER))
    # a swinging reference orbit (E_ref < 0): the decay rate stays steady
    b = S3.decide_exponential(pr_run, runs.energy_decay(PAPER, e_ref=-0.02, t_final=20.0,
                                                        window=5.0))
    _two(a, b)
    assert a.verdict == "fails" and b.verdict == "holds-after-correction"


def test_aims_away_mutated_start():
    x0 = {k: PAPER.initial_state_dict()[k] for k in ("x", "y", "psi")}
    eq35 = dep("lyapunov.eq34_35", "holds-after-correction")
    a = S3B.decide_aims_away(runs.heading_track(make_config(simulation={"t_final": 1.0})), x0, eq35)
    aimed = math.atan2(30.0, 20.0)
    cfg = make_config(initial_state={"psi": aimed, "xdot": 0.5 * math.cos(aimed),
                                     "ydot": 0.5 * math.sin(aimed), "psidot": 0.0},
                      simulation={"t_final": 1.0})
    b = S3B.decide_aims_away(runs.heading_track(cfg), dict(x0, psi=aimed), eq35)
    _two(a, b)


@pytest.mark.slow
def test_heading_two_outcomes():
    track = runs.heading_track(make_config(simulation={"t_final": 2.0}))
    p39, c39 = dep("lyapunov.printed.eq39", "fails"), dep("lyapunov.corrected.eq39",
                                                          "holds-after-correction")
    p38, c38 = dep("lyapunov.printed.eq38", "fails"), dep("lyapunov.corrected.eq38",
                                                          "holds-after-correction")
    a = S3B.decide_heading((p39, c39), (p38, c38), track)
    bad = runs.heading_track(make_config(simulation={"t_final": 2.0}), "printed")
    b = S3B.decide_heading((p39, c39), (p38, c38), bad)
    _two(a, b)


# ---------------------------------------------------------------- restated claims
def test_swing_up_and_regulate():
    s4 = {f"{law}.{k}": dep(f"simulate.section4.{law}.{k}", "fails")
          for law in ("printed", "corrected") for k in ("upright", "regulation")}
    # the paper's design fails; only the suite's (corrected law, critical damping, a catch)
    # works: a fails whose remedy names that record (the correction rule)
    a = P.decide_swing_up_and_regulate(s4, dep("roa.hybrid.critically_damped", "holds"))
    assert a.verdict == "fails" and a.remedy["record"] == "roa.hybrid.critically_damped"
    assert a.remedy["kind"] == "added controller" and "D-no-catch" in a.defects
    ok = {k: dep(k.join(("simulate.section4.", "")), "holds") for k in s4}
    _two(P.decide_swing_up_and_regulate(ok, dep("roa.hybrid.critically_damped", "holds")), a)
    b = P.decide_swing_up_and_regulate(s4, dep("roa.hybrid.critically_damped", "fails"))
    assert b.verdict == "fails" and b.remedy is None


def test_planar_base():
    cons = dep("model.energy_conservation", "holds", paper_max_lateral_velocity=1e-12)
    _two(P.decide_planar_base(dep("audit.eq9", "holds"), cons),
         P.decide_planar_base(dep("audit.eq9", "fails"), cons))


def _s4(verdict_p: str, verdict_c: str, kinds=("bounded", "upright")):
    return {"printed": [dep(f"simulate.section4.printed.{k}", verdict_p, status="diverged",
                            t_end=3.5) for k in kinds],
            "corrected": [dep(f"simulate.section4.corrected.{k}", verdict_c, status="diverged",
                              t_end=3.2) for k in kinds]}


def test_effectiveness_and_figures():
    _two(P.decide_effectiveness(_s4("fails", "fails")),
         P.decide_effectiveness(_s4("holds", "fails")))
    for cid in ("prose.s4_fig2_state_evolution", "prose.s4_fig3_path_phase_energy"):
        _two(S5.decide_figure(cid, _s4("fails", "fails")),
             S5.decide_figure(cid, _s4("fails", "holds")))


def test_almost_all_ic_basins():
    basins = tuple(dep(f"sweep.basin.{k}", "fails") for k in ("printed", "corrected", "hybrid"))
    a = P.decide_almost_all_ic(basins, dep("sweep.tuned_hybrid", "holds-after-correction"))
    assert a.verdict == "fails" and a.remedy == {"kind": "tuned gains", "record":
                                                 "sweep.tuned_hybrid", "text": a.remedy["text"]}
    good = (dep("sweep.basin.printed", "holds"), *basins[1:])
    _two(P.decide_almost_all_ic(good, dep("sweep.tuned_hybrid", "inconclusive")), a)


def test_linear_catch():
    lin = dep("lqr.linear_catch", "holds-after-correction")
    has = S3.paper_has_catch()
    assert has is False
    # the paper has no catch: the one that works is the suite's, so fails with a remedy
    a = P.decide_linear_catch(has, lin, dep("roa.hybrid.critically_damped", "holds"))
    assert a.verdict == "fails" and a.remedy["record"] == "roa.hybrid.critically_damped"
    _two(P.decide_linear_catch(True, lin, dep("roa.hybrid.section4", "holds")), a)
    b = P.decide_linear_catch(has, lin, dep("roa.hybrid.critically_damped", "fails"))
    assert b.verdict == "fails" and b.remedy is None


def test_energy_square_and_VE_proof():
    p27, c27 = dep("lyapunov.printed.eq27", "fails"), dep("lyapunov.corrected.eq27",
                                                          "holds-after-correction")
    runs_ok = (dep("simulate.swing_up_only.printed.energy", "fails"),
               dep("simulate.swing_up_only.corrected.energy", "holds"))
    runs_bad = (runs_ok[0], dep("simulate.swing_up_only.corrected.energy", "fails"))
    _two(P.decide_energy_square((p27, c27), runs_ok), P.decide_energy_square((p27, c27),
                                                                             runs_bad))
    e26 = (dep("lyapunov.eq26", "fails"), dep("lyapunov.eq26", "fails"))
    las = (dep("lyapunov.printed.eq29_lasalle", "fails"),
           dep("lyapunov.corrected.eq29_lasalle", "holds-after-correction"))
    las_bad = (las[0], dep("lyapunov.corrected.eq29_lasalle", "fails"))
    _two(S3.decide_VE_proof(e26, (p27, c27), las), S3.decide_VE_proof(e26, (p27, c27), las_bad))


def test_cart_pole_and_F_realises():
    _two(P.decide_cart_pole(dep("model.cartpole_limit", "holds")),
         P.decide_cart_pole(dep("model.cartpole_limit", "fails")))
    p30 = dep("lyapunov.printed.eq30", "fails")
    _two(S3.decide_F_realises_al(p30, dep("lyapunov.corrected.eq30", "holds-after-correction")),
         S3.decide_F_realises_al(p30, dep("lyapunov.corrected.eq30", "fails")))


def test_pd_regulate_and_gains():
    s4 = (dep("simulate.section4.printed.regulation", "fails"),
          dep("simulate.section4.corrected.regulation", "fails"))
    dp = dep("simulate.critically_damped.printed.task", "fails")
    a = S3B.decide_pd_regulate(s4, (dp, dep("simulate.critically_damped.corrected.task",
                                            "holds")))
    b = S3B.decide_pd_regulate(s4, (dp, dep("simulate.critically_damped.corrected.task",
                                            "fails")))
    c = S3B.decide_pd_regulate(s4, (dp, dep("simulate.critically_damped.corrected.task",
                                            "inconclusive")))
    _two(a, b)
    assert (a.verdict, b.verdict, c.verdict) == ("holds-after-correction", "fails",
                                                 "inconclusive")
    # the claim is regulation: a damped task that fails on its upright part only (the run
    # reached the goal at rest) still regulates the robot to the origin
    d = S3B.decide_pd_regulate(s4, (dp, dep("simulate.critically_damped.corrected.task",
                                            "fails", parts={"regulation": "holds",
                                                            "upright": "fails"})))
    assert d.verdict == "holds-after-correction"
    s4w = dep("simulate.section4.corrected.avoids_singularity", "fails", status="diverged")
    dmp = dep("simulate.critically_damped.corrected.task", "holds", status="singular")
    a = S3B.decide_gains_used(dep("lyapunov.pd_damping", "fails", k_v_required=1.876, k_v=0.16),
                              s4w, dmp)
    b = S3B.decide_gains_used(dep("lyapunov.pd_damping", "holds"), s4w, dmp)
    _two(a, b)
    assert a.severity == "changes-the-motion"


def test_section5_claims():
    with_pd = {"verdict": "fails", "max_vdot": 1.0, "violation_fraction": 0.5,
               "n_samples": 10, "terms": {}}
    no_pd = dict(with_pd, violation_fraction=0.0)
    _two(S5.decide_pd_break((dep("lyapunov.printed.eq27", "fails", with_pd_terms=with_pd),
                             dep("lyapunov.corrected.eq27", "fails", with_pd_terms=with_pd))),
         S5.decide_pd_break((dep("lyapunov.printed.eq27", "fails", with_pd_terms=no_pd),
                             dep("lyapunov.corrected.eq27", "fails", with_pd_terms=no_pd))))
    hyb = dep("roa.hybrid.critically_damped", "holds")
    _two(S5.decide_heading_constant(dep("lyapunov.corrected.eq43_46", "holds",
                                        max_psi_d_ddot_off_ray=1.29), hyb),
         S5.decide_heading_constant(dep("lyapunov.corrected.eq43_46", "holds",
                                        max_psi_d_ddot_off_ray=0.0), hyb))
    e51 = (dep("lyapunov.eq51", "fails"), dep("lyapunov.eq51", "fails"))
    cp = dep("model.cartpole_limit", "holds")
    red = S5.decide_reduction(e51, dep("floquet.eq51_reduction", "holds"), cp)
    assert red.verdict == "fails" and red.remedy["kind"] == "restricted claim"
    assert red.remedy["record"] == "floquet.eq51_reduction"
    _two(S5.decide_reduction((dep("lyapunov.eq51", "holds"), e51[1]),
                             dep("floquet.eq51_reduction", "holds"), cp), red)
    hom = dep("floquet.homoclinic_limit", "holds")
    _two(S5.decide_floquet(dep("floquet.chung_hauser", "fails"), hom),
         S5.decide_floquet(dep("floquet.chung_hauser", "holds"), hom))
    links_ok = tuple(dep(f"link{i}", "holds") for i in range(3))
    _two(S5.decide_argument(links_ok), S5.decide_argument((*links_ok, dep("x", "fails"))))

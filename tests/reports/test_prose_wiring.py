"""The prose claims rest on the records they name, through their registered checks.

In the paper's ``report --quick`` (the session's shared report) every restating prose claim
names the claims it rests on (``numbers["rests_on"]``) and their verdicts; the names are
pinned here (an ``inputs`` of ``@claim(cid, inputs)`` wired to another dependency changes
them), and each verdict it carries must be the verdict of that claim's own record in the same
report (the record the check really used).
"""

from __future__ import annotations

import pytest

from analysis.claims.registry import REGISTRY

WIRING: dict[str, tuple[str, ...]] = {
    'prose.abstract_swing_up_and_regulate': (
        'simulate.section4.printed.upright', 'simulate.section4.printed.regulation',
        'simulate.section4.corrected.upright', 'simulate.section4.corrected.regulation',
        'roa.hybrid.critically_damped'
    ),
    'prose.abstract_effectiveness_demonstrated': (
        'simulate.section4.printed.bounded', 'simulate.section4.printed.avoids_singularity',
        'simulate.section4.printed.heading_converges', 'simulate.section4.printed.swing_up',
        'simulate.section4.printed.upright', 'simulate.section4.printed.regulation',
        'simulate.section4.corrected.bounded', 'simulate.section4.corrected.avoids_singularity',
        'simulate.section4.corrected.heading_converges', 'simulate.section4.corrected.swing_up',
        'simulate.section4.corrected.upright', 'simulate.section4.corrected.regulation'
    ),
    'prose.s3_energy_converges_exponentially': (
        'simulate.swing_up_only.printed.energy',
    ),
    'prose.s3_E0_level_reaches_upright_in_finite_time': (
        'floquet.homoclinic_limit',
    ),
    'prose.s3_heading_converges_asymptotically': (
        'lyapunov.printed.eq39', 'lyapunov.corrected.eq39', 'lyapunov.printed.eq38',
        'lyapunov.corrected.eq38'
    ),
    'prose.s3_pd_terms_regulate_to_origin': (
        'simulate.section4.printed.regulation', 'simulate.section4.corrected.regulation',
        'simulate.critically_damped.printed.task', 'simulate.critically_damped.corrected.task'
    ),
    'prose.s3_critical_damping_prevents_singularity': (
        'simulate.critically_damped.corrected.task',
        'simulate.section4.corrected.avoids_singularity'
    ),
    'prose.intro_linear_catch': (
        'lqr.linear_catch', 'roa.hybrid.critically_damped'
    ),
    'prose.s5_reduction_to_1d_cart_pole': (
        'lyapunov.eq51', 'floquet.eq51_reduction', 'model.cartpole_limit'
    ),
    'prose.s5_stability_by_floquet_chung_hauser': (
        'floquet.chung_hauser', 'floquet.homoclinic_limit'
    ),
    'prose.abstract_nonholonomic_planar_base': (
        'audit.eq9', 'model.energy_conservation'
    ),
    'prose.abstract_static_law_regulates': (
        'simulate.section4.corrected.avoids_singularity',
    ),
    'prose.intro_energy_shaping_almost_all_ic': (
        'sweep.basin.printed', 'sweep.basin.corrected', 'sweep.basin.hybrid', 'sweep.tuned_hybrid'
    ),
    'prose.intro_E0_is_homoclinic': (
        'floquet.homoclinic_limit',
    ),
    'prose.intro_energy_square_lyapunov': (
        'lyapunov.printed.eq27', 'lyapunov.corrected.eq27', 'simulate.swing_up_only.printed.energy',
        'simulate.swing_up_only.corrected.energy'
    ),
    'prose.intro_closer_to_cart_pole_chung_hauser': (
        'model.cartpole_limit',
    ),
    'prose.s3_F_can_realise_al_for_any_kE': (
        'lyapunov.printed.eq30', 'lyapunov.corrected.eq30'
    ),
    'prose.s3_VE_proves_energy_convergence': (
        'lyapunov.eq26', 'lyapunov.printed.eq27', 'lyapunov.corrected.eq27',
        'lyapunov.printed.eq29_lasalle', 'lyapunov.corrected.eq29_lasalle'
    ),
    'prose.s3_feasible_set_D_matches_exceptions': (
        'lyapunov.eq28',
    ),
    'prose.s3_lasalle_energy_all_D': (
        'lyapunov.printed.eq29_lasalle', 'lyapunov.corrected.eq29_lasalle'
    ),
    'prose.s3_F_alone_cannot_regulate': (
        'lqr.linear_catch',
    ),
    'prose.s3_heading_aims_away_from_origin': (
        'lyapunov.eq34_35',
    ),
    'prose.s3_Vpsi_for_positive_gains': (
        'lyapunov.eq36_37', 'lyapunov.corrected.eq38'
    ),
    'prose.s3_pd_gains_used_satisfy_condition': (
        'lyapunov.pd_damping', 'simulate.section4.corrected.avoids_singularity',
        'simulate.critically_damped.corrected.task'
    ),
    'prose.s3_error_terms_radial': (
        'floquet.eq51_reduction',
    ),
    'prose.s4_fig2_state_evolution': (
        'simulate.section4.printed.bounded', 'simulate.section4.printed.avoids_singularity',
        'simulate.section4.printed.upright', 'simulate.section4.printed.regulation',
        'simulate.section4.corrected.bounded', 'simulate.section4.corrected.avoids_singularity',
        'simulate.section4.corrected.upright', 'simulate.section4.corrected.regulation'
    ),
    'prose.s4_fig3_path_phase_energy': (
        'simulate.section4.printed.swing_up', 'simulate.section4.printed.regulation',
        'simulate.section4.corrected.swing_up', 'simulate.section4.corrected.regulation'
    ),
    'prose.s5_pd_terms_break_energy_lyapunov': (
        'lyapunov.printed.eq27', 'lyapunov.corrected.eq27'
    ),
    'prose.s5_heading_tends_to_constant': (
        'lyapunov.corrected.eq43_46', 'roa.hybrid.critically_damped'
    ),
    'prose.s5_task_achieved_by_the_argument': (
        'lyapunov.printed.eq39', 'lyapunov.printed.eq43_46', 'lyapunov.eq51', 'floquet.chung_hauser'
    ),
}
"""What each restating prose claim rests on (ids as the records name them)."""


@pytest.fixture(scope="module")
def records(paper_quick_sections):
    return {c.id: c for sec in paper_quick_sections.values() for c in sec.claims}


def test_every_restatement_rests_on_its_pinned_claims(records):
    prose = {cid: r for cid, r in records.items() if cid.startswith("prose.")}
    got = {cid: tuple(r.numbers["rests_on"]) for cid, r in prose.items()
           if "rests_on" in r.numbers}
    assert got == WIRING
    for deps in WIRING.values():
        assert set(deps) <= set(REGISTRY), sorted(set(deps) - set(REGISTRY))


def test_the_verdicts_a_restatement_carries_are_its_dependencies_own(records):
    checked = 0
    for cid, deps in WIRING.items():
        carried = records[cid].numbers["rests_on_verdicts"]
        assert set(carried) == set(deps), cid
        for dep in deps:
            if dep in records:  # computed by a section of this report
                assert carried[dep] == records[dep].verdict, (cid, dep)
                checked += 1
    assert checked >= 60

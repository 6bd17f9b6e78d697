"""Every record built on the same run (start, law, gains, plant) reports the same run outcome
(issue 23, item 1): over the records of the paper's quick report, and on a synthetic
conflict (the check can fail)."""

from __future__ import annotations

from analysis.simulation import outcome as oc


def _records(paper_quick_report):
    return [(c.id, c.numbers) for s in paper_quick_report.sections for c in s.claims]


def test_records_on_one_run_report_one_outcome(paper_quick_report):
    recs = _records(paper_quick_report)
    assert oc.conflicts(recs) == []
    groups = oc.shared_runs(recs)
    # not vacuous: the Section 4 corrected run is shared by the simulate claims, the sweep's
    # base start, and the prose claims that rest on them -- and all say it escapes
    s4 = next(ids for ids in groups.values()
              if "simulate.section4.corrected.regulation" in ids)
    assert {"simulate.section4.corrected.upright", "sweep.basin.corrected",
            "prose.s3_pd_terms_regulate_to_origin"} <= set(s4)
    by_id = dict(recs)
    for rid in ("simulate.section4.corrected.regulation", "sweep.basin.corrected",
                "roa.hybrid.section4"):
        assert "escaped" in {r["outcome"] for r in oc.run_entries(by_id[rid])}, rid
    # the records over many runs count them by outcome: the tuned design's validation runs
    # and the catch loop's simulated starts
    tuned = by_id["sweep.tuned_hybrid"]
    assert set(tuned["outcome_counts"]) == set(oc.OUTCOMES)
    assert sum(tuned["outcome_counts"].values()) == tuned["n_validate"]
    catch = {k: v for k, v in by_id["roa.catch_region"]["run_outcomes"].items() if k != "rule"}
    assert len(catch) == 2 and all(sum(v.values()) > 0 for v in catch.values())


def test_catch_loop_starts_by_outcome():
    import numpy as np

    from analysis.studies.roa.loop import SimulationBatch

    conv = np.array([True, False, False, False, False])
    b = SimulationBatch(np.zeros((6, 5)), np.zeros((6, 5)), np.ones(5), np.ones(5), conv, 1.0,
                        0, 0.0, statuses=("horizon", "horizon", "diverged", "max_steps",
                                          "singular"))
    assert b.outcome_counts() == {"converged": 1, "not_converged": 1, "diverged": 2,
                                  "numerical": 1}


def test_a_conflict_is_found():
    run = {"outcome": "escaped", "start": {"x": 20.0}, "law": "corrected",
           "gains": {"k_v": 0.16}, "plant": "derived", "t_final": 10.0, "t_stop": 3.2}
    other = dict(run, outcome="numerical")
    later = dict(run, outcome="escaped", t_stop=12.0, t_final=20.0)
    assert oc.conflicts([("a", {"run": run}), ("b", {"run": [run]})]) == []
    found = oc.conflicts([("a", {"run": run}), ("b", {"run": [other]})])
    assert len(found) == 1 and found[0]["outcomes"] == {"a": "escaped", "b": "numerical"}
    # a longer run escaping after the shorter one's horizon agrees with its horizon
    short = dict(run, outcome="horizon", t_stop=10.0)
    assert oc.conflicts([("a", {"run": short}), ("c", {"run": later})]) == []
    assert oc.conflicts([("a", {"run": run}), ("c", {"run": later})]) != []

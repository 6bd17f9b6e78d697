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

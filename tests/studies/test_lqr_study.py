"""The LQR study: parameter errors, headings, the uncontrollable direction."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from analysis import config as config_mod
from analysis.config.sections.lqr import LQRSettings
from analysis.control import linearize as lin
from analysis.control import lqr
from analysis.studies import lqr as catch
from models.parameters import PAPER_PARAMS

PAPER = config_mod.load()


def test_parameter_error_study_nominal_and_perturbed():
    d = lqr.design(PAPER_PARAMS)
    cases = catch.parameter_error_study(PAPER_PARAMS, d, 0.2)
    assert cases[0].label == "nominal"
    assert np.allclose(np.sort_complex(cases[0].eigenvalues), d.eigenvalues, atol=1e-9)
    assert len(cases) == 1 + 6 + 8
    labels = {c.label: c for c in cases}
    assert labels["M -20%"].params["M"] == pytest.approx(0.8)
    # the perturbed plant really differs: eigenvalues move
    assert np.max(np.abs(labels["l +20%"].eigenvalues - d.eigenvalues)) > 1e-3


def test_study_checks_every_configured_heading_and_the_sideways_direction():
    st = LQRSettings.from_config(PAPER)
    an = catch.analyse(PAPER, st)
    assert [h.heading for h in an.headings] == list(st.headings) and len(st.headings) == 6
    assert all(h.rank == 6 and h.lateral_alignment == pytest.approx(1.0) for h in an.headings)
    (u,) = an.uncontrollable_directions
    assert u.lateral_alignment == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(u.vector, catch.uncontrollable_direction(PAPER.params, st.heading))
    # another reported heading moves the direction with it
    an2 = catch.analyse(PAPER, dataclasses.replace(st, heading=0.7))
    assert np.allclose(an2.uncontrollable_directions[0].vector, lin.lateral_direction(0.7),
                       atol=1e-9)
    assert an2.design.K == pytest.approx(lqr.cached_design(PAPER.params, st).K, abs=1e-9)


def test_brockett_gap_is_cached_on_disk_and_equals_a_fresh_search(tmp_path, monkeypatch,
                                                                  fresh_caches):
    fresh = lin.brockett_gap(PAPER_PARAMS, 0.0)
    first = catch.cached_brockett_gap(PAPER_PARAMS, 0.0)
    assert list((tmp_path / catch.CACHE_DIR).glob("brockett-*.pkl"))

    def no_search(*a, **k):
        raise AssertionError("the cached Brockett gap must not be searched again")

    monkeypatch.setattr(lin, "brockett_gap", no_search)
    again = catch.cached_brockett_gap(PAPER_PARAMS, 0.0)
    assert dataclasses.asdict(first) == dataclasses.asdict(fresh)
    assert dataclasses.asdict(again) == dataclasses.asdict(fresh)

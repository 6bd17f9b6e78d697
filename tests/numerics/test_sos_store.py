"""Certificates as data (:mod:`analysis.numerics.sos_store`): a stored certificate is found by
its problem's fingerprint and checked exactly on load, with no solver; a changed problem
finds none; a tampered document is rejected."""

from __future__ import annotations

import copy
import json

import pytest
from sos_problems import planar

from analysis.numerics import sos_level, sos_program, sos_store, sos_verify

SEARCH = {"grid": 32, "fraction_of_cap": 1.0, "cross_check": False}


def _planar(a=1):
    # certified exactly below the level 1/a (sos_problems.planar), named for the store
    return planar(a=a, description="planar")


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    prob = _planar()
    lev = sos_level.grid_level(prob, 3.0, grid=32, cross_check=False)
    assert lev.certified and lev.verification.values
    doc = sos_store.record(prob, lev, SEARCH, {"what": "test"})
    folder = tmp_path_factory.mktemp("certs")
    path = sos_store.write(folder, "planar", doc)
    return lev, folder, path


def _no_solver(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("a solver ran on load")
    monkeypatch.setattr(sos_program.CompiledLevel, "solve", refuse)
    monkeypatch.setattr(sos_verify, "_interior", refuse)


def test_a_stored_certificate_is_verified_without_a_solver(stored, monkeypatch):
    lev, folder, path = stored
    _no_solver(monkeypatch)
    got, why = sos_store.load_level(_planar(), SEARCH, [folder])
    assert got is not None, why
    assert got.certified and got.rho == lev.rho and got.stored == path.name
    assert got.verification.ok and got.verification.solver == "none (stored)"
    # the document is plain JSON, its values exact doubles
    doc = json.loads(path.read_text())
    assert doc["digest"] == sos_store.digest(_planar(), SEARCH) and doc["rho_exact"]


def test_another_problem_or_search_finds_no_certificate(stored):
    _, folder, _ = stored
    for prob, search in ((_planar(a=2), SEARCH), (_planar(), SEARCH | {"grid": 64})):
        got, why = sos_store.load_level(prob, search, [folder])
        assert got is None and "no stored certificate matches" in why


@pytest.mark.parametrize("tamper", ["gram", "level"])
def test_a_tampered_certificate_is_rejected_by_the_exact_check(stored, tmp_path, tamper,
                                                               monkeypatch):
    _, _, path = stored
    doc = copy.deepcopy(json.loads(path.read_text()))
    if tamper == "gram":  # a negative diagonal entry of sigma_0: not positive definite
        doc["values"]["sigma0"][0][0] = -abs(doc["values"]["sigma0"][0][0]) - 10.0
    else:  # a level the values do not prove (the true certified level is 1)
        doc["rho_exact"] = "3/2"
    sos_store.write(tmp_path, "planar", doc)
    _no_solver(monkeypatch)
    ver = sos_store.check(_planar(), doc)
    assert not ver.ok and ver.rejection == "exact-check-failed", ver.reason
    got, why = sos_store.load_level(_planar(), SEARCH, [tmp_path])
    assert got is None and "failed the exact check" in why

"""The catch certificates that ship with the package (issue 21 item 2): the default design's
stored certificates verify exactly on load with no solver call; a changed parameter finds no
matching certificate and searches; a tampered stored file is rejected and searched again."""

from __future__ import annotations

import json
import shutil

import pytest
from config_factory import make_config

from analysis import config as config_mod
from analysis.claims.roa import sos_status
from analysis.config.sections.roa import ROASettings
from analysis.control.lqr import cached_design
from analysis.numerics import blas_env, sos_level, sos_program, sos_verify
from analysis.studies.roa import sos as roa_sos
from analysis.studies.roa.loop import subsystems

PAPER = config_mod.load()


class _Searched(Exception):
    pass


def _no_solver(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("a solver ran although a stored certificate matches")
    monkeypatch.setattr(sos_program.CompiledLevel, "solve", refuse)
    monkeypatch.setattr(sos_verify, "_interior", refuse)


def _search_raises(monkeypatch):
    calls = []

    def search(problem, *a, **k):
        calls.append(problem.description)
        raise _Searched
    monkeypatch.setattr(sos_level, "grid_level", search)
    return calls


def _sub(config, quick, name):
    return subsystems(cached_design(config.params, config.settings("lqr", quick)))[name]


def _shipped(name, quick):
    tag = "quick" if quick else "full"
    return sorted(roa_sos.CERTIFICATE_DIR.glob(f"{name}-{tag}-*.json"))


CASES = [("forward", False), ("forward", True), ("coupled", False), ("coupled", True)]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "quick"), CASES)
def test_the_shipped_certificate_verifies_without_a_search(name, quick, monkeypatch):
    files = _shipped(name, quick)
    if not files:
        pytest.skip(f"no {name} certificate shipped for {'quick' if quick else 'full'} mode")
    _no_solver(monkeypatch)
    _search_raises(monkeypatch)
    st = ROASettings.from_config(PAPER, quick)
    cert = roa_sos.sos_certificate(_sub(PAPER, quick, name), PAPER.params, st)
    assert cert.certified and cert.rho > 0
    assert {lv.stored for lv in cert.levels} == {f.name for f in files}
    docs = [json.loads(f.read_text()) for f in files]
    assert min(float(d["rho"]) for d in docs) * cert.rho_cap == pytest.approx(cert.rho,
                                                                             rel=1e-12)
    assert all(lv.verification.ok and lv.verification.solver == "none (stored)"
               for lv in cert.levels)
    rec = sos_status(cert)  # the roa record says where the level came from
    assert all(src.startswith("stored certificate") for src in rec["certificate_source"])
    assert rec["search_environment"] == [None] * len(files)  # (no search ran)


def test_a_changed_parameter_finds_no_stored_certificate_and_searches(capsys):
    """M + 10 %: the program's fingerprint changes, so no stored certificate matches and the
    level search runs (here a tiny one: four grid levels of the forward program)."""
    cfg = make_config(params={"M": PAPER.params.M * 1.1}, roa={"level_grid": 4,
                                                               "quick_level_grid": 4})
    st = ROASettings.from_config(cfg, quick=True)
    cert = roa_sos.sos_certificate(_sub(cfg, True, "forward"), cfg.params, st)
    err = capsys.readouterr().err
    assert err.count("no stored certificate matches") == 1 and "forward catch loop" in err
    assert all(not lv.stored for lv in cert.levels)
    rec = sos_status(cert)
    assert rec["certificate_source"] == ["searched (sos_level.grid_level)"]
    assert set(rec["rejection_counts"]) == set(sos_verify.REJECTIONS)
    assert cert.certified  # (a coarse grid, still a rigorous certificate)
    # searched in the pinned subprocess (analysis.numerics.blas_env), and the record says so
    env, = rec["search_environment"]
    assert env["pin"] == blas_env.PIN and env["pinned"] is blas_env.can_pin()[0]
    assert env["blas"] and env["kernel_probe"]


@pytest.mark.slow
def test_a_tampered_shipped_certificate_is_rejected(monkeypatch, tmp_path, capsys):
    files = _shipped("forward", True)
    if not files:
        pytest.skip("no quick forward certificate shipped")
    doc = json.loads(files[0].read_text())
    g = doc["values"]["sigma0"]
    g[0][0] = -abs(g[0][0]) - 1.0  # no longer positive definite
    (tmp_path / files[0].name).write_text(json.dumps(doc))
    shutil.copy(files[0], tmp_path / "untouched-copy.json.bak")
    monkeypatch.setattr(roa_sos, "CERTIFICATE_DIRS", [tmp_path])
    calls = _search_raises(monkeypatch)
    with pytest.raises(_Searched):
        roa_sos.sos_certificate(_sub(PAPER, True, "forward"), PAPER.params,
                                ROASettings.from_config(PAPER, quick=True))
    assert calls == ["forward catch loop"]
    assert "failed the exact check" in capsys.readouterr().err

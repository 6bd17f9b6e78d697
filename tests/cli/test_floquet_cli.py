"""Tests of ``python -m analysis floquet`` (analysis.cli.floquet): JSON fields, claims, errors."""

from __future__ import annotations

import json

import pytest

from analysis.cli import main


def test_cli_json_fields(capsys):
    e = -0.05 * 0.1 * 9.81
    code = main(["floquet", "--law", "corrected", "--e-ref", repr(e), "--json", "--no-fd"])
    out = capsys.readouterr().out
    assert code == 0
    doc = json.loads(out)
    (orb,) = doc["orbits"]
    for key in ("e_ref", "period", "multipliers", "trivial_defect", "liouville_residual",
                "verdict", "law", "gains"):
        assert key in orb
    assert orb["law"] == "corrected" and orb["verdict"] == "stable"
    assert orb["e_ref"] == pytest.approx(e)
    assert all(len(pair) == 2 for pair in orb["multipliers"])
    assert set(orb["gains"]) == {"k_E", "k_p", "k_v", "k_psi", "k_psidot"}
    assert set(orb["x0"]) == {"s", "sd", "theta", "thetad"}
    assert "--config" not in orb["reproduce"]  # the packaged default config
    # the claims decided from the orbits of this run
    (claim,) = doc["claims"]
    # judged on the requested law: stable orbits, but only a restricted claim holds (the
    # target E = 0 is homoclinic): fails with that remedy
    assert claim["id"] == "floquet.chung_hauser"
    assert claim["verdict"] == "fails" and claim["numbers"]["judged_law"] == "corrected"
    assert claim["remedy"]["kind"] == "restricted claim"
    assert claim["numbers"]["counts"]["corrected/reduction"]["stable"] == 1


def test_cli_check_reduction_carries_eq51_claim(capsys):
    code = main(["floquet", "--law", "corrected", "--e-ref", "-0.981", "--no-fd",
                 "--check-reduction", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    ids = [c["id"] for c in doc["claims"]]
    assert ids == ["floquet.eq51_reduction", "floquet.chung_hauser"]
    assert doc["claim"] == doc["claims"][0]  # the old key, same record
    assert doc["claims"][0]["verdict"] == "holds"
    assert "ray_invariance" in doc["reduction_check"]["printed"]


def test_cli_homoclinic_e_ref_is_a_clear_error(capsys):
    code = main(["floquet", "--e-ref", "0"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("error: --e-ref") and "homoclinic" in err
    assert "Traceback" not in err


@pytest.mark.slow
def test_cli_report_claims_are_the_report_claims(capsys):
    """--report-claims: the three claims of the report's (non-quick) study."""
    code = main(["floquet", "--law", "corrected", "--e-ref", "-0.981", "--no-fd",
                 "--report-claims", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    verdicts = {c["id"]: c["verdict"] for c in doc["claims"]}
    assert verdicts == {"floquet.eq51_reduction": "holds",
                        "floquet.chung_hauser": "fails", "floquet.homoclinic_limit": "holds"}
    ch = next(c for c in doc["claims"] if c["id"] == "floquet.chung_hauser")
    assert ch["numbers"]["counts"]["printed/printed51"]["unstable"] > 0  # sweep included

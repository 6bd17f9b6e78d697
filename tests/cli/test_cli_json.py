"""Every command's ``--json`` prints exactly one JSON document on stdout (nothing else),
including output that native libraries (IPOPT, CVODES, SDP solvers) might write to fd 1
(``run_cli`` of ``tests/conftest.py`` captures file descriptor 1, not just ``sys.stdout``)."""

from __future__ import annotations

import json

import pytest

from analysis.config import PAPER_CONFIG

# roa: tests/cli/test_catch_cli.py::test_roa_quick_json_carries_the_claims (same command)
CASES = {
    "simulate": ["simulate", "--law", "corrected", "--t-final", "1.0"],
    "lyapunov": ["lyapunov", "--quick", "--law", "printed", "--claim", "eq27"],
    "lqr": ["lqr"],
    "floquet": ["floquet", "--law", "corrected", "--e-ref", "-0.981", "--no-fd"],
    "sweep": ["sweep", "--quick", "--grid", "theta", "--controller", "corrected"],
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_json_stdout_is_one_document(name, run_cli, tmp_path):
    args = CASES[name] + ["--json"]
    if name == "sweep":
        args += ["--out", str(tmp_path)]
    proc = run_cli(*args)
    assert proc.returncode == 0, proc.stderr[-2000:]
    json.loads(proc.stdout)  # raises if anything else was printed on stdout


def test_help_lists_every_command(run_cli):
    proc = run_cli("--help")
    assert proc.returncode == 0
    for cmd in ("audit", "simulate", "lyapunov", "lqr", "roa", "floquet", "sweep", "report"):
        assert cmd in proc.stdout
    assert "not implemented" not in proc.stdout


def test_unknown_config_key_exits_2(run_cli, tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(PAPER_CONFIG.read_text() + "\n[bogus]\nx = 1\n")
    proc = run_cli("lqr", "--config", p, "--json")
    assert proc.returncode == 2
    assert "bogus" in proc.stderr and proc.stdout == ""

"""The generated and hand-written pages against the code they describe."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import suite_docs  # noqa: E402

from analysis import config as cfg  # noqa: E402
from analysis.claims import registry  # noqa: E402


def test_concepts_page_names_every_verdict_evidence_kind_severity_and_correction():
    text = (ROOT / "docs" / "concepts.rst").read_text()
    for name in (*registry.VERDICTS, *registry.EVIDENCE_KINDS, *registry.SEVERITIES,
                 *registry.CORRECTION_KINDS, *registry.KINDS):
        assert f"``{name}``" in text, name


def test_config_reference_has_every_section_and_key_the_schema_enumerates():
    rows = {section: {r.key: r for r in keys} for section, _, keys, _ in
            suite_docs.section_rows()}
    assert list(rows) == [*cfg.REQUIRED_SECTIONS, *cfg.SECTION_CLASSES]
    for section, cls in cfg.SECTION_CLASSES.items():
        assert set(rows[section]) == set(cls.defaults()), section
    assert set(rows["simulation"]) == {"t_final", *cfg.SIMULATION_OPTIONAL}
    # quick column: the value the settings take in quick mode
    quick = cfg.SECTION_CLASSES["lyapunov"].defaults()["quick_samples"]
    assert rows["lyapunov"]["n_samples"].quick == str(quick)
    assert rows["lqr"]["heading"].quick == "same"


def test_config_ranges_are_the_loaders_messages():
    rows = {(section, r.key): r for section, _, keys, _ in suite_docs.section_rows()
            for r in keys}
    assert rows[("lqr", "param_error")].rules == "must be in (0, 1)"
    assert "must be > 0" in rows[("params", "l")].rules
    assert "must be in (0, 1)" in rows[("simulation", "rtol")].rules


def test_probing_finds_a_rule_only_where_the_loader_has_one():
    import tomllib

    base = tomllib.loads(cfg.PAPER_CONFIG.read_text())
    assert suite_docs.key_rules(base, "lqr", "fd_step", 1e-6) == ["must be in (0, 1e-2)"]
    # the heading is any finite angle: no probe of finite values is refused
    assert suite_docs.key_rules(base, "lqr", "heading", 0.0) == []


def test_absolute_value_bars_are_escaped_outside_literals_only():
    lines = ["at most |x - y| of ``|a|``", "| a | b |", "||x|| stays"]
    suite_docs.escape_bars(None, "function", "f", None, {}, lines)
    assert lines == [r"at most \|x - y\| of ``|a|``", "| a | b |", "||x|| stays"]

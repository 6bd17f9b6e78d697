"""Property tests of the config schema (hypothesis).

Every document the schema rejects is rejected with a :class:`ConfigError` whose message
starts with the field (``section``, ``section.key`` or ``section.key[i]``), and the
command line exits 2 with that message; every document it accepts loads, and its
effective values written back as TOML load to the same config (round trip).
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import re
import tomllib

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, find, given, settings
from hypothesis import strategies as st

from analysis import config as cfg
from analysis.cli import main

BASE = tomllib.loads(cfg.PAPER_CONFIG.read_text())
DEFAULT = cfg.load()
FIELDS = [(sec, key) for sec, table in DEFAULT.to_document().items() if isinstance(table, dict)
          for key in table]

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
values = st.one_of(
    finite, st.floats(min_value=-10, max_value=10), st.integers(-10, 10**6),
    st.just(0), st.just(-1.0), st.booleans(), st.just(float("nan")), st.just(float("inf")),
    st.sampled_from(["pi/4", "-2*pi", "1/0", "nan", "x", "", "RK45", "corrected"]),
    st.lists(st.floats(-5, 5), max_size=8), st.just([]),
)


@st.composite
def documents(draw):
    """The paper config with one to three fields replaced (or one unknown key added)."""
    doc, changed = copy.deepcopy(BASE), set()
    for _ in range(draw(st.integers(1, 3))):
        sec, key = draw(st.sampled_from(FIELDS))
        doc.setdefault(sec, {})[key] = draw(values)
        changed.add(sec)
    if draw(st.integers(0, 9)) == 0:
        sec = draw(st.sampled_from(sorted({s for s, _ in FIELDS})))
        doc.setdefault(sec, {})["no_such_key"] = 1.0
        changed.add(sec)
    return doc, changed


def _same(a: cfg.Config, b: cfg.Config) -> bool:
    return (a.params.as_tuple() == b.params.as_tuple() and a.gains == b.gains
            and np.array_equal(a.initial_state, b.initial_state)
            and a.simulation == b.simulation and a.sections == b.sections)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents())
def test_rejected_documents_name_the_field_accepted_ones_round_trip(case):
    doc, changed = case
    try:
        c = cfg.validate(copy.deepcopy(doc))
    except cfg.ConfigError as exc:
        msg = str(exc)
        field = re.match(r"^([a-z_]+)(\.[A-Za-z_]+)?", msg)
        assert field, msg
        assert field.group(1) in changed, msg
        return
    text = tomli_w.dumps(c.to_document())
    again = cfg.validate(tomllib.loads(text))
    assert _same(c, again)
    assert again.to_document() == c.to_document()


@settings(max_examples=25, deadline=None)
@given(documents())
def test_command_line_exits_2_naming_the_field(tmp_path_factory, case):
    doc, _ = case
    try:
        cfg.validate(copy.deepcopy(doc))
        expected = None
    except cfg.ConfigError as exc:
        expected = str(exc).split(":")[0]
    try:
        text = tomli_w.dumps(doc)
    except (TypeError, ValueError):
        return  # not writable as TOML (e.g. nan in a list is fine, but None is not)
    path = tmp_path_factory.mktemp("cfg") / "c.toml"
    path.write_text(text)
    out, err_buf = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err_buf):
        code = main(["config", "--config", str(path), "--json"])
    err = err_buf.getvalue()
    if expected is None:
        assert code == 0, err
        assert json.loads(out.getvalue())["config"]["params"]
    else:
        assert code == 2 and err.startswith(f"error: {expected}"), err


def _accepted(case) -> bool:
    try:
        cfg.validate(copy.deepcopy(case[0]))
        return True
    except cfg.ConfigError:
        return False


@pytest.mark.parametrize("accepted", [True, False])
def test_property_test_sees_both_outcomes(accepted):
    """The strategy itself draws accepted and rejected documents (so both branches of the
    property tests run): hypothesis searches ``documents()`` for one of each."""
    doc, changed = find(documents(), lambda case: _accepted(case) is accepted,
                        settings=settings(max_examples=300, database=None, deadline=None))
    assert changed


def test_every_optional_default_comes_from_one_settings_class():
    """Defaults live in one place: each optional section's defaults are its class's fields."""
    for name, cls in cfg.SECTION_CLASSES.items():
        assert cfg.OPTIONAL_SECTIONS[name] == cls.defaults()


@pytest.mark.parametrize("bad", [math.nan, -1.0])
def test_cli_names_the_field(tmp_path, capsys, bad):
    doc = copy.deepcopy(BASE)
    doc["gains"]["k_v"] = bad
    p = tmp_path / "c.toml"
    p.write_text(tomli_w.dumps(doc))
    assert main(["config", "--config", str(p)]) == 2
    assert "gains.k_v" in capsys.readouterr().err

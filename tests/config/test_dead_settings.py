"""No dead settings: changing a setting, one at a time, changes some computed value.

Every config key of every optional section is classified here: probed (changing it to
:data:`CHANGES` ``[key]`` -- or an automatic neighbour of its default -- must change the
section probe's computed output, with echoes of the settings left out), only a cost (the
output must not change, e.g. worker counts), or in a section whose probe is not written
yet (:data:`NOT_PROBED`, each with its reason).  A new key must be classified.

A key ``k`` with a quick sibling ``quick_k`` is probed in full mode, ``quick_k`` in quick
mode.  The ``[lqr]`` probe is the LQR study (gain, closed loop, heading checks, parameter
errors); the ``[roa]`` probe is the SOS programs (forward, and the coupled loop's first)
and the solver settings that :func:`analysis.studies.roa.sos.sos_certificate` hands to
:func:`analysis.numerics.sos_level.grid_level` (captured, not solved): a setting absorbed before
it reaches the program -- as ``multiplier_degree`` was, by ``max(multiplier_degree,
d0 - 1)`` -- leaves it unchanged and fails here.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable
from typing import Any

import pytest

from analysis.claims.audit import decide_equation
from analysis.config import SECTION_CLASSES, ConfigError, load, validate
from analysis.config.sections.audit import AuditSettings
from analysis.control.lqr import cached_design
from analysis.numerics import sos_level
from analysis.studies.audit import run_audit
from analysis.studies.lqr import analyse
from analysis.studies.roa import loop as roa_loop
from analysis.studies.roa import sos as roa_sos

PAPER = load()

CHANGES: dict[str, Any] = {
    "audit.tolerance": 1.0,  # a threshold: only a change across the residuals shows
    "roa.sos_degree": 4,
    "roa.cross_check": False,
    "roa.quick_cross_check": True,
}
"""``section.key`` -> the changed value (default: :func:`neighbour` of the default)."""

COST_ONLY: dict[str, str] = {}
"""``section.key`` -> why it changes only the cost (the output must stay the same)."""

NOT_PROBED: dict[str, str] = {
    "lyapunov": "probe not written yet: every setting feeds a sampled or simulated study "
                "(a quick study run per setting)",
    "hybrid": "probe not written yet (hybrid runs)",
    "wheels": "probe not written yet (wheel torques of the runs)",
    "simulate": "probe not written yet (Section 4 runs)",
    "floquet": "probe not written yet (periodic orbits)",
    "sweep": "probe not written yet (batch simulations)",
}
"""Section -> why its settings are not probed yet."""

ROA_SAMPLING = ("n_samples", "quick_samples", "seed", "n_sim", "quick_sim", "t_sim",
                "quick_t_sim", "level_rel_tol", "quick_level_rel_tol")
"""``[roa]`` keys of the sampled and simulated levels, which the SOS probe does not reach."""
NOT_PROBED.update({f"roa.{k}": "probe not written yet (sampled/simulated ROA levels)"
                   for k in ROA_SAMPLING})
NOT_PROBED.update({f"roa.{k}": "the report's slices and the parameter-error measurement, not "
                               "the SOS program: tests/studies/test_roa_slices.py drives each "
                               "to a changed computed value"
                   for k in ("slice_grid", "quick_slice_grid", "robust_scalings", "robust_box",
                             "robust_samples", "quick_robust_samples")})


class _Captured(Exception):
    pass


def _audit_probe(config, quick: bool) -> Any:
    rec = decide_equation(run_audit(AuditSettings.from_config(config, quick), keys=("16",),
                                    self_checks=False).equations[0], config)
    numbers = {k: v for k, v in rec.numbers.items() if k not in ("n_samples", "seed",
                                                                   "tolerance")}
    return rec.verdict, repr(numbers), repr(rec.witness)


def _lqr_probe(config, quick: bool) -> Any:
    an = analyse(config)  # the same study in quick mode
    return (repr(an.design.K), an.lin.fd_error, repr(an.eig_closed_full), repr(an.perturbed),
            [(h.rank, h.fd_error, h.uncontrollable, h.lateral_alignment) for h in an.headings])


def _roa_probe(config, quick: bool, monkeypatch: pytest.MonkeyPatch) -> Any:
    calls = []

    def capture(problem, rho_cap, *args, **kw):
        calls.append((repr(dataclasses.astuple(problem)), rho_cap, args, sorted(kw.items())))
        raise _Captured

    monkeypatch.setattr(sos_level, "grid_level", capture)
    monkeypatch.setattr(roa_sos, "CERTIFICATE_DIRS", [])  # the search, not a stored one
    st = config.settings("roa", quick)
    sub = roa_loop.subsystems(cached_design(config.params, config.settings("lqr", quick)))
    for name in ("forward", "coupled"):  # the coupled loop: its first program (yaw settings)
        with pytest.raises(_Captured):
            roa_sos.sos_certificate(sub[name], config.params, st)
    return calls


PROBES: dict[str, Callable[..., Any]] = {"audit": _audit_probe, "lqr": _lqr_probe,
                                         "roa": _roa_probe}
"""Section -> ``probe(config, quick[, monkeypatch])``: the computed output a setting must
change."""


def _keys() -> list[str]:
    return [f"{name}.{k}" for name, cls in SECTION_CLASSES.items() for k in cls.defaults()]


def neighbour(value: Any) -> Any:
    """A valid-looking change of a default: flipped, +1, doubled, or one entry doubled."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return 2 * value if value else 1.0
    if isinstance(value, list) and value:
        return [2 * value[0] if value[0] else 1.0, *value[1:]]
    raise TypeError(f"no automatic change for {value!r}")


def _with(section: str, key: str, value: Any):
    raw = copy.deepcopy(PAPER.raw)
    raw.setdefault(section, {})[key] = value
    return validate(raw, PAPER.source)


def _probed() -> list[str]:
    return [k for k in _keys() if k not in COST_ONLY and k not in NOT_PROBED
            and k.split(".")[0] not in NOT_PROBED]


def _run(section: str, config, quick: bool, monkeypatch) -> Any:
    probe = PROBES[section]
    return probe(config, quick, monkeypatch) if section == "roa" else probe(config, quick)


_BASE: dict[tuple[str, bool], Any] = {}


def _base(section: str, quick: bool, monkeypatch) -> Any:
    if (section, quick) not in _BASE:
        _BASE[(section, quick)] = _run(section, PAPER, quick, monkeypatch)
    return _BASE[(section, quick)]


def test_every_setting_is_classified():
    for k in _probed():
        assert k.split(".")[0] in PROBES, f"{k}: no probe for its section; add one (PROBES), " \
            "or list the key in COST_ONLY / NOT_PROBED with the reason"
    assert set(CHANGES) <= set(_keys()), "CHANGES names a key that does not exist"


@pytest.mark.parametrize("key", _probed())
def test_changing_a_setting_changes_a_computed_value(key, monkeypatch):
    section, name = key.split(".")
    quick = name.startswith("quick_")
    default = SECTION_CLASSES[section].defaults()[name]
    value = CHANGES.get(key, None)
    value = neighbour(default) if value is None else value
    try:
        changed = _with(section, name, value)
    except ConfigError as exc:
        pytest.fail(f"{key}: the change {default!r} -> {value!r} is invalid ({exc}); give a "
                    "valid one in CHANGES")
    assert _run(section, changed, quick, monkeypatch) != _base(section, quick, monkeypatch), (
        f"{key}: {default!r} -> {value!r} changes nothing the {section} probe computes "
        "(a dead setting: make it change the program or remove it)")

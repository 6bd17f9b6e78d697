"""Run configuration: loading and validating TOML files.

A config has the sections ``[params]`` (M, m, J, l, g), ``[gains]`` (k_E, k_p,
k_v, k_psi, k_psidot), ``[initial_state]`` (x, y, psi, xdot, ydot, psidot,
theta, thetadot) and ``[simulation]`` (t_final, and optionally rtol, atol).
Further optional sections are declared in :data:`OPTIONAL_SECTIONS` by the
analyses that use them.

Numbers may be written as TOML numbers or as strings of a tiny arithmetic
grammar with ``pi`` (``"pi/4"``, ``"-2*pi"``).  Every rule violation raises
:class:`ConfigError` (a ``ValueError``) naming the field and the rule.
"""

from __future__ import annotations

import ast
import math
import operator
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from analysis.config.errors import ConfigError
from analysis.config.sections import SECTION_CLASSES, SectionSettings
from models.parameters import ParameterError, ReducedParams

CONSTRAINT_TOL = 1e-9
"""Largest allowed |-xdot sin psi + ydot cos psi| of an initial state [m/s]."""

PAPER_CONFIG = Path(__file__).resolve().parent / "paper.toml"
"""The default config (the paper's Section 4 values), shipped as package data."""


REQUIRED_SECTIONS: dict[str, tuple[str, ...]] = {
    "params": ("M", "m", "J", "l", "g"),
    "gains": ("k_E", "k_p", "k_v", "k_psi", "k_psidot"),
    "initial_state": ("x", "y", "psi", "xdot", "ydot", "psidot", "theta", "thetadot"),
    "simulation": ("t_final",),
}
SIMULATION_OPTIONAL = {"rtol": 1e-10, "atol": 1e-10}

OPTIONAL_SECTIONS: dict[str, dict[str, Any]] = {
    name: cls.defaults() for name, cls in SECTION_CLASSES.items()}
"""Optional section -> ``{key: default}``, derived from :data:`SECTION_CLASSES`."""

_META_KEYS = {"title", "description"}


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
        ast.Div: operator.truediv, ast.USub: operator.neg, ast.UAdd: operator.pos,
        ast.Pow: operator.pow}


def parse_number(value: Any, where: str) -> float:
    """A finite float from a TOML number or an arithmetic string with ``pi``."""
    if isinstance(value, bool):
        raise ConfigError(f"{where}: must be a number, got boolean {value!r}")
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        try:
            out = float(_eval(ast.parse(value, mode="eval").body))
        except (SyntaxError, ValueError, ZeroDivisionError, TypeError) as exc:
            raise ConfigError(
                f"{where}: {value!r} is not a number or an expression of numbers and pi "
                f"({exc})") from None
    else:
        raise ConfigError(f"{where}: must be a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(out):
        raise ConfigError(f"{where}: must be finite, got {out!r}")
    return out


def _eval(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return node.value
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        return _OPS[type(node.op)](_eval(node.left), _eval(node.right))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _OPS:
        return _OPS[type(node.op)](_eval(node.operand))
    raise ValueError(f"unsupported element {ast.dump(node)}")


@dataclass(frozen=True, slots=True)
class Config:
    """A validated configuration: a pure value, nothing is written into it after construction.

    The settings of every optional section are built (and their range rules checked, in
    full and quick mode) when the config is constructed.  Shared results of a run live in
    a :class:`~analysis.claims.registry.Session`, never on the config (it has no
    ``__dict__``).

    Attributes
    ----------
    params : ReducedParams
    gains : dict[str, float]
    initial_state : numpy.ndarray
        Paper 8-state ``[x, y, psi, xdot, ydot, psidot, theta, thetadot]``.
    simulation : dict[str, float]
    sections : dict[str, dict]
        The optional sections, with defaults filled in.
    source : str
        Path of the file (or ``"<dict>"``).
    raw : dict
        The parsed TOML as given.
    """

    params: ReducedParams
    gains: dict[str, float]
    initial_state: np.ndarray
    simulation: dict[str, float]
    sections: dict[str, dict[str, Any]] = field(default_factory=dict)
    source: str = "<dict>"
    raw: dict[str, Any] = field(default_factory=dict)
    _settings: dict[tuple[str, bool], SectionSettings] = field(
        init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        built = {}
        for name, cls in SECTION_CLASSES.items():
            for quick in (False, True):
                try:
                    built[(name, quick)] = cls.from_config(self, quick=quick)
                except ConfigError:
                    raise
                except ValueError as exc:  # a section's own error type: same message, exit 2
                    raise ConfigError(str(exc)) from None
        object.__setattr__(self, "_settings", built)

    def section(self, name: str) -> dict[str, Any]:
        return self.sections[name]

    def settings(self, name: str, quick: bool = False) -> SectionSettings:
        """The validated settings object of optional section ``name`` (built at construction)."""
        if name not in SECTION_CLASSES:
            raise KeyError(f"{name}: no settings class (known: {sorted(SECTION_CLASSES)})")
        return self._settings[(name, bool(quick))]

    def to_document(self) -> dict[str, Any]:
        """Every effective value as a TOML-ready mapping; ``validate`` of it gives this config."""
        doc: dict[str, Any] = {k: v for k, v in self.raw.items() if k in _META_KEYS}
        doc["params"] = dict(zip(REQUIRED_SECTIONS["params"], self.params.as_tuple(),
                                 strict=True))
        doc["gains"] = {k: float(v) for k, v in self.gains.items()}
        doc["initial_state"] = self.initial_state_dict()
        doc["simulation"] = {k: float(v) for k, v in self.simulation.items()}
        for name, values in self.sections.items():
            doc[name] = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
        return doc

    def initial_state_dict(self) -> dict[str, float]:
        return dict(zip(REQUIRED_SECTIONS["initial_state"], self.initial_state.tolist(),
                        strict=True))


def validate(raw: dict[str, Any], source: str = "<dict>") -> Config:
    """Validate a parsed config mapping; raises :class:`ConfigError`."""
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: top level must be a table")
    allowed = set(REQUIRED_SECTIONS) | set(OPTIONAL_SECTIONS) | _META_KEYS
    for key in raw:
        if key not in allowed:
            raise ConfigError(f"{key}: unknown config key; allowed sections are "
                              f"{sorted(allowed - _META_KEYS)}")
    values: dict[str, dict[str, float]] = {}
    for sec, keys in REQUIRED_SECTIONS.items():
        if sec not in raw:
            raise ConfigError(f"{sec}: missing required section [{sec}] with keys {list(keys)}")
        table = raw[sec]
        if not isinstance(table, dict):
            raise ConfigError(f"{sec}: must be a table [{sec}]")
        optional = SIMULATION_OPTIONAL if sec == "simulation" else {}
        for k in table:
            if k not in keys and k not in optional:
                raise ConfigError(f"{sec}.{k}: unknown config key; allowed keys are "
                                  f"{list(keys) + list(optional)}")
        for k in keys:
            if k not in table:
                raise ConfigError(f"{sec}.{k}: missing required key")
        values[sec] = {k: parse_number(table[k], f"{sec}.{k}") for k in table}
        for k, default in optional.items():
            values[sec].setdefault(k, default)
    try:
        params = ReducedParams(**values["params"])
    except ParameterError as exc:
        raise ConfigError(str(exc)) from None
    for k, val in values["gains"].items():
        if val < 0:
            raise ConfigError(f"gains.{k}: must be >= 0 (allowed range [0, inf)), got {val!r}")
    sim = values["simulation"]
    if sim["t_final"] <= 0:
        raise ConfigError(f"simulation.t_final: must be > 0 s, got {sim['t_final']!r}")
    for k in ("rtol", "atol"):
        if not 0 < sim[k] < 1:
            raise ConfigError(f"simulation.{k}: must be in (0, 1), got {sim[k]!r}")
    st = values["initial_state"]
    x0 = np.array([st[k] for k in REQUIRED_SECTIONS["initial_state"]], dtype=float)
    check_initial_state(x0)
    sections: dict[str, dict[str, Any]] = {}
    for name, defaults in OPTIONAL_SECTIONS.items():
        given = raw.get(name, {})
        if not isinstance(given, dict):
            raise ConfigError(f"{name}: must be a table [{name}]")
        for k in given:
            if k not in defaults:
                raise ConfigError(f"{name}.{k}: unknown config key; allowed keys are "
                                  f"{sorted(defaults)}")
        merged = dict(defaults)
        for k, val in given.items():
            dv = defaults[k]
            if isinstance(dv, bool):
                if not isinstance(val, bool):
                    raise ConfigError(f"{name}.{k}: must be true or false, got {val!r}")
                merged[k] = val
            elif isinstance(dv, int):
                if isinstance(val, bool) or not isinstance(val, int):
                    raise ConfigError(f"{name}.{k}: must be an integer, got {val!r}")
                merged[k] = val
            elif isinstance(dv, float):
                merged[k] = parse_number(val, f"{name}.{k}")
            elif isinstance(dv, (list, tuple)):
                if not isinstance(val, list):
                    raise ConfigError(f"{name}.{k}: must be a list, got {val!r}")
                merged[k] = [parse_number(v, f"{name}.{k}[{i}]") for i, v in enumerate(val)]
            elif isinstance(dv, str):
                if not isinstance(val, str):
                    raise ConfigError(f"{name}.{k}: must be a string, got {val!r}")
                merged[k] = val
            else:
                merged[k] = val
        sections[name] = merged
    return Config(params, values["gains"], x0, sim, sections, source, raw)


def check_initial_state(x8: np.ndarray, tol: float = CONSTRAINT_TOL) -> None:
    """Raise :class:`ConfigError` if an 8-state violates the constraint (9)."""
    x8 = np.asarray(x8, dtype=float)
    if x8.shape != (8,):
        raise ConfigError(f"initial_state: must have 8 entries, got shape {x8.shape}")
    if not np.all(np.isfinite(x8)):
        raise ConfigError("initial_state: all entries must be finite")
    psi, xd, yd = x8[2], x8[3], x8[4]
    w = -xd * math.sin(psi) + yd * math.cos(psi)
    if abs(w) > tol:
        raise ConfigError(
            f"initial_state: violates the nonholonomic constraint (9): "
            f"-xdot sin(psi) + ydot cos(psi) = {w:.3e} m/s, allowed |.| <= {tol:g} m/s "
            f"(the velocity must point along the heading psi)")


def load(path: str | Path | None = None) -> Config:
    """Load and validate a TOML config (default: :data:`PAPER_CONFIG`, the packaged one)."""
    p = Path(path) if path is not None else PAPER_CONFIG
    if not p.is_file():
        raise ConfigError(f"--config: file {str(p)!r} does not exist")
    try:
        raw = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc})") from None
    return validate(raw, str(p))


def config_arg(config: Config) -> str | None:
    """The ``--config`` value that reproduces a run with ``config``, or ``None`` for the default.

    A file inside the working directory is given relative to it; any other file by its
    absolute path; a config built from a dict (``"<dict>"``) as given.
    """
    if config.source == str(PAPER_CONFIG):
        return None
    src = Path(config.source)
    try:
        return str(src.resolve().relative_to(Path.cwd().resolve()))
    except (ValueError, OSError):
        return config.source


def reproduce_command(command: str, config: Config, *options: str) -> str:
    """``python -m analysis COMMAND [--config F] OPTIONS...``: the one builder of reproduce lines.

    ``--config`` is left out for the packaged default config (it is what the command loads
    when no ``--config`` is given).
    """
    parts = ["python -m analysis", command]
    arg = config_arg(config)
    if arg is not None:
        parts += ["--config", arg]
    parts += [o for o in options if o]
    return " ".join(parts)

"""The one way tests build a configuration: the paper's, with some keys changed.

``from config_factory import make_config`` (``tests/`` is on ``sys.path``: the root
``conftest.py`` lives there).  Every test that needs a mutated configuration uses
:func:`make_config`, so a change to how documents are validated (a new required section, a
new meta key) is made here once.
"""

from __future__ import annotations

import copy
import tomllib
from typing import Any

from analysis import config as config_mod


def paper_document() -> dict[str, Any]:
    """The packaged paper configuration as a fresh (mutable) parsed TOML document."""
    return tomllib.loads(config_mod.PAPER_CONFIG.read_text())


def make_config(source: str = "<test>", **sections: dict[str, Any]) -> config_mod.Config:
    """The paper's configuration with the keys of ``sections`` changed, validated.

    Parameters
    ----------
    source : str
        The name the config reports as its source (its reproduce commands name it).
    **sections : dict
        ``section=table``: the keys of ``table`` replace (or add to) those of ``[section]``;
        a section the paper's file does not have is added.  The tables are copied.

    Returns
    -------
    analysis.config.Config
        Raises :class:`analysis.config.ConfigError` (naming the field) for a bad value.
    """
    raw = paper_document()
    for sec, table in sections.items():
        raw.setdefault(sec, {}).update(copy.deepcopy(table))
    return config_mod.validate(raw, source)

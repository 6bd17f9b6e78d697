"""The one way tests build a configuration: the paper's, with some keys changed.

``from config_factory import make_config`` (``tests/`` is on ``sys.path``: the root
``conftest.py`` lives there).  Every test that needs a mutated configuration uses
:func:`make_config`, so a change to how documents are validated (a new required section, a
new meta key) is made here once.
"""

from __future__ import annotations

import copy
import hashlib
import os
import tomllib
from pathlib import Path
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


def config_file(name: str, text: str) -> Path:
    """``text`` written to ``build/test-configs/<sha of text>/<name>`` (the working
    directory's ``build/``, where the content-keyed caches live): a path that depends only on
    the content, so results cached with a config's reproduce line (which names the file) are
    found again in the next run."""
    folder = Path("build") / "test-configs" / hashlib.sha256(text.encode()).hexdigest()[:16]
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    if not (path.is_file() and path.read_text() == text):
        tmp = folder / f".{name}.{os.getpid()}.tmp"
        tmp.write_text(text)
        tmp.replace(path)
    return path

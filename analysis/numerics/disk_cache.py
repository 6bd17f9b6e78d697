"""Content-keyed pickle caches of deterministic results (seeded searches, sampling estimates).

:func:`content_key` hashes the inputs (their ``repr``; callers put the library versions
among them) and the source files of the code that computes the result (:func:`source_files`
lists those of modules and packages), so any change to either gives a new key;
:func:`pickled` returns the cached object of a key or computes and stores it.  A missing,
corrupt or foreign file is recomputed, never trusted; a read-only directory only costs the
cache.
"""

from __future__ import annotations

import hashlib
import os
import pickle
from collections.abc import Callable, Iterable
from pathlib import Path
from types import ModuleType
from typing import TypeVar

T = TypeVar("T")


def content_key(inputs: object, sources: Iterable[str]) -> str:
    """SHA-256 (32 hex digits) of ``repr(inputs)`` and the bytes of the files ``sources``."""
    h = hashlib.sha256(repr(inputs).encode())
    for src in sources:
        h.update(Path(src).read_bytes())
    return h.hexdigest()[:32]


def source_files(*modules: ModuleType) -> tuple[str, ...]:
    """The files of ``modules``: a module's own file, every ``.py`` file under a package."""
    out: list[str] = []
    for mod in modules:
        path = Path(mod.__file__ or "")
        out += (sorted(str(f) for f in path.parent.rglob("*.py")) if path.name == "__init__.py"
                else [str(path)])
    return tuple(out)


def pickled(path: Path, kind: type[T], compute: Callable[[], T]) -> T:
    """The object of type ``kind`` pickled at ``path``, or ``compute()`` stored there."""
    if path.is_file():
        try:
            with path.open("rb") as fh:
                out = pickle.load(fh)
            if isinstance(out, kind):
                return out
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
            pass
    out = compute()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")  # concurrent writers do not collide
        with tmp.open("wb") as fh:
            pickle.dump(out, fh)
        tmp.replace(path)
    except OSError:
        pass  # a read-only working directory: no cache
    return out

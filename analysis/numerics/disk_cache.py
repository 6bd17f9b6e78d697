"""Content-keyed pickle caches of deterministic results (seeded searches, sampling estimates).

:func:`content_key` hashes the inputs (their ``repr``; callers put the library versions
among them) and the source files of the code that computes the result (:func:`source_files`
lists those of modules and packages), so any change to either gives a new key;
:func:`pickled` returns the cached object of a key or computes and stores it.  A missing,
corrupt or foreign file is recomputed, never trusted; a read-only directory only costs the
cache.  Processes that ask for the same missing result at once (pytest-xdist workers, report
workers, a benchmark next to them) compute it once: the first holds an exclusive lock on
``<file>.lock`` while it computes, the others wait for it and read the stored result.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import pickle
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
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


def _load(path: Path, kind: type[T]) -> T | None:
    """The object of type ``kind`` pickled at ``path``; ``None`` if missing, corrupt or foreign."""
    if path.is_file():
        try:
            with path.open("rb") as fh:
                out = pickle.load(fh)
            if isinstance(out, kind):
                return out
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
            pass
    return None


@contextmanager
def _exclusive(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``<path>.lock`` (no lock where the folder cannot be written)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fh = open(path.with_name(path.name + ".lock"), "a")  # held open while locked, below
    except OSError:
        yield
        return
    with fh:
        fcntl.flock(fh, fcntl.LOCK_EX)  # released when fh closes
        yield


def pickled(path: Path, kind: type[T], compute: Callable[[], T]) -> T:
    """The object of type ``kind`` pickled at ``path``, or ``compute()`` stored there (once
    across processes: see the module docstring)."""
    out = _load(path, kind)
    if out is not None:
        return out
    with _exclusive(path):
        out = _load(path, kind)  # computed by another process while this one waited
        if out is not None:
            return out
        out = compute()
        try:  # the folder exists unless _exclusive could not create it (then this fails too)
            tmp = path.with_suffix(f".{os.getpid()}.tmp")  # concurrent writers do not collide
            with tmp.open("wb") as fh:
                pickle.dump(out, fh)
            tmp.replace(path)
        except OSError:
            pass  # a read-only working directory: no cache
    return out

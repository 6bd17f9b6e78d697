"""Content-keyed pickle caches (:mod:`analysis.numerics.disk_cache`)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from analysis.numerics import disk_cache

ROOT = Path(__file__).resolve().parents[2]

CHILD = """
import contextlib, os, sys, time
from pathlib import Path
from analysis.numerics import disk_cache
path, counter, barrier, n = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3]), int(sys.argv[4])
if os.environ.get("NO_LOCK"):  # the control: the same run without the exclusive lock
    disk_cache._exclusive = lambda p: contextlib.nullcontext()
(barrier / str(os.getpid())).touch()
deadline = time.monotonic() + 60
while len(list(barrier.iterdir())) < n:  # the barrier: all n processes have started
    if time.monotonic() > deadline:
        sys.exit("barrier: the other processes did not start within 60 s")
    time.sleep(0.005)
entered = time.time()
def compute():
    with open(counter, "a") as fh:
        fh.write("x")
    time.sleep(1.0)
    return 42
value = disk_cache.pickled(path, int, compute)
print(value, entered, time.time())
"""


def _run_concurrently(paths, counter, tmp, no_lock=False):
    """Run one child per path, released together by a barrier; return each child's
    ``(value, time it asked, time it got the value)``."""
    barrier = tmp / f"barrier-{len(list(tmp.glob('barrier-*')))}"
    barrier.mkdir()
    env = dict(os.environ, NO_LOCK="1" if no_lock else "")
    procs = [subprocess.Popen([sys.executable, "-c", CHILD, str(p), str(counter), str(barrier),
                               str(len(paths))], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for p in paths]
    out = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e for _, e in out]
    runs = [o.split() for o, _ in out]
    return [(int(v), float(a), float(b)) for v, a, b in runs]


def _overlapped(runs) -> bool:
    """Every process asked before any got its value (the barrier forced the overlap)."""
    return max(a for _, a, _ in runs) < min(b for _, _, b in runs)


def test_processes_asking_at_once_compute_once(tmp_path):
    counter = tmp_path / "computed"
    runs = _run_concurrently([tmp_path / "cache" / "r.pkl"] * 3, counter, tmp_path)
    assert [v for v, _, _ in runs] == [42] * 3 and _overlapped(runs)
    assert counter.read_text() == "x"  # one computation, two waited and read it
    # the control: the same overlapping run without the lock computes three times
    counter.unlink()
    runs = _run_concurrently([tmp_path / "nolock" / "r.pkl"] * 3, counter, tmp_path,
                             no_lock=True)
    assert _overlapped(runs) and counter.read_text() == "xxx"
    # two different keys at once: each computed
    counter.unlink()
    runs = _run_concurrently([tmp_path / "cache" / "t.pkl", tmp_path / "cache" / "s.pkl"],
                             counter, tmp_path)
    assert _overlapped(runs) and counter.read_text() == "xx"


def test_corrupt_or_foreign_files_are_recomputed(tmp_path):
    path = tmp_path / "r.pkl"
    path.write_bytes(b"not a pickle")
    assert disk_cache.pickled(path, int, lambda: 7) == 7
    assert disk_cache.pickled(path, int, lambda: 8) == 7  # stored, read back
    assert disk_cache.pickled(path, str, lambda: "s") == "s"  # wrong type: recomputed

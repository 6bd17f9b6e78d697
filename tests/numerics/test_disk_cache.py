"""Content-keyed pickle caches (:mod:`analysis.numerics.disk_cache`)."""

from __future__ import annotations

import subprocess
import sys

from analysis.numerics import disk_cache

CHILD = """
import sys, time
from pathlib import Path
from analysis.numerics.disk_cache import pickled
path, counter = Path(sys.argv[1]), sys.argv[2]
def compute():
    with open(counter, "a") as fh:
        fh.write("x")
    time.sleep(0.6)
    return 42
print(pickled(path, int, compute))
"""


def _run_concurrently(args_list, root):
    procs = [subprocess.Popen([sys.executable, "-c", CHILD, *args], cwd=root,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for args in args_list]
    out = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e for _, e in out]
    return [o.strip() for o, _ in out]


def test_processes_asking_at_once_compute_once(tmp_path, root):
    counter = tmp_path / "computed"
    path = tmp_path / "cache" / "r.pkl"
    assert _run_concurrently([(str(path), str(counter))] * 3, root) == ["42"] * 3
    assert counter.read_text() == "x"  # one computation, two waited and read it
    # two different keys at once: each computed
    other = tmp_path / "cache" / "s.pkl"
    counter.unlink()
    _run_concurrently([(str(tmp_path / "cache" / "t.pkl"), str(counter)),
                       (str(other), str(counter))], root)
    assert counter.read_text() == "xx"


def test_corrupt_or_foreign_files_are_recomputed(tmp_path):
    path = tmp_path / "r.pkl"
    path.write_bytes(b"not a pickle")
    assert disk_cache.pickled(path, int, lambda: 7) == 7
    assert disk_cache.pickled(path, int, lambda: 8) == 7  # stored, read back
    assert disk_cache.pickled(path, str, lambda: "s") == "s"  # wrong type: recomputed

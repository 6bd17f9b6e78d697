"""Run a numerical search in a fixed, portable BLAS environment: a subprocess, one kernel.

Clarabel's semidefinite steps (the eigendecompositions and products of its PSD-cone
scaling) call the BLAS/LAPACK that SciPy loads (OpenBLAS), and NumPy's own OpenBLAS does the
eigendecompositions of the post-solve checks and of the exact check's rounding.  OpenBLAS
picks its kernel at load time from the CPU (``Haswell`` on an AVX2 machine, ``SkylakeX``
with AVX-512, ``Prescott`` as the baseline, ...), and two kernels round differently in the
last bits.  On the same bit-identical program data the interior-point iterates then drift
apart (measured on the quick coupled catch program at 7/32 of ``rho_cap``: the printed
iterates agree to five digits up to iteration 14; Clarabel stops after 37 iterations with
the default kernel, 30 with ``Prescott``, at a different point), and near the largest
certifiable level that decides whether the exact check passes.  The thread count made no
difference there (one and two threads: the same bits).

:func:`call` runs a function in a fresh interpreter whose environment pins the kernel
(``OPENBLAS_CORETYPE``, :data:`PIN`) and one BLAS/OpenMP thread *before* NumPy and SciPy load
(OpenBLAS reads them only then, so the running process cannot be switched), and returns the
result together with :func:`describe` of that process (the kernel each loaded BLAS reports,
its thread count, the library versions, whether the pin took).  Arguments and result travel
as pickles through temporary files; stderr (progress) passes through.

What it guarantees: on every x86-64 CPU that can run the pinned kernel (AVX2 and FMA: Intel
since 2013, AMD since 2015) and with the same versions of NumPy, SciPy, Clarabel, cvxpy and
their OpenBLAS builds, the same function of the same arguments computes with the same
kernels, one thread each, hence the same floating-point operations and the same result.  What
it does not: other CPU architectures (aarch64 and others ignore the x86 kernel name and use
their own), other library versions, a CPU without AVX2/FMA (there the subprocess runs with
its default kernel and one thread, and the record says ``"pinned": false`` and why).
"""

from __future__ import annotations

import hashlib
import importlib
import os
import pickle
import platform
import subprocess
import sys
import tempfile
import traceback
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
from threadpoolctl import threadpool_info

PIN: dict[str, Any] = {"OPENBLAS_CORETYPE": "Haswell", "threads": 1}
"""The pinned environment: the OpenBLAS kernel (the one OpenBLAS picks itself on this
project's machines: the pinned search gives the levels the shipped certificates state) and
one BLAS/OpenMP thread.  Part of the SOS search settings (a stored certificate's
fingerprint)."""
REQUIRED_CPU_FEATURES = ("AVX2", "FMA3")
"""CPU features (NumPy's names) the pinned kernel executes; without them it is not pinned."""
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
                    "BLIS_NUM_THREADS")
MARKER = "WMR_PINNED_BLAS"
"""Set in the pinned subprocess: :func:`call` runs there in-process (no second subprocess)."""
LIBRARIES = ("numpy", "scipy", "clarabel", "cvxpy", "scs", "python-flint")


def can_pin() -> tuple[bool, str]:
    """Whether this CPU can run the pinned kernel (``(False, why)`` if not)."""
    machine = platform.machine().lower()
    if machine not in ("x86_64", "amd64"):
        return False, f"CPU architecture {machine!r} (the kernel {PIN['OPENBLAS_CORETYPE']} " \
                      f"is x86-64)"
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as feats
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as feats
    missing = [f for f in REQUIRED_CPU_FEATURES if not feats.get(f, False)]
    if missing:
        return False, f"the CPU lacks {', '.join(missing)}"
    return True, ""


def pinned_environment(base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default: this process's environment) with every OpenBLAS/OpenMP/MKL
    variable replaced by the pin (no kernel variable where :func:`can_pin` says no)."""
    env = {k: v for k, v in (os.environ if base is None else base).items()
           if not k.startswith(("OPENBLAS_", "GOTO_", "OMP_", "MKL_", "BLIS_"))}
    env |= {k: str(PIN["threads"]) for k in THREAD_VARIABLES}
    if can_pin()[0]:
        env["OPENBLAS_CORETYPE"] = str(PIN["OPENBLAS_CORETYPE"])
    env[MARKER] = "1"
    return env


def kernel_probe() -> str:
    """A short digest of the bits of a fixed computation through both BLAS builds (NumPy's
    ``dgemm`` and ``dsyevd``, SciPy's ``dsyevr``, on seeded data): two processes with the same
    probe ran kernels that round these operations alike; different probes mean different
    kernels (as the Clarabel solves of the SOS search would see them)."""
    rng = np.random.default_rng(20261222)
    A = rng.standard_normal((96, 96))
    S = A @ A.T
    h = hashlib.sha256(S.tobytes())
    h.update(np.linalg.eigh(S)[0].tobytes())
    h.update(scipy.linalg.eigh(S, driver="evr", eigvals_only=True).tobytes())
    return h.hexdigest()[:16]


def describe() -> dict[str, Any]:
    """The numerical environment of this process: every loaded BLAS (threadpoolctl: its
    library, version, kernel and threads), the machine, the library versions, and
    ``pinned`` (every BLAS runs the kernel of :data:`PIN` with one thread; ``why_not``) and
    :func:`kernel_probe`."""
    # (both OpenBLAS builds are loaded: NumPy's and SciPy's, imported above)
    blas = [{"library": Path(i.get("filepath", "")).name, "api": i.get("internal_api"),
             "version": i.get("version"), "kernel": i.get("architecture"),
             "threads": i.get("num_threads")}
            for i in threadpool_info() if i.get("user_api") == "blas"]
    versions = {}
    for lib in LIBRARIES:
        try:
            versions[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            versions[lib] = None
    ok, why = can_pin()
    want = PIN["OPENBLAS_CORETYPE"]
    if ok:
        off = [b for b in blas if b["kernel"] != want or b["threads"] != PIN["threads"]]
        if not blas:
            ok, why = False, "no BLAS library found loaded"
        elif off:
            ok, why = False, "; ".join(f"{b['library']} runs {b['kernel']} with {b['threads']} "
                                       f"thread(s)" for b in off)
    return {"pin": dict(PIN), "pinned": ok, "why_not": why, "blas": blas,
            "kernel_probe": kernel_probe(),
            "machine": platform.machine(), "python": platform.python_version(),
            "versions": versions}


def call(fn, *args: Any, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
    """``fn(*args, **kwargs)`` computed in the pinned environment: ``(result, environment)``.

    ``fn``'s arguments and result must be picklable.  In a process that is already the
    pinned one (:data:`MARKER`) ``fn`` runs in-process.  So does an ``fn`` that is not
    importable by its name (a closure, a test's stand-in for a module function: the
    subprocess could not find it); the environment then says ``"pinned": false`` and why.
    An exception of ``fn`` is raised again here (a ``RuntimeError`` with the subprocess's
    traceback if it does not pickle); a subprocess that dies raises ``RuntimeError`` with
    its exit status.
    """
    if os.environ.get(MARKER) == "1":
        return fn(*args, **kwargs), describe()
    if not _importable(fn):
        res = fn(*args, **kwargs)
        return res, describe() | {"pinned": False, "why_not": (
            f"{getattr(fn, '__qualname__', fn)!s} is not importable by name: ran in-process")}
    with tempfile.TemporaryDirectory(prefix="wmr-pinned-") as tmp:
        inp, out = Path(tmp) / "call.pkl", Path(tmp) / "result.pkl"
        inp.write_bytes(pickle.dumps((fn, args, kwargs), protocol=pickle.HIGHEST_PROTOCOL))
        proc = subprocess.run([sys.executable, "-m", __name__, str(inp), str(out)],
                              env=pinned_environment(), stdout=subprocess.PIPE, text=True,
                              check=False)
        if proc.stdout:  # (a library's prints: passed on to stderr, stdout stays clean)
            sys.stderr.write(proc.stdout)
        if not out.exists():
            raise RuntimeError(f"the pinned subprocess of {fn.__qualname__} ended with exit "
                               f"status {proc.returncode} and no result")
        kind, value, env = pickle.loads(out.read_bytes())
    if kind == "error":
        raise value
    return value, env


def _importable(fn) -> bool:
    """``fn`` is the object its module and qualified name resolve to (a subprocess can
    import it)."""
    try:
        obj = importlib.import_module(fn.__module__)
        for part in fn.__qualname__.split("."):
            obj = getattr(obj, part)
    except (AttributeError, ImportError, TypeError):
        return False
    return obj is fn


def _main(argv: list[str]) -> int:
    inp, out = Path(argv[0]), Path(argv[1])
    env: dict[str, Any] = {}
    try:
        fn, args, kwargs = pickle.loads(inp.read_bytes())
        env = describe()
        res: tuple[str, Any, dict] = ("ok", fn(*args, **kwargs), env)
    except Exception as exc:  # handed to the parent, raised there
        res = ("error", exc, env)
        try:
            pickle.dumps(res)
        except Exception:
            res = ("error", RuntimeError(traceback.format_exc()), env)
    out.write_bytes(pickle.dumps(res, protocol=pickle.HIGHEST_PROTOCOL))
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))

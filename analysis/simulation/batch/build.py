"""Compile, cache and load the batch simulator's C library; run one chunk with it.

The generated source (:func:`analysis.simulation.batch.codegen.generate_source`)
is compiled with ``gcc -O3 -shared`` into a cache directory
(``$WMR_AUDIT_CACHE`` or ``~/.cache/wmr-pendulum-audit``) under the SHA-256 of
the source and the compiler flags; a fresh machine rebuilds it automatically
(~10 s).  ``-ffp-contract=off`` and no ``-march=native``/``-ffast-math`` keep
IEEE semantics (``-fno-math-errno`` only drops ``errno``: ``sqrt`` inline without its
call for a negative argument, the same bits); on a CPU with AVX2, ``-mavx2`` is added
(:func:`isa_flags`: the lane code of :mod:`analysis.simulation.batch.vector` in one AVX2
register per operation; no fused multiply-add under ``-ffp-contract=off``) and, when
glibc's ``libmvec`` is there, ``-DWMR_MVEC=1 -lmvec`` (vector ``sin``/``cos``/``atan2``).
Results are bit-identical for any chunking, worker count or backend on machines with the
same flags (the flags are part of the cache key); between an AVX2+libmvec machine and one
without, they differ by the rounding of ``libmvec``.  :func:`run_chunk` is the unit of
work of every backend (:mod:`analysis.simulation.batch.backends`).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import numpy as np

from analysis.simulation.batch.codegen import generate_source
from analysis.simulation.batch.layout import NOUT, NSMP, NSWL, OPT_FIELDS

CFLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-fast-math",
          "-fno-math-errno")
"""Compiler flags on every machine (plus :func:`isa_flags`)."""


MVEC_SYMBOLS = ("_ZGVdN4v_sin", "_ZGVdN4v_cos", "_ZGVdN4vv_atan2", "_ZGVdN4vv_pow")
"""glibc ``libmvec`` AVX2 functions the lane code calls under ``WMR_MVEC``."""


def _has_avx2() -> bool:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("flags"):
                    return " avx2" in line
    except OSError:
        pass
    return False


def _has_mvec() -> bool:
    try:
        lib = ctypes.CDLL("libmvec.so.1")
    except OSError:
        return False
    return all(hasattr(lib, name) for name in MVEC_SYMBOLS)


def isa_flags() -> tuple[str, ...]:
    """``-mavx2`` on a CPU with AVX2, plus ``-DWMR_MVEC=1`` when glibc's ``libmvec`` has
    :data:`MVEC_SYMBOLS` (the lane code then calls them; linked with ``-lmvec``)."""
    if not _has_avx2():
        return ()
    return ("-mavx2", "-DWMR_MVEC=1") if _has_mvec() else ("-mavx2",)


def compile_flags() -> tuple[str, ...]:
    """All flags of this machine's build: :data:`CFLAGS` + :func:`isa_flags`."""
    return tuple(CFLAGS) + isa_flags()


def cache_dir() -> Path:
    """Directory of compiled artifacts (``$WMR_AUDIT_CACHE`` or ``~/.cache/wmr-pendulum-audit``)."""
    env = os.environ.get("WMR_AUDIT_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "wmr-pendulum-audit"


def source_hash(source: str) -> str:
    """SHA-256 of the source and the compiler flags (the artifact's cache key)."""
    h = hashlib.sha256(source.encode())
    h.update(" ".join(compile_flags()).encode())
    return h.hexdigest()[:20]


def compiler() -> str:
    """The C compiler (``$CC`` or gcc/cc on PATH)."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        raise RuntimeError("no C compiler found (set $CC or install gcc); the batch simulator "
                           "compiles its generated code")
    return cc


def build_library(source: str | None = None) -> Path:
    """Compile ``source`` into the cache (if not there yet); return the ``.so`` path.

    Parameters
    ----------
    source : str, optional
        C source (default: :func:`analysis.simulation.batch.codegen.generate_source`).

    Returns
    -------
    pathlib.Path
        ``cache_dir() / libwmrbatch_<source_hash>.so``; the source is kept beside it.

    Raises
    ------
    RuntimeError
        No C compiler, or the compilation failed (the message holds the compiler output).
    """
    source = generate_source() if source is None else source
    key = source_hash(source)
    d = cache_dir()
    lib = d / f"libwmrbatch_{key}.so"
    if lib.exists():
        return lib
    d.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=d) as tmp:
        c_file = Path(tmp) / f"wmrbatch_{key}.c"
        c_file.write_text(source)
        tmp_lib = Path(tmp) / lib.name
        flags = compile_flags()
        libs = ["-lmvec", "-lm"] if "-DWMR_MVEC=1" in flags else ["-lm"]
        cmd = [compiler(), *flags, "-o", str(tmp_lib), str(c_file), *libs]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the batch simulator failed: {' '.join(cmd)}\n"
                               f"{proc.stderr[-4000:]}")
        shutil.copy(c_file, d / c_file.name)
        os.replace(tmp_lib, lib)  # atomic: concurrent builders agree
    return lib


_LIBS: dict[str, ctypes.CDLL] = {}
_LIB_LOCK = threading.Lock()


def load_library(source: str | None = None) -> ctypes.CDLL:
    """Load (building if needed) the compiled library for ``source`` (cached per process).

    Parameters
    ----------
    source : str, optional
        C source (default: the generated source of this process).

    Returns
    -------
    ctypes.CDLL
        With typed entry points ``wmr_batch_run``, ``wmr_batch_run_sampled``, ``wmr_rhs``,
        ``wmr_catch_value``, ``wmr_rhs_bench``, ``wmr_rhs_bench_states``, ``wmr_rhs_bench_lanes``,
        ``wmr_rhs_lanes``.
    """
    source = generate_source() if source is None else source
    key = source_hash(source)
    with _LIB_LOCK:
        if key in _LIBS:
            return _LIBS[key]
        lib = ctypes.CDLL(str(build_library(source)))
        dp = ctypes.POINTER(ctypes.c_double)
        lib.wmr_batch_run.argtypes = [ctypes.c_longlong, dp, dp, dp, dp,
                                      ctypes.POINTER(ctypes.c_int)]
        lib.wmr_batch_run.restype = ctypes.c_int
        lib.wmr_batch_run_sampled.argtypes = [ctypes.c_longlong, dp, dp, dp, dp,
                                              ctypes.POINTER(ctypes.c_int), dp, dp, dp]
        lib.wmr_batch_run_sampled.restype = ctypes.c_int
        lib.wmr_rhs.argtypes = [dp, dp, dp, ctypes.c_int, ctypes.c_double, dp, dp]
        lib.wmr_rhs.restype = ctypes.c_int
        lib.wmr_catch_value.argtypes = [dp, ctypes.c_double, dp]
        lib.wmr_catch_value.restype = ctypes.c_double
        lib.wmr_rhs_bench.argtypes = [ctypes.c_longlong, dp, dp, dp, ctypes.c_int]
        lib.wmr_rhs_bench.restype = ctypes.c_double
        lib.wmr_rhs_bench_states.argtypes = [ctypes.c_longlong, ctypes.c_longlong, dp, dp, dp,
                                             ctypes.c_int]
        lib.wmr_rhs_bench_states.restype = ctypes.c_double
        lib.wmr_rhs_bench_lanes.argtypes = [ctypes.c_longlong, ctypes.c_longlong, dp, dp, dp]
        lib.wmr_rhs_bench_lanes.restype = ctypes.c_double
        lib.wmr_rhs_lanes.argtypes = [dp, dp, dp, ctypes.c_int, ctypes.c_double, dp, dp]
        lib.wmr_rhs_lanes.restype = ctypes.c_int
        _LIBS[key] = lib
        return lib


def ptr(a: np.ndarray):
    """``a``'s data as a ``double *`` (``a`` must be C-contiguous float64)."""
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def run_chunk(source: str, x0: np.ndarray, prm: np.ndarray, opt: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Integrate one chunk with the compiled loop (the unit of work of every backend).

    Parameters
    ----------
    source : str
        The generated C source (a worker on another machine builds it from this).
    x0 : array (n, 7)
    prm : array (n, NPAR)
    opt : array (NOPT,)

    Returns
    -------
    out : array (n, NOUT)
    status : array (n,) of int32
    """
    lib = load_library(source)
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    prm = np.ascontiguousarray(prm, dtype=np.float64)
    opt = np.ascontiguousarray(opt, dtype=np.float64)
    n = x0.shape[0]
    out = np.zeros((n, NOUT))
    status = np.zeros(n, dtype=np.int32)
    lib.wmr_batch_run(n, ptr(x0), ptr(prm), ptr(opt), ptr(out),
                      status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)))
    return out, status


def run_chunk_sampled(source: str, x0: np.ndarray, prm: np.ndarray, opt: np.ndarray,
                      t_eval: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Integrate one chunk with the compiled loop, sampled on the grid ``t_eval``.

    Parameters
    ----------
    source, x0, prm : as :func:`run_chunk`
    opt : array (NOPT,)
        With ``opt[n_eval] == len(t_eval)``.
    t_eval : array (M,)
        The grid (validated by the caller: sorted, within ``[0, t_final]``).

    Returns
    -------
    out : array (n, NOUT)
    status : array (n,) of int32
    samples : array (n, M, NSMP)
        Rows past ``out[:, n_samples]`` are NaN.
    switches : array (n, max_switches + 1, NSWL)
        Rows past ``out[:, n_switches]`` are NaN.
    """
    lib = load_library(source)
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    prm = np.ascontiguousarray(prm, dtype=np.float64)
    opt = np.ascontiguousarray(opt, dtype=np.float64)
    t_eval = np.ascontiguousarray(t_eval, dtype=np.float64)
    o = {n_: i for i, n_ in enumerate(OPT_FIELDS)}
    if int(opt[o["n_eval"]]) != t_eval.shape[0] or t_eval.shape[0] < 1:
        raise ValueError("run_chunk_sampled: opt[n_eval] must equal len(t_eval) >= 1")
    n = x0.shape[0]
    out = np.zeros((n, NOUT))
    status = np.zeros(n, dtype=np.int32)
    samples = np.full((n, t_eval.shape[0], NSMP), np.nan)
    switches = np.full((n, int(opt[o["max_switches"]]) + 1, NSWL), np.nan)
    lib.wmr_batch_run_sampled(n, ptr(x0), ptr(prm), ptr(opt), ptr(out),
                              status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                              ptr(t_eval), ptr(samples), ptr(switches))
    return out, status, samples, switches

"""Where the chunks of a batch run: the local thread pool (default) or a Dask cluster.

Threads: :mod:`ctypes` releases the GIL during the foreign call, so chunks run
in parallel on a thread pool (default: all cores).  Dask (optional extra
``distributed``): ``python -m analysis sweep --scheduler tcp://HOST:PORT`` sends
the chunks to an existing ``dask.distributed`` cluster; each task is
:func:`analysis.simulation.batch.build.run_chunk` with the generated C source as
an argument (scattered to the workers once), so a worker compiles it into its
own cache on first use (it needs this package importable and a C compiler).
Trajectories are independent and each is computed by the same code path
whatever the chunk it lands on (its lane in the lockstep integrator does not matter), so
the results are bit-identical for any backend, worker count or chunk size on machines
with the same compiler flags (:func:`analysis.simulation.batch.build.isa_flags`).
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from analysis.config.sections.sweep import SCHEDULER_SCHEMES, is_scheduler_address
from analysis.simulation.batch.build import load_library, run_chunk
from analysis.simulation.batch.codegen import generate_source
from analysis.simulation.batch.layout import NOUT, BatchError
from analysis.simulation.batch.vector import LANES


class DistributedError(ValueError):
    """The Dask backend is unavailable or the scheduler address is invalid/unreachable."""


def default_workers() -> int:
    """All cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


def chunk_bounds(n: int, chunk_size: int) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` covering ``range(n)`` in chunks of ``chunk_size``."""
    return [(i, min(n, i + chunk_size)) for i in range(0, n, chunk_size)]


class Progress:
    """A stderr progress bar for long batches (silent for short ones)."""

    def __init__(self, total: int, label: str = "batch", enabled: bool | None = None,
                 min_seconds: float = 2.0) -> None:
        self.total, self.label, self.done = total, label, 0
        self.t0 = time.perf_counter()
        self.enabled = enabled
        self.min_seconds = min_seconds
        self._last = 0.0
        self._lock = threading.Lock()

    def update(self, k: int) -> None:
        """Count ``k`` more finished trajectories and redraw (at most twice a second)."""
        with self._lock:
            self.done += k
            now = time.perf_counter() - self.t0
            show = self.enabled if self.enabled is not None else now > self.min_seconds
            if show and (now - self._last > 0.5 or self.done == self.total):
                self._last = now
                frac = self.done / max(self.total, 1)
                bar = "#" * int(30 * frac)
                eta = now / frac - now if frac > 0 else float("nan")
                sys.stderr.write(f"\r[{self.label}] |{bar:<30}| {self.done}/{self.total} "
                                 f"{now:6.1f} s (eta {eta:5.1f} s)")
                if self.done == self.total:
                    sys.stderr.write("\n")
                sys.stderr.flush()


def run_on_threads(source: str, x0: np.ndarray, prm: np.ndarray, opt: np.ndarray, *,
                   workers: int | None = None, chunk_size: int | None = None,
                   progress: bool | None = None, label: str = "batch"
                   ) -> tuple[np.ndarray, np.ndarray, int]:
    """Run packed inputs on a local thread pool.

    Parameters
    ----------
    source : str
        Generated C source.
    x0, prm, opt : numpy.ndarray
        Packed inputs (:func:`analysis.simulation.batch.run.pack_inputs`).
    workers : int, optional
        Threads (default: all cores).
    chunk_size : int, optional
        Trajectories per task (default: about 4 tasks per thread, <= 64, rounded up to a
        multiple of :data:`~analysis.simulation.batch.vector.LANES`).
    progress : bool, optional
        Progress bar on stderr (default: only when the run takes > 2 s).
    label : str
        Label of the progress bar.

    Returns
    -------
    out, status, workers_used

    Raises
    ------
    BatchError
        ``workers`` or ``chunk_size`` < 1.
    """
    n = x0.shape[0]
    nw = default_workers() if workers is None else int(workers)
    if nw < 1:
        raise BatchError(f"workers: must be >= 1, got {workers!r}")
    load_library(source)
    if chunk_size is None:  # a multiple of the lanes: no idle lane but in the last chunk
        chunk_size = LANES * math.ceil(max(1, min(64, math.ceil(n / (4 * nw)))) / LANES)
    if chunk_size < 1:
        raise BatchError(f"chunk_size: must be >= 1, got {chunk_size!r}")
    out = np.zeros((n, NOUT))
    status = np.zeros(n, dtype=np.int32)
    bar = Progress(n, label, progress)

    def work(b: tuple[int, int]) -> None:
        i, j = b
        o, s = run_chunk(source, x0[i:j], prm[i:j], opt)
        out[i:j] = o
        status[i:j] = s
        bar.update(j - i)

    chunks = chunk_bounds(n, chunk_size)
    if nw == 1:
        for b in chunks:
            work(b)
    else:
        with ThreadPoolExecutor(max_workers=nw) as ex:
            list(ex.map(work, chunks))
    return out, status, nw


def _require_dask():
    try:
        from dask import distributed as dd  # optional extra: imported only when used
    except ImportError:
        raise DistributedError(
            "--scheduler: the Dask backend needs the optional extra 'distributed' "
            "(pip install '.[distributed]'); the default local backend needs no Dask"
        ) from None
    return dd


def check_address(address: str) -> str:
    """Return ``address`` if it looks like a scheduler address, else raise.

    Raises
    ------
    DistributedError
        Not ``SCHEME://HOST:PORT`` with a scheme of
        :data:`analysis.config.sections.sweep.SCHEDULER_SCHEMES`.
    """
    if not is_scheduler_address(address):
        raise DistributedError(f"--scheduler: expected an address like tcp://HOST:PORT "
                               f"(schemes {list(SCHEDULER_SCHEMES)}), got {address!r}")
    return address


def run_on_dask(address: str, source: str, x0: np.ndarray, prm: np.ndarray, opt: np.ndarray,
                *, chunk_size: int | None = None, progress: bool | None = None,
                label: str = "batch", timeout: float = 10.0
                ) -> tuple[np.ndarray, np.ndarray, int]:
    """Run packed batch inputs on the cluster at ``address``.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` of a running ``dask.distributed`` scheduler.
    source : str
        Generated C source (:func:`analysis.simulation.batch.codegen.generate_source`).
    x0, prm, opt : numpy.ndarray
        Packed inputs (:func:`analysis.simulation.batch.run.pack_inputs`).
    chunk_size : int, optional
        Trajectories per task (default: about 4 tasks per worker thread, <= 256).
    progress : bool, optional
        Progress bar on stderr.
    label : str
        Label of the progress bar.
    timeout : float
        Seconds to wait for the connection.

    Returns
    -------
    out, status, n_threads
        As :func:`run_on_threads`; ``n_threads`` is the cluster's thread count.

    Raises
    ------
    DistributedError
        Dask missing, bad address, or no connection.
    """
    dd = _require_dask()
    check_address(address)
    try:
        client = dd.Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise DistributedError(f"--scheduler: cannot connect to {address}: {exc}") from None
    try:
        info = client.scheduler_info()
        nthreads = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()) or 1
        n = x0.shape[0]
        if chunk_size is None:
            chunk_size = max(1, min(256, math.ceil(n / (4 * nthreads))))
        src = client.scatter(source, broadcast=True)
        chunks = chunk_bounds(n, int(chunk_size))
        futures = {client.submit(run_chunk, src, x0[i:j], prm[i:j], opt, pure=False): (i, j)
                   for i, j in chunks}
        out = np.zeros((n, NOUT))
        status = np.zeros(n, dtype=np.int32)
        bar = Progress(n, label + " (dask)", progress)
        for fut in dd.as_completed(futures):
            i, j = futures[fut]
            o, s = fut.result()
            out[i:j] = o
            status[i:j] = s
            bar.update(j - i)
        return out, status, int(nthreads)
    finally:
        client.close()


def execute(x0: np.ndarray, prm: np.ndarray, opt: np.ndarray, *, workers: int | None = None,
            chunk_size: int | None = None, scheduler: str | None = None,
            progress: bool | None = None, label: str = "batch"
            ) -> tuple[np.ndarray, np.ndarray, int]:
    """Run packed inputs on threads (default) or on a Dask cluster (``scheduler``).

    Returns
    -------
    out, status, workers_used
        Bit-identical whatever the backend, worker count or chunk size.
    """
    source = generate_source()
    if scheduler:
        return run_on_dask(scheduler, source, x0, prm, opt, chunk_size=chunk_size,
                           progress=progress, label=label)
    return run_on_threads(source, x0, prm, opt, workers=workers, chunk_size=chunk_size,
                          progress=progress, label=label)

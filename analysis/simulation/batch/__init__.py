"""The compiled batch simulator: N closed loops in one call, events, per-trajectory status.

Modules, in import order (each imports only those before it):

* :mod:`~analysis.simulation.batch.layout` -- names, array layouts of the C interface, errors;
* :mod:`~analysis.simulation.batch.vector` -- CasADi functions -> C over several lanes
  (trajectories per SIMD register);
* :mod:`~analysis.simulation.batch.codegen` -- CasADi functions -> C, plus ``driver.c``
  (the integrator loop, package data);
* :mod:`~analysis.simulation.batch.build` -- compile and cache the library, run one chunk;
* :mod:`~analysis.simulation.batch.sampled` -- sampled runs: time series on a grid and
  switch logs (:class:`SampledOutput`);
* :mod:`~analysis.simulation.batch.backends` -- thread pool and Dask backends;
* :mod:`~analysis.simulation.batch.run` -- inputs, :class:`BatchResult`,
  :func:`simulate_batch` (what is simulated: see that module);
* :mod:`~analysis.simulation.batch.catch_loop` -- starts in the catch coordinates under
  the catch LQR (:func:`simulate_catch_loop`, the region-of-attraction entry point);
* :mod:`~analysis.simulation.batch.reference` -- checks against ``solve_ivp`` on CasADi
  (:func:`reference_run`; :func:`reference_hybrid`, the reference of the sampled hybrid run).

This package re-exports their public API.
"""

from analysis.simulation.batch.backends import (
    DistributedError,
    check_address,
    default_workers,
    execute,
    run_on_dask,
    run_on_threads,
)
from analysis.simulation.batch.build import (
    CFLAGS,
    build_library,
    cache_dir,
    compile_flags,
    load_library,
    run_chunk,
    run_chunk_sampled,
    source_hash,
)
from analysis.simulation.batch.catch_loop import (
    DIVERGE_FACTOR,
    CatchLoopResult,
    simulate_catch_loop,
)
from analysis.simulation.batch.codegen import casadi_functions, generate_source
from analysis.simulation.batch.layout import (
    CONTROLLERS,
    METHODS,
    NOUT,
    NX,
    OUT_FIELDS,
    STATE_NAMES,
    STATUS_NAMES,
    SWING_LAWS,
    SWITCH_KINDS,
    BatchError,
)
from analysis.simulation.batch.reference import (
    ReferenceHybrid,
    ReferenceRun,
    casadi_rhs,
    catch_value,
    compiled_rhs,
    compiled_rhs_callable,
    compiled_rhs_lanes,
    reference_hybrid,
    reference_run,
    rhs_cost,
    rhs_cost_lanes,
    rhs_cost_states,
)
from analysis.simulation.batch.run import (
    BatchResult,
    Bounds,
    CatchSpec,
    pack_inputs,
    seeded_starts,
    simulate_batch,
)
from analysis.simulation.batch.sampled import SampledOutput, check_t_eval
from analysis.simulation.batch.vector import LANES

__all__ = [
    "CFLAGS", "CONTROLLERS", "DIVERGE_FACTOR", "LANES", "METHODS", "NOUT", "NX", "OUT_FIELDS",
    "STATE_NAMES", "STATUS_NAMES", "SWING_LAWS", "SWITCH_KINDS", "BatchError", "BatchResult",
    "Bounds", "CatchLoopResult", "CatchSpec", "DistributedError", "ReferenceHybrid",
    "ReferenceRun", "SampledOutput", "build_library", "cache_dir", "casadi_functions",
    "casadi_rhs", "catch_value", "check_address", "check_t_eval",
    "compile_flags", "compiled_rhs", "compiled_rhs_callable", "compiled_rhs_lanes",
    "default_workers", "execute",
    "generate_source", "load_library", "pack_inputs", "reference_hybrid", "reference_run",
    "rhs_cost", "rhs_cost_lanes", "rhs_cost_states", "run_chunk", "run_chunk_sampled",
    "run_on_dask", "run_on_threads",
    "seeded_starts", "simulate_batch", "simulate_catch_loop", "source_hash",
]

"""The catch loop from starts in the catch coordinates ``z``: the region-of-attraction entry point.

:func:`simulate_catch_loop` integrates many starts ``z = (p, e_psi, theta, v, psid,
thetad)`` (:data:`analysis.config.names.CONTROLLABLE_COORDS`) of the derived plant under
the catch LQR (controller ``"lqr"`` of :func:`~analysis.simulation.batch.run.simulate_batch`)
with ``psi_ref = 0`` and zero sideways offset: ``z`` maps to the minimal state
``x = (p, 0, e_psi, theta, v, psid, thetad)``.  It returns, per start, ``V(0)``, ``V(T)``
(``V = z' P z``, ``z`` = :func:`analysis.control.lqr.physical_state` at ``psi_ref = 0``, the
expression compiled into the library), the status, the RHS evaluations and the final ``z``.

A start is ``diverged`` when it crosses the divergence bounds (:class:`Bounds`) or when
``V`` exceeds ``diverge_factor * V(0)`` (the trajectory ends there; ``diverge_factor``
``<= 0`` or ``inf`` disables that bound).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from analysis.simulation.batch.backends import execute
from analysis.simulation.batch.build import load_library, ptr
from analysis.simulation.batch.layout import NX, OUT_FIELDS, PRM_INDEX, STATUS_NAMES, BatchError
from analysis.simulation.batch.run import CatchSpec, pack_inputs

DIVERGE_FACTOR = 1e3
"""Default ``diverge_factor`` of :func:`simulate_catch_loop`: ``V > 1000 V(0)`` is diverged."""
Z_TO_X = (0, 2, 3, 4, 5, 6)
"""Index in the minimal state of each ``z`` coordinate (``y = 0``, ``psi = e_psi``)."""


@dataclass
class CatchLoopResult:
    """Per-start outcome of :func:`simulate_catch_loop` (arrays of length N).

    Attributes
    ----------
    V0, VT : array
        ``V`` at the start and at the end of each trajectory.
    status : array of int
        Codes into :data:`STATUS_NAMES` (``horizon``: ran to ``t_final``;
        ``diverged``; ``max_steps``; ``step_too_small``).
    nfev : array of int
        RHS evaluations per start.
    ZT : array (6, N)
        Final ``z`` (angles as integrated, not wrapped).
    t_end : array
        End time of each trajectory [s].
    wall_time : float
        Seconds of the integration (code generation and build excluded).
    """

    V0: np.ndarray
    VT: np.ndarray
    status: np.ndarray
    nfev: np.ndarray
    ZT: np.ndarray
    t_end: np.ndarray
    wall_time: float = 0.0

    @property
    def diverged(self) -> np.ndarray:
        """Ended by a divergence bound (``V`` bound or the state bounds)."""
        return self.status == STATUS_NAMES.index("diverged")

    def status_names(self) -> list[str]:
        """Status name of each start."""
        return [STATUS_NAMES[i] for i in self.status]


def catch_values(X0: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``V(x; 0)`` at the minimal states ``X0`` (N, 7) by the compiled catch value (the
    expression of ``V_ref_start``)."""
    lib = load_library()
    Pf = np.ascontiguousarray(np.asarray(P, float).ravel(order="F"))  # CasADi: column-major
    X0 = np.ascontiguousarray(X0, dtype=np.float64)
    return np.array([lib.wmr_catch_value(ptr(x), 0.0, ptr(Pf)) for x in X0])


def _params_vector(params) -> np.ndarray:
    p = np.asarray(params.as_tuple() if hasattr(params, "as_tuple") else params, float)
    if p.shape != (5,) or not np.all(np.isfinite(p)) or np.any(p <= 0):
        raise BatchError(f"params: must be ReducedParams or 5 positive numbers (M, m, J, l, g), "
                         f"got {params!r}")
    return p


def simulate_catch_loop(Z0, K, P, params, t_final: float, *, rtol: float = 1e-6,
                        atol: float = 1e-9, method: str = "RK45",
                        diverge_factor: float = DIVERGE_FACTOR, bounds=None,
                        max_steps: int = 1_000_000, workers: int | None = None
                        ) -> CatchLoopResult:
    """Simulate the starts ``Z0`` (6 x N, catch coordinates) under the catch LQR.

    Parameters
    ----------
    Z0 : array (6, N)
        Starts ``z = (p, e_psi, theta, v, psid, thetad)``.
    K : array (2, 6)
        LQR gain on ``z``.
    P : array (6, 6)
        Symmetric positive semi-definite matrix of ``V = z' P z`` (e.g. a subsystem's
        ``P`` embedded in 6-D).
    params : ReducedParams or array (5,)
        ``(M, m, J, l, g)``.
    t_final : float
        Horizon [s].
    rtol, atol : float
        Tolerances (SciPy's meaning).
    method : {"RK45", "DOP853"}
    diverge_factor : float
        ``V > diverge_factor * V(0)`` ends a start as ``diverged`` (``<= 0`` or inf: off).
    bounds : Bounds, optional
        State divergence bounds (default :class:`~analysis.simulation.batch.run.Bounds`).
    max_steps : int
        Step budget per start.
    workers : int, optional
        Threads (default: all cores).

    Returns
    -------
    CatchLoopResult

    Raises
    ------
    BatchError
        Invalid input (names the field).
    """
    Z0 = np.asarray(Z0, float)
    if Z0.ndim != 2 or Z0.shape[0] != 6 or Z0.shape[1] == 0:
        raise BatchError(f"Z0: must have shape (6, N), N >= 1, got {Z0.shape}")
    if not np.all(np.isfinite(Z0)):
        raise BatchError("Z0: all entries must be finite")
    Pm = np.asarray(P, float)
    if Pm.shape != (6, 6) or not np.all(np.isfinite(Pm)):
        raise BatchError(f"P: must be a finite 6x6 matrix, got shape {Pm.shape}")
    Pm = 0.5 * (Pm + Pm.T)
    if np.min(np.linalg.eigvalsh(Pm)) < -1e-12 * max(1.0, np.abs(Pm).max()):
        raise BatchError("P: must be positive semi-definite")
    if not (isinstance(diverge_factor, (int, float)) and not math.isnan(diverge_factor)):
        raise BatchError(f"diverge_factor: must be a number, got {diverge_factor!r}")
    n = Z0.shape[1]
    X0 = np.zeros((n, NX))
    X0[:, list(Z_TO_X)] = Z0.T
    pv = _params_vector(params)
    cs = CatchSpec(K=K, P=np.eye(6), rho_in=1.0, rho_out=2.0, catch_level=0.0)
    V0 = catch_values(X0, Pm)
    vb = diverge_factor * V0 if math.isfinite(diverge_factor) and diverge_factor > 0 else None
    x0, prm, opt = pack_inputs(X0, pv, np.zeros(5), controller="lqr", catch=cs, psi_ref=0.0,
                               t_final=t_final, method=method, rtol=rtol, atol=atol,
                               bounds=bounds, max_steps=max_steps, v_bound=vb)
    i = PRM_INDEX["P"]
    prm[:, i:i + 36] = Pm.ravel(order="F")  # CasADi is column-major
    load_library()  # code generation and build outside the timed part
    t0 = time.perf_counter()
    out, status, _ = execute(x0, prm, opt, workers=workers, progress=False,
                             label="catch loop")
    col = {f: j for j, f in enumerate(OUT_FIELDS)}
    ix = col["x"]
    return CatchLoopResult(
        V0=out[:, col["V_ref_start"]], VT=out[:, col["V_ref_end"]], status=status.astype(int),
        nfev=out[:, col["nfev"]].astype(np.int64),
        ZT=out[:, ix:ix + NX][:, list(Z_TO_X)].T.copy(), t_end=out[:, col["t_end"]],
        wall_time=time.perf_counter() - t0)

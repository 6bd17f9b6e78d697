"""Run N closed loops at once on the compiled batch simulator: inputs, results, the call.

.. rubric:: What is simulated

Each trajectory is the derived plant (:func:`models.dynamics.functions`
``f_min``, minimal state ``x = (x, y, psi, theta, v, psid, thetad)``) closed
by one of the :data:`CONTROLLERS`:

``printed`` / ``corrected``
    The swing-up laws of :func:`analysis.control.laws.law_function` alone.
``hybrid``
    Swing-up law (``swing_law``) until the heading-free catch value ``V_c``
    falls to the switch level ``rho_in``; then the catch LQR of
    :mod:`analysis.control.lqr` (``u = -K z(x; psi_ref)`` with ``psi_ref`` frozen at
    the heading of the switch) until ``V(x; psi_ref)`` exceeds ``rho_out``
    (hysteresis ``rho_in < rho_out``), back to swing-up -- released inside the catch
    region (``V_c <= rho_in``), caught again at once, with the new heading --, at most
    ``max_switches`` switches (more: ``chattering``).  A start with ``V_c(x0) <= rho_in``
    is caught at ``t = 0`` unless ``start_swing``.
``lqr``
    The catch LQR alone, ``psi_ref`` given per trajectory (default: the
    initial heading).

``V(x; psi_ref) = z' P z`` with ``z`` = :func:`analysis.control.lqr.physical_state`
and ``P`` the Riccati matrix of the catch LQR (block diagonal in the forward
and heading subsystems); ``V_c(x) = V(x; psi)`` (heading error zero, position
measured along the current heading).  The *catch set* is
``C = {V_c <= catch_level}``: upright, at rest and on the heading line
through the origin close to it, any heading.  A trajectory is **caught** when
it enters ``C`` and stays there for ``dwell`` seconds (it ends there); the
time to catch is the entry time.  It is a **success** (:attr:`BatchResult.success`)
when it is caught *at the origin*: the distance to the origin at the end is
at most ``origin_tol`` -- the sideways offset ``w`` is uncontrollable for the
linearised catch (:mod:`analysis.control.linearize`), so a catch off the heading line
stays off the origin.

Events (located on the integrator's continuous extension by the Illinois
method to ``4 eps``, as :func:`scipy.integrate.solve_ivp` does with brentq):
divergence (``|x|, |y| > position_bound``, ``|v| > speed_bound``,
``|psid|, |thetad| > rate_bound`` and, when :class:`Bounds` makes them finite,
``|F| > force_bound``, ``|tau| > torque_bound``), heading singularity (``x^2 + y^2 <
singular_radius^2`` while a swing-up law acts: ``atan2(y, x)`` in (31)),
swing-up <-> LQR switches, catch entry/exit and the catch confirmation.
Per-trajectory status: :data:`STATUS_NAMES`.

Output: end states and metrics per trajectory (:class:`BatchResult`); with ``t_eval``, also
the states, modes and ``psi_ref`` on that grid from the integrator's continuous extension
and the switch logs (:mod:`analysis.simulation.batch.sampled`; the same steps).  This is the
one simulation path of the hybrid controller: the sweeps and basins run it unsampled,
:func:`analysis.simulation.hybrid.simulate_hybrid` sampled on one trajectory.

.. rubric:: Integrators

``RK45`` (Dormand-Prince 5(4), 4th-order continuous extension) and ``DOP853``
(Dormand-Prince 8(5,3), 7th-order continuous extension, 3 extra stages per
located event), with the step-size control of :mod:`scipy.integrate`
(same error norms, safety 0.9, factors in [0.2, 10], same initial step
selection); the Butcher tables are SciPy's (:mod:`analysis.simulation.batch.codegen`).
``step_beta > 0`` selects the PI step-size controller of Hairer's DOPRI5 instead
(fewer rejected steps; measured in ``make bench``).

.. rubric:: Why compiled

The *whole* loop (stages, error control, events, metrics) runs in C
(``driver.c`` + CasADi-generated straight-line C of the derivation,
:mod:`analysis.simulation.batch.codegen`, compiled by
:mod:`analysis.simulation.batch.build`); Python only slices the batch into chunks
(:mod:`analysis.simulation.batch.backends`).  Inside a chunk,
up to :data:`~analysis.simulation.batch.vector.LANES` trajectories advance per step (a
hybrid batch keeps 8 x ``LANES`` in flight and steps those in one mode, swing-up or catch,
together where enough are): each
keeps its own step size, error control and events (a finished one is replaced by the
next start at once), and their Runge-Kutta
stages are evaluated together by the lane version of the closed loop
(:mod:`analysis.simulation.batch.vector`: one vector instruction per operation for all
lanes, glibc's ``libmvec`` for ``sin``/``cos``/``atan2`` where available).  A lane is
computed independently of its neighbours, so the result of a trajectory does not depend
on the chunking; measured on the benchmark workloads (``benchmarks/``) this is 2-2.6x
faster than one trajectory at a time.  The catch values of the events at the end of each
step and the step-size factors (``pow``) are computed over the lanes too; the scalar
CasADi code serves the rest (start, continuous extension, located events).  The lane
functions differ from the scalar code by ``libmvec``'s rounding (a few ulp per
``sin``/``cos``/``atan2``/``pow``).
numba was not used: it would add numba + llvmlite (a large dependency) and a second,
hand-maintained translation of the expression graph, for no expected gain over gcc on
the same straight-line code.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields

import numpy as np

from analysis.simulation.batch.backends import execute
from analysis.simulation.batch.build import load_library
from analysis.simulation.batch.codegen import generate_source
from analysis.simulation.batch.layout import (
    CONTROLLERS,
    METHODS,
    NOPT,
    NPAR,
    NX,
    OPT_FIELDS,
    OUT_FIELDS,
    PRM_INDEX,
    STATE_NAMES,
    STATUS_NAMES,
    SWING_LAWS,
    BatchError,
)
from analysis.simulation.batch.sampled import SampledOutput, check_t_eval, run_sampled


@dataclass(frozen=True)
class CatchSpec:
    """Catch set and hybrid switching levels (interface shared with the catch phase).

    Attributes
    ----------
    K : array (2, 6)
        LQR gain on ``z`` (:data:`analysis.control.linearize.CONTROLLABLE_COORDS`), ``u = -K z``.
    P : array (6, 6)
        Riccati matrix; ``V = z' P z``.
    rho_in, rho_out : float
        Switch levels of the hybrid controller (``0 < rho_in < rho_out``).
    catch_level : float
        ``V_c`` level of the catch set (``<= 0`` disables the catch events).
    origin_tol : float
        A caught trajectory is a success if it ends within this distance of the
        origin [m].
    dwell : float
        Time the state must stay in the catch set to count as caught [s].
    max_switches : int
        Switch budget of the hybrid controller (more: status ``chattering``).
    """

    K: np.ndarray
    P: np.ndarray
    rho_in: float
    rho_out: float
    catch_level: float
    origin_tol: float = 0.1
    dwell: float = 2.0
    max_switches: int = 20

    def __post_init__(self) -> None:
        K = np.asarray(self.K, float)
        P = np.asarray(self.P, float)
        if K.shape != (2, 6) or not np.all(np.isfinite(K)):
            raise BatchError(f"catch.K: must be a finite 2x6 gain, got shape {K.shape}")
        if P.shape != (6, 6) or not np.all(np.isfinite(P)):
            raise BatchError(f"catch.P: must be a finite 6x6 matrix, got shape {P.shape}")
        if np.min(np.linalg.eigvalsh(0.5 * (P + P.T))) <= 0:
            raise BatchError("catch.P: must be symmetric positive definite")
        for name in ("rho_in", "rho_out", "origin_tol", "dwell"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise BatchError(f"catch.{name}: must be finite and > 0 (allowed range (0, inf)),"
                                 f" got {v!r}")
        if not self.rho_in < self.rho_out:
            raise BatchError(f"catch.rho_out: must exceed rho_in = {self.rho_in!r} "
                             f"(hysteresis), got {self.rho_out!r}")
        if not math.isfinite(self.catch_level):
            raise BatchError(f"catch.catch_level: must be finite, got {self.catch_level!r}")
        if int(self.max_switches) != self.max_switches or self.max_switches < 1:
            raise BatchError(f"catch.max_switches: must be an integer >= 1, got "
                             f"{self.max_switches!r}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "P", 0.5 * (P + P.T))


@dataclass(frozen=True)
class Bounds:
    """Event bounds (SI): heading singularity radius and divergence bounds.

    ``force_bound`` [N], ``torque_bound`` [N m] bound ``|F|``, ``|tau|`` of the acting
    controller (the ``[simulate]`` bounds of :func:`analysis.simulation.hybrid.simulate_hybrid`);
    the default ``inf`` means none (the inputs are then not evaluated for the event).
    """

    singular_radius: float = 0.01
    position_bound: float = 1000.0
    speed_bound: float = 100.0
    rate_bound: float = 100.0
    force_bound: float = math.inf
    torque_bound: float = math.inf

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            may_be_inf = f.name in ("force_bound", "torque_bound")
            ok = isinstance(v, (int, float)) and v > 0 and (math.isfinite(v) or
                                                            (may_be_inf and v == math.inf))
            if not ok:
                what = "> 0 or inf (allowed range (0, inf])" if may_be_inf else \
                    "finite and > 0 (allowed range (0, inf))"
                raise BatchError(f"bounds.{f.name}: must be {what}, got {v!r}")


@dataclass
class BatchResult:
    """Per-trajectory outcome of :func:`simulate_batch` (arrays of length N).

    Attributes
    ----------
    status : array of int
        Codes into :data:`STATUS_NAMES`.
    t_end : array
        Time of the end of each trajectory [s].
    x_final : array (N, 7)
        Final minimal state.
    t_catch : array
        Entry time into the catch set of a confirmed catch (NaN if not caught) [s].
    t_switch : array
        Time of the first swing-up -> LQR switch (NaN if none) [s].
    n_switches : array of int
    peak_wheel_torque : array (N, 2)
        max |tau_l|, max |tau_r| over accepted steps and events [N m].
    peak_input : array (N, 2)
        max |F| [N], max |tau| [N m].
    peak_displacement : array
        max distance from the start position [m].
    peak_radius : array
        max distance from the origin [m].
    final_sideways : array
        ``-x sin psi + y cos psi`` at the end (offset of the origin from the heading line) [m].
    final_radius : array
        Distance from the origin at the end [m].
    V_end : array
        Heading-free catch value ``V_c`` at the end.
    nfev, n_steps, n_rejected : array of int
        RHS evaluations, accepted and rejected steps.
    mode_end : array of int
        0 swing-up, 1 LQR at the end.
    V_ref_start, V_ref_end : array or None
        ``V(x; psi_ref)`` at the start and the end, ``psi_ref`` that of the LQR then
        (the initial heading or the given ``psi_ref`` before any switch); ``None`` in a
        result rebuilt from saved arrays without them.
    sampled : SampledOutput or None
        Time series and switch logs of a sampled run (``t_eval`` given), else ``None``.
    wall_time : float
        Seconds for the integration of the whole batch (code generation and build excluded).
    workers : int
    controller, method : str
    """

    status: np.ndarray
    t_end: np.ndarray
    x_final: np.ndarray
    t_catch: np.ndarray
    t_switch: np.ndarray
    n_switches: np.ndarray
    peak_wheel_torque: np.ndarray
    peak_input: np.ndarray
    peak_displacement: np.ndarray
    peak_radius: np.ndarray
    final_sideways: np.ndarray
    final_radius: np.ndarray
    V_end: np.ndarray
    nfev: np.ndarray
    n_steps: np.ndarray
    n_rejected: np.ndarray
    mode_end: np.ndarray
    wall_time: float = 0.0
    workers: int = 1
    controller: str = ""
    method: str = ""
    raw: np.ndarray = field(default=None, repr=False)
    V_ref_start: np.ndarray | None = field(default=None, repr=False)
    V_ref_end: np.ndarray | None = field(default=None, repr=False)
    sampled: SampledOutput | None = field(default=None, repr=False)

    origin_tol: float = math.nan

    @property
    def caught(self) -> np.ndarray:
        """Confirmed in the catch set (anywhere)."""
        return self.status == STATUS_NAMES.index("caught")

    @property
    def success(self) -> np.ndarray:
        """Caught upright at the origin: caught and ``final_radius <= origin_tol``."""
        return self.caught & (self.final_radius <= self.origin_tol)

    def status_counts(self) -> dict[str, int]:
        """``{status name: number of trajectories}``."""
        return {name: int(np.sum(self.status == i)) for i, name in enumerate(STATUS_NAMES)}

    def status_names(self) -> list[str]:
        """Status name of each trajectory."""
        return [STATUS_NAMES[i] for i in self.status]

    @classmethod
    def from_raw(cls, out: np.ndarray, status: np.ndarray) -> BatchResult:
        """The result of raw C outputs ``out`` (N, NOUT) and status codes ``status`` (N,)."""
        col = {n: i for i, n in enumerate(OUT_FIELDS)}
        ix = col["x"]
        return cls(
            status=status.astype(int), t_end=out[:, col["t_end"]], x_final=out[:, ix:ix + NX],
            t_catch=out[:, col["t_catch"]], t_switch=out[:, col["t_switch"]],
            n_switches=out[:, col["n_switches"]].astype(int),
            peak_wheel_torque=out[:, [col["peak_tau_l"], col["peak_tau_r"]]],
            peak_input=out[:, [col["peak_F"], col["peak_tau"]]],
            peak_displacement=out[:, col["peak_displacement"]],
            peak_radius=out[:, col["peak_radius"]], final_sideways=out[:, col["final_sideways"]],
            final_radius=out[:, col["final_radius"]], V_end=out[:, col["V_end"]],
            nfev=out[:, col["nfev"]].astype(np.int64),
            n_steps=out[:, col["n_steps"]].astype(np.int64),
            n_rejected=out[:, col["n_rejected"]].astype(np.int64),
            mode_end=out[:, col["mode_end"]].astype(int),
            V_ref_start=out[:, col["V_ref_start"]], V_ref_end=out[:, col["V_ref_end"]], raw=out)


def _broadcast(name: str, a, n: int, width: int) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        if arr.shape[0] != width:
            raise BatchError(f"{name}: must have {width} entries per trajectory, got {arr.shape}")
        arr = np.broadcast_to(arr, (n, width))
    elif arr.shape != (n, width):
        raise BatchError(f"{name}: must have shape ({width},) or ({n}, {width}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise BatchError(f"{name}: all entries must be finite")
    return arr


def _scalar_or_vector(name: str, a, n: int, default: float) -> np.ndarray:
    if a is None:
        return np.full(n, default)
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise BatchError(f"{name}: must be a scalar or have shape ({n},), got {arr.shape}")
    return arr


def pack_inputs(x0, params, gains, *, controller: str = "corrected", swing_law: str = "corrected",
                catch: CatchSpec | None = None, rho_in=None, rho_out=None, psi_ref=None,
                e_ref: float = 0.0, wheels: tuple[float, float] = (0.2, 0.05),
                t_final: float = 20.0, method: str = "RK45", rtol: float = 1e-6, atol: float = 1e-9,
                bounds: Bounds | None = None, max_steps: int = 1_000_000,
                first_step: float = 0.0, step_beta: float = 0.0, v_bound=None,
                start_swing: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate and pack the inputs of :func:`simulate_batch` into C arrays.

    Returns
    -------
    x0 : array (N, 7), prm : array (N, NPAR), opt : array (NOPT,)
    """
    if controller not in CONTROLLERS:
        raise BatchError(f"controller: unknown controller {controller!r}; allowed "
                         f"{list(CONTROLLERS)}")
    if swing_law not in SWING_LAWS:
        raise BatchError(f"swing_law: unknown law {swing_law!r}; allowed {list(SWING_LAWS)}")
    if method not in METHODS:
        raise BatchError(f"method: unknown integrator {method!r}; allowed {list(METHODS)}")
    for name, v, lo, hi in (("rtol", rtol, 1e-14, 1.0), ("atol", atol, 1e-300, 1.0)):
        if not (isinstance(v, (int, float)) and lo <= v < hi):
            raise BatchError(f"{name}: must be in [{lo:g}, {hi:g}), got {v!r}")
    if not (isinstance(t_final, (int, float)) and math.isfinite(t_final) and t_final > 0):
        raise BatchError(f"t_final: must be finite and > 0 s, got {t_final!r}")
    if int(max_steps) != max_steps or max_steps < 1:
        raise BatchError(f"max_steps: must be an integer >= 1, got {max_steps!r}")
    if not (isinstance(step_beta, (int, float)) and 0.0 <= step_beta <= 0.2):
        raise BatchError(f"step_beta: must be in [0, 0.2] (0: SciPy's controller), got "
                         f"{step_beta!r}")
    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    if x0.ndim != 2 or x0.shape[1] != NX:
        raise BatchError(f"x0: must have shape (N, 7) (minimal states {STATE_NAMES}), got "
                         f"{np.shape(x0)}")
    if not np.all(np.isfinite(x0)):
        raise BatchError("x0: all entries must be finite")
    n = x0.shape[0]
    if n == 0:
        raise BatchError("x0: must hold at least one initial state")
    p = _broadcast("params", params, n, 5)
    if np.any(p <= 0):
        raise BatchError("params: (M, m, J, l, g) must all be > 0")
    k = _broadcast("gains", gains, n, 5)
    if np.any(k < 0):
        raise BatchError("gains: (k_E, k_p, k_v, k_psi, k_psidot) must all be >= 0")
    if controller in ("hybrid", "lqr") and catch is None:
        raise BatchError(f"catch: controller {controller!r} needs a CatchSpec (LQR gain and P)")
    bounds = bounds or Bounds()
    prm = np.zeros((n, NPAR))
    I = PRM_INDEX  # noqa: E741
    prm[:, I["p"]:I["p"] + 5] = p
    prm[:, I["k"]:I["k"] + 5] = k
    prm[:, I["e_ref"]] = float(e_ref)
    prm[:, I["psi_ref"]] = _scalar_or_vector("psi_ref", psi_ref, n, math.nan)
    if catch is not None:
        r_in = _scalar_or_vector("rho_in", rho_in, n, catch.rho_in)
        r_out = _scalar_or_vector("rho_out", rho_out, n, catch.rho_out)
        if np.any(~np.isfinite(r_in)) or np.any(r_in <= 0):
            raise BatchError("rho_in: switch levels must be finite and > 0")
        if np.any(~(r_out > r_in)):
            raise BatchError("rho_out: must exceed rho_in for every trajectory (hysteresis)")
        prm[:, I["rho_in"]] = r_in
        prm[:, I["rho_out"]] = r_out
        prm[:, I["K"]:I["K"] + 12] = catch.K.ravel(order="F")  # CasADi is column-major
        prm[:, I["P"]:I["P"] + 36] = catch.P.ravel(order="F")
    else:
        prm[:, I["P"]:I["P"] + 36] = np.eye(6).ravel()
        prm[:, I["rho_in"]] = 1.0
        prm[:, I["rho_out"]] = 2.0
    d, R = wheels
    if not (d > 0 and R > 0 and math.isfinite(d) and math.isfinite(R)):
        raise BatchError(f"wheels: half track d and radius R must be finite and > 0, got "
                         f"{wheels!r}")
    prm[:, I["wheel_d"]] = d
    prm[:, I["wheel_R"]] = R
    vb = _scalar_or_vector("v_bound", v_bound, n, 0.0)
    if np.any(np.isnan(vb)):
        raise BatchError("v_bound: must not be NaN (<= 0 or inf: no bound)")
    prm[:, I["v_bound"]] = np.where(np.isfinite(vb), vb, 0.0)
    opt = np.zeros(NOPT)
    o = {n_: i for i, n_ in enumerate(OPT_FIELDS)}
    opt[o["t_final"]] = t_final
    opt[o["rtol"]] = rtol
    opt[o["atol"]] = atol
    opt[o["method"]] = METHODS.index(method)
    law = swing_law if controller == "hybrid" else controller
    opt[o["swing"]] = SWING_LAWS.index(law) if law in SWING_LAWS else 1
    opt[o["hybrid"]] = 1.0 if controller == "hybrid" else 0.0
    opt[o["lqr_only"]] = 1.0 if controller == "lqr" else 0.0
    for f in fields(bounds):
        opt[o[f.name]] = getattr(bounds, f.name)
    if catch is not None and catch.catch_level > 0:
        opt[o["catch_level"]] = catch.catch_level
        opt[o["dwell"]] = catch.dwell
        opt[o["max_switches"]] = catch.max_switches
    else:
        opt[o["catch_level"]] = 0.0
        opt[o["dwell"]] = 1.0
        opt[o["max_switches"]] = catch.max_switches if catch is not None else 1
    opt[o["max_steps"]] = max_steps
    opt[o["first_step"]] = first_step
    opt[o["step_beta"]] = step_beta
    opt[o["start_swing"]] = 1.0 if start_swing else 0.0
    opt[o["n_eval"]] = 0.0
    return np.ascontiguousarray(x0), prm, opt


def simulate_batch(x0, params, gains, *, controller: str = "corrected",
                   swing_law: str = "corrected", catch: CatchSpec | None = None,
                   rho_in=None, rho_out=None, psi_ref=None, e_ref: float = 0.0,
                   wheels: tuple[float, float] = (0.2, 0.05), t_final: float = 20.0,
                   method: str = "RK45", rtol: float = 1e-6, atol: float = 1e-9,
                   bounds: Bounds | None = None, max_steps: int = 1_000_000,
                   first_step: float = 0.0, step_beta: float = 0.0, v_bound=None,
                   start_swing: bool = False, t_eval=None, workers: int | None = None,
                   chunk_size: int | None = None, scheduler: str | None = None,
                   progress: bool | None = None, label: str = "batch") -> BatchResult:
    """Simulate N closed loops at once with the compiled integrator.

    Parameters
    ----------
    x0 : array (N, 7)
        Initial minimal states ``(x, y, psi, theta, v, psid, thetad)``.
    params : array (5,) or (N, 5)
        ``(M, m, J, l, g)``.
    gains : array (5,) or (N, 5)
        ``(k_E, k_p, k_v, k_psi, k_psidot)`` of the swing-up law.
    controller : {"printed", "corrected", "hybrid", "lqr"}
    swing_law : {"printed", "corrected"}
        Swing-up law of the hybrid controller.
    catch : CatchSpec, optional
        Catch set, LQR gain and switch levels; required for ``hybrid``/``lqr``;
        without it there are no catch events.
    rho_in, rho_out : float or array (N,), optional
        Per-trajectory switch levels (default: ``catch.rho_in``/``rho_out``).
    psi_ref : float or array (N,), optional
        Heading reference of the ``lqr`` controller (default: the initial heading).
    e_ref : float
        Energy reference of the swing-up law (0: the paper).
    wheels : (d, R)
        Half track and wheel radius for the wheel torques [m].
    t_final : float
        Horizon [s].
    method : {"RK45", "DOP853"}
    rtol, atol : float
        Tolerances (SciPy's meaning).
    bounds : Bounds, optional
    max_steps : int
        Budget of (accepted + rejected) steps per trajectory.
    first_step : float
        Initial step (0: SciPy's automatic choice).
    step_beta : float
        Step-size controller: 0 (default) SciPy's, the same steps as ``solve_ivp``;
        ``> 0`` the PI controller of Hairer's DOPRI5 (factor
        ``0.9 err^-(1/(q+1) - 0.75 beta) err_prev^beta``; Hairer's default 0.04).
    v_bound : float or array (N,), optional
        Under the LQR, a catch value ``V(x; psi_ref)`` above ``v_bound`` ends the
        trajectory as ``diverged`` (default: no such bound).
    start_swing : bool
        ``hybrid``: start in swing-up even when ``V_c(x0) <= rho_in`` (the switch is armed
        once ``V_c`` has risen above ``rho_in``); default: such a start is caught at ``t = 0``.
    t_eval : array (M,), optional
        A sampled run (:mod:`analysis.simulation.batch.sampled`): the grid (sorted, in
        ``[0, t_final]``), shared by the batch; the result's :attr:`BatchResult.sampled`
        holds the states, modes, ``psi_ref`` at the grid and the switch logs.  Runs in the
        calling thread (``workers``, ``chunk_size``, ``scheduler`` do not apply).  Default:
        not sampled.
    workers : int, optional
        Threads (default: all cores).
    chunk_size : int, optional
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a ``dask.distributed`` scheduler (needs the
        ``distributed`` extra); default: local threads.
    progress : bool, optional
        Progress bar on stderr (default: only when the run takes > 2 s).

    Returns
    -------
    BatchResult

    Raises
    ------
    BatchError
        Invalid input (the message names the field and the allowed range).
    """
    X0, prm, opt = pack_inputs(x0, params, gains, controller=controller, swing_law=swing_law,
                               catch=catch, rho_in=rho_in, rho_out=rho_out,
                               psi_ref=psi_ref, e_ref=e_ref,
                               wheels=wheels, t_final=t_final, method=method, rtol=rtol,
                               atol=atol, bounds=bounds, max_steps=max_steps,
                               first_step=first_step, step_beta=step_beta, v_bound=v_bound,
                               start_swing=start_swing)
    if t_eval is not None:
        check_t_eval(t_eval, t_final)
        load_library()
        t0 = time.perf_counter()
        out, status, smp = run_sampled(generate_source(), X0, prm, opt, t_eval)
        res = BatchResult.from_raw(out, status)
        res.wall_time = time.perf_counter() - t0
        res.sampled = smp
        res.controller, res.method = controller, method
        res.origin_tol = catch.origin_tol if catch is not None else math.nan
        return res
    if scheduler:
        generate_source()
    else:
        load_library()  # code generation and build outside the timed part
    t0 = time.perf_counter()
    out, status, nw = execute(X0, prm, opt, workers=workers, chunk_size=chunk_size,
                              scheduler=scheduler, progress=progress, label=label)
    res = BatchResult.from_raw(out, status)
    res.wall_time = time.perf_counter() - t0
    res.workers = nw
    res.controller = controller
    res.method = method
    res.origin_tol = catch.origin_tol if catch is not None else math.nan
    return res


def seeded_starts(n: int, seed: int, *, xy: float = 30.0, ang: float = math.pi,
                  rate: float = 1.0) -> np.ndarray:
    """The benchmark's random starts: x, y in [-xy, xy]; psi, theta in [-ang, ang];
    v, psid, thetad in [-rate, rate] (shape (n, 7), seeded)."""
    rng = np.random.default_rng(seed)
    X = np.empty((n, NX))
    X[:, 0:2] = rng.uniform(-xy, xy, (n, 2))
    X[:, 2:4] = rng.uniform(-ang, ang, (n, 2))
    X[:, 4:7] = rng.uniform(-rate, rate, (n, 3))
    return X

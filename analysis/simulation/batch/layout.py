"""The interface between Python and the compiled batch loop: names, array layouts, errors.

The C driver (``driver.c``) reads one parameter row per trajectory
(:data:`PRM_LAYOUT`), one option vector per batch (:data:`OPT_FIELDS`) and
writes one output row per trajectory (:data:`OUT_FIELDS`) and a status code
(:data:`STATUS_NAMES`); a sampled run (``opt[n_eval] > 0``) also writes one row per
grid point (:data:`SAMPLE_LAYOUT`) and one per switch (:data:`SWITCH_LAYOUT`, kinds
:data:`SWITCH_KINDS`).  :mod:`analysis.simulation.batch.codegen` turns these
layouts into ``#define`` s of the generated source; :mod:`analysis.simulation.batch.run`
packs and unpacks the arrays with the same tables, so the two cannot disagree.
"""

from __future__ import annotations

from analysis.config.names import (
    BATCH_CONTROLLERS,
    INTEGRATION_METHODS,
    LAW_NAMES,
    STATE_NAMES,
)

NX = len(STATE_NAMES)
"""Dimension of the minimal state."""
CONTROLLERS = BATCH_CONTROLLERS
"""Controllers of the batch simulator (:data:`analysis.config.names.BATCH_CONTROLLERS`)."""
SWING_LAWS = LAW_NAMES
"""Swing-up laws (:data:`analysis.config.names.LAW_NAMES`), in the order of ``opt[swing]``."""
METHODS = INTEGRATION_METHODS
"""Integrators (:data:`analysis.config.names.INTEGRATION_METHODS`), in the order of
``opt[method]``."""

STATUS_NAMES: tuple[str, ...] = ("horizon", "caught", "diverged", "singular", "max_steps",
                                 "step_too_small", "chattering")
"""Status codes (index = code): ``horizon`` reached ``t_final`` without a terminal event;
``caught`` confirmed in the catch set; ``diverged`` crossed a divergence bound;
``singular`` reached the heading singularity under a swing-up law; ``max_steps``
hit the step budget; ``step_too_small`` step size underflow (e.g. non-finite RHS);
``chattering`` more than ``max_switches`` swing-up/LQR switches."""

PRM_LAYOUT: tuple[tuple[str, int], ...] = (
    ("p", 5), ("k", 5), ("e_ref", 1), ("rho_in", 1), ("rho_out", 1), ("psi_ref", 1),
    ("K", 12), ("P", 36), ("wheel_d", 1), ("wheel_R", 1), ("v_bound", 1))
"""Per-trajectory parameter row (doubles): name and width of each block (``v_bound``: a
catch value ``V(x; psi_ref)`` above it counts as diverged under the LQR; ``<= 0``: no such
bound)."""
OPT_FIELDS: tuple[str, ...] = (
    "t_final", "rtol", "atol", "method", "swing", "hybrid", "lqr_only", "singular_radius",
    "position_bound", "speed_bound", "rate_bound", "catch_level", "dwell",
    "max_switches", "max_steps", "first_step", "step_beta", "force_bound", "torque_bound",
    "start_swing", "n_eval")
"""Global options of one batch (doubles); ``step_beta`` = 0: SciPy's step-size controller,
> 0: the PI controller of Hairer's DOPRI5 with that beta; ``force_bound``,
``torque_bound``: divergence bounds on ``|F|``, ``|tau|`` (``inf``: none, the inputs are then
not evaluated for the event); ``start_swing`` = 1: the hybrid controller starts in
swing-up even inside the catch region (the switch is armed once ``V_c`` has risen above
``rho_in``); ``n_eval``: number of grid points of a sampled run (0: not sampled)."""
OUT_FIELDS: tuple[str, ...] = (
    "t_end", "x", "y", "psi", "theta", "v", "psid", "thetad",
    "t_catch", "t_switch", "n_switches", "peak_tau_l", "peak_tau_r", "peak_F", "peak_tau",
    "peak_displacement", "peak_radius", "final_sideways", "final_radius", "V_end",
    "nfev", "n_steps", "n_rejected", "mode_end", "V_ref_start", "V_ref_end", "n_samples")
"""Per-trajectory output row (doubles); ``V_ref_start``/``V_ref_end``: ``V(x; psi_ref)`` at the
start and the end with the ``psi_ref`` of the LQR at that time; ``n_samples``: grid points
reached (sampled run; the rest lie after ``t_end``), 0 in an unsampled run."""

SAMPLE_LAYOUT: tuple[tuple[str, int], ...] = (("x", NX), ("mode", 1), ("psi_ref", 1))
"""One row per grid point of a sampled run (doubles): the state from the integrator's
continuous extension (the state itself at a step end), the mode (0 swing-up, 1 LQR) and
the ``psi_ref`` of the step that holds the point (at a switch time: the mode before)."""
SWITCH_LAYOUT: tuple[tuple[str, int], ...] = (("t", 1), ("kind", 1), ("x", NX),
                                              ("psi_ref", 1))
"""One row per switch of a sampled run (doubles; at most ``max_switches + 1`` rows, the last
one the switch that made the run ``chattering``): time, kind (index into
:data:`SWITCH_KINDS`), state, ``psi_ref`` after the switch (of a release: the released
LQR's)."""
SWITCH_KINDS: tuple[str, ...] = ("catch", "release")
"""Kinds of switches: swing-up -> LQR (``catch``), LQR -> swing-up (``release``)."""


def _offsets(layout: tuple[tuple[str, int], ...]) -> dict[str, int]:
    out, i = {}, 0
    for name, n in layout:
        out[name] = i
        i += n
    out["_size"] = i
    return out


PRM_INDEX: dict[str, int] = _offsets(PRM_LAYOUT)
"""Offset of each parameter block in a row (``_size``: the row length)."""
NPAR = PRM_INDEX["_size"]
SMP_INDEX: dict[str, int] = _offsets(SAMPLE_LAYOUT)
"""Offset of each block in a sample row (``_size``: the row length)."""
SWL_INDEX: dict[str, int] = _offsets(SWITCH_LAYOUT)
"""Offset of each block in a switch row (``_size``: the row length)."""
NSMP = SMP_INDEX["_size"]
NSWL = SWL_INDEX["_size"]
NOPT = len(OPT_FIELDS)
NOUT = len(OUT_FIELDS)


class BatchError(ValueError):
    """Invalid batch-simulator input (names the field and the allowed range)."""

"""The hybrid swing-up / catch law: modes, catch value, switch levels and switch rules.

Modes:

* **swing-up** (mode 0) -- a law of :mod:`analysis.control.laws` (``[hybrid] law``).
  Catch: the heading-free catch value ``V_c(x) = V(x; psi)`` (position measured along
  the current heading, heading error zero) falls through ``rho_in``; ``psi_ref`` is then
  frozen at the current heading.
* **catch** (mode 1) -- the catch law of :mod:`analysis.control.lqr`
  (:func:`~analysis.control.lqr.law_function`: the LQR gain on ``z_c(x; psi_ref)`` with
  ``sin theta`` in place of ``theta`` and the yaw terms compensated; the law whose region of
  attraction :mod:`analysis.studies.roa.sos` certifies).
  Release: ``V(x; psi_ref)`` rises through ``rho_out > rho_in`` (the hysteresis), back to
  swing-up.

``V = z_c^T P z_c`` with the Riccati matrix of the catch LQR.  When ``rho_in`` is at most
the certified level of the coupled catch, the catch starts inside a set where ``V``
decreases along the nominal closed loop, so ``V`` never reaches ``rho_out`` there: the
hysteresis only acts on a model error or disturbance, and the release level need not be
certified.  Levels come from the
``[hybrid]`` settings (:func:`configured_levels`) or from a level of the catch's region of
attraction (:func:`levels_from_base`; :func:`analysis.studies.roa.resolve_levels`
chooses the level).  The event-located simulation is :mod:`analysis.simulation.hybrid`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from analysis.config.sections.hybrid import HybridInputError, HybridSettings
from analysis.control import laws
from analysis.control import lqr as lqr_mod

MODES = ("swing", "lqr")
"""Mode names; index 0 is swing-up, 1 the LQR catch."""
SWING, CATCH = 0, 1


@dataclass(frozen=True)
class Levels:
    """Resolved switch levels and where they come from.

    Attributes
    ----------
    rho_in : float
        Catch level: swing-up -> LQR when ``V_c`` falls through it.
    rho_out : float
        Release level (``> rho_in``): LQR -> swing-up when ``V`` rises through it.
    source : str
        Where the levels come from (words).
    rho_certified : float or None
        The certified level of the coupled catch the levels rest on (``rho_in`` is at most
        it), or ``None`` (levels from the config, or no certificate).
    """

    rho_in: float
    rho_out: float
    source: str
    rho_certified: float | None = None


def configured_levels(st: HybridSettings) -> Levels | None:
    """The levels given in ``[hybrid]`` (``rho_in > 0``), or ``None`` (take them from the ROA).

    ``rho_out`` defaults to ``hysteresis * rho_in``.

    Raises
    ------
    HybridInputError
        If ``rho_out <= rho_in``.
    """
    if not st.rho_in > 0:
        return None
    rho_out = st.rho_out if st.rho_out > 0 else st.hysteresis * st.rho_in
    if not rho_out > st.rho_in:
        raise HybridInputError(f"hybrid.rho_out: must be > rho_in = {st.rho_in!r}, got "
                               f"{rho_out!r}")
    return Levels(st.rho_in, rho_out, "config")


def levels_from_base(st: HybridSettings, base: float, source: str,
                     certified: float | None = None) -> Levels:
    """``rho_in = rho_fraction * base``, ``rho_out`` from ``[hybrid]`` or ``hysteresis * rho_in``.

    Parameters
    ----------
    st : HybridSettings
    base : float
        A good level of ``V`` (certified, checked or sampled region of attraction).
    source : str
        What ``base`` is (words, kept in :attr:`Levels.source`).
    certified : float, optional
        The certified level ``base`` is (kept in :attr:`Levels.rho_certified`).
    """
    rho_in = st.rho_fraction * base
    rho_out = st.rho_out if st.rho_out > rho_in else st.hysteresis * rho_in
    return Levels(rho_in, rho_out, f"{st.rho_fraction:g} x {source} {base:.6g}", certified)


@lru_cache(maxsize=1)
def catch_value_function() -> ca.Function:
    """CasADi ``(x7, psi_ref, P[6x6]) -> V = z_c^T P z_c``.

    ``z_c`` is :func:`analysis.control.lqr.physical_state` of ``x7`` at ``psi_ref``.
    """
    X = ca.SX.sym("x", 7)
    pr = ca.SX.sym("psi_ref")
    P = ca.SX.sym("P", 6, 6)
    z = lqr_mod.physical_state(X, pr)
    return ca.Function("catch_value", [X, pr, P], [z.T @ P @ z], ["x", "psi_ref", "P"], ["V"])


class HybridLaw:
    """The hybrid law for one swing-up law, gain vector and catch design.

    Parameters
    ----------
    swing_law : str
        One of :data:`analysis.control.laws.LAW_NAMES`.
    params : numpy.ndarray
        Parameter vector of :func:`models.dynamics.params_vector`.
    gains : numpy.ndarray
        Swing-up gain vector (:func:`analysis.control.laws.gains_vector`).
    design : LQRDesign
        The catch LQR (``K`` and ``P``).
    """

    def __init__(self, swing_law: str, params: np.ndarray, gains: np.ndarray,
                 design: lqr_mod.LQRDesign) -> None:
        self.swing_law = swing_law
        self.p = params
        self.k = gains
        self.K, self.P = design.K, design.P
        self._f_sw = laws.closed_loop(swing_law, "derived")
        self._f_lq = lqr_mod.closed_loop_function()
        self._u_sw = laws.law_function(swing_law)
        self._u_lq = lqr_mod.law_function()
        self._V = catch_value_function()

    def value(self, x: np.ndarray, psi_ref: float) -> float:
        """``V(x; psi_ref)``."""
        return float(self._V(x, psi_ref, self.P))

    def catch_value(self, x: np.ndarray) -> float:
        """The heading-free catch value ``V_c(x) = V(x; psi)``."""
        return self.value(x, x[2])

    def inputs(self, x: np.ndarray, mode: int, psi_ref: float) -> np.ndarray:
        """``u = (F, tau)`` of ``mode`` at ``x`` (``psi_ref``: the catch's reference heading)."""
        return np.asarray(self._u_sw(x, self.p, self.k, 0.0) if mode == SWING
                          else self._u_lq(x, psi_ref, self.K, self.p)).ravel()

    def rhs(self, x: np.ndarray, mode: int, psi_ref: float) -> np.ndarray:
        """Closed-loop ``x7dot`` of ``mode`` on the derived plant."""
        return np.asarray(self._f_sw(x, self.p, self.k, 0.0) if mode == SWING
                          else self._f_lq(x, psi_ref, self.K, self.p)).ravel()

    def switch_value(self, x: np.ndarray, mode: int, psi_ref: float, levels: Levels) -> float:
        """The switch function of ``mode``: ``V_c - rho_in`` (swing-up), ``V - rho_out`` (catch).

        The switch happens when it crosses zero downwards (swing-up) or upwards (catch).
        """
        if mode == SWING:
            return self.catch_value(x) - levels.rho_in
        return self.value(x, psi_ref) - levels.rho_out

    def catches(self, x: np.ndarray, levels: Levels) -> bool:
        """Whether ``x`` is in the catch region ``V_c(x) <= rho_in``."""
        return self.catch_value(x) <= levels.rho_in

"""The closed loops written by hand, the way a diffrax user writes a vector field.

The diffrax peer of ``make bench`` is only a fair peer if its right-hand side is as good as
a user would write it: straight from the derived equations, with the shared
subexpressions (``sin theta``, ``cos theta``, ``M + m sin^2 theta``, ...) computed once, not
the CasADi graph replayed op by op (:mod:`benchmarks.jax_rhs`, kept as a second row).

The functions are generic over the array module ``xp`` (``jax.numpy`` for the peer,
``numpy`` for the tests, which need no jax); :func:`benchmarks.jax_rhs.check_agreement`
compares each with the CasADi closed loop the batch simulator is generated from, at 1000
seeded states, before anything is timed.  The equations (minimal state
``(x, y, psi, theta, v, psid, thetad)``, parameters ``(M, m, J, l, g)``):

* derived plant (:func:`models.derivation.reduced_model`, ``mass_nu``/``rhs_nu``)::

      (M + m s^2) vdot = F - m g s c + m l s (psid^2 s^2 + thetad^2)
      (J + m l^2 s^2) psiddot = tau - m l psid (2 l thetad s c + v s)
      l thetaddot = (g + l psid^2 c) s - c vdot

* the corrected law (:mod:`analysis.control.corrected`): ``E = m l (l thetad^2 / 2 - g (1 -
  c)) - e_ref``, ``a_d = k_E E thetad c + l psid^2 s``, ``nu_1 = m s (g c - l psid^2 s^2 - l
  thetad^2)``, ``F = (M + m s^2) a_d - k_p e_p - k_v v + nu_1``, the heading torque with the
  feedforward ``psi_d ddot``;
* the catch law (:func:`analysis.control.lqr.law_function`): ``F = -K[0] z``, ``tau = (D_y /
  J) (-K[1] z) - b_y``.
"""

from __future__ import annotations

import math
from collections.abc import Callable


def _wrap(xp, a):
    """``(-pi, pi]``, the formula of :func:`analysis.control.laws.wrap_angle`."""
    return a - 2 * math.pi * xp.ceil((a - math.pi) / (2 * math.pi))


def _plant(xp, x, p, F, tau, s, c):
    X, Y, psi, th, v, psid, thd = (x[i] for i in range(7))
    M, m, J, l, g = (p[i] for i in range(5))
    ml = m * l
    vd = (F - m * g * s * c + ml * s * (psid * psid * s * s + thd * thd)) / (M + m * s * s)
    psidd = (tau - ml * psid * (2 * l * thd * s * c + v * s)) / (J + ml * l * s * s)
    thdd = ((g + l * psid * psid * c) * s - c * vd) / l
    return xp.stack([v * xp.cos(psi), v * xp.sin(psi), psid, thd, vd, psidd, thdd])


def corrected(xp) -> Callable:
    """``f(x, p, k, e_ref) -> xdot``: the corrected law on the derived plant."""

    def f(x, p, k, e_ref=0.0):
        X, Y, psi, th, v, psid, thd = (x[i] for i in range(7))
        M, m, J, l, g = (p[i] for i in range(5))
        kE, kp, kv, kpsi, kpsid = (k[i] for i in range(5))
        s, c = xp.sin(th), xp.cos(th)
        cp, sp = xp.cos(psi), xp.sin(psi)
        ml = m * l
        s2 = s * s
        D = M + m * s2
        psid2 = psid * psid
        E = ml * (0.5 * l * thd * thd - g * (1 - c)) - e_ref
        a_d = kE * E * thd * c + l * psid2 * s
        nu1 = m * s * (g * c - l * psid2 * s2 - l * thd * thd)
        F = D * a_d - kp * (X * cp + Y * sp) - kv * v + nu1
        # forward acceleration under F (the yaw block does not couple to it)
        vd = (F - m * g * s * c + ml * s * (psid2 * s2 + thd * thd)) / D
        xd, yd = v * cp, v * sp
        xdd, ydd = vd * cp - psid * yd, vd * sp + psid * xd
        r2 = X * X + Y * Y
        pdd = (X * yd - xd * Y) / r2
        pddd = (X * ydd - xdd * Y - 2 * pdd * (X * xd + Y * yd)) / r2
        e = _wrap(xp, psi - xp.arctan2(Y, X))
        Dy = J + ml * l * s2
        coupling = ml * psid * (2 * l * thd * s * c + v * s)
        tau = coupling + Dy * (pddd - kpsi * e - kpsid * (psid - pdd))
        return _plant(xp, x, p, F, tau, s, c)

    return f


def lqr(xp) -> Callable:
    """``f(x, psi_ref, K[2, 6], p) -> xdot``: the catch law on the derived plant."""

    def f(x, psi_ref, K, p):
        X, Y, psi, th, v, psid, thd = (x[i] for i in range(7))
        M, m, J, l, g = (p[i] for i in range(5))
        s, c = xp.sin(th), xp.cos(th)
        dpsi = psi - psi_ref
        sc = xp.where(c >= 0, s, xp.sign(xp.arctan2(s, c)) * (2 - xp.abs(s)))
        z = (X * xp.cos(psi_ref) + Y * xp.sin(psi_ref), xp.arctan2(xp.sin(dpsi), xp.cos(dpsi)),
             sc, v, psid, thd)
        F = -sum(K[0, j] * z[j] for j in range(6))
        ml = m * l
        b = -ml * psid * (2 * l * thd * s * c + v * s)
        tau = (J + ml * l * s * s) / J * -sum(K[1, j] * z[j] for j in range(6)) - b
        return _plant(xp, x, p, F, tau, s, c)

    return f

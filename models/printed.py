"""The paper's model equations exactly as printed (typos included).

This is the one place where the paper's equations are transcribed.  Each
:class:`PrintedEquation` holds the equation in a comparable sympy form, the
transcription as text, and -- separately and explicitly -- any *typo
hypotheses* (``corrections``): minimal edits that a reader might assume were
intended.  The audit (:mod:`analysis.audit`) decides the equation as printed
and then each correction, so a correction is a claim that is checked, never an
assumption that is silently applied.

Forms
-----
``residual``
    ``LHS - RHS`` of an equation of motion, in the coordinates, velocities and
    accelerations of :mod:`models.symbols` (``lambda`` is the lateral
    constraint force).
``expression``
    A quantity (energy, constraint force) given by a formula.
``vector``
    A position or velocity vector (a 3x1 sympy Matrix).
``map``
    The input map ``(F, tau)`` in terms of the wheel torques.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from models import symbols as s

sin, cos = sp.sin, sp.cos
x, y, psi, theta = s.x, s.y, s.psi, s.theta
xd, yd, psid, thetad = s.xd, s.yd, s.psid, s.thetad
xdd, ydd, psidd, thetadd = s.xdd, s.ydd, s.psidd, s.thetadd
M, m, J, l, g = s.M, s.m, s.J, s.l, s.g
d, R, h, m_c, m_w, m_p = s.d, s.R, s.h, s.m_c, s.m_w, s.m_p
J_w1, J_w2, J_c = s.J_w1, s.J_w2, s.J_c
F, tau, lam = s.F, s.tau, s.lam
half = sp.Rational(1, 2)


@dataclass(frozen=True)
class Correction:
    """A typo hypothesis: what is changed, and the equation after the change."""

    description: str
    expr: object


@dataclass(frozen=True)
class PrintedEquation:
    """One printed equation of the paper.

    Attributes
    ----------
    key : str
        Identifier (``"16"``, ``"lambda"``, ``"input_map"``...).
    equations : tuple of str
        The paper's equation numbers it covers.
    title : str
    form : {"residual", "expression", "vector", "map"}
    expr : sympy expression, Matrix or tuple
        The printed equation in that form.
    text : str
        The transcription, in plain ASCII.
    lead : sympy.Symbol or None
        For ``residual`` forms, the unknown the equation is naturally solved
        for (used to state the printed and the derived value in a witness).
    corrections : tuple of Correction
    """

    key: str
    equations: tuple[str, ...]
    title: str
    form: str
    expr: object
    text: str
    lead: sp.Symbol | None = None
    corrections: tuple[Correction, ...] = field(default_factory=tuple)


def _vec(*c) -> sp.Matrix:
    return sp.Matrix(list(c))


# ---------------------------------------------------------------- kinematics (1)-(8)
EQ1 = PrintedEquation(
    "1", ("1",), "position of the robot's centre of mass", "vector",
    _vec(x, y, -h - l), "r_cm = (x, y, -h-l)")
EQ2 = PrintedEquation(
    "2", ("2",), "position of the right wheel", "vector",
    _vec(x + d * sin(psi), y + d * cos(psi), -h - l),
    "r_right = (x + d sin(psi), y + d cos(psi), -h-l)")
EQ3 = PrintedEquation(
    "3", ("3",), "position of the left wheel", "vector",
    _vec(x - d * sin(psi), y - d * cos(psi), -h - l),
    "r_left = (x - d sin(psi), y - d cos(psi), -h-l)")
EQ4 = PrintedEquation(
    "4", ("4",), "position of the pendulum bob", "vector",
    _vec(x + l * sin(theta) * cos(psi), y + l * sin(theta) * sin(psi), l - l * cos(theta)),
    "r_bob = (x + l sin(theta) cos(psi), y + l sin(theta) sin(psi), l - l cos(theta))")
EQ5 = PrintedEquation(
    "5", ("5",), "velocity of the centre of mass", "vector",
    _vec(xd, yd, 0), "v_cm = (xdot, ydot, 0)")
EQ6 = PrintedEquation(
    "6", ("6",), "velocity of the right wheel", "vector",
    _vec(xd + d * psid * cos(psi), y - d * psid * sin(psi), 0),
    "v_right = (xdot + d psidot cos(psi), y - d psidot sin(psi), 0)   [sic: y, not ydot]",
    corrections=(Correction("read the second component's 'y' as 'ydot'",
                            _vec(xd + d * psid * cos(psi), yd - d * psid * sin(psi), 0)),))
EQ7 = PrintedEquation(
    "7", ("7",), "velocity of the left wheel", "vector",
    _vec(xd - d * psid * cos(psi), y + d * psid * sin(psi), 0),
    "v_left = (xdot - d psidot cos(psi), y + d psidot sin(psi), 0)   [sic: y, not ydot]",
    corrections=(Correction("read the second component's 'y' as 'ydot'",
                            _vec(xd - d * psid * cos(psi), yd + d * psid * sin(psi), 0)),))
_v8 = _vec(x + l * thetad * cos(theta) * cos(psi) - l * psid * sin(theta) * sin(psi),
           yd + l * thetad * cos(theta) * sin(psi) + l * psid * sin(theta) * cos(psi),
           l * thetad * sin(theta))
EQ8 = PrintedEquation(
    "8", ("8",), "velocity of the pendulum bob", "vector", _v8,
    "v_bob = (x + l thetadot cos(theta) cos(psi) - l psidot sin(theta) sin(psi), "
    "ydot + l thetadot cos(theta) sin(psi) + l psidot sin(theta) cos(psi), "
    "l thetadot sin(theta))   [sic: x, not xdot]",
    corrections=(Correction("read the first component's 'x' as 'xdot'",
                            _v8.subs(x, xd)),))

# ---------------------------------------------------------------- constraints (9)-(11)
EQ9 = PrintedEquation(
    "9", ("9",), "no lateral slip", "expression",
    -xd * sin(psi) + yd * cos(psi), "-xdot sin(psi) + ydot cos(psi) = 0")
EQ10 = PrintedEquation(
    "10", ("10",), "right wheel rolls without slipping", "expression",
    xd * cos(psi) + yd * sin(psi) + d * psid - R * s.phird,
    "xdot cos(psi) + ydot sin(psi) + d psidot - R phidot_r = 0")
EQ11 = PrintedEquation(
    "11", ("11",), "left wheel rolls without slipping", "expression",
    xd * cos(psi) + yd * sin(psi) - d * psid - R * s.phild,
    "xdot cos(psi) + ydot sin(psi) - d psidot - R phidot_l = 0")

# ---------------------------------------------------------------- energies (12)-(13)
_T12 = (half * J_w1 * s.phird**2 + half * J_w2 * psid**2
        + half * m_w * ((xd + d * psid * cos(psi))**2 + (yd - d * psid * sin(psi))**2)
        + half * m_w * ((xd - d * psid * cos(psi))**2 + (yd + d * psid * sin(psi))**2)
        + half * m_c * (xd**2 + yd**2) + half * J_c * psid**2
        + half * m_p * ((l * thetad * cos(theta) - l * psid * sin(theta) * sin(psi))**2
                        + (l * thetad * cos(theta) * sin(psi)
                           + l * psid * sin(theta) * cos(psi))**2
                        + (-l * thetad * sin(theta))**2))
EQ12 = PrintedEquation(
    "12", ("12",), "total kinetic energy T of the wheeled robot with pendulum", "expression",
    _T12,
    "T = 1/2 J_w1 phidot_r^2 + 1/2 J_w2 psidot^2 "
    "+ 1/2 m_w((xdot + d psidot cos psi)^2 + (ydot - d psidot sin psi)^2) "
    "+ 1/2 m_w((xdot - d psidot cos psi)^2 + (ydot + d psidot sin psi)^2) "
    "+ 1/2 m_c(xdot^2 + ydot^2) + 1/2 J_c psidot^2 "
    "+ 1/2 m_p((l thetadot cos theta - l psidot sin theta sin psi)^2 "
    "+ (l thetadot cos theta sin psi + l psidot sin theta cos psi)^2 + (-l thetadot sin theta)^2)")
EQ13 = PrintedEquation(
    "13", ("13",), "potential energy V", "expression",
    -m_p * g * (l - l * cos(theta)) - (m_c + 2 * m_w) * g * (l + h),
    "V = -m_p g (l - l cos theta) - (m_c + 2 m_w) g (l + h)")

# ---------------------------------------------------------------- reduced model (16)-(19)
EQ16 = PrintedEquation(
    "16", ("16",), "reduced model, x equation", "residual",
    ((M + m) * xdd + m * l * thetadd * cos(theta) * cos(psi)
     - m * l**2 * thetad**2 * sin(theta) * cos(psi)
     - m * l**2 * thetad * psid * cos(theta) * sin(psi) + lam * sin(psi)) - F * cos(psi),
    "(M+m) xddot + m l thetaddot cos(theta) cos(psi) - m l^2 thetadot^2 sin(theta) cos(psi) "
    "- m l^2 thetadot psidot cos(theta) sin(psi) + lambda sin(psi) = F cos(psi)",
    lead=xdd)
EQ17 = PrintedEquation(
    "17", ("17",), "reduced model, y equation", "residual",
    ((M + m) * ydd + m * l * thetadd * cos(theta) * sin(psi)
     - m * l**2 * thetad**2 * sin(theta) * sin(psi)
     + m * l**2 * thetad * psid * cos(theta) * cos(psi) - lam * cos(psi)) - F * sin(psi),
    "(M+m) yddot + m l thetaddot cos(theta) sin(psi) - m l^2 thetadot^2 sin(theta) sin(psi) "
    "+ m l^2 thetadot psidot cos(theta) cos(psi) - lambda cos(psi) = F sin(psi)",
    lead=ydd)
EQ18 = PrintedEquation(
    "18", ("18",), "reduced model, pendulum equation", "residual",
    (m * l**2 * thetadd + m * l * cos(theta) * (xdd * cos(psi) + ydd * sin(psi))
     - m * l**2 * psid**2 * sin(theta) * cos(theta) - m * g * l * sin(theta)),
    "m l^2 thetaddot + m l cos(theta) (xddot cos(psi) + yddot sin(psi)) "
    "- m l^2 psidot^2 sin(theta) cos(theta) - m g l sin(theta) = 0",
    lead=thetadd)
EQ19 = PrintedEquation(
    "19", ("19",), "reduced model, yaw equation", "residual",
    (J + m * l**2 * sin(theta)**2) * psidd + m * l**2 * thetad * psid * sin(2 * theta) - tau,
    "(J + m l^2 sin^2 theta) psiddot + m l^2 thetadot psidot sin(2 theta) = tau",
    lead=psidd)
EQ_LAMBDA = PrintedEquation(
    "lambda", ("after 19",), "lateral constraint force lambda", "expression",
    M * (2 * psid * (xd * cos(psi) + yd * sin(psi)) + l * thetad * psid * cos(theta)),
    "lambda = M [2 psidot (xdot cos psi + ydot sin psi) + l thetadot psidot cos theta]")
EQ22 = PrintedEquation(
    "22", ("22",), "heading projection (16) cos psi + (17) sin psi", "residual",
    ((M + m) * (xdd * cos(psi) + ydd * sin(psi)) + m * l * thetadd * cos(theta)
     - m * l * thetad**2 * sin(theta)) - F,
    "(M+m)(xddot cos psi + yddot sin psi) + m l thetaddot cos theta "
    "- m l thetadot^2 sin theta = F",
    lead=F)
EQ_INPUT_MAP = PrintedEquation(
    "input_map", ("after 19",), "input map from the wheel torques", "map",
    ((s.tau_l + s.tau_r) / (2 * d), s.tau_r - s.tau_l),
    "F = (tau_l + tau_r)/2d,  tau = tau_r - tau_l")

ALL: tuple[PrintedEquation, ...] = (
    EQ1, EQ2, EQ3, EQ4, EQ5, EQ6, EQ7, EQ8, EQ9, EQ10, EQ11, EQ12, EQ13,
    EQ16, EQ17, EQ18, EQ19, EQ_LAMBDA, EQ22, EQ_INPUT_MAP,
)
BY_KEY: dict[str, PrintedEquation] = {e.key: e for e in ALL}

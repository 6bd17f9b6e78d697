"""The paper's model equations exactly as printed (typos included).

This is the one place where the paper's equations are transcribed.  Each
:class:`PrintedEquation` holds the equation in a comparable sympy form, the
transcription as text, and -- separately and explicitly -- any *typo
hypotheses* (``corrections``): minimal edits that a reader might assume were
intended.  The audit (:mod:`analysis.studies.audit`) decides the equation as printed
and then each correction, so a correction is a claim that is checked, never an
assumption that is silently applied.

.. rubric:: Forms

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


# ================================================================ Control laws as printed
# Section 3 of the paper: the swing-up energy (20), the energy-rate claims (23)-(27), the
# forward force (30) with the PD terms (40)-(42), the desired heading (31)-(33), the heading
# errors (34)-(35), the heading Lyapunov function (36)-(37) and the heading torque (38).
# Transcribed exactly as printed (typos included).  These records are NOT part of ``ALL``
# (the model audit); the controller code (analysis/laws.py) evaluates them in order, each
# record defining one atom (a plain symbol) from the state, the parameters, the gains and
# the atoms defined before it.

k_E, k_p, k_v, k_psi, k_psidot = sp.symbols("k_E k_p k_v k_psi k_psidot", real=True)
GAIN_SYMBOLS = (k_E, k_p, k_v, k_psi, k_psidot)
E_sw = sp.Symbol("E", real=True)              # swing-up energy (20), an atom of the law
Edot_s = sp.Symbol("Edot", real=True)
VE_dot_s = sp.Symbol("V_E_dot", real=True)
a_l_s = sp.Symbol("a_l", real=True)           # forward acceleration xdd cos psi + ydd sin psi
a_d_s, nu_1_s = sp.symbols("a_d nu_1", real=True)
e_v_s, e_p_s = sp.symbols("e_v e_p", real=True)
psi_d_s, psi_d_dot_s, psi_d_ddot_s = sp.symbols("psi_d psi_d_dot psi_d_ddot", real=True)
e_psi_s, e_psidot_s = sp.symbols("e_psi e_psidot", real=True)
V_psi_s, V_psi_dot_s = sp.symbols("V_psi V_psi_dot", real=True)


@dataclass(frozen=True)
class PrintedLawEquation:
    """One printed equation of the control design: ``defines = expr``.

    Attributes
    ----------
    key : str
        Identifier (``"30.a_d"``, ``"38"``...).
    equations : tuple of str
        The paper's equation numbers.
    title : str
    defines : sympy.Symbol
        The atom the equation defines.
    expr : sympy.Expr
        Right-hand side in the symbols of :mod:`models.symbols`, the gain symbols
        :data:`GAIN_SYMBOLS` and atoms defined by earlier records.
    text : str
        The transcription in plain ASCII.
    note : str
        How the transcription reads an ambiguous print (empty if none).
    """

    key: str
    equations: tuple[str, ...]
    title: str
    defines: sp.Symbol
    expr: sp.Expr
    text: str
    note: str = ""


LAW20 = PrintedLawEquation(
    "20", ("20",), "swing-up energy", E_sw,
    half * m * l**2 * thetad**2 - m * g * l * (1 - cos(theta)),
    "E = 1/2 m l^2 thetadot^2 - m g l (1 - cos theta)")
LAW23 = PrintedLawEquation(
    "23", ("23",), "swing-up energy rate after substituting (18) and (22)", Edot_s,
    m * l * (a_l_s - l * psid**2 * sin(theta)) * cos(theta) * thetad,
    "Edot = m l [(xddot cos psi + yddot sin psi) - l psidot^2 sin theta] cos theta thetadot",
    "a_l = xddot cos psi + yddot sin psi (the text names it so after (23))")
LAW24 = PrintedLawEquation(
    "24", ("24",), "commanded forward acceleration", a_l_s,
    l * psid**2 * sin(theta) * cos(theta) - k_E * thetad * cos(theta) * E_sw,
    "a_l = l psidot^2 sin theta cos theta - k_E thetadot cos theta E")
LAW25 = PrintedLawEquation(
    "25", ("25",), "closed-form swing-up energy rate", Edot_s,
    -m * l * k_E * thetad**2 * cos(theta)**2,
    "Edot = -m l k_E thetadot^2 cos^2 theta   [sic: no factor E]")
LAW26 = PrintedLawEquation(
    "26", ("26",), "energy Lyapunov function", sp.Symbol("V_E", real=True),
    half * E_sw**2, "V_E = 1/2 E^2")
LAW27 = PrintedLawEquation(
    "27", ("27",), "rate of the energy Lyapunov function", VE_dot_s,
    -m * l * k_E * E_sw**2 * thetad**2 * cos(theta)**2,
    "V_E dot = E Edot = -m l k_E E^2 thetadot^2 cos^2 theta")
LAW30_AD = PrintedLawEquation(
    "30.a_d", ("30",), "desired forward acceleration a_d", a_d_s,
    l * psid**2 * sin(theta) * cos(theta) - k_E * thetad * cos(theta) * E_sw,
    "a_d = l psidot^2 sin theta cos theta - k_E thetadot cos theta E")
LAW30_NU1 = PrintedLawEquation(
    "30.nu_1", ("30",), "force offset nu_1", nu_1_s,
    (m * g * sin(theta) * cos(theta) + m * l * psid**2 * sin(theta) * cos(theta)**2
     - m * l * thetad**2 * sin(theta)),
    "nu_1 = m g sin theta cos theta + m l psidot^2 sin theta cos^2 theta "
    "- m l thetadot^2 sin theta")
LAW30_F = PrintedLawEquation(
    "30.F", ("30",), "forward force without the PD terms", F,
    (M + m * sin(theta)**2) * a_d_s + nu_1_s,
    "F = (M + m sin^2 theta) a_d + nu_1")
LAW31 = PrintedLawEquation(
    "31", ("31",), "desired heading", psi_d_s, sp.atan2(y, x),
    "tan(psi_d) = y/x",
    "read as psi_d = atan2(y, x): the heading that points away from the origin, as the "
    "text says ('the orientation of WMR is always aiming away from the origin')")
LAW32 = PrintedLawEquation(
    "32", ("32",), "desired heading rate", psi_d_dot_s,
    (x * yd - y * xd) / (x**2 + y**2),
    "psi_d dot = (x ydot - y xdot)/(x^2 + y^2)")
LAW33 = PrintedLawEquation(
    "33", ("33",), "desired heading acceleration", psi_d_ddot_s,
    ((x**2 + y**2) * (x * ydd - y * xdd) - (x * yd - y * xd) * (2 * x * xd + 2 * y * yd))
    / (x**2 + y**2)**2,
    "psi_d ddot = [(x^2+y^2)(x yddot - y xddot) - (x ydot - y xdot)(2 x xdot + 2 y ydot)]"
    "/(x^2+y^2)^2")
LAW34 = PrintedLawEquation(
    "34", ("34",), "heading error", e_psi_s, psi - psi_d_s, "e_psi = psi - psi_d")
LAW35 = PrintedLawEquation(
    "35", ("35",), "heading-rate error", e_psidot_s, psid - psi_d_dot_s,
    "e_psidot = psidot - psi_d dot")
LAW36 = PrintedLawEquation(
    "36", ("36",), "heading Lyapunov function", V_psi_s,
    half * k_psi * e_psi_s**2 + half * k_psidot * e_psidot_s**2,
    "V_psi = 1/2 k_psi (psi - psi_d)^2 + 1/2 k_psidot (psidot - psi_d dot)^2")
LAW37 = PrintedLawEquation(
    "37", ("37",), "rate of the heading Lyapunov function", V_psi_dot_s,
    k_psi * e_psidot_s * e_psi_s + (psidd - psi_d_ddot_s) * e_psidot_s,
    "V_psi dot = k_psi (psidot - psi_d dot)(psi - psi_d) "
    "+ (psiddot - psi_d ddot)(psidot - psi_d dot)")
LAW38 = PrintedLawEquation(
    "38", ("38",), "heading torque", tau,
    (m * l**2 * thetad * psid * sin(2 * theta)
     + (J + m * l**2 * sin(theta)**2) * (-k_psi * e_psi_s - k_psidot * e_psidot_s)),
    "tau = m l^2 thetadot psidot sin(2 theta) "
    "+ (J + m l^2 sin^2 theta)(-k_psi e_psi - k_psidot e_psidot)")
LAW40 = PrintedLawEquation(
    "40", ("40",), "forward force with the PD terms", F,
    (M + m * sin(theta)**2) * a_d_s + nu_1_s - k_v * e_v_s - k_p * e_p_s,
    "F = (M + m sin^2 theta) a_d + nu_1 - k_v e_v - k_p e_p")
LAW41 = PrintedLawEquation(
    "41", ("41",), "velocity-like error", e_v_s, xd * cos(psi) + yd * sin(psi),
    "e_v = xdot cos psi + ydot sin psi")
LAW42 = PrintedLawEquation(
    "42", ("42",), "position-like error", e_p_s, x * cos(psi) + y * sin(psi),
    "e_p = x cos psi + y sin psi")

LAWS_PRINTED: tuple[PrintedLawEquation, ...] = (
    LAW20, LAW23, LAW24, LAW25, LAW26, LAW27, LAW30_AD, LAW30_NU1, LAW30_F, LAW31, LAW32,
    LAW33, LAW34, LAW35, LAW36, LAW37, LAW38, LAW40, LAW41, LAW42,
)
LAWS_PRINTED_BY_KEY: dict[str, PrintedLawEquation] = {e.key: e for e in LAWS_PRINTED}
PRINTED_CONTROLLER: tuple[str, ...] = (
    "20", "30.a_d", "30.nu_1", "41", "42", "40", "31", "32", "34", "35", "38",
)
"""Keys of :data:`LAWS_PRINTED` that make up the printed controller, in evaluation order
(the forward force (40) includes (30); the heading torque (38) uses (31), (32), (34), (35))."""


# ================================================================ Stability statements as printed
# Sections 3 and 5 of the paper: the domain D (28), the LaSalle sets S (29) and S^1 (39) and the
# steady-state argument (43)-(50), transcribed as printed ((51) is EQ51 in the next section).
# The closed forms (23), (25), (27), (36), (37) are the records LAW23 ... LAW37 above; the typo
# / error hypotheses about them are collected in STABILITY_CORRECTIONS (each one is checked by
# analysis/lyapunov.py, never assumed).  Sets are sympy Boolean conditions on the state
# (theta = (2n+1) pi is written cos(theta) = -1, theta = (2p+1) pi/2 as cos(theta) = 0).
# Not part of ``ALL`` (the model audit).

k_ray = sp.Symbol("k", real=True)             # slope of the ray y = k x, (47)-(50)


@dataclass(frozen=True)
class PrintedStatement:
    """One printed stability statement.

    Attributes
    ----------
    key : str
    equations : tuple of str
    title : str
    form : {"set", "residual"}
        ``set``: a sympy Boolean condition (membership); ``residual``: ``LHS - RHS``.
    expr : sympy expression or Boolean
    text : str
        The transcription, in plain ASCII.
    corrections : tuple of Correction
    """

    key: str
    equations: tuple[str, ...]
    title: str
    form: str
    expr: object
    text: str
    corrections: tuple[Correction, ...] = field(default_factory=tuple)


STAB28 = PrintedStatement(
    "28", ("28",), "domain D of feasible initial conditions of the swing-up law", "set",
    sp.And(sp.Ne(thetad, 0), sp.Ne(cos(theta), -1)),
    "D = {(theta, thetadot) | thetadot != 0 and theta != (2n+1) pi, n in Z}")
STAB29 = PrintedStatement(
    "29", ("29",), "LaSalle set S = {V_E dot = 0}, claimed S subset of D", "set",
    sp.Or(sp.Eq(thetad, 0), sp.Eq(cos(theta), 0)),
    "S = {(theta, thetadot) | V_E dot = 0} = {thetadot = 0 or theta = (2p+1) pi/2, p in Z}",
    corrections=(Correction("add the factor E of (27): V_E dot = 0 also on E = 0",
                            sp.Or(sp.Eq(thetad, 0), sp.Eq(cos(theta), 0), sp.Eq(E_sw, 0))),))
STAB39 = PrintedStatement(
    "39", ("39",), "LaSalle set S^1 = {V_psi dot = 0}", "set",
    sp.Eq(psid, psi_d_dot_s),
    "S^1 = {(psi, psidot) | V_psi dot = 0} = {(psi, psidot) | psidot = psi_d dot}")
STAB43 = PrintedStatement(
    "43", ("43",), "heading from the nonholonomic constraint", "residual",
    sin(psi) * xd - cos(psi) * yd, "tan psi = ydot/xdot   (cross-multiplied)")
STAB44 = PrintedStatement(
    "44", ("44",), "heading after convergence", "residual",
    sin(psi) * x - cos(psi) * y, "tan psi = tan psi_d = y/x   (cross-multiplied)")
STAB45 = PrintedStatement(
    "45", ("45",), "ray condition", "residual", y * xd - x * yd,
    "y/x = ydot/xdot   (cross-multiplied)")
STAB46 = PrintedStatement(
    "46", ("46",), "ray condition rearranged", "residual", xd * y - yd * x,
    "xdot y - ydot x = 0")
STAB47_50 = PrintedStatement(
    "47-50", ("47", "48", "49", "50"), "motion on the ray y = k x", "residual",
    sp.Matrix([y - k_ray * x, yd - k_ray * xd, ydd - k_ray * xdd, k_ray - sp.tan(psi)]),
    "y = k x,  ydot = k xdot,  yddot = k xddot,  k = tan psi")
STABILITY_STATEMENTS: tuple[PrintedStatement, ...] = (
    STAB28, STAB29, STAB39, STAB43, STAB44, STAB45, STAB46, STAB47_50,
)
# (51) itself, with its hypotheses, is EQ51 below (shared with analysis/floquet.py).
STABILITY_BY_KEY: dict[str, PrintedStatement] = {e.key: e for e in STABILITY_STATEMENTS}
STABILITY_CORRECTIONS: dict[str, tuple[Correction, ...]] = {
    "23": (Correction("overall sign: Edot = -m l [a_l - l psidot^2 sin theta] cos theta "
                      "thetadot (what (18) gives)", -LAW23.expr),),
    "25": (Correction("factor E, as (27) V_E dot = E Edot implies: "
                      "Edot = -m l k_E E thetadot^2 cos^2 theta", E_sw * LAW25.expr),),
    "36": (Correction("unit weight on the rate error, the function whose derivative (37) is: "
                      "V_psi = 1/2 k_psi e_psi^2 + 1/2 e_psidot^2",
                      half * k_psi * e_psi_s**2 + half * e_psidot_s**2),),
    "37": (Correction("derivative of (36) as printed: the second term weighted by k_psidot",
                      k_psi * e_psidot_s * e_psi_s
                      + k_psidot * (psidd - psi_d_ddot_s) * e_psidot_s),),
}
"""Typo / error hypotheses about the printed closed forms LAW23, LAW25, LAW36, LAW37."""


# ================================================================ (51) as printed
# Section 5: after the heading has converged, (47)-(50) put the robot on the ray y = k x,
# k = tan psi, and the control law is said to reduce to the 1-D equation (51).  Transcribed
# exactly as printed: no k_E, the factor 1/(M + m sin^2 theta) under the energy term, the
# Cartesian x with sqrt(k^2 + 1) (so x sqrt(k^2 + 1) = s sign(cos psi) for the distance s
# along the heading).  (51) gives the cart equation only; the pendulum equation on the ray
# is (18) with psidot = 0.  The atom E is the swing-up energy (20) (E - e_ref when an
# energy reference is used).  NOT part of ``ALL``; used by analysis/floquet.py, which
# checks (51) and the hypotheses below against the suite's own reduction of the closed loop.
k_ray = sp.Symbol("k", real=True)  # (50): k = tan psi
_coef51 = M + m * sin(theta)**2
EQ51 = PrintedEquation(
    "51", ("51",), "steady-state 1-D equation on the ray y = k x", "residual",
    ((xdd + k_v * xd + k_p * x) * sp.sqrt(k_ray**2 + 1)
     + E_sw * thetad * cos(theta) / _coef51),
    "(xddot + k_v xdot + k_p x) sqrt(k^2 + 1) = - E thetadot cos(theta) / (M + m sin^2 theta)",
    lead=xdd,
    corrections=(
        Correction("printed law (40), cos(psi) > 0: k_E inserted and 1/(M + m sin^2 theta) "
                   "moved from the energy term to the PD terms",
                   ((xdd + (k_v * xd + k_p * x) / _coef51) * sp.sqrt(k_ray**2 + 1)
                    + k_E * E_sw * thetad * cos(theta))),
        Correction("printed law (40), any heading: as the first hypothesis with sqrt(k^2 + 1) "
                   "read as 1/cos(psi) (the two agree only for cos(psi) > 0; x sqrt(k^2 + 1) "
                   "is the distance along the heading times sign(cos psi))",
                   ((xdd + (k_v * xd + k_p * x) / _coef51) / cos(psi)
                    + k_E * E_sw * thetad * cos(theta))),
        Correction("corrected law (energy term of a_d with the opposite sign), any heading: as "
                   "the second hypothesis with + k_E E thetadot cos(theta) on the right",
                   ((xdd + (k_v * xd + k_p * x) / _coef51) / cos(psi)
                    - k_E * E_sw * thetad * cos(theta))),
    ))
EQ51_PENDULUM = PrintedEquation(
    "51.pendulum", ("18", "51"), "pendulum equation on the ray: (18) with psidot = 0",
    "residual", EQ18.expr.subs(psid, 0),
    "m l^2 thetaddot + m l cos(theta) (xddot cos(psi) + yddot sin(psi)) - m g l sin(theta) = 0",
    lead=thetadd)


# ---------------------------------------------------------------- Section 2 statements
@dataclass(frozen=True)
class PrintedSection2:
    """Section 2's statements about the model, as printed.

    Attributes
    ----------
    M_definition : sympy.Expr
        "M is the total mass of the WMR": the chassis and the two wheels, ``m_c + 2 m_w``.
    configuration_space : tuple of str
        ``SE(2) x S^1 x S^1 x S^1`` (the factors; SE(2) has dimension 3, S^1 dimension 1).
    state_vector : tuple of str
        ``[x, y, psi, phi_r, phi_l, theta, xdot, ydot, psidot, phi_r dot, phi_l dot,
        theta dot]`` (the printed "\\dot \\phi-l" read as phi_l dot).
    constraint_matrix_shape, q_shape : tuple of int
        "A*(q) is a 3x6 matrix and q is a 6x1 column vector" ((14)).
    reduced_configuration_space : tuple of str
        The knife-edge-with-pendulum manifold ``SE(2) x S^1``.
    lda_r, lda_s : tuple of str
        The split ``q = (r, s)`` of the Lagrange-d'Alembert form: the forces enter only
        through ``r`` (the wheel angles, where the torques act, and theta), ``s`` = the
        base pose; the constraints read ``delta s + A delta r = 0``.
    lda_sign : int
        The printed form ``d/dt dL/dr' - dL/dr - f = (+1) A (d/dt dL/ds' - dL/ds)``.
    """

    M_definition: sp.Expr
    configuration_space: tuple[str, ...]
    state_vector: tuple[str, ...]
    constraint_matrix_shape: tuple[int, int]
    q_shape: tuple[int, int]
    reduced_configuration_space: tuple[str, ...]
    lda_r: tuple[str, ...]
    lda_s: tuple[str, ...]
    lda_sign: int
    text: dict[str, str] = field(default_factory=dict)


MANIFOLD_DIMENSIONS: dict[str, int] = {"SE(2)": 3, "S^1": 1}
"""Dimension of each factor of the printed configuration manifolds."""

SECTION2 = PrintedSection2(
    M_definition=m_c + 2 * m_w,
    configuration_space=("SE(2)", "S^1", "S^1", "S^1"),
    state_vector=("x", "y", "psi", "phi_r", "phi_l", "theta", "xd", "yd", "psid", "phird",
                  "phild", "thetad"),
    constraint_matrix_shape=(3, 6), q_shape=(6, 1),
    reduced_configuration_space=("SE(2)", "S^1"),
    lda_r=("phi_r", "phi_l", "theta"), lda_s=("x", "y", "psi"), lda_sign=1,
    text={
        "M": "where M is the total mass of the WMR (Sec. 2, after (16)-(19))",
        "dimensions": "the system evolves on a manifold whose configuration space is SE(2) x "
                      "S^1 x S^1 x S^1, the state vector of the system is [x, y, psi, phi_r, "
                      "phi_l, theta, xdot, ydot, psidot, phi_r dot, phi_l dot, theta dot]; "
                      "A*(q) is a 3x6 matrix and q is a 6x1 column vector (14); the reduced "
                      "system's configuration manifold is SE(2) x S^1 (Sec. 2)",
        "lda": "q = (r, s), the forces enter only through the r coordinates, (14) rewritten "
               "as delta s + A delta r = 0; d/dt dL/dr' - dL/dr - f = A(r, s) (d/dt dL/ds' - "
               "dL/ds), f = (tau_l, tau_r) (Sec. 2)",
    })
"""Section 2's printed statements on the model (checked by :mod:`analysis.studies.section2`)."""

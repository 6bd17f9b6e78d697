"""The one set of sympy symbols shared by the derivation and the printed equations.

Time derivatives are plain symbols (``xd`` is dx/dt, ``xdd`` is d^2x/dt^2) so
that printed and derived expressions can be compared and evaluated without
``Derivative`` objects.  The chain rule ``d/dt f(q, qd) = f_q qd + f_qd qdd``
is applied explicitly by :func:`time_derivative`.
"""

from __future__ import annotations

import sympy as sp

# configuration of the reduced (knife-edge) model and of the full model
x, y, psi, theta, phi_r, phi_l = sp.symbols("x y psi theta phi_r phi_l", real=True)
xd, yd, psid, thetad, phird, phild = sp.symbols("xd yd psid thetad phird phild", real=True)
xdd, ydd, psidd, thetadd, phirdd, phildd = sp.symbols(
    "xdd ydd psidd thetadd phirdd phildd", real=True
)
# minimal (quasi-)velocity: forward speed along the heading, and its rate
v, vd = sp.symbols("v vd", real=True)

# reduced parameters (positive)
M, m, J, l, g = sp.symbols("M m J l g", positive=True)
# wheel-level parameters (positive); h is the constant pivot height (does not enter)
m_c, m_w, J_w1, J_w2, J_c, d, R, m_p, h = sp.symbols(
    "m_c m_w J_w1 J_w2 J_c d R m_p h", positive=True
)

# inputs and constraint forces
F, tau, tau_l, tau_r = sp.symbols("F tau tau_l tau_r", real=True)
lam = sp.Symbol("lambda", real=True)
lam1, lam2, lam3 = sp.symbols("lambda_1 lambda_2 lambda_3", real=True)

# reduced model
Q_RED = [x, y, psi, theta]
QD_RED = [xd, yd, psid, thetad]
QDD_RED = [xdd, ydd, psidd, thetadd]
# full differential-drive model, paper's ordering q = (x, y, psi, phi_r, phi_l, theta)
Q_FULL = [x, y, psi, phi_r, phi_l, theta]
QD_FULL = [xd, yd, psid, phird, phild, thetad]
QDD_FULL = [xdd, ydd, psidd, phirdd, phildd, thetadd]

REDUCED_PARAMS = [M, m, J, l, g]
WHEEL_PARAMS = [m_c, m_w, J_w1, J_w2, J_c, d, R, l, m_p, g]

# minimal state (x, y, psi, theta, v, psid, thetad) and its derivative symbols
NU = [v, psid, thetad]
NUD = [vd, psidd, thetadd]


def time_derivative(expr: sp.Expr, q: list, qd: list, qdd: list) -> sp.Expr:
    """Total time derivative of ``expr(q, qd)`` by the chain rule."""
    out = sp.Integer(0)
    for qi, qdi, qddi in zip(q, qd, qdd, strict=True):
        out += sp.diff(expr, qi) * qdi + sp.diff(expr, qdi) * qddi
    return out


# physical dimensions of every symbol, as powers of (mass, length, time)
DIMENSIONS: dict[sp.Symbol, tuple[int, int, int]] = {
    x: (0, 1, 0), y: (0, 1, 0), psi: (0, 0, 0), theta: (0, 0, 0),
    phi_r: (0, 0, 0), phi_l: (0, 0, 0),
    xd: (0, 1, -1), yd: (0, 1, -1), psid: (0, 0, -1), thetad: (0, 0, -1),
    phird: (0, 0, -1), phild: (0, 0, -1),
    xdd: (0, 1, -2), ydd: (0, 1, -2), psidd: (0, 0, -2), thetadd: (0, 0, -2),
    phirdd: (0, 0, -2), phildd: (0, 0, -2),
    v: (0, 1, -1), vd: (0, 1, -2),
    M: (1, 0, 0), m: (1, 0, 0), J: (1, 2, 0), l: (0, 1, 0), g: (0, 1, -2),
    m_c: (1, 0, 0), m_w: (1, 0, 0), m_p: (1, 0, 0),
    J_w1: (1, 2, 0), J_w2: (1, 2, 0), J_c: (1, 2, 0),
    d: (0, 1, 0), R: (0, 1, 0), h: (0, 1, 0),
    F: (1, 1, -2), tau: (1, 2, -2), tau_l: (1, 2, -2), tau_r: (1, 2, -2),
    lam: (1, 1, -2), lam1: (1, 1, -2), lam2: (1, 1, -2), lam3: (1, 1, -2),
}

"""Code generation of the batch simulator: CasADi functions -> straight-line C + the driver.

The closed-loop right-hand sides, the LQR, the catch value and the wheel
torques are CasADi SX graphs built from the one derivation
(:mod:`models.derivation` -> :mod:`models.dynamics` / :mod:`analysis.control.laws`,
:mod:`analysis.control.lqr`), exported by :class:`casadi.CodeGenerator` as
straight-line C.  :func:`generate_source` appends the *prelude* (the layout
macros of :mod:`analysis.simulation.batch.layout`, the work-array sizes and the
Butcher tables, taken from SciPy's own coefficient tables and written as exact
hexadecimal literals) and the integrator driver ``driver.c`` (package data next
to this module).  The result is one C translation unit that
:mod:`analysis.simulation.batch.build` compiles.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from typing import Any

import casadi as ca
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as d8
from scipy.integrate._ivp.rk import RK45

from analysis.control import laws
from analysis.control import lqr as lqr_mod
from analysis.simulation.batch.layout import (
    NOUT,
    NPAR,
    NSMP,
    NSWL,
    NX,
    OPT_FIELDS,
    OUT_FIELDS,
    PRM_INDEX,
    PRM_LAYOUT,
    SAMPLE_LAYOUT,
    SMP_INDEX,
    SWING_LAWS,
    SWITCH_KINDS,
    SWITCH_LAYOUT,
    SWL_INDEX,
)
from analysis.simulation.batch.vector import vector_function, vector_prelude
from models import derivation
from models import symbols as s
from models.dynamics import functions, sympy_to_casadi

DRIVER_FILE = "driver.c"
"""The C integrator loop, package data of :mod:`analysis.simulation.batch`."""


@lru_cache(maxsize=1)
def casadi_functions() -> dict[str, Any]:
    """The CasADi Functions compiled into the library (built once from the derivation).

    Returns
    -------
    dict
        ``sw_printed``, ``sw_corrected``: ``(x, p, k, e_ref) -> (xdot, u)``;
        ``lqr_rhs``: ``(x, psi_ref, K[2x6], p) -> (xdot, u)``;
        ``catch_v``: ``(x, psi_ref, P[6x6]) -> z' P z``;
        ``catch_vc``: ``(x, P[6x6]) -> z' P z`` at ``psi_ref = psi`` (the heading-free
        catch value ``V_c``; the same expression with ``psi_ref`` replaced by ``x[2]``
        before code generation, so that CasADi folds ``wrap(psi - psi)`` away);
        ``wheel_tq``: ``(u, d, R) -> (tau_l, tau_r)``.
    """
    return _functions()[0]


@lru_cache(maxsize=1)
def last_stage_functions() -> dict[str, Any]:
    """The closed loops with the catch values at the same state, for the last stage of a
    step (its state is the step's ``ynew``, where the events need them): the expressions
    of :func:`casadi_functions` (the same graph nodes), so the shared terms (``sin``/``cos``
    of ``psi`` and ``theta``, ...) are computed once and each output has the bits of its
    own function.

    Returns
    -------
    dict
        ``sw_printed``, ``sw_corrected``: ``(x, p, k, e_ref, P) -> (xdot, u, V_c)``;
        ``lqr_rhs``: ``(x, psi_ref, K, p, P) -> (xdot, u, V_c, V)``.
    """
    return _functions()[1]


@lru_cache(maxsize=1)
def _functions() -> tuple[dict[str, Any], dict[str, Any]]:
    mf = functions()
    X = ca.SX.sym("x", NX)
    P = ca.SX.sym("p", 5)
    K = ca.SX.sym("k", 5)
    EREF = ca.SX.sym("e_ref")
    out: dict[str, Any] = {}
    last: dict[str, Any] = {}
    PSI = ca.SX.sym("psi_ref")
    KM = ca.SX.sym("K", 2, 6)
    PM = ca.SX.sym("P", 6, 6)
    z = lqr_mod.physical_state(X, PSI)
    v_ref = ca.dot(z, PM @ z)
    zc = lqr_mod.physical_state(X, X[2])
    v_c = ca.dot(zc, PM @ zc)
    for law in SWING_LAWS:
        u = laws.law_function(law)(X, P, K, EREF)
        xd = mf.f_min(X, u, P)
        out[f"sw_{law}"] = ca.Function(f"wmr_sw_{law}", [X, P, K, EREF], [xd, u],
                                       ["x", "p", "k", "e_ref"], ["xdot", "u"], {"cse": True})
        last[f"sw_{law}"] = ca.Function(f"wmr_sw_{law}_c", [X, P, K, EREF, PM], [xd, u, v_c],
                                        ["x", "p", "k", "e_ref", "P"], ["xdot", "u", "V_c"],
                                        {"cse": True})
    u = lqr_mod.law_function()(X, PSI, KM, P)
    xd = mf.f_min(X, u, P)
    out["lqr_rhs"] = ca.Function("wmr_lqr_rhs", [X, PSI, KM, P], [xd, u],
                                 ["x", "psi_ref", "K", "p"], ["xdot", "u"], {"cse": True})
    last["lqr_rhs"] = ca.Function("wmr_lqr_rhs_c", [X, PSI, KM, P, PM], [xd, u, v_c, v_ref],
                                  ["x", "psi_ref", "K", "p", "P"], ["xdot", "u", "V_c", "V"],
                                  {"cse": True})
    out["catch_v"] = ca.Function("wmr_catch_v", [X, PSI, PM], [v_ref],
                                 ["x", "psi_ref", "P"], ["V"], {"cse": True})
    out["catch_vc"] = ca.Function("wmr_catch_vc", [X, PM], [v_c],
                                  ["x", "P"], ["V"], {"cse": True})
    U = ca.SX.sym("u", 2)
    D = ca.SX.sym("d")
    RW = ca.SX.sym("R")
    tl, tr = derivation.wheel_torques_from_inputs()
    wt = sympy_to_casadi([tl, tr], [s.F, s.tau, s.d, s.R], [U[0], U[1], D, RW])
    out["wheel_tq"] = ca.Function("wmr_wheel_tq", [U, D, RW], [wt], ["u", "d", "R"], ["tau_lr"])
    return out, last


def _c_array(name: str, a) -> str:
    a = np.asarray(a, dtype=float).ravel()
    body = ", ".join(float(v).hex() for v in a)
    return f"static const double {name}[{a.size}] = {{{body}}};\n"


def butcher_tables() -> str:
    """C arrays of the Butcher tables from SciPy (RK45 class attributes, DOP853 module)."""
    a5 = np.zeros((7, 7))
    a5[:6, :5] = RK45.A
    src = [
        _c_array("RK5_A", a5),  # row s: coefficients of stages 0..s-1 (7x7)
        _c_array("RK5_B", RK45.B),
        _c_array("RK5_C", RK45.C),
        _c_array("RK5_E", RK45.E),
        _c_array("RK5_P", RK45.P),  # 7 x 4, row-major
        _c_array("D8_A", d8.A),  # 16 x 16
        _c_array("D8_B", d8.B),
        _c_array("D8_C", d8.C),
        _c_array("D8_E3", d8.E3),
        _c_array("D8_E5", d8.E5),
        _c_array("D8_D", d8.D),  # 4 x 16
    ]
    return "".join(src)


def driver_source() -> str:
    """The text of the C driver ``driver.c`` (package data)."""
    return resources.files(__package__).joinpath(DRIVER_FILE).read_text()


def prelude(fns: dict[str, Any]) -> str:
    """``#define`` s of the array layouts and work sizes of ``fns``, and the Butcher tables."""
    sz = {"arg": 1, "res": 1, "iw": 1, "w": 1}
    for f in fns.values():
        sz["arg"] = max(sz["arg"], f.sz_arg())
        sz["res"] = max(sz["res"], f.sz_res())
        sz["iw"] = max(sz["iw"], f.sz_iw())
        sz["w"] = max(sz["w"], f.sz_w())
    defines = ["#define WMR_PRELUDE 1", f"#define NX {NX}", f"#define NPAR {NPAR}",
               f"#define NOUT {NOUT}"]
    defines += [f"#define SZ_{k.upper()} {v}" for k, v in sz.items()]
    defines += [f"#define PRM_{n} {PRM_INDEX[n]}" for n, _ in PRM_LAYOUT]
    defines += [f"#define OPT_{n} {i}" for i, n in enumerate(OPT_FIELDS)]
    defines += [f"#define OUT_{n} {i}" for i, n in enumerate(OUT_FIELDS)]
    defines += [f"#define NSMP {NSMP}", f"#define NSWL {NSWL}"]
    defines += [f"#define SMP_{n} {SMP_INDEX[n]}" for n, _ in SAMPLE_LAYOUT]
    defines += [f"#define SWL_{n} {SWL_INDEX[n]}" for n, _ in SWITCH_LAYOUT]
    defines += [f"#define SWITCH_{n.upper()} {i}" for i, n in enumerate(SWITCH_KINDS)]
    return ("\n/* ---- prelude: layouts, work sizes, Butcher tables (generated) ---- */\n"
            + "\n".join(defines) + "\n" + butcher_tables() + "\n")


SQ_HELPER = "casadi_real casadi_sq(casadi_real x) { return x*x;}"
"""CasADi's exported square helper; :func:`inline_helpers` makes it ``static inline``."""


def inline_helpers(code: str) -> str:
    """CasADi's helper ``casadi_sq`` as ``static inline`` (exported, each square was a call
    through the PLT: 2-3 % of the run time in ``perf``; same arithmetic)."""
    if code.count(SQ_HELPER) > 1:
        raise RuntimeError("unexpected CasADi code: casadi_sq defined more than once")
    return code.replace(SQ_HELPER, "static inline " + SQ_HELPER)


VECTOR_FUNCTIONS = {"sw_printed": "vec_sw_printed", "sw_corrected": "vec_sw_corrected",
                    "lqr_rhs": "vec_lqr_rhs"}
"""The closed loops also compiled over the lanes (:mod:`analysis.simulation.batch.vector`;
with the catch values: :func:`last_stage_functions`)."""


def vector_source(fns: dict[str, Any], last: dict[str, Any]) -> str:
    """The lane versions of :data:`VECTOR_FUNCTIONS` and of the last-stage functions
    ``last`` (:func:`last_stage_functions`, named ``vec_<key>_c``), the ``VIN_*``/``VOUT``
    offsets of their inputs and outputs (the driver packs the lanes with them)."""
    parts = [vector_prelude()]
    offs = {}
    for key, name in VECTOR_FUNCTIONS.items():
        src, off_in, off_out = vector_function(fns[key], name, split=True)
        parts.append(src)
        offs[key] = (fns[key], off_in, off_out)
    for key, f in last.items():
        src, off_in, off_out = vector_function(f, f"vec_{key}_c", split=True)
        parts.append(src)
        plain = offs[key]
        if off_in[:len(plain[1])] != plain[1] or off_out[:len(plain[2])] != plain[2]:
            raise RuntimeError(f"the last-stage {key} must extend the inputs and outputs of "
                               "the plain one")
        offs[key + "_c"] = (f, off_in, off_out)
    if offs["sw_printed_c"][1] != offs["sw_corrected_c"][1]:
        raise RuntimeError("the last-stage swing-up laws must have the same inputs")
    defs = []
    for tag, key in (("SW", "sw_corrected"), ("LQR", "lqr_rhs")):
        f, off_in, off_out = offs[key]
        defs.append(f"#define VIN_{tag} {off_in[-1]}")
        defs += [f"#define VIN_{tag}_{f.name_in(i)} {off_in[i]}" for i in range(f.n_in())]
    if offs["sw_printed"][1] != offs["sw_corrected"][1]:
        raise RuntimeError("the swing-up laws must have the same inputs")
    n_out = {offs[k][2][-1] for k in ("sw_printed", "sw_corrected", "lqr_rhs")}
    if len(n_out) != 1:
        raise RuntimeError(f"the lane functions must have the same outputs, got {n_out}")
    defs.append(f"#define VOUT {n_out.pop()}")
    for tag, key in (("SWC", "sw_corrected_c"), ("LQRC", "lqr_rhs_c")):
        f, off_in, off_out = offs[key]
        defs.append(f"#define VIN_{tag} {off_in[-1]}")
        defs.append(f"#define VIN_{tag}_P {off_in[f.index_in('P')]}")
        defs.append(f"#define VOUT_{tag} {off_out[-1]}")
    f, _, off_out = offs["lqr_rhs_c"]
    defs += [f"#define VOUT_{n} {off_out[f.index_out(n)]}" for n in ("V_c", "V")]
    if offs["sw_corrected_c"][2][offs["sw_corrected_c"][0].index_out("V_c")] != \
            off_out[f.index_out("V_c")]:
        raise RuntimeError("the last-stage functions must give V_c in the same row")
    return ("\n/* ---- lane versions of the closed loops (generated) ---- */\n"
            + "\n".join(defs) + "\n" + "".join(parts))


@lru_cache(maxsize=1)
def generate_source() -> str:
    """The complete C source: CasADi-generated functions, the prelude and the driver."""
    fns = casadi_functions()
    cg = ca.CodeGenerator("wmr_batch.c", {"with_header": False, "casadi_real": "double",
                                          "casadi_int": "long long int", "with_export": False,
                                          "verbose": False})
    for f in fns.values():
        cg.add(f)
    return ("/* generated by analysis.simulation.batch.codegen from the CasADi functions of the "
            "derivation and driver.c; do not edit */\n" + inline_helpers(cg.dump())
            + prelude(fns) + vector_source(fns, last_stage_functions()) + driver_source())

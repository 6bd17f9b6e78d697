"""CasADi SX functions -> C over ``WMR_W`` lanes (several trajectories per SIMD register).

:func:`vector_function` replays the instruction list of an ``SXFunction`` (the very graph
that CasADi's own code generator writes as scalar C) as operations on GCC vector types
``vd`` of :data:`LANES` doubles: ``+ - * /`` become single vector instructions, the
elementary functions ``sin``, ``cos``, ``atan2`` the vector functions of glibc's
``libmvec`` when the build has them (``WMR_MVEC``, see
:mod:`analysis.simulation.batch.build`), else a loop over the lanes calling libm.  Each
lane is computed independently of the others, so a trajectory's result does not depend on
its lane or on its neighbours.  :func:`vector_prelude` defines ``vd`` and the lane helpers.
"""

from __future__ import annotations

import casadi as ca

LANES = 4
"""Trajectories per vector (4 doubles: one AVX2 register)."""

_BIN = {"OP_ADD": "({a}+{b})", "OP_SUB": "({a}-{b})", "OP_MUL": "({a}*{b})",
        "OP_DIV": "({a}/{b})"}
_UN = {"OP_NEG": "(-{a})", "OP_SQ": "({a}*{a})", "OP_TWICE": "(2.*{a})", "OP_INV": "(1./{a})",
       "OP_ASSIGN": "{a}"}
_VEC = {"OP_SIN": "V_SIN({a})", "OP_COS": "V_COS({a})", "OP_ATAN2": "V_ATAN2({a}, {b})",
        "OP_FLOOR": "V_FLOOR({a})", "OP_CEIL": "V_CEIL({a})"}
_LANE1 = {"OP_SQRT": "sqrt", "OP_FABS": "fabs", "OP_EXP": "exp", "OP_LOG": "log",
          "OP_TAN": "tan", "OP_ATAN": "atan", "OP_ASIN": "asin", "OP_ACOS": "acos",
          "OP_TANH": "tanh"}
_LANE2 = {"OP_POW": "pow", "OP_CONSTPOW": "pow", "OP_FMOD": "fmod", "OP_FMIN": "fmin",
          "OP_FMAX": "fmax", "OP_COPYSIGN": "copysign", "OP_HYPOT": "hypot"}
_LANEX = {"OP_SIGN": "({a}<0?-1.:({a}>0?1.:{a}))", "OP_LT": "({a}<{b}?1.:0.)",
          "OP_LE": "({a}<={b}?1.:0.)", "OP_EQ": "({a}=={b}?1.:0.)",
          "OP_NE": "({a}!={b}?1.:0.)", "OP_NOT": "({a}==0?1.:0.)",
          "OP_AND": "(({a}!=0&&{b}!=0)?1.:0.)", "OP_OR": "(({a}!=0||{b}!=0)?1.:0.)",
          "OP_IF_ELSE_ZERO": "({a}!=0?{b}:0.)"}


def _op_table() -> dict[int, tuple[str, str]]:
    out = {}
    for table, kind in ((_BIN, "vec"), (_UN, "vec"), (_VEC, "vec"), (_LANE1, "lane1"),
                        (_LANE2, "lane2"), (_LANEX, "lanex")):
        for name, text in table.items():
            if hasattr(ca, name):
                out[getattr(ca, name)] = (kind, text)
    return out


def vector_function(f: ca.Function, name: str, split: bool = False
                    ) -> tuple[str, list[int], list[int]]:
    """C of ``f`` over the lanes: ``static void name(const vd* in, vd* out)``.

    ``in`` holds the nonzeros of all inputs, ``out`` of all outputs, concatenated in
    order (CasADi's column-major order inside a matrix).  Returns the source and the
    offsets of each input and output in ``in`` / ``out`` (last entry: the total).
    ``split``: ``name(const vd* x, const vd* in, vd* o0, vd* o1, vd* o2)`` instead, the
    first input read from ``x`` (its rows in ``in`` unused), the first output written to
    ``o0``, the second to ``o1`` and the others, concatenated, to ``o2`` (the caller's
    arrays themselves: no copies in and out).
    """
    if not f.is_a("SXFunction"):
        f = f.expand()
    ops = _op_table()
    off_in, off_out = [0], [0]
    for i in range(f.n_in()):
        off_in.append(off_in[-1] + f.nnz_in(i))
    for i in range(f.n_out()):
        off_out.append(off_out[-1] + f.nnz_out(i))
    head = ("const vd* restrict x, const vd* restrict in, vd* restrict o0, vd* restrict o1, "
            "vd* restrict o2" if split else "const vd* restrict in, vd* restrict out")
    lines = [f"static void {name}({head}) {{", f"  vd w[{max(1, f.sz_w())}];"]

    def src(i: int, nz: int) -> str:
        return f"x[{nz}]" if split and i == 0 else f"in[{off_in[i] + nz}]"

    def dst(i: int, nz: int) -> str:
        if not split:
            return f"out[{off_out[i] + nz}]"
        return f"o{i}[{nz}]" if i < 2 else f"o2[{off_out[i] - off_out[2] + nz}]"

    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins, outs = list(f.instruction_input(k)), list(f.instruction_output(k))
        if op == ca.OP_INPUT:
            lines.append(f"  w[{outs[0]}] = {src(ins[0], ins[1])};")
        elif op == ca.OP_OUTPUT:
            lines.append(f"  {dst(outs[0], outs[1])} = w[{ins[0]}];")
        elif op == ca.OP_CONST:
            lines.append(f"  w[{outs[0]}] = vbcast({float(f.instruction_constant(k)).hex()});")
        else:
            if op not in ops:
                raise NotImplementedError(f"CasADi operation {op} of {f.name()} has no vector "
                                          "form")
            kind, text = ops[op]
            a, o = f"w[{ins[0]}]", f"w[{outs[0]}]"
            b = f"w[{ins[1]}]" if len(ins) > 1 else ""
            if kind == "vec":
                lines.append(f"  {o} = {text.format(a=a, b=b)};")
            else:
                if kind == "lane1":
                    e = f"{text}({a}[l])"
                elif kind == "lane2":
                    e = f"{text}({a}[l], {b}[l])"
                else:
                    e = text.format(a=f"{a}[l]", b=f"{b}[l]")
                lines.append(f"  {{ vd r; for (int l = 0; l < WMR_W; l++) r[l] = {e}; {o} = r; }}")
    lines.append("}")
    return "\n".join(lines) + "\n", off_in, off_out


def vector_prelude() -> str:
    """``WMR_W``, the vector type ``vd``, ``vbcast`` and ``V_SIN``/``V_COS``/``V_ATAN2``/
    ``V_POW`` (libmvec's AVX2 functions under ``WMR_MVEC``, else lane loops over libm),
    ``V_FLOOR``/``V_CEIL`` (one ``vroundpd`` with AVX, else lane loops; exact either way)."""
    w = LANES
    return f"""
#define WMR_W {w}
typedef double vd __attribute__((vector_size({8 * w})));
static inline vd vbcast(double c) {{ vd z = {{0}}; return z + c; }}
#if defined(WMR_MVEC) && WMR_W == 4
vd _ZGVdN4v_sin(vd); vd _ZGVdN4v_cos(vd); vd _ZGVdN4vv_atan2(vd, vd);
vd _ZGVdN4vv_pow(vd, vd);
#define V_POW(a, b) _ZGVdN4vv_pow(a, b)
#define V_SIN(a) _ZGVdN4v_sin(a)
#define V_COS(a) _ZGVdN4v_cos(a)
#define V_ATAN2(a, b) _ZGVdN4vv_atan2(a, b)
#else
static inline vd v_sin(vd a) {{ vd r; for (int l = 0; l < WMR_W; l++) r[l] = sin(a[l]); return r; }}
static inline vd v_cos(vd a) {{ vd r; for (int l = 0; l < WMR_W; l++) r[l] = cos(a[l]); return r; }}
static inline vd v_atan2(vd a, vd b) {{
  vd r; for (int l = 0; l < WMR_W; l++) r[l] = atan2(a[l], b[l]); return r; }}
static inline vd v_pow(vd a, vd b) {{
  vd r; for (int l = 0; l < WMR_W; l++) r[l] = pow(a[l], b[l]); return r; }}
#define V_POW(a, b) v_pow(a, b)
#define V_SIN(a) v_sin(a)
#define V_COS(a) v_cos(a)
#define V_ATAN2(a, b) v_atan2(a, b)
#endif
#if defined(__AVX__) && WMR_W == 4
/* vroundpd: each lane rounded as floor()/ceil() round it (exact, no inexact flag) */
#define V_FLOOR(a) __builtin_ia32_roundpd256(a, 0x09)
#define V_CEIL(a) __builtin_ia32_roundpd256(a, 0x0a)
#else
static inline vd v_floor(vd a) {{
  vd r; for (int l = 0; l < WMR_W; l++) r[l] = floor(a[l]); return r; }}
static inline vd v_ceil(vd a) {{
  vd r; for (int l = 0; l < WMR_W; l++) r[l] = ceil(a[l]); return r; }}
#define V_FLOOR(a) v_floor(a)
#define V_CEIL(a) v_ceil(a)
#endif
"""

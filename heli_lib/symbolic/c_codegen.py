"""Generator of ``heli_lib/generated/heli3dof.h`` and ``heli3dof.c``: the controller law and
the plant model as dependency-free C99, for real-time targets.

The expressions are the ones the Python modules are generated from
(:func:`heli_lib.symbolic.controller_codegen.function_exprs`,
:func:`heli_lib.symbolic.plant_codegen.plant_exprs`),
with the same common subexpressions and the same per-rig constants hoisted out, printed by
SymPy's C99 code printer. The C needs only ``<math.h>``; a test compiles it with the system
C compiler and compares it with the Python functions.

Listed in :data:`heli_lib.symbolic.codegen.GENERATORS` (``make generate``); ``make c`` runs
only this generator (``python -m heli_lib.symbolic.codegen --only c_codegen``), and
``make c C_OUT=DIR`` (``--out DIR``) writes the two files elsewhere (a Simulink project, a
firmware tree). Build time only: needs SymPy.
"""
from __future__ import annotations

import sympy as sp
from sympy.printing.c import C99CodePrinter

__all__ = ["generate", "HEADER", "SOURCE"]

HEADER, SOURCE = "heli3dof.h", "heli3dof.c"


class _Printer(C99CodePrinter):
    """C99 with small integer powers as products (``pow`` is a library call)."""

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        if e.is_Integer and 2 <= abs(int(e)) <= 4:
            prod = "*".join([self.parenthesize(b, 1000)] * abs(int(e)))
            return f"({prod})" if int(e) > 0 else f"(1.0/({prod}))"
        return super()._print_Pow(expr)


_P = _Printer()


def _function(name: str, doc: str, inputs, outputs: tuple[str, list], decls=None) -> tuple[str, str]:
    """(prototype, definition) of ``void name(const double a[n], ..., double out[m])``.

    ``inputs``: pairs (argument name, its symbols); ``outputs``: (argument name, exprs).
    """
    oname, exprs = outputs
    args = [f"const double {a}[{len(syms)}]" for a, syms in inputs] + \
           [f"double {oname}[{len(exprs)}]"]
    proto = f"void {name}({', '.join(args)})"
    repl, red = sp.cse(list(exprs), symbols=sp.numbered_symbols("_c"))
    body = []
    for a, syms in inputs:
        used = set().union(*(e.free_symbols for _, e in repl), *(e.free_symbols for e in red))
        for i, s in enumerate(syms):
            if s in used:
                body.append(f"    const double {s} = {a}[{i}];")
    for sym, e in repl:
        body.append(f"    const double {sym} = {_P.doprint(e)};")
    for i, e in enumerate(red):
        body.append(f"    {oname}[{i}] = {_P.doprint(e)};")
    comment = "\n".join(f" * {ln}".rstrip() for ln in doc.split("\n"))
    return (f"/*\n{comment}\n */\n{proto};\n", f"{proto}\n{{\n" + "\n".join(body) + "\n}\n")


def _functions():
    from .controller_codegen import CONTROL_OUTPUTS, _args, function_exprs, hoist_constants
    from .plant_codegen import plant_exprs

    args = _args()
    fx = function_exprs()
    an, law, doc = fx["control_law"]
    consts = set(args["c"][1]) | set(args["k"][1])
    names, values, rest = hoist_constants(law, consts)
    p, kvals, ksyms, terms = plant_exprs()
    c_names = ", ".join(str(s) for s in args["c"][1])
    k_names = ", ".join(str(s) for s in args["k"][1])
    return [
        ("HELI_N_C", len(args["c"][1]), "coefficients of (27)"),
        ("HELI_N_KC", len(names), "per-rig constants of the controller law"),
        ("HELI_N_PLANT_K", len(ksyms), "per-rig constants of the plant model"),
        ("HELI_N_PARAMS", len(p), "parameters, in the order of heli_lib.params.PARAM_NAMES"),
    ], [
        _function("heli_coefficients",
                  f"Coefficients c = ({c_names}) of the simplified model (27) from the\n"
                  f"parameter vector p (heli_lib.params.PARAM_NAMES order).",
                  [("p", args["p"][1])], ("c", fx["coefficients"][1])),
        _function("heli_control_constants",
                  f"Per-rig constants kc of heli_control_law from c and the gains\n"
                  f"k = ({k_names}); compute once.",
                  [("c", args["c"][1]), ("k", args["k"][1])], ("kc", values)),
        _function("heli_control_law",
                  f"{doc}\nout = ({', '.join(CONTROL_OUTPUTS)}); q, dq: angles and rates; "
                  f"xi = (e1I, e2I);\nr1, r2: jets (y, y', ..., y'''') of travel and elevation; "
                  f"kc from heli_control_constants.\nThrusts: F_b = (u1 + u2)/2, "
                  f"F_f = (u1 - u2)/2.",
                  [args["q"], args["dq"], args["xi"], args["r1"], args["r2"], ("kc", names)],
                  ("out", rest)),
        _function("heli_plant_constants",
                  "Monomial coefficients k of the full model's D, g, B from p; compute once.",
                  [("p", p)], ("k", list(kvals))),
        _function("heli_plant_terms",
                  "Full model at (q, dq): out = (D11, D12, D13, D22, D23, D33, h1, h2, h3,\n"
                  "B11, B12, B21, B22, B31, B32), D q'' = B F - h + friction,\n"
                  "h = C(q, dq) dq + g(q), F = (F_b, F_f).",
                  [args["q"], args["dq"], ("k", ksyms)], ("out", terms)),
    ]


def generate() -> dict[str, str]:
    """file name -> text of the C header and source."""
    consts, funcs = _functions()
    note = ("Generated by heli_lib.symbolic.c_codegen from the SymPy derivation of heli_lib;\n"
            " * do not edit: run `make c`. C99, needs only <math.h> (link with -lm).")
    guard = "HELI3DOF_H"
    defines = "\n".join(f"#define {n} {v}  /* {what} */" for n, v, what in consts)
    header = (f"/* Quanser 3-DOF helicopter: flatness-based controller law (29), (32) and full\n"
              f" * model, as in the paper of Kiefer, Kugi and Kemmetmueller (NOLCOS 2004).\n"
              f" * {note}\n */\n#ifndef {guard}\n#define {guard}\n\n{defines}\n\n"
              f"#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n"
              + "\n".join(proto for proto, _ in funcs)
              + f"\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {guard} */\n")
    source = (f"/* {note}\n */\n#include <math.h>\n\n#include \"{HEADER}\"\n\n"
              + "\n".join(body for _, body in funcs))
    return {HEADER: header, SOURCE: source}

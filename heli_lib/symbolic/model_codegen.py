"""Generator of ``heli_lib/generated/model_math.py`` (scalar, lumped) and ``model_numpy.py`` (arrays).

``model_math`` takes the lumped coefficients ``k = lumped_parameters(p)``, computed once per
rig, so that one evaluation costs a few microseconds. ``model_numpy`` takes the parameter
vector ``p`` itself (shape (38,) or (38, N)) and arrays q of shape (3, N) for batched runs.
"""
from __future__ import annotations

import sympy as sp

from . import model as M
from .codegen import function_source, module_header
from .lumped import Lumper


def _exprs():
    q, dq = M.coordinates()
    D = M.mass_matrix()
    C = M.coriolis_matrix()
    g = M.gravity_vector()
    h = (C * sp.Matrix(dq) + g).applyfunc(sp.expand)
    return {
        "mass_matrix": (("q",), D.tolist(), "D(q), eq. (12)."),
        "coriolis_matrix": (("q", "dq"), C.tolist(), "C(q, dq) with C_ij = Γ_ijk dq_k."),
        "gravity_vector": (("q",), list(g), "g(q) = dU/dq."),
        "bias_forces": (("q", "dq"), list(h), "C(q, dq) dq + g(q)."),
        "input_matrix": (("q",), M.input_matrix().tolist(), "B(q): Q = B [F_b, F_f], eqs. (20)-(21)."),
        "input_matrix_modified": (("q",), M.input_matrix(modified=True).tolist(),
                                  "B(q) of the modified forces (25)."),
        "potential_energy": (("q",), M.potential_energy(), "U(q)."),
    }


def _math_module() -> str:
    q, dq = M.coordinates()
    p = list(M.parameter_symbols().values())
    lump = Lumper(q, dq)
    # all expressions first, so that every function unpacks the same complete k
    rewritten = {name: (args, lump.rewrite_all(expr), doc) for name, (args, expr, doc) in _exprs().items()}
    funcs = []
    for name, (args, expr, doc) in rewritten.items():
        argsyms = [("q", q) if a == "q" else ("dq", dq) for a in args]
        funcs.append(function_source(name, argsyms + [("k", lump.symbols)], expr, doc, "math"))
    head = function_source(
        "lumped_parameters", [("p", p)], list(lump.coefficients),
        "The lumped coefficients k(p) that the other functions take; compute once per rig.", "math")
    doc = ("The helicopter model on scalars (math). q, dq are (q1, q2, q3); k = lumped_parameters(p)\n"
           "with p the parameter vector in PARAM_NAMES order.")
    return module_header(doc, "math") + f"\nN_LUMPED = {len(lump.symbols)}\n\n\n" + "\n\n".join([head] + funcs)


def _numpy_module() -> str:
    q, dq = M.coordinates()
    p = list(M.parameter_symbols().values())
    funcs = []
    for name, (args, expr, doc) in _exprs().items():
        argsyms = [("q", q) if a == "q" else ("dq", dq) for a in args]
        funcs.append(function_source(name, argsyms + [("p", p)], expr, doc, "numpy"))
    doc = ("The helicopter model on arrays (numpy), for batched runs: q, dq of shape (3, N) or (3,),\n"
           "p the parameter vector in PARAM_NAMES order, shape (38,) or (38, N). Entries that do not\n"
           "depend on the inputs come back as scalars: wrap results with numpy.broadcast_arrays.")
    return module_header(doc, "numpy") + "\n\n" + "\n\n".join(funcs)


def generate() -> dict[str, str]:
    return {"model_math.py": _math_module(), "model_numpy.py": _numpy_module()}

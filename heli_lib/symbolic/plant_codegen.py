"""Generator of ``heli_lib/generated/plant_math.py`` and ``plant_numpy.py``: the simulator's
fast form of the full model.

The general model code (``model_math.py``) keeps all 38 parameters symbolic in every
evaluation; its ``C(q, q') q'`` alone costs tens of microseconds in Python. The simulator
evaluates the dynamics four times per millisecond, so it splits the work:

1. ``plant_constants(p)``, once per parameter set: every entry of D(q), g(q) and B(q) is a
   polynomial in ``sin q2, cos q2, sin q3, cos q3`` (D does not depend on q1); the
   coefficients of its monomials depend on the parameters only and become a constant vector
   ``k``.
2. ``plant_terms(q, dq, k)``, per evaluation: D(q), its partial derivatives ``∂D/∂q2`` and
   ``∂D/∂q3`` (the monomials differentiated, coefficients unchanged), g(q), B(q), and the
   Coriolis/centrifugal forces from the identity

       C(q, q') q' = Ḋ q' - ½ ∂/∂q (q'ᵀ D q'),   Ḋ = ∂D/∂q2 q2' + ∂D/∂q3 q3',

   which is the Christoffel form (eq. 4) written with D's derivatives (a test compares it
   with ``model_math.bias_forces``).

This module needs SymPy and is used only by ``python -m heli_lib.symbolic.codegen``.
"""
from __future__ import annotations

import sympy as sp

from . import model as M
from .codegen import function_source, module_header
from .lumped import Lumper


def _build():
    q, dq = M.coordinates()
    P = M.parameter_symbols()
    D = M.mass_matrix()
    g = M.gravity_vector()
    B = M.input_matrix()
    # D, g and B as sums of lumped parameter coefficients times trigonometric monomials;
    # the derivatives of D act on the monomials only (the coefficients are constants)
    lump = Lumper(q, [])
    Dv = D.applyfunc(lump.rewrite)
    D2, D3 = Dv.diff(q[1]), Dv.diff(q[2])
    gv = [lump.rewrite(e) for e in g]
    Bv = [[lump.rewrite(B[i, j]) for j in range(2)] for i in range(3)]
    dq = sp.Matrix(dq)
    Ddot = D2 * dq[1] + D3 * dq[2]
    quad = [sp.Integer(0), (dq.T * D2 * dq)[0, 0], (dq.T * D3 * dq)[0, 0]]
    h = [(Ddot * dq)[i] - quad[i] / 2 + gv[i] for i in range(3)]
    p = [P[n] for n in P]
    return p, lump.coefficients, lump.symbols, Dv, h, Bv


def plant_exprs():
    """``(p, consts, ksyms, out_exprs)``: parameter symbols, the monomial coefficients k in
    p, their symbols, and the 15 outputs of ``plant_terms`` in k, q, q' (also printed as C
    by :mod:`heli_lib.symbolic.c_codegen`)."""
    p, consts, ksyms, Dv, h, Bv = _build()
    out_exprs = [Dv[0, 0], Dv[0, 1], Dv[0, 2], Dv[1, 1], Dv[1, 2], Dv[2, 2],
                 h[0], h[1], h[2], Bv[0][0], Bv[0][1], Bv[1][0], Bv[1][1], Bv[2][0], Bv[2][1]]
    return p, consts, ksyms, out_exprs


def generate() -> dict[str, str]:
    """Both plant modules: file name -> source."""
    q, dq = M.coordinates()
    p, consts, ksyms, out_exprs = plant_exprs()
    files = {}
    for module in ("math", "numpy"):
        kind = "scalars (math)" if module == "math" else "arrays (numpy, elementwise)"
        doc = (f"The simulator's fast full model on {kind}, from heli_lib.symbolic.plant_codegen.\n\n"
               "plant_constants(p) -> k once per parameter vector p (PARAM_NAMES order);\n"
               "plant_terms(q, dq, k) -> (D11, D12, D13, D22, D23, D33, h1, h2, h3,\n"
               "B11, B12, B21, B22, B31, B32) with h = C(q, dq) dq + g(q) and B the input\n"
               "matrix of the original forces (20)")
        src = [module_header(doc, module)]
        src.append(function_source("plant_constants", [("p", p)], list(consts),
                                   "Monomial coefficients k of D, g, B (depend on p only).",
                                   module))
        src.append(function_source("plant_terms", [("q", list(q)), ("dq", list(dq)),
                                                    ("k", ksyms)], out_exprs,
                                   "D entries, h = C dq + g, B entries at (q, dq).", module))
        files[f"plant_{module}.py"] = src[0] + "\n\n" + "\n\n".join(src[1:])
    return files


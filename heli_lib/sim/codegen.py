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

from ..symbolic import model as M
from ..symbolic.codegen import function_source, module_header

# Names in the generated code; monomials m_abcd = s2**a c2**b s3**c c3**d.
_TRIG = sp.symbols("s2 c2 s3 c3", real=True)


def _poly_terms(expr, q):
    """Monomials of expr in (sin q2, cos q2, sin q3, cos q3): list of (exponents, coeff)."""
    s2, c2, s3, c3 = _TRIG
    sub = {sp.sin(q[1]): s2, sp.cos(q[1]): c2, sp.sin(q[2]): s3, sp.cos(q[2]): c3}
    e = sp.expand(sp.expand(expr).subs(sub))
    left = e.free_symbols & set(q)
    if left:
        raise ValueError(f"not a polynomial in sin/cos of q2, q3: depends on {left}")
    if e == 0:
        return []
    return sp.Poly(e, *_TRIG).terms()


def _monomial(exps):
    out = sp.Integer(1)
    for s, n in zip(_TRIG, exps):
        out *= s**n
    return out


def _dmonomial(exps, which):
    """d/dq of a monomial for q = q2 (which = 0) or q3 (which = 1): d sin = cos, d cos = -sin."""
    a = list(exps)
    si, ci = (0, 1) if which == 0 else (2, 3)
    s, c = _TRIG[si], _TRIG[ci]
    rest = [n if j not in (si, ci) else 0 for j, n in enumerate(a)]
    base = _monomial(rest)
    ns, nc = a[si], a[ci]
    # d(s^ns c^nc) = ns s^(ns-1) c^(nc+1) - nc s^(ns+1) c^(nc-1)
    return base * (ns * s**max(ns - 1, 0) * c**(nc + 1) - nc * s**(ns + 1) * c**max(nc - 1, 0))


def _build():
    q, dq = M.coordinates()
    P = M.parameter_symbols()
    D = M.mass_matrix()
    g = M.gravity_vector()
    B = M.input_matrix()
    consts: list[sp.Expr] = []
    ksyms: list[sp.Symbol] = []

    def coeff_symbol(c):
        # identical coefficients share one constant
        for kk, cc in zip(ksyms, consts):
            if sp.expand(cc - c) == 0:
                return kk
        k = sp.Symbol(f"k{len(consts)}", real=True)
        consts.append(c)
        ksyms.append(k)
        return k

    def fast(expr):
        terms = _poly_terms(expr, q)
        val = sum((coeff_symbol(c) * _monomial(e) for e, c in terms), sp.Integer(0))
        d2 = sum((coeff_symbol(c) * _dmonomial(e, 0) for e, c in terms), sp.Integer(0))
        d3 = sum((coeff_symbol(c) * _dmonomial(e, 1) for e, c in terms), sp.Integer(0))
        return val, sp.expand(d2), sp.expand(d3)

    Dv = sp.zeros(3, 3)
    D2 = sp.zeros(3, 3)
    D3 = sp.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            Dv[i, j], D2[i, j], D3[i, j] = fast(D[i, j])
            Dv[j, i], D2[j, i], D3[j, i] = Dv[i, j], D2[i, j], D3[i, j]
    gv = [fast(g[i])[0] for i in range(3)]
    Bv = [[fast(B[i, j])[0] for j in range(2)] for i in range(3)]
    v = sp.Matrix(dq)
    Ddot = D2 * dq[1] + D3 * dq[2]
    quad = [sp.Integer(0), (v.T * D2 * v)[0, 0], (v.T * D3 * v)[0, 0]]
    h = [(Ddot * v)[i] - quad[i] / 2 + gv[i] for i in range(3)]
    p = [P[n] for n in P]
    return p, consts, ksyms, Dv, h, Bv


def generate() -> dict[str, str]:
    """Both plant modules: file name -> source."""
    q, dq = M.coordinates()
    p, consts, ksyms, Dv, h, Bv = _build()
    s2, c2, s3, c3 = _TRIG
    out_exprs = [Dv[0, 0], Dv[0, 1], Dv[0, 2], Dv[1, 1], Dv[1, 2], Dv[2, 2],
                 h[0], h[1], h[2], Bv[0][0], Bv[0][1], Bv[1][0], Bv[1][1], Bv[2][0], Bv[2][1]]
    trig = {s2: sp.sin(q[1]), c2: sp.cos(q[1]), s3: sp.sin(q[2]), c3: sp.cos(q[2])}
    out_exprs = [e.subs(trig) for e in out_exprs]
    files = {}
    for module in ("math", "numpy"):
        kind = "scalars (math)" if module == "math" else "arrays (numpy, elementwise)"
        doc = (f"The simulator's fast full model on {kind}, from heli_lib.sim.codegen.\n\n"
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


if __name__ == "__main__":  # pragma: no cover - regenerate only the plant modules
    from ..symbolic.codegen import GENERATED_DIR

    for name, text in generate().items():
        (GENERATED_DIR / name).write_text(text)
        print(f"wrote heli_lib/generated/{name}")

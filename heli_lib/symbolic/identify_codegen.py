"""Generator of ``heli_lib/generated/identify_numpy.py``: the regressor and the model in θ.

Build time (SymPy). The generated module gives the identification runtime, on numpy arrays:

- ``BASE_NAMES``: the base parameters θ (:func:`~heli_lib.symbolic.identify.base_parameters`),
- ``base_parameters(p, K_f, fr)``: θ of a rig from its physical parameters,
- ``regressor(q, dq, ddq, V, sgn)``: the rows of Y_b, with E = Y_b θ = 0 along a motion,
- ``mass_matrix(q, th)``, ``bias_forces(q, dq, th)``, ``input_matrix(q, th)``: D(q),
  C q' + g and B K_f of the model written in θ (friction, linear in θ, is added by the
  simulator), for output-error simulation with estimated base parameters,
- ``CONTROLLER_WEIGHTS``: each coefficient the controller needs as weights on θ.
"""
from __future__ import annotations

import sympy as sp

from . import identify as S
from . import model as M
from .codegen import function_source, module_header


def _theta_symbols(n: int):
    return sp.symbols(f"th0:{n}", real=True)


def _source() -> str:
    base = S.base_parameters()
    q, dq = M.coordinates()
    ddq, V, sgn = S.signal_symbols()
    th = _theta_symbols(base.rank)
    Yb = base.regressor()
    E = (Yb * sp.Matrix(th)).applyfunc(sp.expand)
    zero = {**{x: 0 for x in ddq}, **{x: 0 for x in V}, **{x: 0 for x in sgn}}
    fr = S.friction_symbols()
    # friction enters E as b_i dq_i + c_i sgn_i: drop it from the bias (the simulator adds it)
    fr_idx = [base.names.index(n) for n in S.FRICTION_NAMES]
    nofr = {th[i]: 0 for i in fr_idx}
    Dm = sp.Matrix(3, 3, lambda i, j: E[i].diff(ddq[j]))
    h = sp.Matrix([E[i].xreplace(zero).xreplace(nofr) for i in range(3)])
    BK = sp.Matrix(3, 2, lambda i, j: -E[i].diff(V[j]))
    p = list(M.parameter_symbols().values())
    thk = S.thrust_symbol()
    funcs = [
        function_source("base_parameters", [("p", p), ("K_f", [thk]), ("fr", list(fr))],
                        list(base.theta), "θ(p): the base parameters of a rig (p in PARAM_NAMES "
                        "order, fr = viscous b1..b3 then Coulomb c1..c3).", "numpy"),
        function_source("regressor", [("q", q), ("dq", dq), ("ddq", ddq), ("V", V), ("sgn", sgn)],
                        Yb.tolist(), "Y_b: three rows of BASE_NAMES columns; E = Y_b θ.", "numpy"),
        function_source("mass_matrix", [("q", q), ("th", th)], Dm.tolist(),
                        "D(q) in θ.", "numpy"),
        function_source("bias_forces", [("q", q), ("dq", dq), ("th", th)], list(h),
                        "C(q, dq) dq + g(q) in θ (no friction).", "numpy"),
        function_source("input_matrix", [("q", q), ("th", th)], BK.tolist(),
                        "B(q) K_f in θ: generalized forces per motor volt.", "numpy"),
    ]
    weights = S.controller_combinations()
    wl = ",\n".join(f"    {n!r}: ({', '.join(repr(float(x)) for x in w)},)" for n, w in weights.items())
    names = ",\n".join(f"    {n!r}" for n in base.names)
    doc = ("The identification model on arrays (numpy): the base parameters θ, the regressor\n"
           "E = Y_b θ of D q'' + C q' + g + friction - B K_f V, and D, C q' + g, B K_f in θ.\n"
           "Arguments are sequences of floats or arrays of one shape; constant entries come\n"
           "back as scalars (wrap with numpy.broadcast_arrays).")
    head = (module_header(doc, "numpy")
            + f"\nBASE_NAMES = (\n{names},\n)\n\nN_BASE = {base.rank}\n"
            + f"\nGAUGE = {S.GAUGE!r}\n\nFRICTION_NAMES = {S.FRICTION_NAMES!r}\n"
            + f"\n#: Each coefficient the controller needs, c = w · θ (weights on BASE_NAMES).\n"
            + f"CONTROLLER_WEIGHTS = {{\n{wl},\n}}\n\n\n")
    return head + "\n\n".join(funcs)


def generate() -> dict[str, str]:
    return {"identify_numpy.py": _source()}

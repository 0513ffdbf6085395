"""Generator of ``heli_lib/generated/controller_math.py`` and ``controller_numpy.py``.

Listed in :data:`heli_lib.symbolic.codegen.GENERATORS`; ``make generate`` writes the files.
The generated functions take the named coefficients ``c = coefficients(p)`` of (27)
(computed once per rig), so one controller evaluation is a few hundred float operations.
The controller evaluates u1, then u1', then u2 in one function: u1 and u1' are substituted
into the later laws and common subexpression elimination shares them.

Every function of the paper's (27) has a twin with the suffix ``_ext`` for the extended
(27) of :mod:`heli_lib.symbolic.simplified`: it takes ``ce`` (the ten coefficients
:data:`~heli_lib.symbolic.simplified.EXTENDED_NAMES`) instead of ``c`` and the known joint
torques ``tau = (tau1, tau1', tau1'', tau2, tau2', tau2'', tau3)`` (``simplified_rhs_ext``:
``tau = (tau1, tau2, tau3)``). The paper's functions stay as they were, so a symmetric rig
runs exactly the code it always ran.
"""
from __future__ import annotations

import sympy as sp

from . import model as M
from .codegen import function_source, module_header
from . import simplified as S
from . import controller as SC
from . import flat as SF
from .jets import gain_symbols, integrator_symbols, reference_jets

__all__ = ["generate", "function_exprs", "hoist_constants", "fold_constants", "CONTROL_OUTPUTS",
           "FLAT_OUTPUTS"]

CONTROL_OUTPUTS = ("u1", "u2", "w", "e1dd", "e1ddd", "c2", "c3")
FLAT_OUTPUTS = ("dq3", "ddq3", "u1", "u2", "dR_dq3")


def _args():
    q, dq = M.coordinates()
    c = list(S.coefficient_symbols().values())
    r1, r2 = reference_jets()
    k1, k2 = gain_symbols()
    t1, t2, t3 = S.torque_jets()
    return {
        "q": ("q", list(q)), "dq": ("dq", list(dq)), "xi": ("xi", list(integrator_symbols())),
        "r1": ("r1", list(r1[:5])), "r2": ("r2", list(r2[:5])), "c": ("c", c),
        "ce": ("ce", list(S.extended_coefficient_symbols().values())),
        "tau": ("tau", [*t1[:3], *t2[:3], t3[0]]), "taus": ("tau", [t1[0], t2[0], t3[0]]),
        "k": ("k", list(k1) + list(k2)), "u": ("u", list(S.input_symbols())),
        "q3": ("q3", [q[2]]),
        "p": ("p", list(M.parameter_symbols().values())),
    }


# torque arguments of the _ext twins, where not the full jets ``tau``
_TORQUE_ARGS = {"simplified_rhs": ("taus",), "u2_factor": ()}


def function_exprs() -> dict[str, tuple[tuple[str, ...], list, str]]:
    """name -> (argument names, expressions, docstring) of every generated function."""
    defs = S.coefficient_definitions()
    out = {
        "coefficients": (("p",), [defs[n] for n in S.COEFFICIENT_NAMES],
                         "Named coefficients (a1, a2, a3, d11, d22, d33, a_x, a_y) of (27) from p."),
        "asymmetry_coefficients": (("p",), [defs[n] for n in S.ASYMMETRY_NAMES],
                                   "(a4, a_dy) = (g m3 y3, (a_y4 - a_y5)/2) of the extended (27) from p."),
        "structure_residual": (("p",), S.structure_coefficients(),
                               "Parameter combinations that must vanish for (27) (y3 term, a_y4 - a_y5)."),
    }
    out.update(_law_exprs(extended=False))
    out.update({f"{name}_ext": (tuple("ce" if a == "c" else a for a in an) + extra, e,
                                d + " Extended (27): ce = EXTENDED_NAMES coefficients, tau the joint torques.")
                for name, (an, e, d) in _law_exprs(extended=True).items()
                for extra in [_TORQUE_ARGS.get(name, ("tau",))]})
    args = _args()
    for name, (an, e, _) in out.items():
        known = {s for a in an for s in args[a][1]}
        free = set().union(*(sp.sympify(x).free_symbols for x in (e if isinstance(e, list) else [e])))
        if not free <= known:  # a symbol the function does not take: a derivation error
            raise RuntimeError(f"generated {name} would need {sorted(map(str, free - known))}")
    return out


def _law_exprs(extended: bool) -> dict[str, tuple[tuple[str, ...], list, str]]:
    """The laws of (27) (``extended``: of the extended (27)), by generated function name."""
    u1, _ = S.input_symbols()
    u1d, _ = SC.signal_symbols()
    _, U1 = SC.elevation_law(extended)
    U1d, _ = SC.u1_derivatives(extended)
    U2, _ = SC.travel_law(extended)
    w = SC.u2_coefficient(extended)
    q1dd, q1ddd, _ = SC.travel_derivatives(extended)
    r1 = reference_jets()[0]

    v2s, v2ds, v2dds = SC.elevation_symbols()
    v2, v2d, v2dd = SC.elevation_signals()

    def closed(e):  # substitute in dependency order: u1' contains u1, all contain v2...
        e = e.xreplace({u1d: U1d}).xreplace({u1: U1})
        return e.xreplace({v2dds: v2dd}).xreplace({v2ds: v2d}).xreplace({v2s: v2})

    q3d = SF.pitch_rate_symbol()
    q3d_e, q3dd_e = SF.pitch_derivatives(extended)
    q3dd = sp.Symbol("q3dd", real=True)
    U1f = SF.flat_thrust_sum(extended)
    U2f = SF.flat_thrust_difference(extended).xreplace({q3dd: q3dd_e}).xreplace({q3d: q3d_e})
    R = SF.implicit_equation(extended)
    q, _ = M.coordinates()
    out = {
        "simplified_rhs": (("q", "u", "c"), list(S.simplified_dynamics(extended)),
                           "Accelerations of the simplified model (27); u = (u1, u2)."),
        "control_law": (("q", "dq", "xi", "r1", "r2", "c", "k"),
                        [closed(U1), closed(U2), closed(w), closed(q1dd - r1[2]),
                         closed(q1ddd - r1[3]), sp.cos(q[1]), sp.cos(q[2])],
                        "(u1, u2, w, e1dd, e1ddd, cos q2, cos q3) of the controller (29), (32): w = a_x u1 + a3 s2 s3^2, e1dd, e1ddd = 2nd, 3rd derivative of e1."),
        "flat_residual": (("q3", "r1", "r2", "c"), R, "R(q3; y) of the implicit pitch equation."),
        "flat_state": (("q3", "r1", "r2", "c"),
                       [q3d_e, q3dd_e.xreplace({q3d: q3d_e}), U1f, U2f, R.diff(q[2])],
                       "(dq3, ddq3, u1, u2, dR/dq3) of the flat parametrization at a root q3."),
    }
    # the factor w of the u2 coefficient (the singularity), for the feasibility check
    out["u2_factor"] = (("q", "u", "c"), w, "w (factor of the u2 coefficient of (32)) at q, u = (u1, u2).")
    return out


def hoist_constants(exprs: list, constants: set) -> tuple[list, list, list]:
    """Split ``exprs`` into per-rig constants and the rest.

    Common subexpressions that depend on ``constants`` only (1/a_x, d22 k21, k21 - k22², ...)
    are computed once per rig instead of at every sample. Returns ``(names, values, rest)``:
    symbols of the hoisted constants (including the raw constants still used), their
    expressions in ``constants``, and ``exprs`` rewritten in those symbols.

    >>> a, b, x = sp.symbols("a b x")
    >>> hoist_constants([x / (a * b) + 1 / (a * b)], {a, b})
    ([kc0], [1/(a*b)], [kc0*x + kc0])
    """
    repl, red = sp.cse(exprs, symbols=sp.numbered_symbols("_h"))
    hoisted, known, rest_repl = {}, set(constants), []
    for sym, e in repl:
        if e.free_symbols <= known:
            hoisted[sym] = e
            known.add(sym)
        else:
            rest_repl.append((sym, e))
    for sym, e in reversed(rest_repl):
        red = [r.xreplace({sym: e}) for r in red]
    names = [sp.Symbol(f"kc{i}", real=True) for i in range(len(hoisted))]
    ren = dict(zip(hoisted, names))
    values = []
    for sym, e in hoisted.items():  # expand earlier hoisted symbols into constants
        for prev, pe in hoisted.items():
            if prev == sym:
                break
            e = e.xreplace({prev: pe})
        values.append(e)
    rest = [r.xreplace(ren) for r in red]
    # constant factors and terms left inside the per-sample expressions (-k20 in
    # -k20 e2I, a_x kc1 in a_x kc1 dq3 ...) become per-rig constants too
    rest, folded = fold_constants(rest, set(names) | set(constants))
    start = len(names)
    expand = dict(zip(names, values))
    for i, (sym, e) in enumerate(folded.items()):
        names.append(sp.Symbol(f"kc{start + i}", real=True))
        values.append(e.xreplace(expand))
    rest = [r.xreplace({sym: n for sym, n in zip(folded, names[start:])}) for r in rest]
    used = sorted({s for r in rest for s in r.free_symbols} & set(constants), key=str)
    return names + used, values + used, rest


def fold_constants(exprs: list, constants: set) -> tuple[list, dict]:
    """Group the constant factors of every product, and the constant terms of every sum,
    of ``exprs`` into one new symbol each.

    Returns the rewritten expressions and ``{new symbol: the group it stands for}``; a
    group that is a single symbol or a number stays as it is, a lone negated symbol
    (``-k20``) becomes a new constant, so the evaluation saves the negation too.

    >>> a, b, x, y = sp.symbols("a b x y")
    >>> fold_constants([-a * b * x + a * y + 2 * a * b], {a, b})
    ([_k0*x + _k1 + a*y], {_k0: -a*b, _k1: 2*a*b})
    """
    groups: dict = {}

    def fold(e):
        if e.is_Atom:
            return e
        args = [fold(a) for a in e.args]
        if e.is_Mul or e.is_Add:
            const = [a for a in args if a.free_symbols <= constants]
            var = [a for a in args if not a.free_symbols <= constants]
            if var and (len(const) >= 2 or (len(const) == 1 and not const[0].is_Atom)):
                g = e.func(*const)
                if not g.is_Number:
                    if g not in groups:
                        groups[g] = sp.Symbol(f"_k{len(groups)}", real=True)
                    return e.func(groups[g], *var)
        return e.func(*args)

    out = [fold(e) for e in exprs]
    return out, {sym: g for g, sym in groups.items()}


def _fast_control(kind: str, suffix: str = "") -> list[str]:
    args = _args()
    an, exprs, doc = function_exprs()["control_law" + suffix]
    c = "ce" if suffix else "c"
    consts = set(args[c][1]) | set(args["k"][1])
    names, values, rest = hoist_constants(exprs, consts)
    head = function_source(f"control_constants{suffix}", [args[c], args["k"]], values,
                           f"Per-rig constants kc of control_law_fast{suffix} from {c} and k; compute once.",
                           kind)
    state = [args[a] for a in an[:5]] + ([args["tau"]] if suffix else [])
    # the law runs at every sample: powers as products (the constants run once per rig)
    body = function_source(f"control_law_fast{suffix}", state + [("kc", names)], rest,
                           doc + f" Same as control_law{suffix} with kc = control_constants{suffix}({c}, k).",
                           kind, products=True)
    return [head, body]


def _module(kind: str) -> str:
    args = _args()
    funcs = [function_source(name, [args[a] for a in an], exprs, doc, kind)
             for name, (an, exprs, doc) in function_exprs().items()]
    funcs += _fast_control(kind) + _fast_control(kind, "_ext")
    doc = (f"Flatness-based controller and flat parametrization of (27) ({kind}).\n\n"
           "c = coefficients(p) (p in PARAM_NAMES order); r1, r2 are the jets (y, y', ..., y⁽⁴⁾);\n"
           "k = (k10, ..., k14, k20, k21, k22); xi = (e1I, e2I).")
    return (module_header(doc, kind) + f"\nCONTROL_OUTPUTS = {CONTROL_OUTPUTS!r}\n"
            f"FLAT_OUTPUTS = {FLAT_OUTPUTS!r}\n\n\n" + "\n\n".join(funcs))


def generate() -> dict[str, str]:
    """file name -> source of the generated controller modules."""
    return {"controller_math.py": _module("math"), "controller_numpy.py": _module("numpy")}

"""Configuration flat outputs: n - 1 independent first integrals of the vector field η.

The outputs y must satisfy dy(η) = 0, i.e. η(y_j) = 0. Locally they always exist (a
one-dimensional distribution is integrable), but finding them means solving the
characteristic system dq_i/dq_k = η^i/η^k. Covered here:

* coordinates with η^i ≡ 0 are first integrals (e.g. η = ∂3 gives y = (q1, q2));
* a ratio η^i/η^k that depends only on q_k, the coordinates already known to be first
  integrals and constants of earlier steps: y_i = q_i - ∫ η^i/η^k dq_k (quadrature; this
  covers every constant η and the centre of oscillation of the planar ducted fan);
* a ratio that also depends on q_i itself: the scalar ODE is handed to ``sympy.dsolve`` and
  its constant of integration is solved for; the result is substituted into later ratios.

Not covered: characteristic systems that do not decouple this way (several unknowns in one
ratio, or ODEs that dsolve cannot solve or invert). Then :class:`OutputsNotFound` says so;
the rank condition still holds, only explicit outputs are missing.
"""
from __future__ import annotations

import sympy as sp

from .trigpoly import TrigAlgebra

__all__ = ["OutputsNotFound", "first_integrals"]


class OutputsNotFound(Exception):
    """The characteristic system of η is outside the solvable cases (see module text)."""


def _free_coords(expr, q):
    return sp.sympify(expr).free_symbols & set(q)


def _integral_for(i, k, f, q):
    """A first integral of dq_i/dq_k = f(q_k, q_i, constants)."""
    t, x = q[k], q[i]
    if x not in f.free_symbols:
        F = sp.integrate(f, t)
        if F.has(sp.Integral):
            raise OutputsNotFound(f"no closed-form integral of {f} d{t}")
        return x - F
    u = sp.Function("u")
    sol = sp.dsolve(sp.Eq(u(t).diff(t), f.subs(x, u(t))), u(t))
    sol = sol[0] if isinstance(sol, list) else sol
    C1 = sp.Symbol("C1")
    rhs = sol.rhs
    if C1 not in rhs.free_symbols:
        raise OutputsNotFound(f"dsolve gave no constant for dq_{i+1}/d{t} = {f}")
    consts = sp.solve(sp.Eq(rhs, x), C1)
    if not consts:
        raise OutputsNotFound(f"cannot solve the general solution {sol} for its constant")
    return consts[0]


def _try_with(k, eta, q, A, invariant):
    n = len(q)
    ratios = {i: A.simplify(eta[i] / eta[k]) for i in range(n) if i != k and i not in invariant}
    allowed = {q[k]} | {q[j] for j in invariant}
    solved = {}   # i -> first integral I_i(q)
    inverse = {}  # q_i -> expression in q_k and the constant c_i
    consts = {}   # c_i -> I_i(q)
    pending = list(ratios)
    while pending:
        progress = False
        for i in list(pending):
            f = ratios[i].subs(inverse)
            if _free_coords(f, q) - allowed - {q[i]}:
                continue
            I = _integral_for(i, k, f, q).subs(consts)
            solved[i] = I
            c = sp.Dummy(f"c{i + 1}")
            consts[c] = I
            sols = sp.solve(sp.Eq(I, c), q[i])
            if sols:
                inverse[q[i]] = sols[0]
            pending.remove(i)
            progress = True
        if not progress:
            raise OutputsNotFound(
                "the characteristic system dq_i/dq_%d = η^i/η^%d does not decouple" % (k + 1, k + 1))
    out = []
    for i in range(n):
        if i == k:
            continue
        out.append(q[i] if i in invariant else solved[i])
    return out


def first_integrals(eta, q, algebra: TrigAlgebra | None = None):
    """n - 1 functions y with η(y_j) = 0, and the index k of the complementing coordinate.

    Parameters
    ----------
    eta : sequence of Expr
        Components of η in the coordinates q.
    q : sequence of Symbol

    Returns
    -------
    (list of Expr, int)
        The outputs and the index k such that (y, q_k) are local coordinates (η^k ≢ 0).

    Raises
    ------
    OutputsNotFound
        If the characteristic system is not in the covered cases.

    Examples
    --------
    >>> import sympy as sp
    >>> x, y, th, e = sp.symbols("x y theta epsilon")
    >>> first_integrals([0, 0, 1], [x, y, th])
    ([x, y], 2)
    >>> first_integrals([e*sp.cos(th), e*sp.sin(th), 1], [x, y, th])
    ([-epsilon*sin(theta) + x, epsilon*cos(theta) + y], 2)
    """
    q = tuple(q)
    A = algebra or TrigAlgebra(q)
    eta = [sp.sympify(e) for e in eta]
    zero = [i for i in range(len(q)) if A.is_zero(eta[i])]
    candidates = [i for i in range(len(q)) if i not in zero]
    if not candidates:
        raise OutputsNotFound("η vanishes identically")
    # Prefer an angle as the parameter of the characteristics (an angle as the unknown of
    # an ODE brings inverse trig functions), then a component of η free of q.
    angles = {a.args[0] for e in eta for a in e.atoms(sp.sin, sp.cos, sp.tan)}
    candidates.sort(key=lambda i: (q[i] not in angles, bool(_free_coords(eta[i], q)), i))
    reasons, found = [], []
    for k in candidates:
        try:
            found.append((_tidy(_try_with(k, eta, q, A, set(zero)), A), k))
        except (OutputsNotFound, NotImplementedError, ValueError) as exc:
            reasons.append(f"q_{k + 1}: {exc}")
            continue
        if all(_rational(y, A) for y in found[-1][0]):
            break  # good enough; further dsolve attempts only cost time
    if not found:
        raise OutputsNotFound("; ".join(reasons))
    # Several completing coordinates may work; keep the simplest outputs (rational in
    # q, sin q, cos q preferred: inverse trig from dsolve brings branches and roots).
    return min(found, key=lambda f: (not all(_rational(y, A) for y in f[0]),
                                     sum(sp.count_ops(y) for y in f[0])))


def _rational(expr, A: TrigAlgebra) -> bool:
    try:
        A.to_poly(expr)
    except Exception:
        return False
    return not sp.sympify(expr).has(sp.Piecewise, sp.Pow) or all(
        p.exp.is_Integer for p in sp.sympify(expr).atoms(sp.Pow))


def _tidy(outputs, A: TrigAlgebra):
    """The shortest of a few exactly equal forms of each output."""
    out = []
    for y in outputs:
        forms = [y]
        if _rational(y, A):
            s = A.simplify(y)
            forms += [s, sp.expand(s)]
        out.append(min(forms, key=sp.count_ops))
    return out

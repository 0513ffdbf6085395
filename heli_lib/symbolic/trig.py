"""Polynomial reduction of trigonometric expressions modulo sin² + cos² - 1.

``simplify``/``trigsimp`` on the helicopter's matrices are slow and give no canonical form.
Writing s_i = sin q_i, c_i = cos q_i makes every entry a polynomial in (s, c); replacing
c_i² by 1 - s_i² until every c_i has degree at most one gives a *canonical* representative
of the expression modulo the ideal (s_i² + c_i² - 1). Two expressions are equal as functions
exactly when their reductions agree, so this also decides zero-equivalence.
"""
from __future__ import annotations

from functools import reduce
from typing import Sequence

import sympy as sp

__all__ = ["trig_reduce", "to_polynomial", "from_polynomial", "trig_equal"]


def _sc(q: Sequence[sp.Symbol]):
    s = [sp.Dummy(f"s_{x}") for x in q]
    c = [sp.Dummy(f"c_{x}") for x in q]
    return s, c


def to_polynomial(expr: sp.Expr, q: Sequence[sp.Symbol], s, c) -> sp.Expr:
    """Replace sin(q_i), cos(q_i) by the symbols s_i, c_i (expanding sums of angles first)."""
    expr = sp.sympify(expr)
    # sin(q1 + q2), cos(2 q3), ...: expand to functions of single angles first
    if any(f.args[0] not in q for f in expr.atoms(sp.sin, sp.cos, sp.tan)):
        expr = sp.expand_trig(expr)
    rep = {}
    for qi, si, ci in zip(q, s, c):
        rep[sp.sin(qi)] = si
        rep[sp.cos(qi)] = ci
        rep[sp.tan(qi)] = si / ci
    return expr.xreplace(rep)


def from_polynomial(expr: sp.Expr, q, s, c) -> sp.Expr:
    rep = {}
    for qi, si, ci in zip(q, s, c):
        rep[si] = sp.sin(qi)
        rep[ci] = sp.cos(qi)
    return expr.xreplace(rep)


def _reduce_poly(num: sp.Expr, s, c) -> sp.Expr:
    """Reduce a polynomial in (s, c) (other symbols are coefficients) modulo s²+c²-1."""
    num = sp.expand(num)
    if num == 0:
        return num
    gens = list(s) + list(c)
    poly = sp.Poly(num, *gens)
    n = len(s)
    out = {}
    for monom, coeff in poly.terms():
        # c^k = c^(k mod 2) (1 - s²)^(k div 2), expanded binomially
        terms = {tuple(monom[:n]) + tuple(k % 2 for k in monom[n:]): coeff}
        for i, k in enumerate(monom[n:]):
            h = k // 2
            if h == 0:
                continue
            new = {}
            for m, cf in terms.items():
                for j in range(h + 1):
                    mm = list(m)
                    mm[i] += 2 * j
                    key = tuple(mm)
                    new[key] = new.get(key, 0) + cf * sp.binomial(h, j) * (-1) ** j
            terms = new
        for m, cf in terms.items():
            out[m] = out.get(m, 0) + cf
    res = 0
    for m, cf in out.items():
        cf = sp.expand(cf)
        if cf != 0:
            res += cf * reduce(lambda a, b: a * b, [g**e for g, e in zip(gens, m)], sp.Integer(1))
    return res


def trig_reduce(expr, q: Sequence[sp.Symbol]):
    """Canonical form of a trigonometric polynomial (or rational function) in the angles q.

    Works elementwise on matrices. Numerator and denominator are reduced separately.

    Examples
    --------
    >>> x, a = sp.symbols("x a")
    >>> trig_reduce(a * sp.sin(x)**2 + a * sp.cos(x)**2, [x])
    a
    >>> trig_reduce(sp.cos(x)**3, [x])
    -sin(x)**2*cos(x) + cos(x)
    """
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(lambda e: trig_reduce(e, q))
    s, c = _sc(q)
    p = to_polynomial(expr, q, s, c)
    num, den = sp.fraction(sp.together(p)) if p.is_rational_function(*s, *c) and not p.is_polynomial(*s, *c) else (p, 1)
    num = _reduce_poly(num, s, c)
    if den != 1:
        den = _reduce_poly(den, s, c)
    return from_polynomial(sp.sympify(num) / den, q, s, c)


def trig_equal(a, b, q: Sequence[sp.Symbol]) -> bool:
    """True when a - b reduces to zero modulo sin² + cos² - 1 (elementwise for matrices).

    >>> x = sp.Symbol("x")
    >>> trig_equal(sp.cos(2 * x), 1 - 2 * sp.sin(x)**2, [x])
    True
    """
    d = sp.Matrix(a) - sp.Matrix(b) if isinstance(a, sp.MatrixBase) else sp.Matrix([a - b])
    return all(trig_reduce(sp.expand_trig(e), q) == 0 for e in d)

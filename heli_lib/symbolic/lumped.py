"""Lumped parameters: split model expressions into parameter-only coefficients and monomials.

Every entry of D, C q' + g, B and U is a polynomial in (sin q_i, cos q_i, q'_i) whose
coefficients depend on the parameters only. Computing those coefficients once per rig
(``lumped_parameters(p)``) instead of at every call makes the generated runtime code
several times faster; it is also the classical base-parameter form used in identification.
"""
from __future__ import annotations

from typing import Sequence

import sympy as sp

from .trig import TrigAlgebra


class Lumper:
    """Collects the distinct coefficients of many expressions as symbols k0, k1, ...

    >>> x, a, b = sp.symbols("x a b")
    >>> L = Lumper([x], [])
    >>> L.rewrite(a * b * sp.sin(x) + 2 * sp.cos(x)), L.rewrite(-a * b * sp.cos(x))
    (k0*sin(x) + 2*cos(x), -k0*cos(x))
    >>> L.coefficients
    [a*b]
    """

    def __init__(self, angles: Sequence[sp.Symbol], rates: Sequence[sp.Symbol], prefix: str = "k"):
        self.angles, self.rates = list(angles), list(rates)
        self.algebra = TrigAlgebra(self.angles)   # the one sin/cos <-> s/c mapping
        self.s, self.c = list(self.algebra.s), list(self.algebra.c)
        self.prefix = prefix
        self.coefficients: list[sp.Expr] = []
        self.symbols: list[sp.Symbol] = []
        self._index: dict[sp.Expr, int] = {}

    def _symbol_for(self, coeff: sp.Expr) -> sp.Expr:
        if coeff.is_number:
            return coeff
        for sign in (1, -1):
            i = self._index.get(sp.expand(sign * coeff))
            if i is not None:
                return sign * self.symbols[i]
        k = sp.Symbol(f"{self.prefix}{len(self.symbols)}", real=True)
        self._index[coeff] = len(self.symbols)
        self.coefficients.append(coeff)
        self.symbols.append(k)
        return k

    def rewrite(self, expr: sp.Expr) -> sp.Expr:
        """``expr`` with every parameter coefficient replaced by its lumped symbol."""
        e = sp.expand(self.algebra.to_poly(expr))
        gens = self.s + self.c + self.rates
        if e == 0:
            return sp.Integer(0)
        poly = sp.Poly(e, *gens)
        out = sp.Integer(0)
        for monom, coeff in poly.terms():
            m = self.algebra.from_poly(sp.Mul(*[g**k for g, k in zip(gens, monom)]))
            out += self._symbol_for(sp.expand(coeff)) * m
        return out

    def rewrite_all(self, exprs):
        """Elementwise :meth:`rewrite` of a scalar, list, or list of lists."""
        if isinstance(exprs, sp.MatrixBase):
            exprs = exprs.tolist()
        if isinstance(exprs, list):
            return [self.rewrite_all(e) for e in exprs]
        return self.rewrite(exprs)

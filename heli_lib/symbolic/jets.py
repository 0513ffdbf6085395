"""Symbols for reference jets and gains, and the total time derivative along the model.

Shared by the symbolic flat parametrization and the symbolic controller (SymPy; build
time only). A *jet* is a signal and its derivatives, ``r1_0 .. r1_5`` for y1 = q1 and
``r2_0 .. r2_5`` for y2 = q2.
"""
from __future__ import annotations

from functools import cache
from typing import Mapping

import sympy as sp

__all__ = ["JET_ORDER", "reference_jets", "gain_symbols", "integrator_symbols", "total_derivative"]

JET_ORDER = 6  # r_k for k = 0..5: one above what any law needs, so derivatives stay closed


@cache
def reference_jets() -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """(r1_0..r1_5), (r2_0..r2_5): desired q1, q2 and their time derivatives.

    >>> reference_jets()[1][:3]
    (r2_0, r2_1, r2_2)
    """
    return (tuple(sp.symbols(f"r1_0:{JET_ORDER}", real=True)),
            tuple(sp.symbols(f"r2_0:{JET_ORDER}", real=True)))


@cache
def gain_symbols() -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """(k10..k14) of the travel error system (31) and (k20..k22) of the elevation one (28)."""
    return (tuple(sp.symbols("k10:15", real=True)), tuple(sp.symbols("k20:23", real=True)))


@cache
def integrator_symbols() -> tuple[sp.Symbol, sp.Symbol]:
    """e1I = ∫(q1 - q1d) dt and e2I = ∫(q2 - q2d) dt."""
    return sp.symbols("e1I e2I", real=True)


def total_derivative(expr: sp.Expr, rates: Mapping[sp.Symbol, sp.Expr]) -> sp.Expr:
    """d/dt of ``expr`` by the chain rule, where ``rates`` maps each symbol to its derivative.

    Symbols missing from ``rates`` are constants.

    >>> x, v, a = sp.symbols("x v a")
    >>> total_derivative(x**2 * v, {x: v, v: a})
    a*x**2 + 2*v**2*x
    """
    return sp.Add(*[expr.diff(s) * r for s, r in rates.items() if expr.has(s)])


def reference_rates() -> dict[sp.Symbol, sp.Symbol]:
    """r_k -> r_{k+1} for both jets (the highest entry has no rate: it must not appear)."""
    out = {}
    for jet in reference_jets():
        for k in range(JET_ORDER - 1):
            out[jet[k]] = jet[k + 1]
    return out

"""The flatness-based tracking controller (28)-(32), derived in SymPy (build time only).

Step by step, each a function:

1. :func:`elevation_law` — the error system (28) for e2 = q2 - q2d fixes q2'' = v2;
   solving (27b) for u1 gives (29).
2. :func:`travel_derivatives` — q1'' is (27a); q1⁽³⁾ and q1⁽⁴⁾ are total time derivatives
   along (27) with u1, u1', u1'' as unknown signals (30). q1⁽⁴⁾ is affine in u2.
3. :func:`u1_derivatives` — u1' and u1'' as total derivatives of (29) along the closed
   loop; u1'' contains q3'' and hence u2.
4. :func:`travel_law` — equating q1⁽⁴⁾ with the error system (31) and solving for u2 (32).

The laws keep the computed values ``u1`` and ``u1d`` (= u1') as symbols where they appear;
the code generator evaluates them first, so the expressions stay small.

Every step takes ``extended``: the same derivation on the extended (27) of
:mod:`.simplified` (an asymmetric rig, ``a4``, ``a_dy``, and known joint torques whose jets
``tau_i_k`` are signals of time, as the reference is).
"""
from __future__ import annotations

from functools import cache

import sympy as sp

from . import model as M
from .jets import (gain_symbols, integrator_symbols, reference_jets, reference_rates,
                   total_derivative)
from .simplified import input_symbols, simplified_dynamics, torque_rates

__all__ = ["signal_symbols", "closed_loop_rates", "elevation_law", "travel_derivatives",
           "u1_derivatives", "travel_law", "u2_coefficient", "error_signals"]


@cache
def signal_symbols() -> tuple[sp.Symbol, sp.Symbol]:
    """u1d = u1' and u1dd = u1'' as symbols."""
    return sp.symbols("u1d u1dd", real=True)


@cache
def elevation_symbols() -> tuple[sp.Symbol, sp.Symbol, sp.Symbol]:
    """v2 (the desired q2'' of (28)) and its derivatives v2d, v2dd as symbols."""
    return sp.symbols("v2 v2d v2dd", real=True)


def closed_loop_rates(extended: bool = False) -> dict[sp.Symbol, sp.Expr]:
    """Time derivatives of every symbol along (27) closed by (29), with u1, u1' as signals.

    (29) makes q2'' = v2 exactly, so q2'' is the symbol v2 (computed once) instead of
    (27b) with u1 substituted; q1'' and q3'' are (27a), (27c).
    """
    q, dq = M.coordinates()
    f = simplified_dynamics(extended)
    (r1, r2), (e1I, e2I) = reference_jets(), integrator_symbols()
    u1, _ = input_symbols()
    u1d, u1dd = signal_symbols()
    v2, v2d, v2dd = elevation_symbols()
    rates = {q[i]: dq[i] for i in range(3)}
    rates.update({dq[0]: f[0], dq[1]: v2, dq[2]: f[2]})
    rates.update({e1I: q[0] - r1[0], e2I: q[1] - r2[0], u1: u1d, u1d: u1dd,
                  v2: v2d, v2d: v2dd})
    rates.update(reference_rates())
    if extended:
        rates.update(torque_rates())
    return rates


@cache
def elevation_signals() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """v2 of (28) and its derivatives v2', v2'' along the closed loop (q2'' = v2)."""
    _, k2 = gain_symbols()
    _, e2I = integrator_symbols()
    r2 = reference_jets()[1]
    e = error_signals()
    v2 = r2[2] - k2[2] * e["e2d"] - k2[1] * e["e2"] - k2[0] * e2I
    rates = closed_loop_rates()
    v2s = elevation_symbols()[0]
    v2d = total_derivative(v2, rates)          # contains q2'' = v2 (the symbol)
    v2dd = total_derivative(v2d.xreplace({v2s: v2}), rates)
    return v2, v2d, v2dd


@cache
def error_signals() -> dict[str, sp.Expr]:
    """e1, e1', e2, e2' in the state and the reference."""
    q, dq = M.coordinates()
    r1, r2 = reference_jets()
    return {"e1": q[0] - r1[0], "e1d": dq[0] - r1[1], "e2": q[1] - r2[0], "e2d": dq[1] - r2[1]}


@cache
def elevation_law(extended: bool = False) -> tuple[sp.Expr, sp.Expr]:
    """(v2, u1): the desired q2'' of (28) and the thrust sum (29) that achieves it.

    u1 is returned in terms of the symbol v2.

    >>> v2, U1 = elevation_law()
    >>> v2
    -e2I*k20 - k21*(q2 - r2_0) - k22*(dq2 - r2_1) + r2_2
    >>> U1
    (-a1*cos(q2) + a2*sin(q2) - a3*sin(q2)*cos(q3) - d22*v2)/(a_x*cos(q3))
    """
    v2 = elevation_signals()[0]
    v2s = elevation_symbols()[0]
    u1, _ = input_symbols()
    f2 = simplified_dynamics(extended)[1]
    sol = sp.solve(sp.Eq(f2, v2s), u1, dict=True)
    if len(sol) != 1:  # pragma: no cover - (27b) is affine in u1
        raise RuntimeError("(27b) is not uniquely solvable for u1")
    return v2, sp.together(sol[0][u1])


@cache
def travel_derivatives(extended: bool = False) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """q1'', q1⁽³⁾, q1⁽⁴⁾ along (27), with u1, u1', u1'' as symbols (eq. 30)."""
    rates = closed_loop_rates(extended)
    q1dd = simplified_dynamics(extended)[0]
    # no expand: the chain-rule structure keeps the generated code short after cse
    q1ddd = total_derivative(q1dd, rates)
    q1dddd = total_derivative(q1ddd, rates)
    return q1dd, q1ddd, q1dddd


@cache
def u1_derivatives(extended: bool = False) -> tuple[sp.Expr, sp.Expr]:
    """u1' and u1'' of the law (29) along the closed loop.

    u1' keeps u1 as a symbol (through q2'' = f2(u1)); u1'' keeps u1 and u1' and contains
    u2 (through q3'').
    """
    rates = closed_loop_rates(extended)
    _, U1 = elevation_law(extended)
    U1d = total_derivative(U1, rates)
    U1dd = total_derivative(U1d, rates)
    return U1d, U1dd


@cache
def travel_law(extended: bool = False) -> tuple[sp.Expr, sp.Expr]:
    """(u2, coefficient): the law (32) from (30) = (31), and the coefficient of u2 in q1⁽⁴⁾.

    ``u2`` contains ``u1`` and ``u1d`` as symbols (their laws come first).
    """
    (k1, _), (e1I, _) = gain_symbols(), integrator_symbols()
    r1 = reference_jets()[0]
    u1, u2 = input_symbols()
    _, u1dd = signal_symbols()
    e = error_signals()
    q1dd, q1ddd, q1dddd = travel_derivatives(extended)
    _, U1dd = u1_derivatives(extended)
    q4 = q1dddd.xreplace({u1dd: U1dd})
    alpha = q4.diff(u2)
    if alpha.has(u2):  # pragma: no cover - guaranteed by the structure of (27)
        raise RuntimeError("q1'''' is not affine in u2")
    beta = q4.xreplace({u2: 0})
    target = (r1[4] - k1[4] * (q1ddd - r1[3]) - k1[3] * (q1dd - r1[2]) - k1[2] * e["e1d"]
              - k1[1] * e["e1"] - k1[0] * e1I)
    return (target - beta) / alpha, alpha


@cache
def u2_coefficient(extended: bool = False) -> sp.Expr:
    """The factor of the coefficient of u2 in q1⁽⁴⁾ that can vanish away from c2, c3 = 0.

    >>> u2_coefficient()
    a3*sin(q2)*sin(q3)**2 + a_x*u1
    """
    u1, _ = input_symbols()
    _, alpha = travel_law(extended)
    # express the integrator state through u1 (law (29)), so the factor comes out clean
    v2s = elevation_symbols()[0]
    _, U1 = elevation_law(extended)
    v2_of_u1 = sp.solve(sp.Eq(U1, u1), v2s)[0]
    alpha = sp.factor(M.reduce(sp.expand(alpha.subs(v2s, v2_of_u1))))
    factors = [f for f in sp.Mul.make_args(alpha) if f.has(u1)]
    if len(factors) != 1:  # pragma: no cover
        raise RuntimeError(f"unexpected structure of the u2 coefficient: {alpha}")
    return sp.expand(factors[0] if factors[0].as_coeff_Mul()[0] > 0 else -factors[0])

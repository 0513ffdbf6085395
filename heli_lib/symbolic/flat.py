"""The flat parametrization of the simplified model (27), derived in SymPy (build time only).

With y = (q1, q2) given as jets ``r1_k``, ``r2_k`` (k-th derivatives):

* (27b) with q2 = y2, q2'' = y2'' gives u1 as a function of q3 and y2, y2'';
* (27a) with that u1 gives the implicit equation R(q3; y1'', y2, y2'') = 0 for the pitch;
* implicit differentiation gives q3' and q3'' (needs y up to y⁽⁴⁾);
* (27c) gives u2.

The numeric side (:mod:`heli_lib.control.flat`) finds the root of R by bracketing.
Each function takes ``extended``: the same steps on the extended (27) of
:mod:`.simplified` (asymmetric rig, known joint torques as jets ``tau_i_k``).

>>> R = implicit_equation()        # d11 y1'' c3 - s3 cos y2 (d22 y2'' + a1 cos y2 - ...)
>>> R
-a1*sin(q3)*cos(r2_0)**2 + a2*sin(q3)*sin(r2_0)*cos(r2_0) - a3*sin(q3)*sin(r2_0)*cos(q3)*cos(r2_0) + d11*r1_2*cos(q3) - d22*r2_2*sin(q3)*cos(r2_0)
"""
from __future__ import annotations

from functools import cache

import sympy as sp

from . import model as M
from .jets import reference_jets, reference_rates, total_derivative
from .simplified import input_symbols, simplified_dynamics, torque_rates

__all__ = ["pitch_rate_symbol", "flat_thrust_sum", "implicit_equation", "pitch_derivatives",
           "flat_thrust_difference"]


@cache
def pitch_rate_symbol() -> sp.Symbol:
    """q3' as a symbol (computed before q3'')."""
    return sp.Symbol("q3d", real=True)


def _on_outputs(expr):
    q, dq = M.coordinates()
    r1, r2 = reference_jets()
    return expr.subs({q[0]: r1[0], q[1]: r2[0], dq[0]: r1[1], dq[1]: r2[1]})


@cache
def flat_thrust_sum(extended: bool = False) -> sp.Expr:
    """u1(q3, y2, y2'') from (27b)."""
    u1, _ = input_symbols()
    r2 = reference_jets()[1]
    f2 = _on_outputs(simplified_dynamics(extended)[1])
    return sp.solve(sp.Eq(f2, r2[2]), u1)[0]


@cache
def implicit_equation(extended: bool = False) -> sp.Expr:
    """R(q3, y) = 0: (27a) with u1 of (27b), cleared of denominators (d11 cos q3 d22)."""
    u1, _ = input_symbols()
    r1 = reference_jets()[0]
    f1 = _on_outputs(simplified_dynamics(extended)[0]).subs(u1, flat_thrust_sum(extended))
    num, _ = sp.fraction(sp.together(r1[2] - f1))
    return sp.expand(num)


def _rates(extended: bool = False):
    q, _ = M.coordinates()
    rates = dict(reference_rates())
    if extended:
        rates.update(torque_rates())
    rates[q[2]] = pitch_rate_symbol()
    return rates


@cache
def pitch_derivatives(extended: bool = False) -> tuple[sp.Expr, sp.Expr]:
    """(q3', q3'') by implicit differentiation of R; q3'' keeps q3' as the symbol ``q3d``."""
    q, _ = M.coordinates()
    q3d = pitch_rate_symbol()
    R = implicit_equation(extended)
    dR = total_derivative(R, _rates(extended))
    # dR is affine in q3d: q3d = -(dR at q3d = 0) / (dR/dq3d) = -R_t / R_q3
    q3d_expr = -dR.subs(q3d, 0) / R.diff(q[2])
    q3dd_expr = total_derivative(q3d_expr, _rates(extended))
    return q3d_expr, q3dd_expr


@cache
def flat_thrust_difference(extended: bool = False) -> sp.Expr:
    """u2(q3, q3'', u1) from (27c), with q3'' as the symbol ``q3dd``.

    In the paper's (27) u1 does not enter (27c); in the extended one (``a_dy != 0``) u1 is
    the flat thrust sum of (27b), substituted here.
    """
    u1, u2 = input_symbols()
    f3 = _on_outputs(simplified_dynamics(extended)[2])
    sol = sp.solve(sp.Eq(f3, sp.Symbol("q3dd", real=True)), u2)[0]
    return sol.subs(u1, flat_thrust_sum(extended)) if extended else sol

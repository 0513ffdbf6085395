"""The PDE condition (24): which annihilators ζ give rank V ≤ n - 1.

rank V ≤ n - 1 means every n x n minor of V = [ζ, ∇_{∂1}ζ, ..., ∇_{∂n}ζ] vanishes. With ζ
left as unknown functions this is a system of first-order PDEs in the components of ζ. For
the helicopter (n = 3, constant diagonal D, ζ¹ = 1, ζ independent of q1) only one minor
survives, det[ζ, ∂2ζ, ∂3ζ] = ∂2ζ² ∂3ζ³ - ∂3ζ² ∂2ζ³ = 0, which is (24).
"""
from __future__ import annotations

import itertools
from typing import Sequence

import sympy as sp

from .connection import christoffel_first_kind, lowered_covariant_derivative
from .errors import FlatnessError

__all__ = ["rank_conditions", "modified_annihilator_condition"]


def rank_conditions(D, q: Sequence[sp.Symbol], zeta) -> list[sp.Expr]:
    """The distinct nonzero n x n minors of V; rank V ≤ n - 1 iff all vanish.

    ``zeta`` may contain undefined functions (then the minors are PDE expressions).
    Minors are of V itself (the lowered minor divided by det D).

    Examples
    --------
    >>> q = sp.symbols("q1:3")
    >>> f = sp.Function("f")(q[1])
    >>> rank_conditions(sp.eye(2), q, [1, f])
    [Derivative(f(q2), q2)]
    """
    q = tuple(q)
    n = len(q)
    D = sp.Matrix(D)
    zeta = sp.Matrix(zeta)
    if zeta.shape != (n, 1):
        raise FlatnessError(f"zeta must have {n} components, got shape {zeta.shape}")
    G1 = christoffel_first_kind(D, q)
    cols = [D * zeta] + [lowered_covariant_derivative(D, q, zeta, i, G1) for i in range(n)]
    V = sp.Matrix.hstack(*cols)
    detD = sp.factor(D.det())
    if detD == 0:
        raise FlatnessError("metric D is singular")
    out = []
    for cc in itertools.combinations(range(n + 1), n):
        m = sp.factor(sp.cancel(V.extract(list(range(n)), list(cc)).det() / detD))
        if m != 0 and not any(sp.cancel(m - o) == 0 or sp.cancel(m + o) == 0 for o in out):
            out.append(m)
    return out


def modified_annihilator_condition(D, q: Sequence[sp.Symbol], *, fixed: dict | None = None,
                                   independent_of: Sequence[sp.Symbol] | None = None):
    """Condition (24) on a general ζ with some components fixed.

    Parameters
    ----------
    D : Matrix
        The metric (constant for the paper's simplified model).
    q : sequence of Symbol
    fixed : dict, optional
        Component index -> value; default ``{0: 1}`` (ζ¹ = 1, as in the paper).
    independent_of : sequence of Symbol, optional
        Coordinates the free components do not depend on; default ``(q[0],)``.

    Returns
    -------
    (Matrix, list of Expr)
        The general ζ (undefined functions ``zeta2``, ... of the other coordinates) and the
        PDE expressions that must all vanish.

    Examples
    --------
    The paper's (24) for D = diag(d11, d22, d33):

    >>> q = sp.symbols("q1:4"); d = sp.symbols("d11 d22 d33", positive=True)
    >>> zeta, conds = modified_annihilator_condition(sp.diag(*d), q)
    >>> zeta.T
    Matrix([[1, zeta2(q2, q3), zeta3(q2, q3)]])
    >>> z2, z3 = zeta[1], zeta[2]
    >>> sp.expand(conds[0] - (z2.diff(q[1])*z3.diff(q[2]) - z2.diff(q[2])*z3.diff(q[1])))
    0
    >>> len(conds)
    1
    """
    q = tuple(q)
    fixed = {0: 1} if fixed is None else dict(fixed)
    independent_of = (q[0],) if independent_of is None else tuple(independent_of)
    args = [qi for qi in q if qi not in independent_of]
    zeta = sp.Matrix([fixed[i] if i in fixed else sp.Function(f"zeta{i + 1}")(*args)
                      for i in range(len(q))])
    return zeta, rank_conditions(D, q, zeta)
